# PPO hyperparameters per env id, rl-zoo style (see sac.yaml for the keys).
default:
  n_timesteps: 50000
  policy: MlpPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.98
  gae_lambda: 0.95
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh

wbc/PandaReach-v0:
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 512
  batch_size: 128
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.95
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: tanh
  eval_freq: 5000
  n_eval_episodes: 20
  checkpoint_freq: 10000
