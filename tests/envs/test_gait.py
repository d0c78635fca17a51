"""The gait scheduler, swing trajectories and Raibert footholds (``wbc_envs.controllers.gait``)."""

from __future__ import annotations

import numpy as np
import pytest

from wbc_envs.controllers.gait import (
    EARLY_CONTACT_PROGRESS,
    Gait,
    GaitScheduler,
    raibert_foothold,
    stand,
    swing_trajectory,
    trot,
)

DT = 0.002


def run(scheduler: GaitScheduler, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """Stance and progress per leg over ``seconds`` of steps of DT."""
    stance, progress = [], []
    for _ in range(round(seconds / DT)):
        scheduler.update(DT)
        stance.append(scheduler.stance.copy())
        progress.append(scheduler.progress.copy())
    return np.array(stance), np.array(progress)


def test_trot_moves_diagonal_pairs_together_with_the_duty_factor() -> None:
    gait = trot(period=0.5, duty=0.6)
    stance, _ = run(GaitScheduler(gait), 5.0)
    assert np.array_equal(stance[:, 0], stance[:, 3]) and np.array_equal(stance[:, 1], stance[:, 2])
    assert not np.array_equal(stance[:, 0], stance[:, 1])
    np.testing.assert_allclose(stance.mean(axis=0), 0.6, atol=DT / 0.5 + 1e-9)
    # Duty 0.6 > 1/2: never fewer than two feet down, and four at each switch.
    assert stance.sum(axis=1).min() == 2
    assert (stance.sum(axis=1) == 4).any()


def test_stand_never_swings() -> None:
    stance, progress = run(GaitScheduler(stand()), 2.0)
    assert stance.all() and not progress.any()


def test_swing_progress_runs_from_zero_to_one_over_the_swing_time() -> None:
    gait = trot(period=0.5, duty=0.6)
    scheduler = GaitScheduler(gait)
    _, progress = run(scheduler, 1.0)
    swinging = progress[:, 0] > 0.0
    steps = np.diff(progress[swinging, 0])
    steps = steps[steps > 0.0]  # within a swing
    np.testing.assert_allclose(steps, DT / gait.swing_time, rtol=1e-9)
    assert progress.max() < 1.0 and progress[swinging, 0].min() < 2 * DT / gait.swing_time


def test_an_early_contact_in_the_second_half_ends_the_swing_until_the_next_lift_off() -> None:
    gait = trot(period=0.5, duty=0.6)
    scheduler = GaitScheduler(gait)
    touching = np.zeros(4, dtype=bool)
    touching[1] = True  # FR "touches" all the time
    stances, progress = [], []
    for _ in range(round(1.0 / DT)):
        scheduler.update(DT, touching)
        stances.append(scheduler.stance.copy())
        progress.append(scheduler.progress.copy())
    stance, progress = np.array(stances), np.array(progress)
    # FR swings only in the first half of each of its swings; RL, its pair, the whole swing.
    assert progress[:, 1].max() < EARLY_CONTACT_PROGRESS
    assert progress[:, 2].max() > 0.95
    swing_fr, swing_rl = (~stance[:, 1]).sum(), (~stance[:, 2]).sum()
    assert swing_fr == pytest.approx(EARLY_CONTACT_PROGRESS * swing_rl, abs=2)
    # A contact in the first half of a swing does not end it.
    early = GaitScheduler(gait)
    early.update(DT * round(0.55 / DT + 5))  # FR (offset 1/2) lifts off at 0.55 s: 5 steps into its swing
    assert not early.stance[1]
    early.update(DT, touching)
    assert not early.stance[1]


def test_time_to_touchdown_counts_down_the_swing() -> None:
    gait = trot(period=0.5, duty=0.6)
    scheduler = GaitScheduler(gait)
    scheduler.update(0.35)  # FL and RR: 0.05 s into their 0.2 s swing
    np.testing.assert_allclose(scheduler.time_to_touchdown(), [0.15, 0.0, 0.0, 0.15], atol=1e-12)


@pytest.mark.parametrize("progress", [0.01, 0.13, 0.5, 0.77, 0.99])
def test_swing_trajectory_derivatives_match_finite_differences(progress: float) -> None:
    start, end = np.array([0.1, -0.2, 0.02]), np.array([0.25, -0.15, 0.03])
    duration, h = 0.2, 1e-6

    def position(s: float) -> np.ndarray:
        return swing_trajectory(start, end, 0.08, s, duration)[0]

    _, velocity, acceleration = swing_trajectory(start, end, 0.08, progress, duration)
    lo, hi = max(progress - h, 0.0), min(progress + h, 1.0)
    fd_velocity = (position(hi) - position(lo)) / ((hi - lo) * duration)
    # (central differences at h = 1e-6 of the progress: measured errors 3e-10 and 1.5e-9)
    np.testing.assert_allclose(velocity, fd_velocity, atol=1e-8)

    def speed(s: float) -> np.ndarray:
        return swing_trajectory(start, end, 0.08, s, duration)[1]

    fd_acceleration = (speed(hi) - speed(lo)) / ((hi - lo) * duration)
    np.testing.assert_allclose(acceleration, fd_acceleration, atol=1e-8)


def test_swing_trajectory_ends_at_rest_and_clears_the_apex() -> None:
    start, end = np.array([0.0, 0.0, 0.02]), np.array([0.2, 0.1, 0.02])
    for s, point in ((0.0, start), (1.0, end)):
        p, v, a = swing_trajectory(start, end, 0.08, s, 0.2)
        np.testing.assert_allclose(p, point, atol=1e-15)
        np.testing.assert_allclose(v, 0.0, atol=1e-15)
        np.testing.assert_allclose(a, 0.0, atol=1e-12)
    middle, _, _ = swing_trajectory(start, end, 0.08, 0.5, 0.2)
    np.testing.assert_allclose(middle, [0.1, 0.05, 0.1], atol=1e-15)
    heights = [swing_trajectory(start, end, 0.08, s, 0.2)[0][2] for s in np.linspace(0, 1, 101)]
    assert max(heights) == pytest.approx(0.1, abs=1e-15)


def test_raibert_foothold_is_the_hip_plus_half_the_stance_travel_plus_the_velocity_correction() -> None:
    hip = np.array([0.2, 0.15])
    # On command: half the stance's travel ahead of the hip.
    np.testing.assert_allclose(raibert_foothold(hip, [0.5, 0.0], [0.5, 0.0], 0.3, 0.3), [0.275, 0.15])
    # Too slow: the foot lands behind, braking less, by sqrt(h / g) of the error.
    slow = raibert_foothold(hip, [0.3, 0.0], [0.5, 0.0], 0.3, 0.3)
    np.testing.assert_allclose(slow, [0.275 - np.sqrt(0.3 / 9.81) * 0.2, 0.15])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"period": 0.0}, "period"),
        ({"duty": 0.0}, "duty"),
        ({"duty": 1.5}, "duty"),
        ({"offsets": (0.0, 1.0)}, "offsets"),
    ],
)
def test_bad_gaits_are_clear_errors(kwargs: dict, match: str) -> None:
    base = {"name": "g", "period": 0.5, "duty": 0.6, "offsets": (0.0, 0.5)}
    with pytest.raises(ValueError, match=match):
        Gait(**{**base, **kwargs})


def test_bad_scheduler_input_is_a_clear_error() -> None:
    scheduler = GaitScheduler(trot())
    with pytest.raises(ValueError, match="one entry per leg"):
        scheduler.update(DT, [True, False])
    with pytest.raises(ValueError, match="dt"):
        scheduler.update(-1.0)
    with pytest.raises(ValueError, match="duration"):
        swing_trajectory(np.zeros(3), np.ones(3), 0.1, 0.5, 0.0)
