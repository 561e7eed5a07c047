# Best of Optuna study 'sbx_tqc_v1_0.15': trial 0, tracking score -0.05658 (minus the mean penalized RMS error, m, on the training tasks) after 150000 steps
# python -m agents.train --algo sbx_tqc --env SphereRoll-v1 --control-dt 0.15 --hyperparams-file agents/hyperparams/tuned/sbx_tqc_SphereRoll-v1_dt0.15.yml
SphereRoll-v1:
  n_envs: 6
  n_timesteps: 420000.0
  policy: MlpPolicy
  normalize: false
  reward_scale: 10.0
  action_scale: 0.4
  gamma_horizon: 4.0
  learning_rate: 0.0005978616623384385
  n_steps: 5
  buffer_size: 300000
  batch_size: 256
  learning_starts: 3000
  train_freq: 1
  gradient_steps: 3
  tau: 0.01
  ent_coef: auto_0.01
  target_entropy: -1.1807245135362519
  top_quantiles_to_drop_per_net: 2
  use_sde: false
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: relu
    n_quantiles: 25
    n_critics: 2
  squared_error_weight: 0.0
  randomize:
    sphere_mass: 0.0
    pendulum_mass: 0.0
