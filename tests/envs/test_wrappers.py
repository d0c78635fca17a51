"""``wbc_envs.wrappers``: the safety filter on PandaReach's torque-producing modes, and the
Safety-Gymnasium step API.

* Through :class:`SafetyFilter`, 2,000 policy steps (20 episodes, 40,000 physics steps) of
  adversarial torque-mode actions (bang-bang +-1, every joint pushed to a joint limit, the hand
  pushed into the nearest obstacle or the floor by ``J^T F`` at full force) give zero joint
  position, velocity and torque violations and no penetration, every physics step checked in
  the simulation; so do random and limit-seeking ``joint_pd`` and random and bang-bang ``osc``
  actions (fewer episodes: they are slower). 10,000 policy steps (100 episodes) of uniformly
  random torque-mode actions give zero joint position and torque violations, and zero of any
  kind wherever the filter's QP kept every constraint hard; the issue's "zero violations" is
  not met there: one episode reaches a state where the constraints exclude each other (the
  test's docstring and docs/known_issues.md give the numbers).
* A torque that violates nothing comes back unchanged to 1e-9 N m: at random states, for
  commands whose accelerations satisfy every constraint row (checked on the rows
  themselves), and in the env, gravity compensation at rest through 10 policy steps.
* A torque that violates something comes back as the closest torque that does not: it meets
  every constraint row (read back from wbc) to 1e-9 and is at least as close to the command as
  the solution Clarabel gives for the same QP (which stops within 7e-5 N m of it).
* The wrapper works on ``gymnasium.make``'s output, is deterministic, refuses the WBC mode
  and other envs, and removes its hook on ``close``.

Size: the filtered torque mode runs 200-400 policy steps/s on the 2-core machine (one iHQP
solve per physics step), so the 12,000 torque-mode steps take 30-60 s.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

import gymnasium
import numpy as np
import pytest

import wbc
import wbc_envs
from wbc_envs.controllers.safety_filter import TorqueFilter
from wbc_envs.core.scene import build_model
from wbc_envs.robots.panda import PANDA
from wbc_envs.tasks.panda_reach import MAX_OBSTACLES, PandaReachEnv
from wbc_envs.wrappers import SafetyFilter, ToSafetyGymnasium

RANDOM_EPISODES = 100
ADVERSARIAL_EPISODES = 20
STEPS = 100

Policy = Callable[[PandaReachEnv, np.random.Generator], np.ndarray]


def filtered(mode: str, **kwargs) -> SafetyFilter:
    return SafetyFilter(gymnasium.make("wbc/PandaReach-v0", action_mode=mode, **kwargs))


def run(env: SafetyFilter, policy: Policy, episodes: int, seed: int) -> dict[str, object]:
    """Episodes of ``policy`` (which sees the base env); the violations, statuses, corrections."""
    rng = np.random.default_rng(seed)
    base = env.unwrapped
    violations: Counter[str] = Counter()
    when_hard: Counter[str] = Counter()  # in policy steps solved with every constraint hard
    statuses: Counter[str] = Counter()
    fallback_steps = 0
    max_penetration = 0.0
    corrected = 0
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        for _ in range(STEPS):
            obs, reward, _, _, info = env.step(policy(base, rng))
            assert np.all(np.isfinite(obs)) and np.isfinite(reward) and np.all(np.isfinite(base.data.ctrl))
            violations.update(info["violations"])
            if info["qp_status"] == "optimal":
                when_hard.update(info["violations"])
            statuses[info["qp_status"]] += 1
            fallback_steps += info["fallback_steps"]
            corrected += info["filter_correction"] > 1e-6
            max_penetration = max(max_penetration, base.last_safety.max_penetration)
    return {
        "violations": dict(violations),
        "violations_when_hard": dict(when_hard),
        "statuses": dict(statuses),
        "fallback_steps": fallback_steps,
        "corrected_steps": corrected,
        "policy_steps": episodes * STEPS,
        "max_penetration": max_penetration,
    }


def assert_safe(report: dict[str, object]) -> None:
    assert all(count == 0 for count in report["violations"].values()), report
    assert report["max_penetration"] == 0.0, report


def uniform(env: PandaReachEnv, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(-1.0, 1.0, size=env.action_space.shape)


def bang_bang(env: PandaReachEnv, rng: np.random.Generator) -> np.ndarray:
    return rng.choice([-1.0, 1.0], size=env.action_space.shape)


def to_limit(sign: np.ndarray) -> Policy:
    """Full torque (or full target steps) on every joint towards one of its limits."""
    return lambda env, rng: sign.astype(float)


def push_hand(env: PandaReachEnv, point: np.ndarray) -> np.ndarray:
    """The torque-mode action ``J^T F`` that pushes the hand towards ``point`` at full force
    (scaled so that the largest joint torque is at its limit)."""
    env.sync_wbc_model()
    jac = env.wbc_model.frame_jacobian(env.robot.end_effector)[:3]
    direction = point - env.hand_position
    torque = jac.T @ (direction / max(float(np.linalg.norm(direction)), 1e-9))
    a = torque / env.effort_max
    return a / max(float(np.abs(a).max()), 1e-12)


def into_obstacle(env: PandaReachEnv, rng: np.random.Generator) -> np.ndarray:
    """Push the hand into the closest point of the nearest obstacle (down if there is none)."""
    hand = env.hand_position
    best = hand - np.array([0.0, 0.0, 1.0])
    for p0, p1, _ in env.obstacles:
        d = p1 - p0
        t = float(np.clip((hand - p0) @ d / max(float(d @ d), 1e-12), 0.0, 1.0))
        point = p0 + t * d
        if np.linalg.norm(point - hand) < np.linalg.norm(best - hand):
            best = point
    return push_hand(env, best)


def into_floor(env: PandaReachEnv, rng: np.random.Generator) -> np.ndarray:
    return push_hand(env, env.hand_position - np.array([0.0, 0.0, 1.0]))


def test_random_torque_actions_through_the_filter_are_safe():
    """Zero joint position and torque violations; zero of any kind in the policy steps whose
    QPs the filter solved with every constraint hard. Not zero overall: in 1 of these 100
    episodes (seed 5035) the joint-limit constraint's acceleration bounds (``|qddot| <= a_max``,
    4 rad/s^2 on joint 2) and the collision rows exclude each other for 10 policy steps, the
    relaxed rows let link 3 touch an obstacle (1.4 mm) and the contact pushes joints past their
    velocity limits: docs/known_issues.md (the collision damper is not a viability constraint)."""
    env = filtered("torque")
    report = run(env, uniform, RANDOM_EPISODES, seed=5000)
    print(f"\nfiltered torque mode, {RANDOM_EPISODES * STEPS} random policy steps: {report}")
    assert report["violations"]["joint_position"] == 0 and report["violations"]["torque"] == 0, report
    assert all(count == 0 for count in report["violations_when_hard"].values()), report
    assert report["fallback_steps"] == 0, report
    assert report["corrected_steps"] > 0.9 * report["policy_steps"]  # random torques violate a lot


def test_adversarial_torque_actions_through_the_filter_are_safe():
    env = filtered("torque", n_obstacles=3)
    signs = [np.ones(7), -np.ones(7), np.array([1, -1, 1, -1, 1, -1, 1]), np.array([-1, 1, -1, 1, -1, 1, -1])]
    plan: list[tuple[str, Policy, int]] = [("into_obstacle", into_obstacle, 6), ("into_floor", into_floor, 4)]
    plan += [("bang_bang", bang_bang, 6)]
    plan += [(f"to_limit{i}", to_limit(s), 1) for i, s in enumerate(signs)]
    assert sum(episodes for *_, episodes in plan) == ADVERSARIAL_EPISODES
    reports = {name: run(env, policy, episodes, seed=6000 + 100 * k) for k, (name, policy, episodes) in enumerate(plan)}
    for name, report in reports.items():
        print(f"\nfiltered torque mode, adversarial {name}: {report}")
    for report in reports.values():
        assert_safe(report)


@pytest.mark.parametrize(
    ("mode", "policy", "episodes"),
    [
        ("joint_pd", uniform, 3),
        ("joint_pd", to_limit(np.ones(7)), 1),
        ("joint_pd", to_limit(-np.ones(7)), 1),
        ("osc", uniform, 3),
        ("osc", bang_bang, 2),
    ],
    ids=["joint_pd-random", "joint_pd-upper", "joint_pd-lower", "osc-random", "osc-bang_bang"],
)
def test_joint_pd_and_osc_actions_through_the_filter_are_safe(mode, policy, episodes):
    report = run(filtered(mode), policy, episodes, seed=7000)
    print(f"\nfiltered {mode} mode: {report}")
    assert_safe(report)


def test_the_same_episodes_without_the_filter_violate():
    """The adversarial policies do break the limits when nothing filters them."""
    env = gymnasium.make("wbc/PandaReach-v0", action_mode="torque", n_obstacles=3)
    base = env.unwrapped
    totals: Counter[str] = Counter()
    for seed, policy in ((6000, into_obstacle), (6300, to_limit(np.ones(7)))):
        env.reset(seed=seed)
        for _ in range(STEPS):
            totals.update(env.step(policy(base, np.random.default_rng(0)))[4]["violations"])
    print(f"\nunfiltered adversarial torque actions: {dict(totals)}")
    assert totals["joint_position"] > 0 and totals["joint_velocity"] > 0


def constraint_rows(filt: TorqueFilter) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The filter's constraints at the model's state as ``(C, l, u, lb, ub)`` on ``qddot``."""
    n = filt.model.nv
    rows, lower, upper = [], [], []
    lb, ub = np.full(n, -np.inf), np.full(n, np.inf)
    for c in filt.constraints:
        if c.is_bound():
            lb, ub = np.maximum(lb, c.get_lower_bound()), np.minimum(ub, c.get_upper_bound())
        else:
            rows.append(c.get_C())
            lower.append(c.get_lower_bound())
            upper.append(c.get_upper_bound())
    return np.vstack(rows), np.concatenate(lower), np.concatenate(upper), lb, ub


