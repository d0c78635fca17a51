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
import os
import sys
import time

import numpy as np
from anchor_runner import ROOT, Job, default_anchor_bench, interleave, print_versions, summary, time_steps

#: job name -> which interpreter runs it ("wbc": this one).
JOBS = {"wbc": "wbc", "placo-ik": "placo", "mink-daqp": "anchor", "pink-daqp": "anchor"}
CASES = ("panda_diffik",)


def run_wbc() -> None:
    """The wbc job: ``PandaIK.step`` in ``anchor_bench.py``'s loop; prints its CSV row."""
    sys.path.insert(0, str(ROOT / "examples"))
    from panda_ik import EE, PandaIK

    ik = PandaIK()
    now = time.perf_counter_ns

    def step(k: int) -> tuple[int]:
        ik.step(k)
        return (now(),)

    def check(k: int) -> float:
        # untimed, as anchor_bench's err(): the hand after the step vs its target
        ik.model.set_state(ik.q, ik.v)
        return float(np.linalg.norm(ik.model.frame_pose(EE)[0] - ik.target(k)) * 1e3)

    med, p90, _, err = time_steps(step, check, ("step",))
    print(f"wbc,panda_diffik,7,14,{med:.1f},{p90:.1f},,,,{err:.3g}", flush=True)


def main() -> None:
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
    ap.add_argument("--anchor-bench", default=str(default_anchor_bench()))
    ap.add_argument("--rounds", type=int, default=3, help="rounds of every job (default 3)")
    ap.add_argument("--job", choices=["wbc"], help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.job == "wbc":
        run_wbc()
        return
    pythons = {"anchor": args.anchor_python, "placo": args.placo_python}
    print_versions(pythons, args.anchor_bench)
    jobs = [
        Job(job, [sys.executable, os.path.abspath(__file__), "--job", "wbc"])
        if kind == "wbc"
        else Job(job, [pythons[kind], args.anchor_bench, "--job", job])
        for job, kind in JOBS.items()
    ]
    best = summary(interleave(jobs, args.rounds, CASES), ours="wbc")
    ours = best.get("wbc")
    if ours and "placo" in best:
        print(f"goal wbc <= 1.0x placo: {'met' if ours.median_us <= best['placo'].median_us else 'NOT met'}")
    for lib in ("mink[daqp]", "pink[daqp]"):
        if ours and lib in best:
            met = ours.median_us <= 0.1 * best[lib].median_us
            print(f"goal wbc <= 0.1x {lib}: {'met' if met else 'NOT met'}")


if __name__ == "__main__":
    main()
