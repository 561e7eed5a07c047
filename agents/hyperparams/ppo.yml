# PPO hyperparameters for agents.train, rl-zoo style: one entry per env id.
# Extensions of agents.train beyond SB3's PPO arguments:
#   n_envs, n_timesteps, policy, normalize (VecNormalize keyword arguments or false),
#   gamma_horizon: time constant in s; gamma = exp(-control_dt / gamma_horizon) unless gamma
#   is given, so the discounting means the same time span at every control period.
#   learning_rate: a number or "lin_<x>" (linear decay from x to 0).
#   policy_kwargs.activation_fn: "tanh", "relu" or "elu".
#   reward_scale: multiplies the reward; squared_error_weight (1/m): adds
#   -control_dt * w * error^2 to it (training only; both default to no change).
#   randomize: the env's domain randomization {field: r} (e.g. {sphere_mass: 0.2}), for the
#   training and the evaluation-callback envs (default: the nominal plant).
SphereRoll-v1: &sphere
  n_envs: 64
  n_timesteps: 1.0e+7
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  gamma_horizon: 4.0
  n_steps: 128
  batch_size: 2048
  n_epochs: 10
  learning_rate: lin_5.0e-4
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [128, 128]}
    activation_fn: tanh
    log_std_init: -1.5
    ortho_init: true

SphereRoll-v0: *sphere

# The 3D robot in MuJoCo, ~1/15 of SphereRoll-v1's steps per second: fewer envs, a shorter run
# and small, careful updates, made to fine-tune a SphereRoll-v1 agent (--init-from): with
# lin_1.5e-4 and the v1 exploration noise the fine-tuned agent collapsed after 1 M steps.
SphereRoll3D-v1: &sphere3d
  <<: *sphere
  n_envs: 16
  n_timesteps: 2.0e+6
  learning_rate: lin_5.0e-5
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  clip_range: 0.1
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [128, 128]}
    activation_fn: tanh
    log_std_init: -2.5
    ortho_init: true

# SphereRoll3D-v2 (the axle tilt observed): the same settings, made to fine-tune the 3D
# follower's distilled actor (python -m studies.distill3d, then --init-from).
SphereRoll3D-v2: *sphere3d
