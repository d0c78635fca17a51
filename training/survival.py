"""Survival against push magnitude: how often a policy is still standing at the end of an episode.

For push-recovery environments (``wbc/G1Stand-v0``) whose ``reset`` takes
``options={"push_force": F}`` (the episode's push magnitude, N) and whose ``info["is_success"]``
says "not fallen". The policy is the zero action (the controller's own behaviour in WBC mode)
or a trained run (its final model, deterministic, with its normaliser statistics). Episodes
can run in several processes (``processes``); each episode is seeded, so the result does not
depend on how they are shared out.

Example::

    python -m training.survival --env wbc/G1Stand-v0 --forces 0 100 200 300 --episodes 20
"""

from __future__ import annotations

import argparse
import multiprocessing
import sys
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

from training.common import ConfigError, EnvFactory, ensure_registered, parse_overrides

Policy = Callable[[np.ndarray], np.ndarray]


def load_policy(run_dir: str | Path | None, action_space: Any) -> Policy:
    """The zero action (``run_dir=None``) or the trained policy of a run directory."""
    if run_dir is None:
        zero = np.zeros(action_space.shape, dtype=action_space.dtype)
        return lambda obs: zero
    from training.evaluate import load_model

    model, normaliser = load_model(Path(run_dir))

    def act(obs: np.ndarray) -> np.ndarray:
        if normaliser is not None:
            obs = normaliser.normalize_obs(obs)
        return model.predict(obs, deterministic=True)[0]

    return act


def _survived(job: tuple[str, dict[str, Any], str | None, float | None, list[int]]) -> int:
    """Episodes (one per seed) still standing at their end; ``push_force=None``: the env's own
    random magnitude."""
    env_id, env_kwargs, run_dir, push_force, seeds = job
    env = EnvFactory(env_id, env_kwargs)()
    policy = load_policy(run_dir, env.action_space)
    options = None if push_force is None else {"push_force": float(push_force)}
    standing = 0
    for seed in seeds:
        obs, info = env.reset(seed=seed, options=options)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            done = terminated or truncated
        standing += bool(info["is_success"])
    env.close()
    return standing


def survival(
    env_id: str,
    env_kwargs: dict[str, Any],
    run_dir: str | Path | None,
    *,
    push_force: float | None,
    seeds: Iterable[int],
    processes: int = 1,
) -> float:
    """The share of seeded episodes the policy survives at one push magnitude (N; ``None``:
    the env's random magnitude in ``[0, max_push]``)."""
    ensure_registered(env_id)
    seeds = list(seeds)
    if not seeds:
        raise ConfigError("at least one seed is needed")
    if processes < 1:
        raise ConfigError(f"processes must be >= 1, got {processes}")
    run = None if run_dir is None else str(run_dir)
    jobs = [(env_id, env_kwargs, run, push_force, seeds[i::processes]) for i in range(processes)]
    jobs = [job for job in jobs if job[4]]
    if len(jobs) == 1:
        return _survived(jobs[0]) / len(seeds)
    with multiprocessing.get_context("spawn").Pool(len(jobs)) as pool:
        return sum(pool.map(_survived, jobs)) / len(seeds)


def survival_curve(
    env_id: str,
    policies: dict[str, tuple[dict[str, Any], str | Path | None]],
    forces: Sequence[float],
    *,
    episodes: int,
    seed: int = 2_000_000,
    processes: int = 1,
) -> dict[str, list[float]]:
    """Per policy name ``-> (env kwargs, run dir or None)``: the survival rate at each force,
    over ``episodes`` episodes seeded from ``seed`` (the same seeds for every policy)."""
    seeds = range(seed, seed + episodes)
    return {
        name: [survival(env_id, kwargs, run, push_force=f, seeds=seeds, processes=processes) for f in forces]
        for name, (kwargs, run) in policies.items()
    }


def plot_survival(curves: dict[str, list[float]], forces: Sequence[float], path: Path, title: str) -> Path:
    """Survival rate against push magnitude, one line per policy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for name, rates in curves.items():
        ax.plot(forces, [100.0 * r for r in rates], marker="o", label=name)
    ax.set_xlabel("push magnitude (N, 0.1 s on the pelvis)")
    ax.set_ylabel("episodes survived (%)")
    ax.set_ylim(-5, 105)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    """Entry point: the zero action's survival curve; exit code 2 on bad input."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="wbc/G1Stand-v0")
    p.add_argument("--forces", type=float, nargs="+", required=True)
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--run", help="a run directory (default: the zero action)")
    p.add_argument("--env-kwarg", action="append", metavar="KEY=VALUE")
    p.add_argument("--processes", type=int, default=1)
    args = p.parse_args(argv)
    try:
        curve = survival_curve(
            args.env,
            {"policy": (parse_overrides(args.env_kwarg), args.run)},
            args.forces,
            episodes=args.episodes,
            processes=args.processes,
        )
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    for force, rate in zip(args.forces, curve["policy"], strict=True):
        print(f"{force:8.1f} N  {100.0 * rate:5.1f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
