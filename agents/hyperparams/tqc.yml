# TQC (sb3-contrib, the `recurrent` extra) hyperparameters for agents.train: SAC's settings of
# sac.yml (see the reasons there), with TQC's own at sb3-contrib's defaults: two critics of 25
# quantiles each, the top 2 of each dropped from the target. A cell's tuned SAC file
# (agents/hyperparams/tuned/sac_<env>_dt<dt>.yml) can be passed with --hyperparams-file as it is.
SphereRoll-v1: &sphere
  n_envs: 6
  n_timesteps: 4.2e+5
  policy: MlpPolicy
  normalize: false
  reward_scale: 10.0
  action_scale: 0.4
  gamma_horizon: 4.0
  learning_rate: 7.0e-4
  n_steps: 5
  buffer_size: 300000
  batch_size: 256
  learning_starts: 3000
  train_freq: 1
  gradient_steps: 3
  tau: 0.01
  ent_coef: auto_0.01
  target_entropy: -4.0
  top_quantiles_to_drop_per_net: 2
  use_sde: false
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: relu
    n_quantiles: 25
    n_critics: 2

SphereRoll-v0: *sphere
