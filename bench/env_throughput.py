"""wbc/PandaReach-v0: policy steps per second in WBC mode vs torque mode, side by side.

    OMP_NUM_THREADS=1 .venv/bin/python bench/env_throughput.py [--episodes 5] [--rounds 3]

Same scene (2 obstacles), same frame skip (20 physics steps of 2 ms per policy step), uniformly
random actions, no rendering. The two modes alternate in rounds of ``--episodes`` episodes
(100 policy steps each) so that machine noise hits both alike; the median steps/s over the
rounds is reported, with the ratio WBC / torque (goal: >= 0.3). The WBC solve time per physics
step (model.set_state + stack.update + iHQP.solve + computed torque, from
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


def run(env: gymnasium.Env, episodes: int, seed: int) -> tuple[float, list[np.ndarray], int]:
    """Steps/s over ``episodes`` episodes, the per-physics-step solve times, fallback steps."""
    env.action_space.seed(seed)
    timings: list[np.ndarray] = []
    fallbacks = 0
    steps = 0
    start = time.perf_counter()
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        truncated = False
        while not truncated:
            _, _, _, truncated, info = env.step(env.action_space.sample())
            steps += 1
            timings.append(env.unwrapped.wbc_timing.copy())
            fallbacks += info["fallback_steps"]
    return steps / (time.perf_counter() - start), timings, fallbacks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=5, help="episodes per mode and round")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    envs = {mode: gymnasium.make("wbc/PandaReach-v0", action_mode=mode) for mode in ("torque", "wbc")}
    rates: dict[str, list[float]] = {mode: [] for mode in envs}
    solve_times: list[np.ndarray] = []
    fallback_steps = 0
    for r in range(args.rounds):
        for mode, env in envs.items():
            rate, timings, fallbacks = run(env, args.episodes, seed=1000 * r)
            rates[mode].append(rate)
            if mode == "wbc":
                solve_times += timings
                fallback_steps += fallbacks
    torque, wbc_rate = statistics.median(rates["torque"]), statistics.median(rates["wbc"])
    solve = np.concatenate(solve_times)
    frame_skip = envs["wbc"].unwrapped.frame_skip
    print(f"wbc/PandaReach-v0, {args.rounds} rounds x {args.episodes} episodes x 100 policy steps per mode")
    print(f"{'mode':<8}{'policy steps/s (median)':>26}{'physics steps/s':>18}")
    for mode, rate in (("torque", torque), ("wbc", wbc_rate)):
        print(f"{mode:<8}{rate:>26.1f}{rate * frame_skip:>18.0f}")
    print(f"ratio wbc / torque: {wbc_rate / torque:.2f}  (goal >= 0.3)")
    print(
        f"WBC solve per physics step (us): p50 {np.percentile(solve, 50):.1f}  "
        f"p99 {np.percentile(solve, 99):.1f}  max {solve.max():.1f}  over {solve.size} steps; "
        f"fallbacks {fallback_steps} ({100.0 * fallback_steps / solve.size:.2f} %)"
    )
    for env in envs.values():
        env.close()


if __name__ == "__main__":
    main()
