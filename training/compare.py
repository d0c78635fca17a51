"""Compare the WBC action space with raw torques: same env, same budget, K seeds each.

Example::

    python -m training.compare --env wbc/PandaReach-v0 --algo sac --seeds 0 1 2 --out runs/compare

Trains every (mode, seed) with :func:`training.train.train` (env kwarg ``action_mode``),
evaluates each with :func:`training.evaluate.evaluate`, and writes into ``--out``:
``learning_curves.png`` (return, success and cost against env steps: mean over seeds, band =
min..max), ``compare.md`` (the table of the final evaluations, mean +- std over seeds) and
``compare.json``. Runs already finished are reused and unfinished ones resumed, so an
interrupted comparison continues where it stopped.

For a push-recovery env (``wbc/G1Stand-v0``), ``--survival N`` also writes the survival against
push magnitude (:mod:`training.survival`): N magnitudes from 0 to 2x the env's ``max_push``, the
zero action in WBC mode (the controller alone) and each mode's trained policies (mean over
seeds), ``--survival-episodes`` episodes per point, into ``survival.png`` and the table. The
G1 comparison of the issue is one command::

    python -m training.compare --env wbc/G1Stand-v0 --algo sac --modes wbc joint_pd torque \
        --seeds 0 1 2 --survival 5 --out runs/g1stand_compare
"""

from __future__ import annotations

import argparse
import json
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
    ALGO_NAMES,
    ConfigError,
    fmt,
    load_evaluations,
    markdown_table,
    parse_overrides,
    plot_curves,
    resolve_config,
)
from training.evaluate import evaluate
from training.survival import plot_survival, survival_curve
from training.train import INTERRUPTED_EXIT_CODE, TrainingInterrupted, train

MODE_KWARG = "action_mode"


def run_one(
    env_id: str,
    algo: str,
    run_dir: Path,
    *,
    seed: int,
    steps: int | None,
    env_kwargs: dict[str, Any],
    config: str | None = None,
    overrides: dict[str, Any] | None = None,
    n_envs: int | None = None,
    episodes: int = 20,
    progress: bool = True,
) -> dict[str, Any]:
    """Train (or resume, or reuse) one run and evaluate it; return its metrics."""
    metrics_path = run_dir / "metrics.json"
    if (run_dir / "config.yaml").is_file():
        done = (run_dir / "model.zip").is_file() and metrics_path.is_file()
        if done:
            metrics = json.loads(metrics_path.read_text())
            if steps is None or metrics["num_timesteps"] >= steps:
                return metrics
        train(out=run_dir, resume=True, steps=steps, progress_bar=progress)
    else:
        train(
            env_id,
            algo,
            steps=steps,
            seed=seed,
            n_envs=n_envs,
            config=config,
            overrides=overrides,
            env_kwargs=env_kwargs,
            out=run_dir,
            progress_bar=progress,
        )
    return evaluate(run_dir, episodes=episodes, progress=progress)


def _mean_std(values: list[float | None], scale: float = 1.0, digits: int = 2) -> str:
    vals = [v * scale for v in values if v is not None]
    if not vals:
        return "n/a"
    return f"{fmt(float(np.mean(vals)), digits)} ± {fmt(float(np.std(vals)), digits)}"


