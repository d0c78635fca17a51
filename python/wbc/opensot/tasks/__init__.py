"""pyopensot's ``tasks``: the acceleration level (``tasks.acceleration``)."""

from wbc.opensot.tasks import acceleration

__all__ = ["acceleration"]
