"""Policy steps per second in WBC mode vs a baseline mode (torque or joint PD), for a ``wbc_envs`` env.

    OMP_NUM_THREADS=1 .venv/bin/python bench/env_throughput.py [--env G1Stand] [--steps 500] [--rounds 3]

``--env PandaReach`` (default; 2 obstacles, 20 physics steps of 2 ms per policy step),
``G1Stand`` or ``Go2Walk`` (10 physics steps of 2 ms per policy step, the whole-body controller
at every one; Go2Walk's baseline mode is ``joint_pd``, the legged-RL default, and its WBC steps
switch contacts as the trot goes). Uniformly random actions, no rendering. The two modes
alternate in rounds of ``--steps``
policy steps (an episode that ends is reset; only ``env.step`` is timed, not the resets) so
that machine noise hits both alike; the median steps/s over the rounds is reported, with the
ratio WBC / baseline against the env's goal (PandaReach 0.3, G1Stand 0.4; Go2Walk has none). The WBC solve time per
physics step (model.set_state + stack.update + iHQP.solve + computed torque, from
``env.unwrapped.wbc_timing``) is given as p50 / p99 / max over all rounds, with the share of
physics steps that used a fallback.
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium
import numpy as np

import wbc_envs

gymnasium.register_envs(wbc_envs)

#: Per env: the registered id, the goal of the ratio WBC / baseline (issues 7 and 13; None: no
#: goal) and the baseline mode.
ENVS = {
    "PandaReach": ("wbc/PandaReach-v0", 0.3, "torque"),
    "G1Stand": ("wbc/G1Stand-v0", 0.4, "torque"),
    "Go2Walk": ("wbc/Go2Walk-v0", None, "joint_pd"),
}


def run(env: gymnasium.Env, steps: int, seed: int) -> tuple[float, list[np.ndarray], int]:
    """Steps/s over ``steps`` policy steps, the per-physics-step solve times, fallback steps."""
    env.action_space.seed(seed)
    timings: list[np.ndarray] = []
    fallbacks = 0
    elapsed = 0.0
    episode = 0
    env.reset(seed=seed)
    for _ in range(steps):
        action = env.action_space.sample()
        start = time.perf_counter()
        _, _, terminated, truncated, info = env.step(action)
        elapsed += time.perf_counter() - start
        timings.append(env.unwrapped.wbc_timing.copy())
        fallbacks += info["fallback_steps"]
        if terminated or truncated:
            episode += 1
            env.reset(seed=seed + episode)
    return steps / elapsed, timings, fallbacks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", choices=sorted(ENVS), default="PandaReach")
    parser.add_argument("--steps", type=int, default=500, help="policy steps per mode and round")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    env_id, goal, baseline = ENVS[args.env]
    envs = {mode: gymnasium.make(env_id, action_mode=mode) for mode in (baseline, "wbc")}
    rates: dict[str, list[float]] = {mode: [] for mode in envs}
    solve_times: list[np.ndarray] = []
    fallback_steps = 0
    for r in range(args.rounds):
        for mode, env in envs.items():
            rate, timings, fallbacks = run(env, args.steps, seed=1000 * r)
            rates[mode].append(rate)
            if mode == "wbc":
                solve_times += timings
                fallback_steps += fallbacks
    base_rate, wbc_rate = statistics.median(rates[baseline]), statistics.median(rates["wbc"])
    solve = np.concatenate(solve_times)
    frame_skip = envs["wbc"].unwrapped.frame_skip
    print(f"{env_id}, {args.rounds} rounds x {args.steps} policy steps per mode (random actions)")
    print(f"{'mode':<10}{'policy steps/s (median)':>26}{'physics steps/s':>18}")
    for mode, rate in ((baseline, base_rate), ("wbc", wbc_rate)):
        print(f"{mode:<10}{rate:>26.1f}{rate * frame_skip:>18.0f}")
    print(f"ratio wbc / {baseline}: {wbc_rate / base_rate:.2f}" + (f"  (goal >= {goal})" if goal else ""))
    print(
        f"WBC solve per physics step (us): p50 {np.percentile(solve, 50):.1f}  "
        f"p99 {np.percentile(solve, 99):.1f}  max {solve.max():.1f}  over {solve.size} steps; "
        f"fallbacks {fallback_steps} ({100.0 * fallback_steps / solve.size:.2f} %)"
    )
    for env in envs.values():
        env.close()


if __name__ == "__main__":
    main()
