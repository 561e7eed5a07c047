# Best of Optuna study 'ppo_v0_0.15': trial 0, tracking score -0.0332 (minus the mean penalized RMS error, m, on the training tasks) after 1000000 steps
# python -m agents.train --algo ppo --env SphereRoll-v0 --control-dt 0.15 --hyperparams-file agents/hyperparams/tuned/ppo_SphereRoll-v0_dt0.15.yml
SphereRoll-v0:
  n_envs: 64
  n_timesteps: 10000000.0
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
  gamma_horizon: 4.0
  n_steps: 128
  batch_size: 2048
  n_epochs: 10
  learning_rate: lin_0.0005
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
      pi:
      - 64
      - 64
      vf:
      - 128
      - 128
    activation_fn: tanh
    log_std_init: -1.5
    ortho_init: true
  squared_error_weight: 0.0
  randomize:
    sphere_mass: 0.0
    pendulum_mass: 0.0