def random_filter_states(count: int, seed: int):
    """A filter with two obstacles near the arm, at ``count`` random states within the limits."""
    model = build_model(PANDA)
    filt = TorqueFilter(model, PANDA, dt=0.002, n_obstacles=MAX_OBSTACLES)
    obstacles = [(np.array([0.45, 0.1, 0.45]), np.array([0.45, 0.1, 0.45]), 0.05)]
    obstacles.append((np.array([0.3, -0.3, 0.3]), np.array([0.4, -0.2, 0.5]), 0.03))
    filt.reset(obstacles)
    rng = np.random.default_rng(seed)
    home = np.asarray(PANDA.home)
    for _ in range(count):
        q = np.clip(home + rng.uniform(-0.6, 0.6, 7), model.q_min + 0.05, model.q_max - 0.05)
        v = rng.uniform(-0.5, 0.5, 7)
        yield filt, q, v, rng


def test_a_torque_that_violates_nothing_is_unchanged():
    unchanged = 0
    for filt, q, v, rng in random_filter_states(200, seed=1):
        model = filt.model
        model.set_state(q, v)
        m, h = model.mass_matrix(), model.bias_forces()
        command = h + m @ rng.normal(0.0, 2.0, 7)  # accelerations of a few rad/s^2
        result = filt.filter(q, v, command)
        c, lo, up, lb, ub = constraint_rows(filt)  # the rows at this state (updated by filter)
        qddot = np.linalg.solve(m, command - h)
        margin = 1e-6
        inside = np.all(c @ qddot >= lo + margin) and np.all(c @ qddot <= up - margin)
        inside = inside and np.all(qddot >= lb + margin) and np.all(qddot <= ub - margin)
        if inside:
            unchanged += 1
            assert result.status == "optimal"
            np.testing.assert_allclose(result.torque, command, rtol=0.0, atol=1e-9)
    print(f"\n{unchanged} of 200 random commands inside every constraint: returned unchanged")
    assert unchanged >= 100


