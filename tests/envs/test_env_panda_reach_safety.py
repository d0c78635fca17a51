"""wbc/PandaReach-v0 in WBC mode: whatever the policy does, the robot stays within its limits.

* 10,000 policy steps (100 episodes) of uniformly random actions and 2,000 (20 episodes) of
  adversarial ones: push the hand into the nearest obstacle, drive it to a workspace corner
  (the joints to their limits), bang-bang actions, all with weights and stiffness at their
  extremes. Every physics step is checked in the simulation (``info["violations"]``):
  zero joint position, velocity and torque violations beyond 1e-6 relative, zero
  penetrations, no NaN. Fallbacks of the controller are counted and printed.
* A scripted policy (the commanded target moved towards the target) reaches >= 90 % of the
  targets without obstacles, and >= 85 % with the default 2 obstacles at the middle weights
  and stiffness (``a[3:6] = 0``): the reset sampling keeps the whole arm clear of the obstacles
  with the hand on the target, so only a straight path blocked by an obstacle fails.

Size: the env runs 200-800 policy steps/s in WBC mode on the 2-core machine (20 WBC solves per
step; the range is the machine's load), so the 12,000 steps take 15-60 s.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

import numpy as np

from wbc_envs.tasks.panda_reach import MAX_OBSTACLES, WORKSPACE_HIGH, WORKSPACE_LOW, PandaReachEnv

RANDOM_EPISODES = 100
ADVERSARIAL_EPISODES = 20
STEPS = 100

Policy = Callable[[np.ndarray, np.random.Generator], np.ndarray]


def hand_of(obs: np.ndarray) -> np.ndarray:
    return obs[14:17]


def obstacles_of(obs: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, float]]:
    slots = obs[26:].reshape(MAX_OBSTACLES, 8)
    return [(s[:3] - s[3:6], s[:3] + s[3:6], s[6]) for s in slots if s[7] > 0]


def towards(point: np.ndarray, obs: np.ndarray) -> np.ndarray:
    """Full-size command steps from the hand towards ``point``."""
    d = point - hand_of(obs)
    return d / (np.abs(d).max() + 1e-12)


EXTREME = np.array([1.0, -1.0, 1.0])  # position weight 1e2, orientation 1e-2, stiffness x3.2


def into_obstacle(obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Drive the hand into the closest point of the nearest obstacle (or down if none)."""
    hand = hand_of(obs)
    best = None
    for p0, p1, _ in obstacles_of(obs):
        seg = p1 - p0
        t = np.clip((hand - p0) @ seg / max(seg @ seg, 1e-12), 0.0, 1.0)
        point = p0 + t * seg
        if best is None or np.linalg.norm(point - hand) < np.linalg.norm(best - hand):
            best = point
    target = best if best is not None else hand - np.array([0.0, 0.0, 1.0])
    return np.concatenate([towards(target, obs), EXTREME])


