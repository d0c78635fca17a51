"""wbc: hierarchical whole-body control in Rust, for Python.

``wbc.Model`` is the rigid-body model (URDF -> kinematics and dynamics in MuJoCo's
conventions); ``wbc.robots`` gives the URDFs of the example-robot-data robots. Tasks
(``wbc.tasks``) and constraints (``wbc.constraints``) combine with OpenSoT's operators
(``+``, ``*``, ``%``, ``/``, ``<<``) into an ``AutoStack`` that ``iHQP`` or ``eHQP`` solves;
``wbc.QP`` is one QP back-end on its own.
"""

from wbc import constraints, robots, tasks
from wbc._wbc import (
    QP,
    AffineHelper,
    AutoStack,
    Constraint,
    Model,
    OptvarHelper,
    SolverError,
    Task,
    WbcError,
    computed_torque,
    eHQP,
    iHQP,
)

__all__ = [
    "QP",
    "AffineHelper",
    "AutoStack",
    "Constraint",
    "Model",
    "OptvarHelper",
    "SolverError",
    "Task",
    "WbcError",
    "computed_torque",
    "constraints",
    "eHQP",
    "iHQP",
    "robots",
    "tasks",
]
