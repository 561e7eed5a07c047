# SAC hyperparameters for agents.train, rl-zoo style: one entry per env id (see ppo.yml for the
# extension keys). Differences from SB3's defaults that make SAC learn SphereRoll:
#   normalize: false     raw SI observations. VecNormalize's running statistics are dominated by the
#                        wild states of the first random/high-entropy steps (pendulum spinning at
#                        tens of rad/s, errors of metres), which squeezes the states that matter for
#                        tracking (mm, 0.1 rad) into ~1e-2 of the network's input range, and keeps
#                        shifting under the critic.
#   action_scale: 0.4    the agent acts in +-1 N m (0.4 x 2.5 N m) instead of +-2.5 N m: random
#                        warm-up actions, initial exploration and the entropy-target noise all shrink
#                        by 2.5x; +-1 N m costs the LQR nothing on the paper circle (16.3 vs 16.0 mm).
#   ent_coef: auto_0.01, target_entropy: -4   less exploration noise (std ~0.03 of the range).
#   n_steps: 5           5-step returns (SB3 >= 2.x NStepReplayBuffer, timeouts handled): the value
#                        of a 4 s horizon (40 steps) propagates 5x faster and the critic's
#                        pessimism (Q well below the Monte-Carlo return) shrinks.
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
  use_sde: false
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: relu

SphereRoll-v0: *sphere
