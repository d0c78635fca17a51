"""Acceleration-level constraints: ``x = qddot`` (or any ``AffineHelper`` variable holding it).

Discrete-time limits are written for MuJoCo's semi-implicit Euler integrator
(``v+ = v + dt qddot``, ``q+ = q + dt v+``) with the control period ``dt``:
``JointLimits`` (viability bounds that stay feasible near the limits), ``VelocityLimits``,
``TorqueLimits`` (``|M qddot + h| <= tau_max``) and ``CollisionAvoidance`` (a second-order
damper on capsule distances).
"""

from __future__ import annotations

from wbc._wbc import constraints_acceleration as _compiled

JointLimits = _compiled.JointLimits
VelocityLimits = _compiled.VelocityLimits
TorqueLimits = _compiled.TorqueLimits
CollisionAvoidance = _compiled.CollisionAvoidance

__all__ = ["CollisionAvoidance", "JointLimits", "TorqueLimits", "VelocityLimits"]
