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
  # `make demo`'s default. Gradient steps dominate the cost (~7 ms CPU each vs ~1.2 ms per WBC
  # env step), so the budget buys cheap env steps: two subprocess envs, one gradient step per
  # 4 transitions. Measured (README, Results): 26 % success, zero cost, `make demo` 13 min 11 s
  # wall on the 2-core VM at load ~2 (100k steps of the same configuration: 14 %).
  # The 90 % target of issue 6 is NOT reached with this (or any tried) configuration.
  n_timesteps: 250000
  policy: MlpPolicy
  n_envs: 2
  vec_env: subproc
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 1.0e-3
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.95
  tau: 0.02
  train_freq: 2
  gradient_steps: 1
  # less exploration noise than SAC's default (-6 = -dim(A)); the hypothesis was that the noisy
  # command pushes the policy to the lowest stiffness (which filters it); measured effect within
  # noise (14 % at 100k steps vs 12 % at 60k steps without it, one seed each)
  target_entropy: -18
  policy_kwargs:
    net_arch: [128, 128]
  eval_freq: 10000
  n_eval_episodes: 10
  checkpoint_freq: 25000
