# sac.yml's SphereRoll-v1 settings with both masses randomized by +-30 % (the widest range
# agents.tune searches; hand-set, not tuned): the sac.yml agent at 0.1 s ran away on robots
# with both masses 20 % lighter. The shipped SAC agent of SphereRoll-v1 at 0.1 s trained with
# python -m agents.train --algo sac --env SphereRoll-v1 --task mixed --control-dt 0.1 \
#   --timesteps 420000 --seed 0 --hyperparams-file agents/hyperparams/sac_randomized.yml
SphereRoll-v1:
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
  use_sde: false
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: relu
  randomize:
    sphere_mass: 0.3
    pendulum_mass: 0.3
