# RecurrentPPO (sb3-contrib) hyperparameters for agents.train, rl-zoo style: one entry per env
# id; the keys are those of ppo.yml (see there), and policy_kwargs adds the LSTM's own.
# SphereRoll3D-v2: the PPO settings of the 3D robot (small, careful updates, low exploration
# noise), made to fine-tune the 3D follower's LSTM student (python -m studies.distill3d --lstm
# 64, then --init-from); n_steps is also the length of the sequences the LSTM is trained on.
SphereRoll3D-v2:
  n_envs: 16
  n_timesteps: 1.0e+6
  policy: MlpLstmPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  gamma_horizon: 4.0
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  learning_rate: lin_5.0e-5
  gae_lambda: 0.95
  clip_range: 0.1
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [128, 128]}
    activation_fn: tanh
    log_std_init: -2.5
    ortho_init: true
    lstm_hidden_size: 64
    n_lstm_layers: 1
    shared_lstm: false
    enable_critic_lstm: true
