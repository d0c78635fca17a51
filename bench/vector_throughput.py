"""Env steps per second (summed over the envs) of the native vector env vs one env vs subprocesses.

    OMP_NUM_THREADS=1 .venv/bin/python bench/vector_throughput.py [--env PandaReach] [--steps 400] [--rounds 3]

``--env PandaReach`` (default), ``G1Stand`` or ``Go2Walk``, in ``--action-mode`` (default
``wbc``); ``--num-envs`` (default 2 4 8). The modes, each with N envs for every N:

* ``single``: one env (``gymnasium.make``), stepped in a loop;
* ``native``: the native vector env, ``gymnasium.make_vec(id, N,
  vectorization_mode="vector_entry_point")`` (threads of this process, one per core);
* ``subproc``: stable-baselines3's ``SubprocVecEnv`` (one process per env, observations through
  pipes), what ``training.train --vec-env subproc`` uses;
* ``async``: gymnasium's ``AsyncVectorEnv`` (one process per env; ``--no-async`` leaves it out).

Every vector env resets an env whose episode ended inside its step (gymnasium's ``SameStep``
autoreset, SB3's own), so the resets are timed in every mode, also in ``single``. Uniformly
random actions, no rendering. The modes alternate in rounds of ``--steps`` env steps each (a
vector env takes ``steps // N`` vector steps) so that machine noise hits all alike; the median
over the rounds is reported, with the ratios of the issue's goals (issue 19: native >= 1.7x one
env and >= 1.3x ``subproc`` with the same N).
"""

from __future__ import annotations

import argparse
import functools
import statistics
import time
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.vec_env import SubprocVecEnv

import wbc_envs

gymnasium.register_envs(wbc_envs)

ENVS = {"PandaReach": "wbc/PandaReach-v0", "G1Stand": "wbc/G1Stand-v0", "Go2Walk": "wbc/Go2Walk-v0"}
#: Issue 19's goals for the native vector env: over one env, and over SubprocVecEnv of the same N.
GOAL_SINGLE, GOAL_SUBPROC = 1.7, 1.3


def run_single(env: gymnasium.Env, steps: int, seed: int) -> float:
    """Env steps/s of one env over ``steps`` steps, its resets included."""
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.reset(seed=seed)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def run_vector(envs: Any, num_envs: int, action_space: gymnasium.Space, steps: int, seed: int) -> float:
    """Env steps/s of a gymnasium or SB3 vector env of ``num_envs`` envs over ``steps // num_envs``
    vector steps (each resets the envs whose episode ended)."""
    action_space.seed(seed)
    actions = [np.stack([action_space.sample() for _ in range(num_envs)]) for _ in range(steps // num_envs)]
    if isinstance(envs, SubprocVecEnv):
        envs.seed(seed)
        envs.reset()
    else:
        envs.reset(seed=seed)
    start = time.perf_counter()
    for action in actions:
        envs.step(action)
    return len(actions) * num_envs / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", choices=sorted(ENVS), default="PandaReach")
    parser.add_argument("--action-mode", default="wbc")
    parser.add_argument("--num-envs", type=int, nargs="+", default=[2, 4, 8])
    parser.add_argument("--steps", type=int, default=400, help="env steps per mode and round")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--no-async", action="store_true", help="leave gymnasium's AsyncVectorEnv out")
    args = parser.parse_args()
    env_id = ENVS[args.env]
    kwargs = {"action_mode": args.action_mode}
    single = gymnasium.make(env_id, **kwargs)
    # SubprocVecEnv's workers import wbc_envs through the module:id form.
    make = functools.partial(gymnasium.make, f"wbc_envs:{env_id}", **kwargs)
    vectors: dict[str, tuple[Any, int]] = {}
    for n in args.num_envs:  # the processes first: no fork of a process with the native env's threads
        vectors[f"subproc {n}"] = (SubprocVecEnv([make] * n), n)
        if not args.no_async:
            async_envs = gymnasium.make_vec(
                env_id, n, vectorization_mode="async", vector_kwargs={"autoreset_mode": "SameStep"}, **kwargs
            )
            vectors[f"async {n}"] = (async_envs, n)
    for n in args.num_envs:
        native = gymnasium.make_vec(
            env_id, n, vectorization_mode="vector_entry_point", autoreset_mode="SameStep", **kwargs
        )
        vectors[f"native {n}"] = (native, n)
    vectors = dict(sorted(vectors.items(), key=lambda item: (item[1][1], item[0])))
    threads = vectors[f"native {args.num_envs[0]}"][0].unwrapped.num_threads
    rates: dict[str, list[float]] = {"single": [], **{name: [] for name in vectors}}
    for r in range(args.rounds):
        rates["single"].append(run_single(single, args.steps, seed=1000 * r))
        for name, (envs, n) in vectors.items():
            rates[name].append(run_vector(envs, n, single.action_space, args.steps, seed=1000 * r))
    median = {name: statistics.median(values) for name, values in rates.items()}
    print(
        f"{env_id} action_mode={args.action_mode}: {args.rounds} rounds x {args.steps} env steps per mode "
        f"(random actions; native with {threads} threads)"
    )
    print(f"{'mode':<12}{'env steps/s (median)':>22}{'x single':>10}{'native / this':>15}")
    for name, rate in median.items():
        n = name.split()[-1]
        native = median.get(f"native {n}")
        versus = f"{native / rate:>15.2f}" if native is not None and not name.startswith("native") else ""
        print(f"{name:<12}{rate:>22.1f}{rate / median['single']:>10.2f}{versus}")
    for n in args.num_envs:
        native = median[f"native {n}"]
        print(
            f"native {n}: {native / median['single']:.2f}x single (goal >= {GOAL_SINGLE}), "
            f"{native / median[f'subproc {n}']:.2f}x subproc {n} (goal >= {GOAL_SUBPROC})"
        )
    single.close()
    for envs, _ in vectors.values():
        envs.close()


if __name__ == "__main__":
    main()
