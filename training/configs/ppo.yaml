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

wbc/Go2Walk-v0:
  # The two-mode comparison of issue 15 (python -m training.compare --env wbc/Go2Walk-v0
  # --algo ppo --modes wbc joint_pd, docs/environments.md). PPO as in legged RL (rsl_rl's
  # defaults where SB3 has them: gamma 0.99, lambda 0.95, clip 0.2, 5 epochs, entropy 0.01,
  # ELU [512, 256, 128]); 2 subprocess envs, the machine's cores. Not tuned, not yet run: at
  # ~10 ms per WBC-mode env step on the 2-core VM, 1M steps per run is ~3 h (joint PD ~30 min),
  # ~10 h for the six runs; Playground trains its Go1 joystick policy on 200M GPU steps.
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 2
  vec_env: subproc
  normalize: {norm_obs: true, norm_reward: true}
  n_steps: 2048
  batch_size: 512
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  max_grad_norm: 1.0
  policy_kwargs:
    net_arch: [512, 256, 128]
    activation_fn: elu
  eval_freq: 50000
  n_eval_episodes: 5
  checkpoint_freq: 50000
