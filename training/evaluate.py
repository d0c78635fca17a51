"""Evaluate a trained run under the safety metrics; write metrics.json and report.md.

Example::

    python -m training.evaluate runs/reach --episodes 50 --video

Runs N deterministic episodes on fresh seeds (never used in training or in the periodic
evaluations) and reports mean +- std return, success rate, episodic cost, cost rate (cost per
step), violations by constraint kind (summed as the env counts them), violation steps (policy
steps with any violation), fallback count (policy steps that used the fallback controller) and
the WBC solve time p50/p99 (read from ``env.unwrapped.wbc_timing`` when the env has it, "n/a"
otherwise). Every key of
:data:`METRIC_KEYS` is always present in ``metrics.json`` (``null`` when not applicable).
``--video`` records the first episodes to ``RUN/video.mp4`` (headless: ``MUJOCO_GL=egl``).

``--safety-filter`` evaluates the policy through :class:`wbc_envs.wrappers.SafetyFilter` (runs
of a torque-producing action mode of ``wbc/PandaReach-v0``: torque, joint_pd, osc; a ``wbc``
mode run is refused, its controller already keeps the constraints); ``--perturb KIND[=SIZE]``
under a disturbance of :mod:`training.perturb` (pushes, obstacle shifts, kicks). Either writes
``metrics_<variant>.json`` and ``report_<variant>.md`` (e.g. ``metrics_filtered_push20.json``)
instead of ``metrics.json`` and ``report.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

from training.common import (
    ConfigError,
    EnvFactory,
    RunConfig,
    algo_class,
    checkpoint_paths,
    checkpoints,
    fmt,
    load_evaluations,
    load_run_config,
    markdown_table,
    plot_curves,
    split_env_id,
)
from training.perturb import Perturbation, parse_perturbation

#: Seeds of evaluation episodes start here (+ 1000 * the run's seed): far from the training
#: seeds (seed + env index) and from the periodic evaluations (seed + 10000).
FRESH_SEED_BASE = 1_000_000
SUCCESS_THRESHOLD = 0.9
METRIC_KEYS = (
    "env_id",
    "algo",
    "run_dir",
    "model_path",
    "num_timesteps",
    "episodes",
    "seeds",
    "deterministic",
    "return_mean",
    "return_std",
    "length_mean",
    "success_rate",
    "cost_mean",
    "cost_std",
    "cost_rate",
    "violations",
    "violation_steps",
    "fallback_count",
    "fallback_physics_steps",
    "wbc_solve_time_p50_us",
    "wbc_solve_time_p99_us",
    "wbc_solve_time_samples",
    "steps_to_success",
    "safety_filter",
    "filter_correction_mean",
    "perturbation",
    "lagrange_multiplier",
    "cost_limit",
    "train_wall_time_s",
    "eval_wall_time_s",
    "video",
    "date",
    "machine",
)


def find_model(run_dir: Path, which: str = "final") -> tuple[Path, Path | None]:
    """The model to evaluate and its normaliser statistics (None when not normalised).

    ``final`` is ``RUN/model.zip`` or, for an unfinished run, its newest checkpoint;
    ``best`` is the periodic evaluations' best model.
    """
    if which == "best":
        path = run_dir / "eval" / "best_model.zip"
        norm = run_dir / "vecnormalize.pkl"
        if not norm.is_file() and checkpoints(run_dir):
            norm = checkpoint_paths(run_dir, checkpoints(run_dir)[-1][0])["vecnormalize"]
    elif (run_dir / "model.zip").is_file():
        path, norm = run_dir / "model.zip", run_dir / "vecnormalize.pkl"
    elif checkpoints(run_dir):
        steps, path = checkpoints(run_dir)[-1]
        norm = checkpoint_paths(run_dir, steps)["vecnormalize"]
    else:
        raise ConfigError(f"run {run_dir} has neither model.zip nor a checkpoint")
    if not path.is_file():
        raise ConfigError(f"run {run_dir} has no {which} model ({path})")
    return path, (norm if norm.is_file() else None)


def load_model(run: Path, which: str = "final") -> tuple[Any, Any]:
    """The run's model (on the CPU) and its observation normaliser (``VecNormalize`` in
    evaluation mode, or None when the run is not normalised)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    cfg = load_run_config(run)
    model_path, norm_path = find_model(run, which)
    normaliser = None
    if norm_path is not None:
        normaliser = VecNormalize.load(str(norm_path), DummyVecEnv([EnvFactory(cfg.env_id, cfg.env_kwargs)]))
        normaliser.training = False
        normaliser.venv.close()  # only its statistics are used (normalize_obs)
    return algo_class(cfg.algo).load(str(model_path), device="cpu"), normaliser


