"""Gaits for legged robots: a phase-based contact schedule, swing-foot trajectories and the
Raibert foothold heuristic.

A :class:`Gait` is periodic: leg ``i`` is at phase ``(t / period + offset_i) mod 1``; it stands
while its phase is below ``duty`` and swings for the rest of the cycle. :class:`GaitScheduler`
keeps the time and says, per leg, whether it stands and how far its swing has come (0 at
lift-off, 1 at touch-down). Touch-down is scheduled, with one early-contact rule: a leg in the
second half of its swing (progress >= :data:`EARLY_CONTACT_PROGRESS`) whose foot is measured
in contact (:meth:`GaitScheduler.update` ``touching``) stands from then until its next
scheduled lift-off. A foot that has not reached the floor at its scheduled touch-down stands
anyway: its contact task holds it where it is, and its force may be zero until it lands.

:func:`swing_trajectory` is the foot's path from lift-off to touch-down: the horizontal
position by a quintic smooth step (zero velocity and acceleration at both ends), the height a
quintic smooth step from start to end height plus a bump ``apex * 64 s^3 (1 - s)^3`` (``apex``
above the straight line at ``s = 1/2``, zero velocity and acceleration at both ends).

:func:`raibert_foothold` is the touch-down point of MIT Cheetah's heuristic (Raibert 1986;
Di Carlo et al. 2018): under the hip at touch-down, plus half the stance's travel at the
commanded velocity, plus ``sqrt(h / g) (v - v_cmd)`` to correct a velocity error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: A swing this far along (fraction) ends at a measured contact.
EARLY_CONTACT_PROGRESS = 0.5
GRAVITY = 9.81


@dataclass(frozen=True)
class Gait:
    """A periodic contact schedule.

    Attributes:
        name: What to call it.
        period: Duration of one cycle (s, > 0).
        duty: Fraction of the cycle each leg stands, in (0, 1] (1: never swings).
        offsets: Phase offset per leg, in [0, 1).
    """

    name: str
    period: float
    duty: float
    offsets: tuple[float, ...]

    def __post_init__(self) -> None:
        if not (np.isfinite(self.period) and self.period > 0.0):
            raise ValueError(f"gait period must be > 0 (s), got {self.period!r}")
        if not 0.0 < self.duty <= 1.0:
            raise ValueError(f"gait duty factor must be in (0, 1], got {self.duty!r}")
        if not self.offsets or any(not 0.0 <= o < 1.0 for o in self.offsets):
            raise ValueError(f"gait phase offsets must be in [0, 1), got {self.offsets!r}")

    @property
    def stance_time(self) -> float:
        """How long a leg stands per cycle (s)."""
        return self.duty * self.period

    @property
    def swing_time(self) -> float:
        """How long a leg swings per cycle (s; 0 for a gait that never swings)."""
        return (1.0 - self.duty) * self.period


def trot(period: float = 0.4, duty: float = 0.5, legs: int = 4) -> Gait:
    """Diagonal pairs in phase (legs ordered FL, FR, RL, RR): FL+RR, then FR+RL. A duty
    factor above 1/2 gives a moment of four-leg support at each switch, but the swing is then
    shorter than the stance and the foot must move faster than the base: on the Go2 at
    1-1.5 m/s, period 0.5 s and duty 0.6 drive the calves past their velocity limits at
    touch-down (measured: 1-10 joint-velocity violations in 1,000 random WBC steps of
    ``wbc/Go2Walk-v0``; none at the defaults)."""
    if legs != 4:
        raise ValueError(f"a trot needs 4 legs, got {legs}")
    return Gait("trot", period, duty, (0.0, 0.5, 0.5, 0.0))


def stand(legs: int = 4, period: float = 0.5) -> Gait:
    """Every leg always on the floor."""
    return Gait("stand", period, 1.0, (0.0,) * legs)


class GaitScheduler:
    """The contact state of each leg over time (see the module docstring)."""

    def __init__(self, gait: Gait) -> None:
        self.gait = gait
        self.reset()

    @property
    def legs(self) -> int:
        """Number of legs."""
        return len(self.gait.offsets)

    def reset(self, gait: Gait | None = None) -> None:
        """Time 0 (and, if given, a new gait)."""
        if gait is not None:
            self.gait = gait
        self.time = 0.0
        self._landed = np.zeros(self.legs, dtype=bool)
        self._cycle = np.full(self.legs, -1)
        self.stance = np.ones(self.legs, dtype=bool)
        self.progress = np.zeros(self.legs)

    def phases(self, time: float | None = None) -> FloatArray:
        """Each leg's phase in [0, 1) at ``time`` (default: now)."""
        t = self.time if time is None else time
        return np.mod(t / self.gait.period + np.asarray(self.gait.offsets), 1.0)

    def update(self, dt: float, touching: npt.ArrayLike | None = None) -> None:
        """Advance by ``dt`` (s) and set :attr:`stance` (bool per leg) and :attr:`progress`
        (swing progress in [0, 1) per leg, 0 while standing). ``touching`` (bool per leg,
        measured contacts) applies the early-contact rule."""
        if not dt >= 0.0:
            raise ValueError(f"dt must be >= 0, got {dt!r}")
        self.time += dt
        gait = self.gait
        phase = self.phases()
        cycle = np.floor(self.time / gait.period + np.asarray(gait.offsets)).astype(int)
        new_cycle = cycle != self._cycle
        self._landed[new_cycle] = False
        self._cycle = cycle
        swinging = phase >= gait.duty
        progress = np.where(swinging, (phase - gait.duty) / max(1.0 - gait.duty, 1e-12), 0.0)
        if touching is not None:
            touch = np.asarray(touching, dtype=bool)
            if touch.shape != (self.legs,):
                raise ValueError(f"touching must have one entry per leg ({self.legs}), got shape {touch.shape}")
            self._landed |= swinging & touch & (progress >= EARLY_CONTACT_PROGRESS)
        self.stance = ~swinging | self._landed
        self.progress = np.where(self.stance, 0.0, progress)

    def time_to_touchdown(self) -> FloatArray:
        """Per leg, the time (s) until its scheduled touch-down (0 for a standing leg)."""
        return np.where(self.stance, 0.0, (1.0 - self.progress) * self.gait.swing_time)


