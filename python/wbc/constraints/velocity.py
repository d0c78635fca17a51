"""Velocity-level constraints: ``x = qdot`` (or any ``AffineHelper`` variable of size ``nv``).

``JointLimits`` and ``VelocityLimits`` are bounds on the joint velocities (handed to the QP as
variable bounds); ``CartesianPosition`` and ``CollisionAvoidance`` are general rows, one per
half-space or pair. Each constraint keeps the ``wbc.Model`` it was built on, so
``stack.update()`` re-reads the state of the last ``model.set_state(q, v)``.
"""

from wbc._wbc import constraints_velocity as _compiled

JointLimits = _compiled.JointLimits
VelocityLimits = _compiled.VelocityLimits
CartesianPosition = _compiled.CartesianPosition
CollisionAvoidance = _compiled.CollisionAvoidance

__all__ = ["CartesianPosition", "CollisionAvoidance", "JointLimits", "VelocityLimits"]
