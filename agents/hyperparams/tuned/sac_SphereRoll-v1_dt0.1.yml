# Best of Optuna study 'sac_v1_0.1': trial 7, tracking score -0.1065 (minus the mean penalized RMS error, m, on the training tasks) after 150000 steps
# python -m agents.train --algo sac --env SphereRoll-v1 --control-dt 0.1 --hyperparams-file agents/hyperparams/tuned/sac_SphereRoll-v1_dt0.1.yml
SphereRoll-v1:
  n_envs: 6
  n_timesteps: 420000.0
  policy: MlpPolicy
  normalize: false
  reward_scale: 10.0
  action_scale: 0.4
  gamma_horizon: 4.0
  learning_rate: 0.00018624332660159383
  n_steps: 8
  buffer_size: 300000
  batch_size: 256
  learning_starts: 3000
  train_freq: 1
  gradient_steps: 3
  tau: 0.01
  ent_coef: auto_0.01
  target_entropy: -2.919031802023599
  use_sde: false
  policy_kwargs:
    net_arch:
    - 128
    - 128
    activation_fn: relu
  squared_error_weight: 0.0
  randomize:
    sphere_mass: 0.1
    pendulum_mass: 0.1
