"""Seeds x hyperparameter variants as parallel Ray Tune trials, gathered into one table.

Examples::

    python -m training.sweep --env wbc/PandaReach-v0 --algo sac --seeds 0 1 \\
        --grid learning_rate=3e-4,1e-3 --grid batch_size=128,256 --steps 20000 --out runs/sweep
    python -m training.sweep ... --address head-host:6379     # an existing Ray cluster

Each trial is :func:`training.train.train` then :func:`training.evaluate.evaluate` on its own
run directory (``OUT/runs/<variant>_seed<k>``), scheduled by Ray Tune with ``--cpus-per-trial``
CPUs each; a local Ray instance is started by default. ``--address`` takes whatever
``ray.init`` takes: a node's GCS address ``host:port`` (or ``auto``) when this command runs on
a node of the cluster, ``ray://host:10001`` from elsewhere. The results go to ``OUT/sweep.md``
(per trial with the node it ran on, and per variant, mean +- std over seeds) and
``OUT/sweep.json`` (the trials with their node id and IP, and the cluster's nodes with their
resources); Ray's own trial records are under ``OUT/ray``. On a cluster every node needs this
repository's dependencies installed (``make build``); the code itself is shipped as the job's
working directory (see docs/scale_out.md).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import re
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
    markdown_table,
    parse_overrides,
    resolve_config,
)

REPO_ROOT = Path(__file__).resolve().parent.parent
SCALAR_METRICS = (
    "return_mean",
    "return_std",
    "success_rate",
    "cost_mean",
    "cost_rate",
    "violation_steps",
    "fallback_count",
    "steps_to_success",
    "wbc_solve_time_p50_us",
    "wbc_solve_time_p99_us",
    "train_wall_time_s",
    "num_timesteps",
)
#: The keys of a result row: the trial, where Ray ran it (``node_ip`` is Tune's own entry), its metrics.
ROW_KEYS = ("variant", "seed", "run_dir", "node_id", "node_ip", *SCALAR_METRICS)


def parse_grid(items: list[str] | None) -> list[dict[str, Any]]:
    """``["learning_rate=3e-4,1e-3", "batch_size=64,128"]`` -> the cartesian product of overrides."""
    axes: list[tuple[str, list[Any]]] = []
    for item in items or []:
        key, sep, raw = item.partition("=")
        if not sep or not raw:
            raise ConfigError(f"--grid {item!r} must look like key=v1,v2,...")
        values = [parse_overrides([f"{key}={v}"])[key.strip()] for v in _split_top_level(raw)]
        axes.append((key.strip(), values))
    if not axes:
        return [{}]
    return [dict(zip([k for k, _ in axes], combo, strict=True)) for combo in itertools.product(*(v for _, v in axes))]


def _split_top_level(raw: str) -> list[str]:
    """Split on commas outside brackets, so ``[64,64],[256,256]`` gives two values."""
    parts, depth, cur = [], 0, ""
    for ch in raw:
        depth += ch in "[{"
        depth -= ch in "]}"
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    return [*parts, cur]


def variant_name(overrides: dict[str, Any]) -> str:
    """A file-name-safe label of a variant (``default`` when empty)."""
    if not overrides:
        return "default"
    text = ",".join(f"{k}={v}" for k, v in overrides.items())
    return re.sub(r"[^A-Za-z0-9_.=,+-]+", "", text.replace(" ", ""))[:120]


def run_trial(params: dict[str, Any], settings: dict[str, Any], variants: list[dict[str, Any]]) -> dict[str, Any]:
    """One trial: train and evaluate one (variant, seed); returns the scalar metrics."""
    from training.evaluate import evaluate
    from training.train import train

    overrides = variants[params["variant"]]
    seed = int(params["seed"])
    run_dir = Path(settings["out"]) / "runs" / f"{variant_name(overrides)}_seed{seed}"
    resume = (run_dir / "config.yaml").is_file()
    train(
        settings["env_id"] if not resume else None,
        settings["algo"] if not resume else None,
        steps=settings["steps"],
        seed=seed,
        n_envs=settings["n_envs"],
        config=settings["config"],
        overrides=overrides,
        env_kwargs=settings["env_kwargs"],
        out=run_dir,
        resume=resume,
        progress_bar=False,
    )
    metrics = evaluate(run_dir, episodes=settings["episodes"], progress=False)
    row = {k: metrics[k] for k in SCALAR_METRICS}
    row.update({"variant": variant_name(overrides), "seed": seed, "run_dir": str(run_dir)})
    return row


def _tune_trainable(params: dict[str, Any], settings: dict[str, Any], variants: list[dict[str, Any]]) -> None:
    """The Tune function: :func:`run_trial`, reported with the id of the Ray node it ran on."""
    import ray
    from ray import tune

    row = run_trial(params, settings, variants)
    row["node_id"] = ray.get_runtime_context().get_node_id()
    tune.report({k: (float("nan") if v is None else v) for k, v in row.items()})


def sweep(
    env_id: str,
    algo: str,
    *,
    seeds: list[int],
    out: str | Path,
    variants: list[dict[str, Any]] | None = None,
    steps: int | None = None,
    n_envs: int | None = None,
    config: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    episodes: int = 10,
    address: str | None = None,
    num_cpus: int | None = None,
    cpus_per_trial: float = 1.0,
) -> list[dict[str, Any]]:
    """Run every variant x seed as a Ray Tune trial; write and return the result rows."""
    import ray
    from ray import tune

    out = Path(out).resolve()
    variants = variants or [{}]
    if not seeds:
        raise ConfigError("at least one seed is needed")
    for overrides in variants:  # every config error before Ray starts
        resolve_config(env_id, algo, steps=steps, n_envs=n_envs, config=config, overrides=overrides)
    settings = {
        "env_id": env_id,
        "algo": algo,
        "steps": steps,
        "n_envs": n_envs,
        "config": config,
        "env_kwargs": env_kwargs or {},
        "episodes": episodes,
        "out": str(out),
    }
    out.mkdir(parents=True, exist_ok=True)
    started_here = not ray.is_initialized()
    if started_here:
        path = os.pathsep.join(p for p in (str(REPO_ROOT), os.environ.get("PYTHONPATH", "")) if p)
        if address is None:
            os.environ["PYTHONPATH"] = path  # local workers inherit the driver's environment
            ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
        else:
            # Ray puts the shipped working dir first on the workers' PYTHONPATH (so training/ is
            # the driver's); envs/ next, so that wbc_envs is the driver's too, not the node's own.
            ray.init(
                address=address,
                runtime_env={
                    "working_dir": str(REPO_ROOT),
                    "excludes": [".git", ".venv", "target", "runs", "out"],
                    "env_vars": {"PYTHONPATH": "envs"},
                },
            )
    start = time.perf_counter()
    try:
        trainable = tune.with_resources(
            tune.with_parameters(_tune_trainable, settings=settings, variants=variants),
            {"cpu": cpus_per_trial},
        )
        tuner = tune.Tuner(
            trainable,
            param_space={
                "variant": tune.grid_search(list(range(len(variants)))),
                "seed": tune.grid_search(list(seeds)),
            },
            run_config=tune.RunConfig(name="sweep", storage_path=str(out / "ray"), verbose=1),
        )
        results = tuner.fit()
        nodes = [
            {
                "node_id": n["NodeID"],
                "node_ip": n["NodeManagerAddress"],
                "alive": n["Alive"],
                "resources": n["Resources"],
            }
            for n in ray.nodes()
        ]
    finally:
        if started_here:
            ray.shutdown()
    rows, errors = [], []
    for result in results:
        if result.error is not None:
            errors.append(str(result.error))
        elif result.metrics:
            rows.append({k: result.metrics.get(k) for k in ROW_KEYS})
    rows.sort(key=lambda r: (str(r["variant"]), int(r["seed"])))
    write_table(out, rows, variants, env_id, algo, time.perf_counter() - start, nodes)
    if errors:
        raise RuntimeError(f"{len(errors)} of {len(variants) * len(seeds)} trials failed; first: {errors[0]}")
    return rows


def _num(v: Any) -> float | None:
    return None if v is None or (isinstance(v, float) and np.isnan(v)) else float(v)


def write_table(
    out: Path,
    rows: list[dict[str, Any]],
    variants: list[dict[str, Any]],
    env_id: str,
    algo: str,
    wall: float,
    nodes: list[dict[str, Any]],
) -> Path:
    """``OUT/sweep.md`` (per variant over seeds, then per trial) and ``OUT/sweep.json``."""
    headers = [
        "variant",
        "seed",
        "return",
        "success",
        "episodic cost",
        "cost rate",
        "violation steps",
        "fallbacks",
        "steps to 90%",
        "train time (s)",
        "node",
    ]
    trial_rows = []
    for r in rows:
        success = _num(r["success_rate"])
        trial_rows.append(
            [
                str(r["variant"]),
                str(r["seed"]),
                fmt(_num(r["return_mean"])),
                "n/a" if success is None else f"{100 * success:.0f}%",
                fmt(_num(r["cost_mean"])),
                fmt(_num(r["cost_rate"]), 4),
                str(int(r["violation_steps"])),
                str(int(r["fallback_count"])),
                fmt(_num(r["steps_to_success"]), 0),
                fmt(_num(r["train_wall_time_s"]), 0),
                f"{r['node_ip']} ({str(r['node_id'])[:8]})",
            ]
        )
    agg_rows = []
    for name in dict.fromkeys(str(r["variant"]) for r in rows):
        group = [r for r in rows if str(r["variant"]) == name]

        def ms(key: str, scale: float = 1.0, digits: int = 2, group: list[dict[str, Any]] = group) -> str:
            vals = [v * scale for r in group if (v := _num(r[key])) is not None]
            return "n/a" if not vals else f"{np.mean(vals):.{digits}f} ± {np.std(vals):.{digits}f}"

        agg_rows.append(
            [
                name,
                str(len(group)),
                ms("return_mean"),
                ms("success_rate", 100, 0),
                ms("cost_mean"),
                ms("cost_rate", digits=4),
            ]
        )
    text = "\n".join(
        [
            f"# Sweep: {algo.upper()} on `{env_id}`",
            "",
            f"{len(rows)} trials ({len(variants)} variants), {time.strftime('%Y-%m-%d')}, {wall:.0f} s on Ray Tune; "
            f"they ran on {len({r['node_id'] for r in rows})} of the cluster's {sum(n['alive'] for n in nodes)} "
            "live nodes (node: IP and the start of its id).",
            "",
            "## Per variant (mean ± std over seeds)",
            "",
            markdown_table(["variant", "seeds", "return", "success (%)", "episodic cost", "cost rate"], agg_rows),
            "",
            "## Per trial",
            "",
            markdown_table(headers, trial_rows),
            "",
        ]
    )
    path = out / "sweep.md"
    path.write_text(text)
    (out / "sweep.json").write_text(
        json.dumps(
            {"env_id": env_id, "algo": algo, "variants": variants, "trials": rows, "nodes": nodes},
            indent=2,
            default=str,
        )
        + "\n"
    )
    print(text)
    return path


def main(argv: list[str] | None = None) -> int:
    """Entry point; exit code 2 on bad input, 1 when trials failed."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="wbc/PandaReach-v0")
    p.add_argument("--algo", choices=ALGO_NAMES, default="sac")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    p.add_argument("--grid", action="append", metavar="KEY=V1,V2", help="a hyperparameter axis (repeatable)")
    p.add_argument("--steps", type=int)
    p.add_argument("--n-envs", type=int)
    p.add_argument("--config")
    p.add_argument("--env-kwarg", action="append", metavar="KEY=VALUE")
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument(
        "--address",
        help="an existing Ray cluster, as ray.init takes it: head-host:6379 on a node of the cluster, "
        "ray://head-host:10001 from elsewhere (default: start a local Ray instance)",
    )
    p.add_argument("--num-cpus", type=int, help="CPUs of the local Ray instance (default: all)")
    p.add_argument("--cpus-per-trial", type=float, default=1.0)
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    try:
        sweep(
            args.env,
            args.algo,
            seeds=args.seeds,
            out=args.out,
            variants=parse_grid(args.grid),
            steps=args.steps,
            n_envs=args.n_envs,
            config=args.config,
            env_kwargs=parse_overrides(args.env_kwarg),
            episodes=args.episodes,
            address=args.address,
            num_cpus=args.num_cpus,
            cpus_per_trial=args.cpus_per_trial,
        )
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except RuntimeError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
