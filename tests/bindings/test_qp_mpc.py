"""The 62 dense problems of the public mpc_qpbenchmark test set, solved by wbc.QP(active_set)
with primal and dual residuals <= 1e-7 (the benchmark's high-accuracy criterion).

The data live in ``<repo>/../shared/bench/mpc_qpbenchmark`` (override the ``shared`` folder
with the environment variable ``WBC_SHARED``).
"""

import glob
import os

import numpy as np
import pytest

import wbc

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SHARED = os.environ.get("WBC_SHARED", os.path.join(REPO, "..", "shared"))
DATA = os.path.join(SHARED, "bench", "mpc_qpbenchmark")
FILES = sorted(glob.glob(os.path.join(DATA, "*.npz")))


def load(path):
    z = np.load(path, allow_pickle=True)
    return {k: (z[k] if z[k].shape != () else None) for k in ("P", "q", "G", "h", "A", "b", "lb", "ub")}


def as_rows(p):
    """All general constraints as l <= C x <= u (equalities first), plus the bounds."""
    n = p["P"].shape[0]
    C, lo, hi = [np.zeros((0, n))], [np.zeros(0)], [np.zeros(0)]
    if p["A"] is not None and p["A"].size:
        C.append(np.atleast_2d(p["A"]))
        lo.append(np.atleast_1d(p["b"]))
        hi.append(np.atleast_1d(p["b"]))
    if p["G"] is not None and p["G"].size:
        C.append(np.atleast_2d(p["G"]))
        lo.append(np.full(len(np.atleast_1d(p["h"])), -np.inf))
        hi.append(np.atleast_1d(p["h"]))
    lb = p["lb"] if p["lb"] is not None and p["lb"].size else np.full(n, -np.inf)
    ub = p["ub"] if p["ub"] is not None and p["ub"].size else np.full(n, np.inf)
    return np.vstack(C), np.concatenate(lo), np.concatenate(hi), lb.astype(float), ub.astype(float)


def residuals(P, q, C, lo, hi, lb, ub, x, y, z):
    r = C @ x
    prim = max(
        np.max(np.maximum(r - hi, 0), initial=0.0),
        np.max(np.maximum(lo - r, 0), initial=0.0),
        np.max(np.maximum(x - ub, 0), initial=0.0),
        np.max(np.maximum(lb - x, 0), initial=0.0),
    )
    dual = np.abs(P @ x + q + C.T @ y + z).max()
    return prim, dual


def test_data_present():
    assert FILES, (
        f"mpc_qpbenchmark data not found in {DATA}: set WBC_SHARED to the folder that holds bench/mpc_qpbenchmark/*.npz"
    )
    assert len(FILES) == 62


@pytest.mark.parametrize("path", FILES, ids=[os.path.basename(f)[:-4] for f in FILES])
def test_mpc_problem(path):
    p = load(path)
    P = np.asarray(p["P"], dtype=float)
    q = np.asarray(p["q"], dtype=float)
    C, lo, hi, lb, ub = as_rows(p)
    n, m = P.shape[0], C.shape[0]
    qp = wbc.QP(n, m)
    x = qp.solve(P, q, C, lo, hi, lb, ub)
    assert qp.status == "optimal", qp.status
    prim, dual = residuals(P, q, C, lo, hi, lb, ub, x, qp.y, qp.z)
    assert prim <= 1e-7, prim
    assert dual <= 1e-7, dual
    # Dual sign: multipliers only push from the side they belong to.
    assert np.all(qp.y[np.isneginf(lo) & (lo != hi)] >= -1e-9)
