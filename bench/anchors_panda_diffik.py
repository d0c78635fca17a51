#!/usr/bin/env python3
"""wbc side by side with the anchors (mink, pink, placo) on ``panda_diffik``, in one run.

The case is the one of ``shared/bench/ANCHORS.md`` (Panda, fingers locked, hand 6D pose +
posture, joint position and velocity limits, dt 2 ms, the 10 cm target circle). The anchors
run through ``shared/bench/anchor_bench.py --job NAME`` (their exact set-up and timing loop;
nothing of it is copied here); wbc runs ``examples/panda_ik.py``'s ``PandaIK.step`` in the
same loop as ``anchor_bench.py``'s ``run_loop``: 500 warm-up steps, 3000 timed steps
(``time.perf_counter_ns`` around one step, GC disabled), the tracking error computed after
each step, untimed. Every job runs in a fresh process with ``OMP_NUM_THREADS=1``; the jobs are
interleaved over ``--rounds`` rounds (the order rotates each round) so that all libraries see
the same machine load. The summary keeps each library's smallest median (noise on a shared
machine only adds time) and prints the ratios wbc / anchor.

The anchors need two virtual environments outside the repository (placo 0.10.2 pins
``pin==3.8.0``, which clashes with pink's ``pin`` 4.1)::

    python3.11 -m venv /work/anchor-venv
    /work/anchor-venv/bin/pip install example-robot-data==6.0.0 mink==1.3.0 pin-pink==4.4.0 \\
        pin==4.1.0 mujoco==4.0.1 "qpsolvers[daqp]==4.13.0" daqp==0.11.0
    python3.11 -m venv /work/placo-venv
    /work/placo-venv/bin/pip install placo==0.10.2 example-robot-data==6.0.0

Run (after ``make build``)::

    OMP_NUM_THREADS=1 .venv/bin/python bench/anchors_panda_diffik.py \\
        --anchor-python /work/anchor-venv/bin/python --placo-python /work/placo-venv/bin/python

``--anchor-bench`` names ``anchor_bench.py`` (default ``$WBC_SHARED/bench/anchor_bench.py``,
``WBC_SHARED`` defaulting to ``../shared`` next to the repository). ``WARMUP`` / ``STEPS``
env vars override 500 / 3000 for every job. A benchmark, not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import gc
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
WARMUP = int(os.environ.get("WARMUP", "500"))
STEPS = int(os.environ.get("STEPS", "3000"))
#: job name -> which interpreter runs it ("wbc": this one).
JOBS = {"wbc": "wbc", "placo-ik": "placo", "mink-daqp": "anchor", "pink-daqp": "anchor"}


@dataclass
class Row:
    """One job's result (a CSV row of ``anchor_bench.py``)."""

    library: str
    median_us: float
    p90_us: float
    max_err_mm: float
    load: float


def run_wbc() -> None:
    """The wbc job: ``PandaIK.step`` in ``anchor_bench.py``'s loop; prints its CSV row."""
    sys.path.insert(0, str(ROOT / "examples"))
    from panda_ik import EE, PandaIK

    ik = PandaIK()
    for k in range(WARMUP):
        ik.step(k)
    times = np.empty(STEPS)
    errors = np.empty(STEPS)
    now = time.perf_counter_ns
    gc.disable()
    try:
        for i in range(STEPS):
            k = WARMUP + i
            t0 = now()
            ik.step(k)
            times[i] = (now() - t0) / 1e3
            # untimed check, as anchor_bench's err(): the hand after the step vs its target
            ik.model.set_state(ik.q, ik.v)
            errors[i] = np.linalg.norm(ik.model.frame_pose(EE)[0] - ik.target(k)) * 1e3
    finally:
        gc.enable()
    med, p90 = np.median(times), np.percentile(times, 90)
    print(f"wbc,panda_diffik,7,14,{med:.1f},{p90:.1f},,,,{errors.max():.3g}", flush=True)