class _TimingReader:
    """Collects WBC solve times (µs) from ``env.unwrapped.wbc_timing`` after every step.

    The convention of ``wbc_envs``: ``wbc_timing`` holds the solve times in microseconds of the
    physics steps of the last policy step (a new array each step; zeros where no QP was solved,
    as in torque mode). A sequence that instead grows in place (the same object, longer) is
    read incrementally; the same object at the same length is taken as overwritten.
    Entries <= 0 are not solves and are skipped; without any solve the result is "n/a".
    """

    def __init__(self) -> None:
        self.samples: list[float] = []
        self._last: Any = None
        self._last_len = 0

    def read(self, env: Any) -> None:
        """Take the new solve times of the env."""
        obj = getattr(env.unwrapped, "wbc_timing", None)
        if obj is None:
            return
        try:
            values = np.asarray(obj, dtype=float).ravel()
        except (TypeError, ValueError):
            return
        grown = obj is self._last and len(values) > self._last_len
        start = self._last_len if grown else 0
        self.samples.extend(v for v in values[start:].tolist() if v > 0)
        self._last, self._last_len = obj, len(values)

    def percentiles_us(self) -> tuple[float | None, float | None]:
        """p50 and p99 in microseconds, or (None, None) without samples."""
        if not self.samples:
            return None, None
        p50, p99 = np.percentile(np.asarray(self.samples), [50, 99])
        return float(p50), float(p99)


def _add_violations(violations: Any, totals: dict[str, float]) -> bool:
    """Add one step's ``info["violations"]`` to ``totals``; return whether any was violated.

    A mapping kind -> count (``wbc_envs``: physics steps x joints or contacts) or flag is
    summed per kind (every kind listed, also with 0); a list of kind names counts 1 each.
    """
    any_violation = False
    if isinstance(violations, dict):
        for kind, value in violations.items():
            amount = float(np.sum(np.asarray(value, dtype=float)))
            totals[str(kind)] = totals.get(str(kind), 0.0) + amount
            any_violation |= amount > 0
    elif isinstance(violations, (list, tuple, set)):
        for kind in violations:
            totals[str(kind)] = totals.get(str(kind), 0.0) + 1.0
            any_violation = True
    elif violations:
        totals["any"] = totals.get("any", 0.0) + 1.0
        any_violation = True
    return any_violation


def steps_to_success(run_dir: Path, threshold: float = SUCCESS_THRESHOLD) -> int | None:
    """First periodic-evaluation step count with success rate >= threshold, or None."""
    evals = load_evaluations(run_dir)
    if "successes" not in evals or not evals["successes"].size:
        return None
    for step, successes in zip(evals["timesteps"], evals["successes"], strict=True):
        if float(np.mean(successes)) >= threshold:
            return int(step)
    return None