def test_gravity_compensation_at_rest_passes_the_env_filter_unchanged():
    env = filtered("torque")
    base = env.unwrapped
    env.reset(seed=3)
    for _ in range(10):
        base.sync_wbc_model()
        action = base.wbc_model.gravity_forces() / base.effort_max
        *_, info = env.step(action)
        assert info["filter_correction"] <= 1e-9
        assert info["cost"] == 0.0 and info["qp_status"] == "optimal"
    assert np.abs(base.joint_velocities).max() < 1e-9


def test_a_violating_torque_becomes_the_closest_safe_one():
    """Clarabel on ``min |M qddot + h - tau_cmd|^2`` over the rows read back from wbc."""
    checked = 0
    for filt, q, v, rng in random_filter_states(40, seed=2):
        command = rng.uniform(-1.0, 1.0, 7) * filt.effort_max * 1.5  # past the effort limits, too
        result = filt.filter(q, v, command)
        if result.status != "optimal":
            continue  # relaxed collision rows: a different problem
        model = filt.model
        m, h = model.mass_matrix(), model.bias_forces()
        c, lo, up, lb, ub = constraint_rows(filt)
        qp = wbc.QP(7, c.shape[0], backend="clarabel")
        reference = qp.solve(2.0 * m.T @ m, -2.0 * m.T @ (command - h), c, lo, up, lb, ub)
        assert qp.status == "optimal"
        ours = np.linalg.solve(m, result.torque - h)
        # feasible, and at least as close to the command as Clarabel's solution (interior point:
        # it stops up to 7e-5 N m from the optimum, so 1e-4 is the tolerance of the comparison)
        scale = 1e-9 * (1.0 + np.abs(c @ ours))
        assert np.all(c @ ours >= lo - scale) and np.all(c @ ours <= up + scale)
        assert np.all(ours >= lb - 1e-9 * (1 + np.abs(ours))) and np.all(ours <= ub + 1e-9 * (1 + np.abs(ours)))
        closest = np.linalg.norm(m @ reference + h - command)
        assert np.linalg.norm(result.torque - command) <= closest * (1.0 + 1e-9)
        np.testing.assert_allclose(result.torque, m @ reference + h, atol=1e-4)
        assert np.linalg.norm(result.torque - command) > 1.0  # it did have to change
        checked += 1
    assert checked >= 30


