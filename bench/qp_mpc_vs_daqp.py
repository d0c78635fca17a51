"""wbc.QP (active_set) vs DAQP on the public dense MPC test set, per family, in one run.

    OMP_NUM_THREADS=1 python bench/qp_mpc_vs_daqp.py

Each problem is solved cold (wbc: `reset()` before every solve, so no warm start helps; DAQP:
`daqp.solve`, as in shared/bench/mpc_qpbenchmark/run_reference.py), repeated 20 times (3 for
QUADCMPC); the per-problem time is the median, the family time the median over its problems.
Success: status optimal and primal residual <= 1e-7 (for wbc also the dual residual).
Requires `pip install daqp` (optional benchmark dependency).
"""

import glob
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.environ.get("WBC_SHARED", os.path.join(HERE, "..", "..", "shared"))
DATA = os.path.join(SHARED, "bench", "mpc_qpbenchmark")
sys.path.insert(0, DATA)

import run_reference as ref  # noqa: E402

import wbc  # noqa: E402


def time_wbc(p, reps):
    C, lo, hi, lb, ub = ref.as_rows(p)
    P, q = np.asarray(p["P"], float), np.asarray(p["q"], float)
    qp = wbc.QP(P.shape[0], C.shape[0])
    ts = []
    for _ in range(reps):
        qp.reset()
        t0 = time.perf_counter()
        x = qp.solve(P, q, C, lo, hi, lb, ub)
        ts.append(time.perf_counter() - t0)
    dual = np.abs(P @ x + q + C.T @ qp.y + qp.z).max()
    ok = qp.status == "optimal" and ref.residuals(p, x) <= 1e-7 and dual <= 1e-7
    return float(np.median(ts)), ok


def time_daqp(p, reps):
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        x, ok = ref.solve_daqp(p)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), ok and ref.residuals(p, x) <= 1e-7


def main():
    files = sorted(glob.glob(os.path.join(DATA, "*.npz")))
    if not files:
        sys.exit(f"no problems in {DATA}: set WBC_SHARED")
    fam = {}
    for f in files:
        name = os.path.basename(f)[:-4]
        p = ref.load(f)
        reps = 20 if p["P"].shape[0] < 100 else 3
        tw, okw = time_wbc(p, reps)
        td, okd = time_daqp(p, reps)
        fam.setdefault(name.rstrip("0123456789"), []).append((tw, okw, td, okd))
    print("mpc_qpbenchmark dense set, cold solves, median us per solve (from Python)")
    print(f"{'family':9s} {'count':>5} {'wbc':>10} {'daqp':>10} {'ratio':>7} {'wbc ok':>7} {'daqp ok':>8}")
    for f, rows in fam.items():
        tw = np.median([r[0] for r in rows]) * 1e6
        td = np.median([r[2] for r in rows]) * 1e6
        okw = sum(r[1] for r in rows)
        okd = sum(r[3] for r in rows)
        n = len(rows)
        print(f"{f:9s} {n:5d} {tw:10.1f} {td:10.1f} {tw / td:7.2f} {okw:4d}/{n:<2d} {okd:5d}/{n:<2d}")


if __name__ == "__main__":
    main()