def _quintic(s: float) -> tuple[float, float, float]:
    """The smooth step ``10 s^3 - 15 s^4 + 6 s^5`` and its first two derivatives."""
    return (
        s**3 * (10.0 - 15.0 * s + 6.0 * s**2),
        30.0 * s**2 * (1.0 - s) ** 2,
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
    )


def swing_trajectory(
    start: FloatArray, end: FloatArray, apex: float, progress: float, duration: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Position, velocity and acceleration (world) of a swinging foot at ``progress`` in [0, 1]
    of a swing of ``duration`` s from ``start`` to ``end`` (see the module docstring)."""
    if not duration > 0.0:
        raise ValueError(f"swing duration must be > 0, got {duration!r}")
    s = float(np.clip(progress, 0.0, 1.0))
    rate = 1.0 / duration
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    step, d_step, dd_step = _quintic(s)
    delta = end - start
    position = start + step * delta
    velocity = d_step * rate * delta
    acceleration = dd_step * rate**2 * delta
    u = s * (1.0 - s)
    bump = 64.0 * apex * u**3
    d_bump = 64.0 * apex * 3.0 * u**2 * (1.0 - 2.0 * s)
    dd_bump = 64.0 * apex * (6.0 * u * (1.0 - 2.0 * s) ** 2 - 6.0 * u**2)
    position[2] += bump
    velocity[2] += d_bump * rate
    acceleration[2] += dd_bump * rate**2
    return position, velocity, acceleration


def raibert_foothold(
    hip: FloatArray,
    velocity: FloatArray,
    command: FloatArray,
    stance_time: float,
    height: float,
) -> FloatArray:
    """The horizontal touch-down point (world, 2) of a foot whose hip will be at ``hip`` (its
    nominal foot position under the hip, world, 2) at touch-down, for a base moving at
    ``velocity`` (world, 2) under the commanded ``command`` (world, 2), a stance of
    ``stance_time`` s and a base ``height`` m above the floor."""
    hip, velocity, command = (np.asarray(x, dtype=float)[:2] for x in (hip, velocity, command))
    gain = np.sqrt(max(height, 0.0) / GRAVITY)
    return hip + 0.5 * stance_time * command + gain * (velocity - command)