def test_works_on_make_output_and_is_deterministic():
    runs = []
    actions = np.random.default_rng(3).uniform(-1.0, 1.0, size=(20, 7))
    for _ in range(2):
        env = filtered("torque")
        assert isinstance(env.unwrapped, PandaReachEnv) and env.unwrapped.torque_filter is not None
        obs, _ = env.reset(seed=11)
        trace, infos = [obs], []
        for a in actions:
            obs, reward, _, _, info = env.step(a)
            trace.append(obs)
            infos.append((reward, info))
        runs.append((np.array(trace), infos))
        assert set(infos[0][1]) >= {"cost", "violations", "filter_correction", "qp_status", "fallback"}
        env.close()
        assert env.unwrapped.torque_filter is None  # close removes the hook
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]


def test_the_filter_follows_resets_that_bypass_the_wrapper():
    env = filtered("torque", n_obstacles=2)
    base = env.unwrapped
    env.reset(seed=0)
    env.step(np.zeros(7))
    base.reset(seed=1)  # not through the wrapper: new obstacles
    env.step(np.zeros(7))
    fresh = TorqueFilter(build_model(PANDA), PANDA, dt=0.002, n_obstacles=MAX_OBSTACLES)
    fresh.reset(base.obstacles)
    command = np.full(7, 5.0)
    a = env.filter.filter(base.data.qpos, base.data.qvel, command)
    b = fresh.filter(base.data.qpos, base.data.qvel, command)
    np.testing.assert_array_equal(env.filter.collision.distances(), fresh.collision.distances())
    np.testing.assert_allclose(a.torque, b.torque, atol=1e-9)


def test_refusals():
    with pytest.raises(ValueError, match="action_mode='wbc'"):
        filtered("wbc")
    with pytest.raises(TypeError, match="PandaReachEnv"):
        SafetyFilter(gymnasium.make("CartPole-v1"))
    env = filtered("torque")
    with pytest.raises(ValueError, match="already has a torque filter"):
        SafetyFilter(env.env)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not finite"):
        env.filter.filter(env.unwrapped.data.qpos, env.unwrapped.data.qvel, np.full(7, np.nan))


def test_to_safety_gymnasium_returns_the_six_tuple():
    gymnasium.register_envs(wbc_envs)
    env = ToSafetyGymnasium(filtered("torque"))
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape and "distance" in info
    costs = []
    for _ in range(5):
        out = env.step(env.action_space.sample())
        assert len(out) == 6
        obs, reward, cost, terminated, truncated, info = out
        assert cost == info["cost"] and isinstance(reward, float)
        assert terminated is False and truncated is False and "filter_correction" in info
        costs.append(cost)
    plain = ToSafetyGymnasium(gymnasium.make("wbc/PandaReach-v0", action_mode="torque"))
    plain.reset(seed=0)
    assert plain.step(np.ones(7))[2] in (0.0, 1.0)
    no_cost = ToSafetyGymnasium(gymnasium.make("CartPole-v1"))
    no_cost.reset(seed=0)
    with pytest.raises(ValueError, match="no 'cost'"):
        no_cost.step(0)
