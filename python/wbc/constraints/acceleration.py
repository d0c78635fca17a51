"""Acceleration-level constraints: ``x = qddot`` (or any ``AffineHelper`` variable holding it).

Discrete-time limits are written for MuJoCo's semi-implicit Euler integrator
(``v+ = v + dt qddot``, ``q+ = q + dt v+``) with the control period ``dt``:
``JointLimits`` (viability bounds that stay feasible near the limits), ``VelocityLimits``,
``TorqueLimits`` (``|M qddot + h - sum J_i^T f_i| <= tau_max``, contact forces optional) and
``CollisionAvoidance`` (a second-order damper on capsule distances). On a floating base,
``DynamicFeasibility`` keeps the six un-actuated rows of the equations of motion with the
contact forces as further variables of ``x``; its ``computed_torque(x)`` gives the torques.
"""

from __future__ import annotations

from wbc._wbc import constraints_acceleration as _compiled

JointLimits = _compiled.JointLimits
VelocityLimits = _compiled.VelocityLimits
TorqueLimits = _compiled.TorqueLimits
DynamicFeasibility = _compiled.DynamicFeasibility
CollisionAvoidance = _compiled.CollisionAvoidance

__all__ = [
    "CollisionAvoidance",
    "DynamicFeasibility",
    "JointLimits",
    "TorqueLimits",
    "VelocityLimits",
]
