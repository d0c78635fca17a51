"""What the side-by-side benchmarks against the anchors share (``anchors_*.py``).

Each job (one library on one case) runs in a fresh process with ``OMP_NUM_THREADS=1`` and
prints the CSV row of ``shared/bench/anchor_bench.py``
(``library,case,n_vars,n_constraints,median_us,p90_us,build_us,solve_us,apply_us,max_err_mm``);
a wbc job may add ``#phases,<library>,<name>=<us>,...`` and ``#check,<library>,<name>=<value>,...``
lines (phase medians, untimed checks). The jobs are interleaved over a
number of rounds (the order rotates each round) so that every library sees the same machine
load, and the summary keeps each library's smallest median (noise on a shared machine only
adds time). Also the timing loop of ``anchor_bench.py``'s ``run_loop``, for the wbc jobs:
warm-up steps, then timed steps (``time.perf_counter_ns``, GC disabled), an untimed check after
each step. Nothing here is a test: nothing is asserted.
"""

from __future__ import annotations

import gc
import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
WARMUP = int(os.environ.get("WARMUP", "500"))
STEPS = int(os.environ.get("STEPS", "3000"))


def default_anchor_bench() -> Path:
    """``$WBC_SHARED/bench/anchor_bench.py`` (``WBC_SHARED`` defaults to ``../shared``)."""
    return Path(os.environ.get("WBC_SHARED", ROOT.parent / "shared")) / "bench" / "anchor_bench.py"


@dataclass
class Row:
    """One job's result (a CSV row of ``anchor_bench.py``, plus the load when it started)."""

    library: str
    case: str
    n_vars: str
    n_constraints: str
    median_us: float
    p90_us: float
    max_err_mm: float
    load: float
    #: phase name -> median µs (``#phases`` line of a wbc job, or build/solve/apply of an anchor).
    phases: dict[str, float] = field(default_factory=dict)
    #: check name -> value (``#check`` line of a wbc job).
    checks: dict[str, float] = field(default_factory=dict)


@dataclass
class Job:
    """A job: its name and the command that runs it (in a fresh process)."""

    name: str
    command: list[str]


def parse(job: str, out: str, load: float, cases: Sequence[str]) -> list[Row]:
    """The CSV rows of ``cases`` in a job's output (empty, with a message, if it failed)."""
    rows: list[Row] = []
    extra: dict[str, dict[str, dict[str, float]]] = {"#phases": {}, "#check": {}}
    for line in out.splitlines():
        fields = line.split(",")
        if fields[0] in extra and len(fields) > 2:
            extra[fields[0]][fields[1]] = {k: float(v) for k, v in (f.split("=") for f in fields[2:])}
        elif len(fields) == 10 and fields[1] in cases:
            anchor_phases = {}
            if fields[6]:
                anchor_phases = {n: float(v) for n, v in zip(("build", "solve", "apply"), fields[6:9], strict=True)}
            rows.append(
                Row(fields[0], fields[1], fields[2], fields[3], float(fields[4]), float(fields[5]), float(fields[9]),
                    load, anchor_phases)
            )  # fmt: skip
    for row in rows:
        row.phases = extra["#phases"].get(row.library, row.phases)
        row.checks = extra["#check"].get(row.library, {})
    if not rows:
        print(f"# {job} failed: {out.strip()[-400:]}", flush=True)
    return rows


