"""Acceleration-level tasks: ``x = qddot`` (or any ``AffineHelper`` variable of size ``nv``).

Every task writes rows ``A qddot ≈ b`` with ``A`` the Jacobian of a task quantity ``s(q)`` and
``b = s̈_ref + Kd (ṡ_ref - ṡ) + lambda * Kp (s_ref - s) - J̇ v`` (OpenSoT's convention), so that
``A qddot = b`` makes the error obey ``ë + Kd ė + lambda Kp e = 0``. Gains default to
``Kp = 100`` and ``Kd = 2 sqrt(Kp)`` (critically damped; ``Kd`` follows ``Kp`` until set).
A task keeps the ``wbc.Model`` it was built on: after ``model.set_state(q, v)``,
``stack.update()`` re-reads it. ``wbc.computed_torque(model, qddot)`` turns a solution into
joint torques.
"""

from __future__ import annotations

from wbc._wbc import tasks_acceleration as _compiled

AccelerationTask = _compiled.AccelerationTask
Cartesian = _compiled.Cartesian
Postural = _compiled.Postural
CoM = _compiled.CoM

__all__ = ["AccelerationTask", "Cartesian", "CoM", "Postural"]
