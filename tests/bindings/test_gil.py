"""The bindings release the GIL while Rust works: other Python threads run during a solve, and
two threads solving two stacks overlap in time (what a threaded vector env relies on).

The proofs are causal, not speed-ups: while a thread holds the GIL inside a C call, no other
thread can execute Python, so a Python clock read by another thread inside the call's interval
(or a second solve overlapping the first) happens only if the call released the GIL. The
intervals are long (a cold solve of a 300-variable two-level stack, ~0.15 s here) next to the
interpreter's 5 ms switch interval, which bounds what a preemption just before the call can
account for: the checks look at the middle half of an interval.
"""

from __future__ import annotations

import threading
import time

import numpy as np

import wbc
from wbc.constraints import GenericConstraint
from wbc.tasks import GenericTask

N = 300


def cold_solver(seed: int) -> wbc.iHQP:
    """A new iHQP (no warm start) of two dense levels and a dense constraint in ``N`` variables."""
    rng = np.random.default_rng(seed)
    upper = GenericTask("upper", rng.standard_normal((N // 2, N)), rng.standard_normal(N // 2))
    lower = GenericTask("lower", rng.standard_normal((N, N)), rng.standard_normal(N))
    box = GenericConstraint("box", rng.standard_normal((N, N)), -np.ones(N), np.ones(N))
    return wbc.iHQP((wbc.AutoStack(upper) / lower) << box)


def timed_solve(solver: wbc.iHQP, out: list[tuple[float, float]], start: threading.Barrier | None = None) -> None:
    """Solve once and append the (start, end) perf_counter interval of the call to ``out``."""
    if start is not None:
        start.wait()
    begin = time.perf_counter()
    solver.solve()
    out.append((begin, time.perf_counter()))
    assert solver.status == "optimal"


def middle_half(interval: tuple[float, float]) -> tuple[float, float]:
    begin, end = interval
    quarter = 0.25 * (end - begin)
    return begin + quarter, end - quarter


def test_python_threads_run_while_a_stack_is_solved() -> None:
    solver = cold_solver(0)
    ticks: list[float] = []
    done = threading.Event()

    def tick() -> None:
        while not done.is_set():
            ticks.append(time.perf_counter())

    ticker = threading.Thread(target=tick)
    ticker.start()
    intervals: list[tuple[float, float]] = []
    try:
        time.sleep(0.01)  # the ticker is running
        timed_solve(solver, intervals)
    finally:
        done.set()
        ticker.join()
    lo, hi = middle_half(intervals[0])
    inside = [t for t in ticks if lo < t < hi]
    assert hi - lo > 0.005, f"the solve took only {intervals[0][1] - intervals[0][0]:.4f} s"
    assert inside, "no Python thread ran during the middle half of the solve: the GIL was held"


def test_two_threads_solving_two_stacks_overlap_in_time() -> None:
    solvers = [cold_solver(1), cold_solver(2)]
    intervals: list[tuple[float, float]] = []
    start = threading.Barrier(2)
    threads = [threading.Thread(target=timed_solve, args=(s, intervals, start)) for s in solvers]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(intervals) == 2, "a solve failed in its thread"
    (b0, e0), (b1, e1) = intervals
    overlap = min(e0, e1) - max(b0, b1)
    shorter = min(e0 - b0, e1 - b1)
    assert overlap > 0.5 * shorter, f"the solves overlap {overlap:.4f} s of {shorter:.4f} s"


def test_a_solver_made_in_one_thread_solves_in_another() -> None:
    # iHQP is no longer bound to the thread that made it (a vector env's worker threads step
    # envs built in the main thread); the result is that of its twin solved here
    moved, twin = cold_solver(3), cold_solver(3)
    out: list[np.ndarray] = []
    worker = threading.Thread(target=lambda: out.append(moved.solve().copy()))
    worker.start()
    worker.join()
    assert len(out) == 1, "the solve failed in the worker thread"
    np.testing.assert_array_equal(out[0], twin.solve())