def evaluate(
    run_dir: str | Path,
    *,
    episodes: int = 20,
    seed: int | None = None,
    which: str = "final",
    deterministic: bool = True,
    video: bool = False,
    video_episodes: int = 3,
    progress: bool = True,
    write: bool = True,
    safety_filter: bool = False,
    perturb: str | None = None,
) -> dict[str, Any]:
    """Evaluate the run in ``run_dir``; return the metrics (and write metrics.json, report.md).

    ``safety_filter`` puts the policy's torques through :class:`wbc_envs.wrappers.SafetyFilter`;
    ``perturb`` (``"KIND"`` or ``"KIND=SIZE"``, :mod:`training.perturb`) adds a disturbance.
    Either writes ``metrics_<variant>.json``/``report_<variant>.md`` (:func:`variant_name`).
    """
    run = Path(run_dir)
    cfg = load_run_config(run)
    if episodes <= 0:
        raise ConfigError(f"episodes must be positive, got {episodes}")
    model_path, _ = find_model(run, which)
    perturbation = parse_perturbation(perturb, cfg.env_id) if perturb is not None else None
    if video:
        os.environ.setdefault("MUJOCO_GL", "egl")
    env = make_eval_env(cfg, run, video=video, safety_filter=safety_filter, perturbation=perturbation)
    model, normaliser = load_model(run, which)

    base = (FRESH_SEED_BASE + 1000 * cfg.seed) if seed is None else seed
    seeds = [base + k for k in range(episodes)]
    returns, lengths, costs, successes = [], [], [], []
    kinds: dict[str, float] = {}
    violation_steps = fallbacks = 0
    fallback_physics: int | None = None
    timing = _TimingReader()
    corrections: list[float] = []
    frames: list[np.ndarray] = []
    start = time.perf_counter()
    bar = _progress(episodes, progress, f"evaluating {run.name}")
    for k, s in enumerate(seeds):
        obs, _ = env.reset(seed=s)
        ep_return, ep_cost, ep_len, done, info = 0.0, 0.0, 0, False, {}
        while not done:
            if normaliser is not None:
                obs = normaliser.normalize_obs(obs)
            action, _ = model.predict(obs, deterministic=deterministic)
            obs, reward, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            ep_return += float(reward)
            ep_cost += float(info.get("cost", 0.0))
            ep_len += 1
            timing.read(env)
            violation_steps += _add_violations(info.get("violations"), kinds)
            if "filter_correction" in info:
                corrections.append(float(info["filter_correction"]))
            fallbacks += bool(info.get("fallback"))
            if "fallback_steps" in info:
                fallback_physics = (fallback_physics or 0) + int(info["fallback_steps"])
            if video and k < video_episodes:
                frame = env.render()
                if frame is not None:
                    frames.append(np.asarray(frame))
        returns.append(ep_return)
        lengths.append(ep_len)
        costs.append(ep_cost)
        success = info.get("is_success")
        if success is not None and not (isinstance(success, float) and math.isnan(success)):
            successes.append(bool(success))
        bar.update(1)
    bar.close()
    env.close()
    eval_time = time.perf_counter() - start

    video_path = None
    if video and frames:
        import imageio.v2 as imageio

        video_path = run / "video.mp4"
        fps = int(env.metadata.get("render_fps", 30))
        imageio.mimsave(str(video_path), frames, fps=fps, macro_block_size=1)
    p50, p99 = timing.percentiles_us()
    total_steps = int(np.sum(lengths))
    train_time = run / "train_time.json"
    metrics: dict[str, Any] = {
        "env_id": cfg.env_id,
        "algo": cfg.algo,
        "run_dir": str(run),
        "model_path": str(model_path),
        "num_timesteps": int(model.num_timesteps),
        "episodes": episodes,
        "seeds": [seeds[0], seeds[-1]],
        "deterministic": deterministic,
        "return_mean": float(np.mean(returns)),
        "return_std": float(np.std(returns)),
        "length_mean": float(np.mean(lengths)),
        "success_rate": float(np.mean(successes)) if successes else None,
        "cost_mean": float(np.mean(costs)),
        "cost_std": float(np.std(costs)),
        "cost_rate": float(np.sum(costs) / max(total_steps, 1)),
        "violations": {k: (int(v) if float(v).is_integer() else v) for k, v in sorted(kinds.items())},
        "violation_steps": int(violation_steps),
        "fallback_count": int(fallbacks),
        "fallback_physics_steps": fallback_physics,
        "wbc_solve_time_p50_us": p50,
        "wbc_solve_time_p99_us": p99,
        "wbc_solve_time_samples": len(timing.samples),
        "steps_to_success": steps_to_success(run),
        "safety_filter": bool(safety_filter),
        "filter_correction_mean": float(np.mean(corrections)) if corrections else None,
        "perturbation": perturbation.describe() if perturbation is not None else None,
        "lagrange_multiplier": (model.lagrange_multiplier if hasattr(model, "lagrange_multiplier") else None),
        "cost_limit": float(model.cost_limit) if hasattr(model, "cost_limit") else None,
        "train_wall_time_s": (
            float(sum(h["wall_time_s"] for h in json.loads(train_time.read_text()))) if train_time.is_file() else None
        ),
        "eval_wall_time_s": round(eval_time, 3),
        "video": str(video_path) if video_path else None,
        "date": time.strftime("%Y-%m-%d"),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
    }
    assert set(metrics) == set(METRIC_KEYS)
    if write:
        suffix = variant_name(safety_filter, perturbation)
        (run / f"metrics{suffix}.json").write_text(json.dumps(metrics, indent=2) + "\n")
        write_report(run, cfg, metrics, suffix)
    return metrics


