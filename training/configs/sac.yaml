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
  # 4 transitions. The env's opt-in relative observation (target - command, also magnified
  # near zero, and hand-to-obstacle vectors) and proximity reward (exp(-(d / 5 cm)^2)) give the
  # last centimetres a steep feature and a slope. Measured (README, Results): 94 % success,
  # zero cost, `make demo` 8 min 07 s wall on the 2-core VM at load 2.3-4.2 (seed 0); seeds 1
  # and 2 of the same configuration: 94 % and 92 %, zero cost (train 397 s and 501 s wall).
  # SAC's default target entropy (-6): the -18 of the earlier default explored too little.
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 2
  vec_env: subproc
  normalize: {norm_obs: true, norm_reward: false}
  env_kwargs: {relative_observation: true, proximity_reward: 1.0}
  learning_rate: 1.0e-3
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

wbc/G1Stand-v0:
  # The three-mode comparison of issue 13 (python -m training.compare ... --modes wbc joint_pd
  # torque, docs/environments.md). Not tuned, not yet run: 20k steps per run is what fits the
  # issue's 1 h for nine runs on the 2-core VM (a WBC-mode env step costs ~10-30 ms there);
  # docs/environments.md proposes the budget a real comparison needs.
  n_timesteps: 20000
  policy: MlpPolicy
  n_envs: 2
  vec_env: subproc
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 3.0e-4
  buffer_size: 200000
  learning_starts: 2000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 2
  gradient_steps: 1
  policy_kwargs:
    net_arch: [256, 256]
  eval_freq: 5000
  n_eval_episodes: 5
  checkpoint_freq: 10000
