"""A pool of threads that each work through one contiguous chunk of ``0 .. size - 1``.

:class:`ChunkPool` is what the native vector envs step their environments with
(:class:`wbc_envs.core.vector.ThreadVectorEnv`, and the stable-baselines3 adapter in
``training/native_vec_env.py``). Indices are split once into as many contiguous chunks as there
are threads; :meth:`ChunkPool.map` hands each worker thread its chunk, runs the first chunk in
the calling thread, and returns when all are done. One hand-off per thread and call (not one
future per index) keeps the Python overhead of a vector step small. Threads run at the same
time only where the GIL is released: inside MuJoCo's ``mj_step`` and the ``wbc`` calls that
release it.
"""

from __future__ import annotations

import itertools
import os
import queue
import threading
import weakref
from collections.abc import Callable

__all__ = ["ChunkPool", "default_num_threads"]

#: What a chunk reports back: ``None``, or the first index that raised and its exception.
_Outcome = tuple[int, BaseException] | None
#: A worker thread's inbox: the function to run on its chunk, or None to return.
_Tasks = queue.SimpleQueue[Callable[[int], None] | None]


def default_num_threads() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    if hasattr(os, "sched_getaffinity"):
        return max(len(os.sched_getaffinity(0)), 1)
    return os.cpu_count() or 1


def _work(tasks: _Tasks, done: queue.SimpleQueue[_Outcome], chunk: range) -> None:
    """A worker thread: run each function it is given on its chunk, until it is given None.

    It holds no reference to the pool or, between calls, to the last function (an env's bound
    method), so that a pool nobody closed can be collected and its finalizer stop the thread.
    """
    while True:
        fn = tasks.get()
        if fn is None:
            return
        done.put(_run_chunk(fn, chunk))
        del fn


def _stop(tasks: list[_Tasks]) -> None:
    """Tell every worker thread to return."""
    for queue_ in tasks:
        queue_.put(None)


def _run_chunk(fn: Callable[[int], None], chunk: range) -> _Outcome:
    """``fn(i)`` for each ``i`` of ``chunk`` in order; stops at the first exception and returns it."""
    i = chunk.start
    try:
        for i in chunk:
            fn(i)
    except BaseException as err:
        return i, err
    return None


class ChunkPool:
    """``num_threads`` threads (the caller's included) that call a function on ``0 .. size - 1``.

    ``num_threads`` defaults to :func:`default_num_threads` (one thread per core) and is capped
    at ``size``; with one thread, :meth:`map` runs everything in the calling thread.
    """

    def __init__(self, size: int, num_threads: int | None = None) -> None:
        if size < 1:
            raise ValueError(f"num_envs must be >= 1, got {size}")
        threads = default_num_threads() if num_threads is None else num_threads
        if threads < 1:
            raise ValueError(f"num_threads must be >= 1, got {num_threads}")
        threads = min(threads, size)
        base, extra = divmod(size, threads)
        bounds = [k * base + min(k, extra) for k in range(threads + 1)]
        #: The contiguous chunks, one per thread; the first is the calling thread's.
        self.chunks: tuple[range, ...] = tuple(itertools.starmap(range, itertools.pairwise(bounds)))
        self._tasks: list[_Tasks] = [queue.SimpleQueue() for _ in self.chunks[1:]]
        self._done: queue.SimpleQueue[_Outcome] = queue.SimpleQueue()
        self._pending = 0  # results not collected yet (a map interrupted while waiting)
        self._workers = [
            threading.Thread(target=_work, args=(tasks, self._done, chunk), name=f"wbc-pool-{k}", daemon=True)
            for k, (tasks, chunk) in enumerate(zip(self._tasks, self.chunks[1:], strict=True), start=1)
        ]
        for worker in self._workers:
            worker.start()
        #: Stops the threads when the pool is closed, or collected without being closed.
        self._stop = weakref.finalize(self, _stop, self._tasks)
        self.closed = False

    @property
    def num_threads(self) -> int:
        """The threads that run :meth:`map`, the calling thread included."""
        return len(self.chunks)

    def _collect(self) -> list[_Outcome]:
        outcomes = []
        while self._pending:
            outcomes.append(self._done.get())
            self._pending -= 1
        return outcomes

    def map(self, fn: Callable[[int], None]) -> None:
        """Call ``fn(i)`` for every index, each chunk in order in its thread; return when all are done.

        ``fn`` must only touch what belongs to its index. If calls raise, every chunk still
        runs to its end or its first exception, and the exception of the lowest index is
        re-raised here, with a note naming that index.
        """
        if self.closed:
            raise RuntimeError("the thread pool is closed")
        self._collect()  # results of an interrupted call
        for tasks in self._tasks:
            tasks.put(fn)
        self._pending = len(self._tasks)
        try:
            outcomes = [_run_chunk(fn, self.chunks[0])]
        finally:
            outcomes += self._collect()
        failures = [outcome for outcome in outcomes if outcome is not None]
        if failures:
            index, err = min(failures, key=lambda failure: failure[0])
            err.add_note(f"(raised by env {index} of the vector env)")
            raise err

    def close(self) -> None:
        """Stop and join the worker threads (idempotent)."""
        if self.closed:
            return
        self.closed = True
        self._collect()
        self._stop()
        for worker in self._workers:
            worker.join()
