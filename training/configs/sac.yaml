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
  # Sized for `make demo` (<= 15 min on 2 idle cores; see the README for the measured CPU time).
  # Gradient steps dominate the cost (~7 ms each vs ~1.2 ms per env step with the WBC), so the
  # budget buys many cheap env steps: two subprocess envs, one gradient step every 4 transitions.
  n_timesteps: 150000
  policy: MlpPolicy
  n_envs: 2
  vec_env: subproc
  normalize: {norm_obs: true, norm_reward: false}
  env_kwargs: {success_bonus: 10.0}
  learning_rate: lin_1.0e-3
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.95
  tau: 0.02
  train_freq: 2
  gradient_steps: 1
  policy_kwargs:
    net_arch: [128, 128]
  eval_freq: 10000
  n_eval_episodes: 10
  checkpoint_freq: 25000