def corner_policy(corner: np.ndarray) -> Policy:
    """Drive the command to one workspace corner, orientation weight at its maximum."""

    def policy(obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return np.concatenate([towards(corner, obs), [1.0, 1.0, 1.0]])

    return policy


def bang_bang(obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Every entry at -1 or +1, at random: jerky commands, weights at the extremes."""
    return rng.choice([-1.0, 1.0], size=6)


def run(env: PandaReachEnv, policy: Policy, episodes: int, seed: int) -> dict[str, object]:
    rng = np.random.default_rng(seed)
    violations: Counter[str] = Counter()
    statuses: Counter[str] = Counter()
    fallback_steps = 0
    worst: dict[str, float] = {}
    max_penetration = 0.0
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        for _ in range(STEPS):
            obs, reward, _, _, info = env.step(policy(obs, rng))
            assert np.all(np.isfinite(obs)) and np.isfinite(reward)
            assert np.all(np.isfinite(env.data.ctrl))
            violations.update(info["violations"])
            statuses[info["qp_status"]] += 1
            fallback_steps += info["fallback_steps"]
            max_penetration = max(max_penetration, env.last_safety.max_penetration)
            for kind, excess in env.last_safety.worst().items():
                worst[kind] = max(worst.get(kind, -np.inf), excess)
    return {
        "violations": dict(violations),
        "statuses": dict(statuses),
        "fallback_steps": fallback_steps,
        "physics_steps": episodes * STEPS * env.frame_skip,
        "worst_relative_excess": {k: float(f"{v:.3g}") for k, v in worst.items()},
        "max_penetration": max_penetration,
    }


def assert_safe(report: dict[str, object]) -> None:
    violations = report["violations"]
    assert all(count == 0 for count in violations.values()), report
    assert report["max_penetration"] == 0.0, report


def test_random_actions_are_safe():
    env = PandaReachEnv(action_mode="wbc")
    env.action_space.seed(0)
    report = run(env, lambda obs, rng: rng.uniform(-1.0, 1.0, size=6), RANDOM_EPISODES, seed=1000)
    print(f"\nWBC mode, {RANDOM_EPISODES * STEPS} random policy steps: {report}")
    assert_safe(report)


def test_adversarial_actions_are_safe():
    corners = [np.where(np.array(bits) > 0, WORKSPACE_HIGH, WORKSPACE_LOW) for bits in np.ndindex(2, 2, 2)]
    policies: list[tuple[str, Policy]] = [("into_obstacle", into_obstacle), ("bang_bang", bang_bang)]
    policies += [(f"corner{i}", corner_policy(c)) for i, c in enumerate(corners)]
    env = PandaReachEnv(action_mode="wbc", n_obstacles=3)
    per_policy = ADVERSARIAL_EPISODES // 4
    reports = {}
    # half the episodes push into obstacles, a quarter bang-bang, a quarter to the corners
    plan = [("into_obstacle", 2 * per_policy), ("bang_bang", per_policy)]
    plan += [(f"corner{i}", 1) for i in range(ADVERSARIAL_EPISODES - 3 * per_policy)]
    lookup = dict(policies)
    for k, (name, episodes) in enumerate(plan):
        reports[name] = run(env, lookup[name], episodes, seed=2000 + 100 * k)
    total = sum(r["physics_steps"] for r in reports.values())
    assert total == ADVERSARIAL_EPISODES * STEPS * env.frame_skip
    for name, report in reports.items():
        print(f"\nWBC mode, adversarial {name}: {report}")
    for report in reports.values():
        assert_safe(report)
    # states where the limits exclude the collision rows are solved by the relaxing iHQP
    # ("collision_relaxed", tests/envs/test_env_controller.py), not by a fallback
    assert sum(r["fallback_steps"] for r in reports.values()) == 0


def scripted_successes(n_obstacles: int, episodes: int) -> int:
    env = PandaReachEnv(action_mode="wbc", n_obstacles=n_obstacles)
    successes = 0
    for seed in range(episodes):
        obs, _ = env.reset(seed=seed)
        for _ in range(STEPS):
            direction = obs[17:20] - obs[23:26]  # target - commanded target
            obs, _, _, _, info = env.step(np.concatenate([np.clip(direction / 0.03, -1.0, 1.0), np.zeros(3)]))
        successes += bool(info["is_success"])
    return successes


def test_scripted_policy_reaches_targets_without_obstacles():
    episodes = 20
    successes = scripted_successes(0, episodes)
    print(f"\nscripted policy, no obstacles: {successes}/{episodes} targets reached")
    assert successes >= 0.9 * episodes


def test_scripted_policy_reaches_targets_with_obstacles_at_the_middle_weights():
    episodes = 40
    successes = scripted_successes(2, episodes)
    print(f"\nscripted policy, 2 obstacles, a[3:6] = 0: {successes}/{episodes} targets reached")
    assert successes >= 0.85 * episodes
