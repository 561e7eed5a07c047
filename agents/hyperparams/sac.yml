# SAC hyperparameters for agents.train, rl-zoo style: one entry per env id.
# Extensions beyond SB3's SAC arguments: see ppo.yml (n_envs, n_timesteps, normalize,
# gamma_horizon, "lin_<x>" learning rates, activation_fn names).
SphereRoll-v1: &sphere
  n_envs: 6
  n_timesteps: 4.0e+5
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  reward_scale: 10.0
  gamma_horizon: 4.0
  learning_rate: 7.0e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 3000
  train_freq: 1
  gradient_steps: 3
  tau: 0.01
  ent_coef: auto
  target_entropy: -2.0
  use_sde: false
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: relu

SphereRoll-v0: *sphere