def run_job(job: Job, cases: Sequence[str]) -> list[Row]:
    """Run one job in a fresh single-threaded process; its rows."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    load = os.getloadavg()[0]
    r = subprocess.run(job.command, capture_output=True, text=True, env=env, check=False)
    return parse(job.name, r.stdout + r.stderr, load, cases)


def print_versions(pythons: dict[str, str], anchor_bench: Path) -> None:
    """The package versions each anchor interpreter reports (``anchor_bench.py --versions``)."""
    for kind, python in pythons.items():
        out = subprocess.run([python, str(anchor_bench), "--versions"], capture_output=True, text=True, check=False)
        print(out.stdout.strip() or f"# {kind} interpreter {python}: {out.stderr.strip()[-200:]}")


def interleave(jobs: Sequence[Job], rounds: int, cases: Sequence[str]) -> dict[str, list[Row]]:
    """Every job ``rounds`` times, the order rotated each round; prints a line per result and
    returns library -> its rows."""
    print(
        f"# {time.strftime('%Y-%m-%d %H:%M:%S %Z')}, {os.cpu_count()} CPUs, "
        f"WARMUP={WARMUP} STEPS={STEPS}, OMP_NUM_THREADS=1, loadavg at start {os.getloadavg()[0]:.2f}"
    )
    print("round,library,case,median_us,p90_us,max_err_mm,loadavg")
    results: dict[str, list[Row]] = {}
    for r in range(rounds):
        shift = r % len(jobs)
        for job in list(jobs[shift:]) + list(jobs[:shift]):
            for row in run_job(job, cases):
                results.setdefault(row.library, []).append(row)
                print(
                    f"{r + 1},{row.library},{row.case},{row.median_us:.1f},{row.p90_us:.1f},"
                    f"{row.max_err_mm:.3g},{row.load:.2f}",
                    flush=True,
                )
    return results


def best(results: dict[str, list[Row]]) -> dict[str, Row]:
    """Each library's run with the smallest median."""
    return {lib: min(rows, key=lambda x: x.median_us) for lib, rows in results.items()}


def summary(results: dict[str, list[Row]], ours: str | None = None, phases: bool = False) -> dict[str, Row]:
    """Print each library's min median, the p90 and load of that run, the error check and
    (with ``ours``) ``ours / library``; with ``phases`` also the phase medians of that run.
    Returns ``best``."""
    top = best(results)
    mine = top.get(ours) if ours else None
    last = f"  {ours} / library" if ours else ""
    print(f"\n{'library':24s} {'case':14s} min median  (p90)        load  max err mm{last}")
    for lib, row in top.items():
        ratio = (f"   {mine.median_us / row.median_us:.2f}" if mine else "   -") if ours else ""
        print(
            f"{lib:24s} {row.case:14s} {row.median_us:7.1f} us ({row.p90_us:7.1f} us) "
            f"{row.load:5.2f}  {row.max_err_mm:9.3g}{ratio}"
        )
    if phases:
        for lib, row in top.items():
            if row.phases:
                split = ", ".join(f"{k} {v:.1f}" for k, v in row.phases.items())
                print(f"phases {lib}: {split} (µs, medians of the min-median run)")
        for lib, rows in results.items():
            worst: dict[str, float] = {}
            for row in rows:
                for k, v in row.checks.items():
                    worst[k] = max(worst.get(k, v), v)
            if worst:
                print(f"checks {lib} (largest over its runs): " + ", ".join(f"{k} {v:.3g}" for k, v in worst.items()))
    return top


def time_steps(
    step: Callable[[int], Sequence[int]], check: Callable[[int], float], names: Sequence[str]
) -> tuple[float, float, dict[str, float], float]:
    """``anchor_bench.py``'s loop for a wbc step: ``step(k)`` returns the ``perf_counter_ns``
    marks at the end of each phase (``names``), ``check(k)`` the untimed error after it.
    Returns (median µs, p90 µs, phase medians µs, max error)."""
    for k in range(WARMUP):
        step(k)
    total = np.empty(STEPS)
    split = np.empty((STEPS, len(names)))
    errors = np.empty(STEPS)
    now = time.perf_counter_ns
    gc.disable()
    try:
        for i in range(STEPS):
            k = WARMUP + i
            t0 = now()
            marks = step(k)
            total[i] = (marks[-1] - t0) / 1e3
            split[i] = np.diff(np.concatenate(([t0], marks))) / 1e3
            errors[i] = check(k)
    finally:
        gc.enable()
    phases = dict(zip(names, np.median(split, axis=0), strict=True))
    return float(np.median(total)), float(np.percentile(total, 90)), phases, float(errors.max())


def python_of(kind: str, pythons: dict[str, str | None]) -> str:
    """The interpreter of a job kind (``"wbc"``: this one)."""
    return sys.executable if kind == "wbc" else str(pythons[kind])
