"""Training, evaluation, comparison and sweeps of stable-baselines3 agents on WBC-Gym envs.

Scripts (each runs as ``python -m training.NAME`` or ``python training/NAME.py``):
``train`` trains one run, ``evaluate`` evaluates a run under the safety metrics, ``compare``
trains the WBC and the torque action modes side by side, ``sweep`` runs seeds and
hyperparameter variants as Ray Tune trials, ``export_zoo`` writes the configs in rl_zoo3's
format. ``common`` holds the code they share; ``lagrangian`` is PPO-Lagrangian (``--algo
ppo_lag``), ``perturb`` the disturbances of ``evaluate --perturb``.
"""
