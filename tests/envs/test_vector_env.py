"""The native vector env (``wbc_envs.core.vector``) and its thread pool (``wbc_envs.core.pool``).

The oracle is gymnasium's ``SyncVectorEnv`` of the same env functions and seeds: observations,
rewards, terminations, truncations and infos must be exactly equal, over episodes that end
(G1Stand in torque mode falls after 3-9 random actions, at different steps in different envs;
PandaReach with a short ``max_episode_steps`` truncates), in each autoreset mode.
"""

from __future__ import annotations

import functools
import gc
import re
import threading
from typing import Any, ClassVar

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from subprocess_python import run_python

import wbc_envs
from wbc_envs.core.pool import ChunkPool, default_num_threads
from wbc_envs.core.vector import ThreadVectorEnv

gymnasium.register_envs(wbc_envs)


def assert_same(a: Any, b: Any, where: str = "") -> None:
    """Exact equality of nested tuples / dicts / arrays (object arrays element by element) / scalars."""
    assert type(a) is type(b), f"{where}: {type(a)} vs {type(b)}"
    if isinstance(a, tuple):
        assert len(a) == len(b), f"{where}: {len(a)} vs {len(b)} items"
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{k}]")
    elif isinstance(a, dict):
        assert list(a) == list(b), f"{where}: keys {list(a)} vs {list(b)}"
        for key in a:
            assert_same(a[key], b[key], f"{where}.{key}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, f"{where}: {a.dtype}{a.shape} vs {b.dtype}{b.shape}"
        if a.dtype == object:
            for k, (x, y) in enumerate(zip(a, b, strict=True)):
                assert_same(x, y, f"{where}[{k}]")
        else:
            assert np.array_equal(a, b), f"{where}: {a} vs {b}"
    else:
        assert a == b, f"{where}: {a} vs {b}"


def run_side_by_side(
    env_id: str, num_envs: int, steps: int, autoreset_mode: AutoresetMode, **env_kwargs: Any
) -> np.ndarray:
    """Step a ThreadVectorEnv (2 threads) and a SyncVectorEnv of the same env functions with
    the same seeds and random actions, asserting equal results at every step; returns the
    number of episode ends per env."""
    make = functools.partial(gymnasium.make, env_id, **env_kwargs)
    threaded = ThreadVectorEnv([make] * num_envs, num_threads=2, autoreset_mode=autoreset_mode)
    serial = SyncVectorEnv([make] * num_envs, autoreset_mode=autoreset_mode)
    assert threaded.num_threads == 2 and threaded.metadata["autoreset_mode"] == autoreset_mode
    assert threaded.single_action_space == serial.single_action_space
    assert threaded.observation_space == serial.observation_space
    assert_same(threaded.reset(seed=7), serial.reset(seed=7), "reset")
    threaded.action_space.seed(7)
    ends = np.zeros(num_envs, dtype=int)
    for step in range(steps):
        actions = threaded.action_space.sample()
        got, want = threaded.step(actions), serial.step(actions)
        assert_same(got, want, f"step {step}")
        done = got[2] | got[3]
        ends += done
        if autoreset_mode == AutoresetMode.DISABLED and done.any():
            assert_same(
                threaded.reset(options={"reset_mask": done.copy()}),
                serial.reset(options={"reset_mask": done.copy()}),
                f"reset at {step}",
            )
    threaded.close()
    serial.close()
    return ends


@pytest.mark.parametrize("mode", list(AutoresetMode))
def test_falls_equal_sync_vector_env_in_every_autoreset_mode(mode: AutoresetMode) -> None:
    ends = run_side_by_side("wbc/G1Stand-v0", 3, 24, mode, action_mode="torque")
    assert (ends >= 2).all()  # every env fell and was reset at least twice


def test_truncations_in_wbc_mode_equal_sync_vector_env() -> None:
    ends = run_side_by_side("wbc/PandaReach-v0", 3, 9, AutoresetMode.SAME_STEP, max_episode_steps=4)
    assert (ends == 2).all()


@pytest.mark.parametrize("env_id", wbc_envs.ENV_IDS)
def test_make_vec_of_every_id_gives_the_thread_vector_env(env_id: str) -> None:
    envs = gymnasium.make_vec(env_id, 3, vectorization_mode="vector_entry_point", max_episode_steps=2)
    serial = gymnasium.make_vec(env_id, 3, vectorization_mode="sync", max_episode_steps=2)
    assert isinstance(envs, ThreadVectorEnv) and envs.num_envs == 3
    assert envs.num_threads == 1  # (threads do not pay yet: make_vector_env's docstring)
    assert gymnasium.make_vec(env_id, 3, vectorization_mode="vector_entry_point", num_threads=None).num_threads == min(
        default_num_threads(), 3
    )
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert envs.spec.id == env_id and envs.spec.kwargs["vectorization_mode"] == "vector_entry_point"
    assert gymnasium.spec(env_id).to_json()  # a string entry point keeps the spec serialisable
    assert_same(envs.reset(seed=1), serial.reset(seed=1), "reset")
    envs.action_space.seed(1)
    for step in range(6):  # steps 3 and 6 are the autoresets after the truncations
        actions = envs.action_space.sample()
        assert_same(envs.step(actions), serial.step(actions), f"step {step}")
    envs.close()
    serial.close()


def test_env_and_vector_keywords_pass_through() -> None:
    envs = gymnasium.make_vec(
        "wbc/PandaReach-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        action_mode="torque",
        num_threads=1,
        autoreset_mode="SameStep",
    )
    single = gymnasium.make("wbc/PandaReach-v0", action_mode="torque")
    assert envs.get_attr("action_mode") == ("torque", "torque")
    assert envs.single_action_space == single.action_space
    assert envs.num_threads == 1 and envs.autoreset_mode == AutoresetMode.SAME_STEP
    assert envs.get_attr("spec")[0].max_episode_steps == 100  # the registered episode length
    envs.close()
    single.close()


def test_bad_input_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="num_envs must be >= 1, got 0"):
        gymnasium.make_vec("wbc/PandaReach-v0", 0, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="num_threads must be >= 1, got 0"):
        gymnasium.make_vec("wbc/PandaReach-v0", 2, vectorization_mode="vector_entry_point", num_threads=0)
    envs = gymnasium.make_vec(
        "wbc/G1Stand-v0", 2, vectorization_mode="vector_entry_point", action_mode="torque", autoreset_mode="Disabled"
    )
    envs.reset(seed=0)
    message = "actions of shape (2, 9), expected (2, 29) (num_envs 2 x the single action shape (29,))"
    with pytest.raises(ValueError, match=re.escape(message)):
        envs.step(np.zeros((2, 9)))
    with pytest.raises(ValueError, match=r"actions of shape \(29,\), expected \(2, 29\)"):
        envs.step(np.zeros(29))
    envs.action_space.seed(0)
    done = np.zeros(2, dtype=bool)
    while not done.any():
        _, _, terminated, truncated, _ = envs.step(envs.action_space.sample())
        done = terminated | truncated
    ended = np.flatnonzero(done).tolist()
    message = f"envs {ended} ended in the last step and autoreset_mode is DISABLED: reset them first"
    with pytest.raises(RuntimeError, match=re.escape(message)):
        envs.step(envs.action_space.sample())
    envs.close()


