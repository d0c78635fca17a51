"""``wbc.solve_all`` against a Python loop: K whole-body controllers updated and solved per call.

    OMP_NUM_THREADS=1 .venv/bin/python bench/solve_batch.py [--env PandaReach] [--k 1 2 4 8] [--calls 300]

The controllers are those of K environments (``--env PandaReach``: the arm's reach stack with
its collision constraint; ``G1Stand``: the humanoid's contact-force stance stack), each reset
with its own seed, so the K stacks are independent, on their own ``wbc.Model`` at their own
state. Per K, the loop ``for s in solvers: s.stack.update(); s.solve()`` and
``wbc.solve_all(solvers)`` (default threads: one per core) alternate in rounds of ``--calls``
calls so that machine noise hits both alike; the median time per call over the rounds is
reported, per controller, with the speed-up of the batch. The solutions are checked equal.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import gymnasium
import numpy as np

import wbc
import wbc_envs

gymnasium.register_envs(wbc_envs)

ENVS = {"PandaReach": "wbc/PandaReach-v0", "G1Stand": "wbc/G1Stand-v0"}


def solvers_of(env_id: str, k: int) -> tuple[list[gymnasium.Env], list[wbc.iHQP]]:
    """K environments reset with seeds 0..K-1 and their controllers' solvers at that state."""
    envs = [gymnasium.make(env_id, action_mode="wbc") for _ in range(k)]
    solvers = []
    for seed, env in enumerate(envs):
        env.reset(seed=seed)
        base = env.unwrapped
        base.sync_wbc_model()
        solvers.append(base.controller.solver)
    return envs, solvers


def loop(solvers: list[wbc.iHQP]) -> list[np.ndarray]:
    out = []
    for s in solvers:
        s.stack.update()
        out.append(s.solve())
    return out


def time_per_call(f, calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        f()
    return (time.perf_counter() - start) / calls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", choices=sorted(ENVS), default="PandaReach")
    parser.add_argument("--k", type=int, nargs="+", default=[1, 2, 4, 8, 16, 32])
    parser.add_argument("--calls", type=int, default=300)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    print(f"{ENVS[args.env]} controllers, {os.cpu_count()} cores, {args.rounds} rounds x {args.calls} calls")
    print(f"{'K':>4} {'loop us/ctrl':>13} {'solve_all us/ctrl':>18} {'speed-up':>9}")
    for k in args.k:
        envs, solvers = solvers_of(ENVS[args.env], k)
        for a, b in zip(loop(solvers), wbc.solve_all(solvers), strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)  # same problem, warm-started
        times: dict[str, list[float]] = {"loop": [], "batch": []}
        for _ in range(args.rounds):
            times["loop"].append(time_per_call(lambda s=solvers: loop(s), args.calls))
            times["batch"].append(time_per_call(lambda s=solvers: wbc.solve_all(s), args.calls))
        t_loop, t_batch = (statistics.median(times[m]) for m in ("loop", "batch"))
        print(f"{k:>4} {1e6 * t_loop / k:>13.1f} {1e6 * t_batch / k:>18.1f} {t_loop / t_batch:>8.2f}x")
        for env in envs:
            env.close()


if __name__ == "__main__":
    main()
