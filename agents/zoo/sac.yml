# rl-zoo3 hyperparameters for SAC on SphereRoll (python -m rl_zoo3.train --conf-file ...).
# The zoo builds single envs with gym.make(env_id, **env_kwargs) in a DummyVecEnv; here they
# run random circles (radius 0.5-1.5 m, period 15-30 s) at the paper's 0.1 s control period.
# Override with --env-kwargs task:"'step'" control_dt:0.15 and --hyperparams key:value.
SphereRoll-v1: &sphere
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  n_envs: 1
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_kwargs:
    task: circle
    control_dt: 0.1
  learning_rate: !!float 7e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 3000
  ent_coef: 'auto'
  gamma: 0.975
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[128, 128])"

SphereRoll-v0: *sphere