def aggregate(metrics: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean and spread over seeds of one mode's final evaluations."""
    reached = [m["steps_to_success"] for m in metrics if m["steps_to_success"] is not None]
    keys = (
        "return_mean",
        "success_rate",
        "cost_mean",
        "cost_rate",
        "wbc_solve_time_p50_us",
        "wbc_solve_time_p99_us",
        "train_wall_time_s",
    )
    out: dict[str, Any] = {"seeds": len(metrics)}
    for key in keys:
        vals = [m[key] for m in metrics if m[key] is not None]
        out[key] = {"mean": float(np.mean(vals)), "std": float(np.std(vals))} if vals else None
    out["violation_steps"] = int(sum(m["violation_steps"] for m in metrics))
    out["fallback_count"] = int(sum(m["fallback_count"] for m in metrics))
    kinds: dict[str, float] = {}
    for m in metrics:
        for kind, v in m["violations"].items():
            kinds[kind] = kinds.get(kind, 0) + v
    out["violations"] = kinds
    out["steps_to_success"] = {
        "reached": len(reached),
        "mean": float(np.mean(reached)) if reached else None,
    }
    out["episodes_per_seed"] = metrics[0]["episodes"] if metrics else 0
    out["num_timesteps"] = metrics[0]["num_timesteps"] if metrics else 0
    return out


COMPARE_HEADERS = [
    "mode",
    "seeds",
    "return",
    "success",
    "episodic cost",
    "cost rate",
    "violation steps",
    "fallbacks",
    "steps to 90% success",
    "WBC solve p50 / p99 (µs)",
    "train time (s)",
]


def compare_rows(per_mode: dict[str, list[dict[str, Any]]]) -> list[list[str]]:
    """Markdown rows (see :data:`COMPARE_HEADERS`), one per mode."""
    rows = []
    for mode, metrics in per_mode.items():
        agg = aggregate(metrics)
        reach = agg["steps_to_success"]
        p50 = _mean_std([m["wbc_solve_time_p50_us"] for m in metrics], digits=1).split(" ± ")[0]
        p99 = _mean_std([m["wbc_solve_time_p99_us"] for m in metrics], digits=1).split(" ± ")[0]
        rows.append(
            [
                mode,
                str(len(metrics)),
                _mean_std([m["return_mean"] for m in metrics]),
                _mean_std([m["success_rate"] for m in metrics], scale=100, digits=0).replace(" ±", "% ±") + "%"
                if any(m["success_rate"] is not None for m in metrics)
                else "n/a",
                _mean_std([m["cost_mean"] for m in metrics]),
                _mean_std([m["cost_rate"] for m in metrics], digits=4),
                str(agg["violation_steps"]),
                str(agg["fallback_count"]),
                f"{fmt(reach['mean'], 0)} ({reach['reached']}/{len(metrics)} seeds)",
                f"{p50} / {p99}",
                _mean_std([m["train_wall_time_s"] for m in metrics], digits=0),
            ]
        )
    return rows


def compare(
    env_id: str,
    algo: str,
    *,
    seeds: list[int],
    out: str | Path,
    steps: int | None = None,
    modes: tuple[str, ...] = ("wbc", "torque"),
    config: str | None = None,
    overrides: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    n_envs: int | None = None,
    episodes: int = 20,
    progress: bool = True,
    survival_points: int = 0,
    survival_episodes: int = 10,
    processes: int = 1,
) -> dict[str, Any]:
    """Train and evaluate every mode x seed into ``out``; write the curves and the table (and
    with ``survival_points`` > 0 the survival against push magnitude)."""
    out = Path(out)
    if not seeds:
        raise ConfigError("at least one seed is needed")
    if len(set(modes)) != len(modes) or not all(modes):
        raise ConfigError(f"modes must be distinct and non-empty, got {modes}")
    if survival_points < 0 or survival_points == 1 or survival_episodes < 1:
        raise ConfigError("survival needs 0 (off) or >= 2 points and >= 1 episode per point")
    # every config error before the first run starts
    budget = resolve_config(
        env_id, algo, steps=steps, n_envs=n_envs, config=config, overrides=overrides
    ).total_timesteps
    per_mode: dict[str, list[dict[str, Any]]] = {m: [] for m in modes}
    runs = [(m, s) for m in modes for s in seeds]
    start = time.perf_counter()
    for i, (mode, seed) in enumerate(runs, 1):
        print(f"[{i}/{len(runs)}] {algo.upper()} {env_id} {MODE_KWARG}={mode} seed={seed} ({budget} steps)")
        kwargs = {**(env_kwargs or {}), MODE_KWARG: mode}
        per_mode[mode].append(
            run_one(
                env_id,
                algo,
                out / mode / f"seed_{seed}",
                seed=seed,
                steps=budget,
                env_kwargs=kwargs,
                config=config,
                overrides=overrides,
                n_envs=n_envs,
                episodes=episodes,
                progress=progress,
            )
        )
    curves = {mode: [load_evaluations(out / mode / f"seed_{s}") for s in seeds] for mode in modes}
    png = plot_curves(curves, out / "learning_curves.png", f"{algo.upper()} on {env_id}: {' vs '.join(modes)}")
    table = markdown_table(COMPARE_HEADERS, compare_rows(per_mode))
    survival: dict[str, Any] | None = None
    extra: list[str] = []
    if survival_points:
        survival = survival_section(
            env_id, modes, seeds, out, env_kwargs or {}, survival_points, survival_episodes, processes
        )
        extra = [survival["table"], "", "![survival against push magnitude](survival.png)", ""]
    date = time.strftime("%Y-%m-%d")
    machine = f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()}"
    text = "\n".join(
        [
            f"# {algo.upper()} on `{env_id}`: {' vs '.join(modes)}",
            "",
            f"{len(seeds)} seeds per mode ({', '.join(map(str, seeds))}), {budget} environment steps each, "
            f"final evaluation over {episodes} deterministic episodes per seed on fresh seeds "
            f"(mean ± std over seeds). {date}, {machine}.",
            "",
            table,
            "",
            f"![learning curves]({png.name})",
            "",
            *extra,
        ]
    )
    (out / "compare.md").write_text(text)
    summary = {
        "env_id": env_id,
        "algo": algo,
        "seeds": seeds,
        "steps": budget,
        "episodes": episodes,
        "date": date,
        "machine": machine,
        "wall_time_s": round(time.perf_counter() - start, 1),
        "modes": {m: aggregate(ms) for m, ms in per_mode.items()},
        "runs": {m: ms for m, ms in per_mode.items()},
        "survival": survival,
    }
    (out / "compare.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(table)
    print(f"\nwrote {out / 'compare.md'}, {png} and {out / 'compare.json'}")
    return summary


def survival_section(
    env_id: str,
    modes: tuple[str, ...],
    seeds: list[int],
    out: Path,
    env_kwargs: dict[str, Any],
    points: int,
    episodes: int,
    processes: int,
) -> dict[str, Any]:
    """Survival against push magnitude (0 to 2x the env's ``max_push``): the zero action in
    WBC mode and every mode's trained policies (mean over seeds); writes ``survival.png``."""
    from training.common import EnvFactory

    probe = EnvFactory(env_id, {**env_kwargs, MODE_KWARG: modes[0]})()
    max_push = getattr(probe.unwrapped, "max_push", None)
    probe.close()
    if max_push is None:
        raise ConfigError(f"{env_id} has no max_push: survival against push magnitude needs a push env")
    forces = [float(f) for f in np.linspace(0.0, 2.0 * max_push, points)]
    zero = survival_curve(
        env_id,
        {"zero action (wbc)": ({**env_kwargs, MODE_KWARG: "wbc"}, None)},
        forces,
        episodes=episodes,
        processes=processes,
    )
    curves = dict(zero)
    for mode in modes:
        per_seed = survival_curve(
            env_id,
            {str(s): ({**env_kwargs, MODE_KWARG: mode}, out / mode / f"seed_{s}") for s in seeds},
            forces,
            episodes=episodes,
            processes=processes,
        )
        curves[f"trained {mode}"] = [float(np.mean(v)) for v in zip(*per_seed.values(), strict=True)]
    plot_survival(curves, forces, out / "survival.png", f"{env_id}: survival against push magnitude")
    headers = ["policy", *[f"{f:.0f} N" for f in forces]]
    rows = [[name, *[f"{100.0 * r:.0f}%" for r in rates]] for name, rates in curves.items()]
    return {"forces": forces, "episodes": episodes, "curves": curves, "table": markdown_table(headers, rows)}


def main(argv: list[str] | None = None) -> int:
    """Entry point; exit code 2 on bad input, 130 when interrupted."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="wbc/PandaReach-v0")
    p.add_argument("--algo", choices=ALGO_NAMES, default="sac")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--steps", type=int, help="budget per run (default: the config's n_timesteps)")
    p.add_argument("--modes", nargs="+", default=["wbc", "torque"], help=f"values of env kwarg {MODE_KWARG}")
    p.add_argument("--config")
    p.add_argument("--hp", action="append", metavar="KEY=VALUE")
    p.add_argument("--env-kwarg", action="append", metavar="KEY=VALUE")
    p.add_argument("--n-envs", type=int)
    p.add_argument("--episodes", type=int, default=20, help="final evaluation episodes per run")
    p.add_argument("--out", required=True)
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--survival", type=int, default=0, metavar="N", help="push magnitudes of the survival curve")
    p.add_argument("--survival-episodes", type=int, default=10, help="episodes per survival point and policy")
    p.add_argument("--processes", type=int, default=1, help="processes of the survival episodes")
    args = p.parse_args(argv)
    try:
        compare(
            args.env,
            args.algo,
            seeds=args.seeds,
            out=args.out,
            steps=args.steps,
            modes=tuple(args.modes),
            config=args.config,
            overrides=parse_overrides(args.hp),
            env_kwargs=parse_overrides(args.env_kwarg),
            n_envs=args.n_envs,
            episodes=args.episodes,
            progress=not args.no_progress,
            survival_points=args.survival,
            survival_episodes=args.survival_episodes,
            processes=args.processes,
        )
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except TrainingInterrupted as err:
        print(f"error: {err}; run compare again to continue", file=sys.stderr)
        return INTERRUPTED_EXIT_CODE
    return 0


if __name__ == "__main__":
    sys.exit(main())