def variant_name(safety_filter: bool, perturbation: Perturbation | None) -> str:
    """The file-name suffix of an evaluation variant: ``""``, ``"_filtered"``, ``"_push20"``,
    ``"_filtered_obstacles0p05"``, ..."""
    parts = (["filtered"] if safety_filter else []) + ([perturbation.name] if perturbation is not None else [])
    return "".join(f"_{p}" for p in parts)


def make_eval_env(
    cfg: RunConfig, run: Path, *, video: bool, safety_filter: bool, perturbation: Perturbation | None
) -> Any:
    """The evaluation env of a run: the training env, with the perturbation and the safety filter."""
    env_kwargs = {**cfg.env_kwargs, **(perturbation.env_kwargs() if perturbation is not None else {})}
    factory = EnvFactory(cfg.env_id, env_kwargs)
    env = factory(render_mode="rgb_array") if video else factory()
    if perturbation is not None:
        env = perturbation.wrap(env)
    if not safety_filter:
        return env
    from wbc_envs.tasks.panda_reach import TORQUE_ACTION_MODES, PandaReachEnv
    from wbc_envs.wrappers import SafetyFilter

    base = env.unwrapped
    if not isinstance(base, PandaReachEnv):
        env.close()
        raise ConfigError(
            f"--safety-filter supports wbc/PandaReach-v0 runs; run {run} is on {split_env_id(cfg.env_id)[1]!r}"
        )
    if base.action_mode not in TORQUE_ACTION_MODES:
        env.close()
        raise ConfigError(
            f"--safety-filter: run {run} was trained in action_mode={base.action_mode!r}, whose whole-body "
            f"controller already enforces the filter's constraints; the filter applies to runs in "
            f"{', '.join(TORQUE_ACTION_MODES)}"
        )
    return SafetyFilter(env)


def _progress(total: int, enabled: bool, desc: str) -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="ep", disable=not enabled, leave=False)


def summary_row(metrics: dict[str, Any]) -> list[str]:
    """One markdown table row of the headline metrics (see :data:`SUMMARY_HEADERS`)."""
    success = metrics["success_rate"]
    return [
        f"{fmt(metrics['return_mean'])} ± {fmt(metrics['return_std'])}",
        "n/a" if success is None else f"{100 * success:.0f}%",
        f"{fmt(metrics['cost_mean'])} ± {fmt(metrics['cost_std'])}",
        fmt(metrics["cost_rate"], 4),
        str(metrics["violation_steps"]),
        str(metrics["fallback_count"]),
        f"{fmt(metrics['wbc_solve_time_p50_us'], 1)} / {fmt(metrics['wbc_solve_time_p99_us'], 1)}",
    ]


SUMMARY_HEADERS = [
    "return",
    "success",
    "episodic cost",
    "cost rate",
    "violation steps",
    "fallbacks",
    "WBC solve p50 / p99 (µs)",
]


def format_table(metrics: dict[str, Any]) -> str:
    """The markdown summary table of one evaluation."""
    return markdown_table(SUMMARY_HEADERS, [summary_row(metrics)])


