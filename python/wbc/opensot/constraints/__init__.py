"""pyopensot's ``constraints``: ``constraints.acceleration`` and ``constraints.force``."""

from wbc.opensot.constraints import acceleration, force

__all__ = ["acceleration", "force"]
