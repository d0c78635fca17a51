"""Acceleration-level tasks: ``x = qddot`` (or any ``AffineHelper`` variable of size ``nv``).

Every task writes rows ``A qddot ≈ b`` with ``A`` the Jacobian of a task quantity ``s(q)`` and
``b = s̈_ref + Kd (ṡ_ref - ṡ) + lambda * Kp (s_ref - s) - J̇ v`` (OpenSoT's convention), so that
``A qddot = b`` makes the error obey ``ë + Kd ė + lambda Kp e = 0``. Gains default to
``Kp = 100`` and ``Kd = 2 sqrt(Kp)`` (critically damped; ``Kd`` follows ``Kp`` until set).
A task keeps the ``wbc.Model`` it was built on: after ``model.set_state(q, v)``,
``stack.update()`` re-reads it. ``wbc.computed_torque(model, qddot)`` turns a solution into
joint torques. On a floating base, ``Contact`` keeps contact points (or soles) from
accelerating and ``AngularMomentum`` drives the centroidal angular momentum;
``DynamicFeasibility`` (the same class as in ``wbc.constraints.acceleration``: it is used as a
constraint, ``stack << dynamics``) ties ``qddot`` to the contact forces and gives the torques.
"""

from __future__ import annotations

from wbc._wbc import constraints_acceleration as _constraints
from wbc._wbc import tasks_acceleration as _compiled

AccelerationTask = _compiled.AccelerationTask
Cartesian = _compiled.Cartesian
Postural = _compiled.Postural
CoM = _compiled.CoM
AngularMomentum = _compiled.AngularMomentum
Contact = _compiled.Contact
DynamicFeasibility = _constraints.DynamicFeasibility

__all__ = [
    "AccelerationTask",
    "AngularMomentum",
    "Cartesian",
    "CoM",
    "Contact",
    "DynamicFeasibility",
    "Postural",
]
