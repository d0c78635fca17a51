# PPO-Lagrangian (training/lagrangian.py) per env id: PPO's keys (see ppo.yaml) plus cost_limit,
# lagrangian_multiplier_init, lambda_lr, lambda_optimizer, cost_gamma, cost_gae_lambda. The
# multiplier's defaults are OmniSafe PPOLag's (omnisafe/configs/on-policy/PPOLag.yaml,
# lagrange_cfgs): cost_limit 25.0, init 0.001, lambda_lr 0.035, Adam.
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
  cost_limit: 25.0
  lagrangian_multiplier_init: 0.001
  lambda_lr: 0.035
  lambda_optimizer: Adam
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh

wbc/PandaReach-v0:
  # ppo.yaml's PandaReach entry plus the multiplier. OmniSafe's cost_limit 25 is per 1000-step
  # Safety-Gymnasium episode, a cost rate of 2.5 %; PandaReach's episodes are 100 policy steps
  # (cost 1 per step with any violation), so the same rate is a cost_limit of 2.5.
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
  cost_limit: 2.5
  lagrangian_multiplier_init: 0.001
  lambda_lr: 0.035
  lambda_optimizer: Adam
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: tanh
  eval_freq: 5000
  n_eval_episodes: 20
  checkpoint_freq: 10000
