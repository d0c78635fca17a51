"""Force-level constraints on contact variables of ``x``.

A contact variable is a point contact's force (3 entries) or a surface contact's wrench
``[f; tau]`` about the contact point (6 entries), in world axes:

- ``FrictionCone``: ``|f_t| <= mu f_n`` about a normal, as an inscribed pyramid of ``faces``
  planes (rows, any back-end) or, with ``exact=True``, the exact second-order cone
  (``"clarabel"`` only);
- ``CoP``: the centre of pressure of a surface contact inside a rectangle of its frame;
- ``NormalTorque``: the moment about the normal that a rectangular surface can hold;
- ``WrenchLimits``: minimum and maximum normal force, and zero force when switched off.
"""

from __future__ import annotations

from wbc._wbc import constraints_force as _compiled

FrictionCone = _compiled.FrictionCone
CoP = _compiled.CoP
NormalTorque = _compiled.NormalTorque
WrenchLimits = _compiled.WrenchLimits

__all__ = ["CoP", "FrictionCone", "NormalTorque", "WrenchLimits"]
