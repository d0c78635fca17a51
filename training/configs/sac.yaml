# SAC hyperparameters per env id, in the rl-zoo style: an entry per env id (`default` for any
# other id). Keys are SAC constructor arguments, checked against its signature, plus the script
# keys n_timesteps, policy, n_envs, vec_env, normalize, env_kwargs, eval_freq, n_eval_episodes,
# checkpoint_freq (see training/common.py).
default:
  n_timesteps: 20000
  policy: MlpPolicy
  learning_rate: 1.0e-3
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.98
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
  tau: 0.02
  train_freq: 1
  gradient_steps: 1
  policy_kwargs:
    net_arch: [128, 128]
  eval_freq: 3000
  n_eval_episodes: 10
  checkpoint_freq: 5000
