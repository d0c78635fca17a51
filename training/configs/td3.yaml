# TD3 hyperparameters per env id, rl-zoo style (see sac.yaml for the keys).
default:
  n_timesteps: 20000
  policy: MlpPolicy
  learning_rate: 1.0e-3
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.98
  action_noise: {type: normal, sigma: 0.1}
  policy_kwargs:
    net_arch: [256, 256]

wbc/PandaReach-v0:
  n_timesteps: 30000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 1.0e-3
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.95
  tau: 0.01
  action_noise: {type: normal, sigma: 0.1}
  policy_kwargs:
    net_arch: [128, 128]
  eval_freq: 3000
  n_eval_episodes: 10
  checkpoint_freq: 5000