def parse(library: str, out: str, load: float) -> Row | None:
    """The CSV row of ``library`` in a job's output (None if the job failed)."""
    for line in out.splitlines():
        fields = line.split(",")
        if len(fields) == 10 and fields[1] == "panda_diffik":
            return Row(fields[0], float(fields[4]), float(fields[5]), float(fields[9]), load)
    print(f"# {library} failed: {out.strip()[-300:]}", flush=True)
    return None


def run_job(job: str, python: str, anchor_bench: Path) -> Row | None:
    """One job in a fresh single-threaded process."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    if job == "wbc":
        cmd = [sys.executable, __file__, "--job", "wbc"]
    else:
        cmd = [python, str(anchor_bench), "--job", job]
    load = os.getloadavg()[0]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    return parse(job, r.stdout + r.stderr, load)


def main() -> None:
    shared = Path(os.environ.get("WBC_SHARED", ROOT.parent / "shared"))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--anchor-python",
        default=os.environ.get("ANCHOR_PYTHON", "/work/anchor-venv/bin/python"),
        help="interpreter with mink, pink, qpsolvers[daqp] (ANCHORS.md versions)",
    )
    ap.add_argument(
        "--placo-python",
        default=os.environ.get("PLACO_PYTHON", "/work/placo-venv/bin/python"),
        help="interpreter with placo 0.10.2",
    )
    ap.add_argument("--anchor-bench", type=Path, default=shared / "bench" / "anchor_bench.py")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of every job (default 3)")
    ap.add_argument("--job", choices=["wbc"], help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.job == "wbc":
        run_wbc()
        return
    pythons = {"wbc": sys.executable, "anchor": args.anchor_python, "placo": args.placo_python}
    for kind in ("anchor", "placo"):
        out = subprocess.run(
            [pythons[kind], str(args.anchor_bench), "--versions"], capture_output=True, text=True, check=False
        )
        print(out.stdout.strip() or f"# {kind} interpreter {pythons[kind]}: {out.stderr.strip()[-200:]}")
    print(
        f"# {time.strftime('%Y-%m-%d %H:%M:%S %Z')}, {os.cpu_count()} CPUs, "
        f"WARMUP={WARMUP} STEPS={STEPS}, OMP_NUM_THREADS=1"
    )
    print("round,library,median_us,p90_us,max_err_mm,loadavg")
    jobs = list(JOBS)
    results: dict[str, list[Row]] = {}
    for r in range(args.rounds):
        order = jobs[r % len(jobs) :] + jobs[: r % len(jobs)]
        for job in order:
            row = run_job(job, pythons[JOBS[job]], args.anchor_bench)
            if row is not None:
                results.setdefault(row.library, []).append(row)
                print(
                    f"{r + 1},{row.library},{row.median_us:.1f},{row.p90_us:.1f},{row.max_err_mm:.3g},{row.load:.2f}",
                    flush=True,
                )
    print("\nlibrary        min median  (p90 of that run)  load   wbc / library")
    best = {lib: min(rows, key=lambda x: x.median_us) for lib, rows in results.items()}
    ours = best.get("wbc")
    for lib, row in best.items():
        ratio = f"{ours.median_us / row.median_us:.2f}" if ours else "-"
        print(f"{lib:14s} {row.median_us:7.1f} us  ({row.p90_us:6.1f} us)         {row.load:5.2f}   {ratio}")
    if ours and "placo" in best:
        print(f"goal wbc <= 1.0x placo: {'met' if ours.median_us <= best['placo'].median_us else 'NOT met'}")
    for lib in ("mink[daqp]", "pink[daqp]"):
        if ours and lib in best:
            met = ours.median_us <= 0.1 * best[lib].median_us
            print(f"goal wbc <= 0.1x {lib}: {'met' if met else 'NOT met'}")


if __name__ == "__main__":
    main()
