"""Velocity-level tasks: ``x = qdot`` (or any ``AffineHelper`` variable of size ``nv``).

Every task writes rows ``A qdot ≈ b`` with ``A`` the Jacobian of a task quantity ``s(q)`` and
``b = lambda * (s_ref - s) + feed-forward`` (OpenSoT's convention). A task keeps the
``wbc.Model`` it was built on: after ``model.set_state(q, v)``, ``stack.update()`` re-reads it.
A new task holds the current state (its reference is the current pose, posture, CoM, ...).

Poses are ``(position[3], rotation[3, 3])`` tuples, as ``Model.frame_pose`` returns, or 4x4
homogeneous matrices; getters return tuples (:func:`homogeneous` turns one into a matrix).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from wbc._wbc import tasks_velocity as _compiled

Cartesian = _compiled.Cartesian
Postural = _compiled.Postural
CoM = _compiled.CoM
Gaze = _compiled.Gaze
AngularMomentum = _compiled.AngularMomentum
MinimumEffort = _compiled.MinimumEffort
Manipulability = _compiled.Manipulability


def homogeneous(pose: tuple[npt.ArrayLike, npt.ArrayLike]) -> npt.NDArray[np.float64]:
    """The 4x4 homogeneous matrix of a ``(position[3], rotation[3, 3])`` pose."""
    position, rotation = pose
    out = np.eye(4)
    out[:3, :3] = np.asarray(rotation, dtype=np.float64)
    out[:3, 3] = np.asarray(position, dtype=np.float64)
    return out


__all__ = [
    "AngularMomentum",
    "Cartesian",
    "CoM",
    "Gaze",
    "Manipulability",
    "MinimumEffort",
    "Postural",
    "homogeneous",
]
