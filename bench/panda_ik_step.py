#!/usr/bin/env python3
"""Per-control-step time of wbc from Python on the ``panda_diffik`` case (ANCHORS.md).

One step = ``Cartesian.set_reference`` + ``Model.set_state`` + ``AutoStack.update`` +
``iHQP.solve`` + ``Model.integrate`` (``q + dt qdot``) (the anchors time "set target + build + solve + apply").
500 warm-up steps, then 3000 timed steps with ``time.perf_counter_ns``, GC disabled. Prints
one line: median and p90 in µs, plus the medians of the phases (timed separately, in a second
run, so that the phase timers do not inflate the total).

Run: ``python bench/panda_ik_step.py`` (``WARMUP`` / ``STEPS`` env vars override 500 / 3000).
"""

from __future__ import annotations

import gc
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from panda_ik import PandaIK

WARMUP = int(os.environ.get("WARMUP", "500"))
STEPS = int(os.environ.get("STEPS", "3000"))


def total() -> np.ndarray:
    ik = PandaIK()
    for k in range(WARMUP):
        ik.step(k)
    out = np.empty(STEPS)
    now = time.perf_counter_ns
    gc.disable()
    try:
        for i in range(STEPS):
            t0 = now()
            ik.step(WARMUP + i)
            out[i] = now() - t0
    finally:
        gc.enable()
    return out / 1e3


def phases() -> np.ndarray:
    ik = PandaIK()
    for k in range(WARMUP):
        ik.step(k)
    out = np.empty((STEPS, 5))
    now = time.perf_counter_ns
    cart, model, stack, solver, dt = ik.cartesian, ik.model, ik.stack, ik.solver, ik.dt
    gc.disable()
    try:
        for i in range(STEPS):
            target = (ik.target(WARMUP + i), ik.r0)
            t0 = now()
            cart.set_reference(target)
            t1 = now()
            model.set_state(ik.q, ik.v)
            t2 = now()
            stack.update()
            t3 = now()
            qdot = solver.solve()
            t4 = now()
            ik.q = model.integrate(ik.q, qdot, dt)
            t5 = now()
            out[i] = (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)
    finally:
        gc.enable()
    return np.median(out, axis=0) / 1e3


def main() -> None:
    t = total()
    ph = phases()
    print(
        f"wbc panda_diffik step from Python: median {np.median(t):.1f} us, "
        f"p90 {np.percentile(t, 90):.1f} us over {STEPS} steps "
        f"(phase medians: set_reference {ph[0]:.2f}, set_state {ph[1]:.2f}, "
        f"update {ph[2]:.2f}, solve {ph[3]:.2f}, integrate {ph[4]:.2f} us)"
    )


if __name__ == "__main__":
    main()
