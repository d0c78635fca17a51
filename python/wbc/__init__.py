"""wbc: hierarchical whole-body control in Rust, for Python.

``wbc.Model`` is the rigid-body model (URDF -> kinematics and dynamics in MuJoCo's
conventions); ``wbc.robots`` gives the URDFs of the example-robot-data robots.
"""

from wbc import robots
from wbc._wbc import Model, WbcError

__all__ = ["Model", "WbcError", "robots"]
