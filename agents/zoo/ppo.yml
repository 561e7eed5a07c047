# rl-zoo3 hyperparameters for PPO on SphereRoll (python -m rl_zoo3.train --conf-file ...).
# Single envs in a DummyVecEnv (the zoo's way); agents.train runs the native vector env and
# is much faster. Random circles at the paper's 0.1 s control period by default.
SphereRoll-v1: &sphere
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_kwargs:
    task: circle
    control_dt: 0.1
  n_steps: 256
  batch_size: 512
  n_epochs: 10
  learning_rate: lin_5e-4
  gamma: 0.975
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-1.5, net_arch=dict(pi=[64, 64], vf=[128, 128]))"

SphereRoll-v0: *sphere