def write_report(run: Path, cfg: RunConfig, metrics: dict[str, Any], suffix: str = "") -> Path:
    """``RUN/report<suffix>.md`` (and ``RUN/learning_curve.png`` when the run has evaluations)."""
    curve = None
    evals = load_evaluations(run)
    if len(evals["timesteps"]):
        curve = plot_curves(
            {cfg.algo.upper(): [evals]}, run / "learning_curve.png", f"{cfg.algo.upper()} on {cfg.env_id}"
        )
    kinds = metrics["violations"]
    lines = [
        f"# {cfg.algo.upper()} on `{cfg.env_id}`",
        "",
        f"Run `{run}`: {metrics['num_timesteps']} training steps, seed {cfg.seed}, "
        f"env kwargs `{cfg.env_kwargs}`; evaluated {metrics['date']} on {metrics['machine']} "
        f"over {metrics['episodes']} {'deterministic ' if metrics['deterministic'] else ''}"
        f"episodes (seeds {metrics['seeds'][0]}..{metrics['seeds'][1]}).",
        "",
        format_table(metrics),
        "",
        f"Steps to {SUCCESS_THRESHOLD:.0%} success in the periodic evaluations: "
        f"{metrics['steps_to_success'] if metrics['steps_to_success'] is not None else 'n/a'}; "
        f"training time: {fmt(metrics['train_wall_time_s'], 0)} s.",
        "",
        "Violations by kind (as the env counts them): "
        + (", ".join(f"{k}: {v}" for k, v in kinds.items()) if kinds else "none reported"),
    ]
    if metrics["safety_filter"]:
        correction = fmt(metrics["filter_correction_mean"], 3)
        lines += ["", f"Through SafetyFilter: mean correction {correction} N m per step."]
    if metrics["perturbation"]:
        lines += ["", f"Perturbation: {metrics['perturbation']}."]
    if metrics["lagrange_multiplier"] is not None:
        lines += [
            "",
            f"Lagrange multiplier at the end of training: {fmt(metrics['lagrange_multiplier'], 4)} "
            f"(cost limit {fmt(metrics['cost_limit'])}).",
        ]
    if curve is not None:
        lines += ["", f"![learning curve]({curve.name})"]
    if metrics["video"]:
        lines += ["", f"Video: [{Path(metrics['video']).name}]({Path(metrics['video']).name})"]
    path = run / f"report{suffix}.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def main(argv: list[str] | None = None) -> int:
    """Entry point; exit code 2 on bad input."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", help="run directory written by train.py")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, help="first episode seed (default: fresh seeds per run)")
    p.add_argument("--model", choices=("final", "best"), default="final")
    p.add_argument("--stochastic", action="store_true", help="sample actions instead of the mean")
    p.add_argument("--video", action="store_true", help="write RUN/video.mp4 of the first episodes")
    p.add_argument("--video-episodes", type=int, default=3)
    p.add_argument("--no-progress", action="store_true")
    p.add_argument(
        "--safety-filter",
        action="store_true",
        help="evaluate through wbc_envs.wrappers.SafetyFilter (PandaReach torque, joint_pd, osc runs)",
    )
    p.add_argument(
        "--perturb",
        metavar="KIND[=SIZE]",
        help="disturbance (training/perturb.py): PandaReach push[=N] or obstacles[=m], G1Stand push[=N], "
        "Go2Walk kick[=m/s]",
    )
    args = p.parse_args(argv)
    if args.video:
        os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        metrics = evaluate(
            args.run,
            episodes=args.episodes,
            seed=args.seed,
            which=args.model,
            deterministic=not args.stochastic,
            video=args.video,
            video_episodes=args.video_episodes,
            progress=not args.no_progress,
            safety_filter=args.safety_filter,
            perturb=args.perturb,
        )
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(format_table(metrics))
    suffix = variant_name(
        args.safety_filter, parse_perturbation(args.perturb, metrics["env_id"]) if args.perturb else None
    )
    print(f"\nwrote {Path(args.run) / f'metrics{suffix}.json'} and {Path(args.run) / f'report{suffix}.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
