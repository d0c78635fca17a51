"""wbc.QP (active_set, warm-started) vs DAQP on the qp_family warm-start sequence, in one run.

    OMP_NUM_THREADS=1 python bench/qp_vs_daqp.py [n ...]     # default n = 12 40 80, T = 500

Both solvers see the same problems in the same order and are timed the same way: wall time of
the Python call, argument conversion included (DAQP through daqp.Model setup/update as in
shared/bench/qp_family.py's _time_daqp).

"1 KKT" is the lower bound: one LAPACK dsytrf (Bunch-Kaufman LDLᵀ) of the KKT matrix
[H_FF A_WFᵀ; A_WF 0] of the final active set (variables fixed at a bound removed, active rows
kept), called through scipy.linalg.lapack from Python like the solvers (best of 300 calls,
median over 25 problems of the sequence): the least work a method does once it knows the
active set. The last columns give each solver's ratio to it.

Requires `pip install daqp scipy` (optional benchmark dependencies).
"""

import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.environ.get("WBC_SHARED", os.path.join(HERE, "..", "..", "shared"))
sys.path.insert(0, os.path.join(SHARED, "bench"))

import qp_family  # noqa: E402

import wbc  # noqa: E402


def as_wbc(prob):
    """qp_family's (P, q, Aeq, beq, lb, ub, G, h) as wbc.QP arguments (equalities first)."""
    P, q, Aeq, beq, lb, ub, G, h = prob
    A = np.vstack([Aeq, G])
    l = np.concatenate([beq, np.full(len(h), -np.inf)])
    u = np.concatenate([beq, h])
    return P, q, A, l, u, lb, ub


def time_wbc(probs):
    args = [as_wbc(p) for p in probs]
    n, m = args[0][0].shape[0], args[0][2].shape[0]
    qp = wbc.QP(n, m)
    times, xs, stats = [], [], []
    for P, q, A, l, u, lb, ub in args:
        t0 = time.perf_counter()
        x = qp.solve(P, q, A, l, u, lb, ub)
        times.append(time.perf_counter() - t0)
        xs.append(x)
        stats.append((qp.status, qp.y.copy(), qp.z.copy()))
    return times, xs, stats


def kkt_matrix(P, A, y, z):
    """KKT matrix of the final active set (|z| > 0: fixed variable, |y| > 0: active row)."""
    free = np.abs(z) == 0
    rows = np.abs(y) > 0
    Hf = P[np.ix_(free, free)]
    Af = A[rows][:, free]
    q = Af.shape[0]
    return np.block([[Hf, Af.T], [Af, np.zeros((q, q))]])


def kkt_factor_time(mats, reps=300):
    """Median over problems of the best-of-reps time of one dsytrf of the KKT matrix."""
    from scipy.linalg import lapack

    ts = []
    for K in mats:
        K = np.asfortranarray(K)
        best = np.inf
        for _ in range(reps):
            t0 = time.perf_counter()
            lapack.dsytrf(K, lower=1, overwrite_a=0)
            best = min(best, time.perf_counter() - t0)
        ts.append(best)
    return float(np.median(ts))


def main():
    sizes = [int(a) for a in sys.argv[1:]] or [12, 40, 80]
    T = 500
    print(f"qp_family warm-start sequence, T={T} steps, median us per solve (from Python)")
    print(f"{'n':>4} {'wbc':>9} {'daqp':>9} {'ratio':>7} {'1 KKT':>8} {'wbc/KKT':>8} {'daqp/KKT':>9} {'max|dx|':>9}")
    for n in sizes:
        probs = qp_family.sequence(n, T=T)
        tw, xw, stats = time_wbc(probs)
        td, xd = qp_family._time_daqp(probs)
        assert all(s == "optimal" for s, _, _ in stats)
        dx = max(np.abs(a - b).max() for a, b in zip(xw, xd, strict=True))
        mw, md = np.median(tw) * 1e6, np.median(td) * 1e6
        step = max(1, T // 25)
        picked = list(zip(probs, stats, strict=True))[::step]
        mats = [kkt_matrix(p[0], as_wbc(p)[2], y, z) for p, (_, y, z) in picked]
        kkt = kkt_factor_time(mats) * 1e6
        print(f"{n:4d} {mw:9.1f} {md:9.1f} {mw / md:7.2f} {kkt:8.1f} {mw / kkt:8.1f} {md / kkt:9.1f} {dx:9.1e}")


if __name__ == "__main__":
    main()