class WindowEnv(gymnasium.Env):
    """An env with ``render_mode="human"`` (no window is opened: it is never stepped)."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human"]}
    closed = 0

    def __init__(self) -> None:
        self.render_mode = "human"
        self.observation_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(1,))
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(1,))

    def close(self) -> None:
        WindowEnv.closed += 1


def test_human_rendering_needs_one_thread() -> None:
    with pytest.raises(ValueError, match='render_mode="human" draws a window inside step'):
        ThreadVectorEnv([WindowEnv] * 2, num_threads=2)
    assert WindowEnv.closed == 2
    ThreadVectorEnv([WindowEnv] * 2, num_threads=1).close()


def test_an_env_error_names_the_env_and_leaves_the_pool_usable() -> None:
    envs = gymnasium.make_vec("wbc/PandaReach-v0", 3, vectorization_mode="vector_entry_point", num_threads=2)
    envs.reset(seed=0)
    actions = np.zeros(envs.action_space.shape)
    actions[2, 0] = np.nan  # env 2 is the second thread's
    with pytest.raises(ValueError, match="not finite") as info:
        envs.step(actions)
    assert "(raised by env 2 of the vector env)" in info.value.__notes__
    envs.step(np.zeros(envs.action_space.shape))
    envs.close()


def test_close_stops_the_threads() -> None:
    before = set(threading.enumerate())
    envs = gymnasium.make_vec("wbc/PandaReach-v0", 4, num_threads=3)  # the default mode: the vector entry point
    assert isinstance(envs, ThreadVectorEnv)
    workers = set(threading.enumerate()) - before
    assert len(workers) == 2 and all(t.is_alive() for t in workers)  # the caller is the third thread
    envs.close()
    assert envs.closed and not any(t.is_alive() for t in workers)
    envs.close()  # idempotent


def test_a_vector_env_nobody_closed_stops_its_threads_when_collected() -> None:
    before = set(threading.enumerate())
    envs = gymnasium.make_vec("wbc/PandaReach-v0", 2, vectorization_mode="vector_entry_point", num_threads=2)
    envs.reset(seed=0)
    envs.step(np.zeros(envs.action_space.shape))  # the worker has run one of the env's methods
    (worker,) = set(threading.enumerate()) - before
    del envs
    gc.collect()
    worker.join(timeout=10.0)
    assert not worker.is_alive()


def test_render_gives_one_frame_per_env_as_sync_vector_env() -> None:
    code = (
        "import gymnasium, wbc_envs\n"
        "kw = dict(render_mode='rgb_array', width=64, height=48, action_mode='torque')\n"
        "envs = gymnasium.make_vec('wbc/PandaReach-v0', 2, vectorization_mode='vector_entry_point', **kw)\n"
        "sync = gymnasium.make_vec('wbc/PandaReach-v0', 2, vectorization_mode='sync', **kw)\n"
        "envs.reset(seed=3); sync.reset(seed=3)\n"
        "frames, want = envs.render(), sync.render()\n"
        "same = all((f == w).all() for f, w in zip(frames, want))\n"
        "print(type(frames).__name__, len(frames), frames[0].shape, same)\n"
        "envs.close(); sync.close()\n"
    )
    assert run_python(code, env={"MUJOCO_GL": "egl"}).split() == ["tuple", "2", "(48,", "64,", "3)", "True"]


def test_pool_splits_into_contiguous_chunks_and_runs_the_first_in_the_caller() -> None:
    pool = ChunkPool(7, num_threads=3)
    assert pool.chunks == (range(0, 3), range(3, 5), range(5, 7))
    seen: dict[int, int] = {}
    pool.map(lambda i: seen.__setitem__(i, threading.get_ident()))
    assert sorted(seen) == list(range(7))
    threads = [{seen[i] for i in chunk} for chunk in pool.chunks]
    assert all(len(t) == 1 for t in threads) and len(set.union(*threads)) == 3
    assert threads[0] == {threading.get_ident()}
    pool.close()
    with pytest.raises(RuntimeError, match="the thread pool is closed"):
        pool.map(print)
    assert ChunkPool(2, num_threads=8).num_threads == 2


def test_pool_reraises_the_lowest_failing_index_after_every_chunk_ran() -> None:
    pool = ChunkPool(6, num_threads=3)
    ran: list[int] = []

    def fn(i: int) -> None:
        if i in (1, 3):
            raise KeyError(i)
        ran.append(i)

    with pytest.raises(KeyError) as info:
        pool.map(fn)
    assert info.value.args == (1,) and info.value.__notes__ == ["(raised by env 1 of the vector env)"]
    assert sorted(ran) == [0, 2, 4, 5]  # each chunk stopped at its own first error only
    pool.close()
