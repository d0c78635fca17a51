"""wbc: hierarchical whole-body control in Rust, for Python.

``wbc.Model`` is the rigid-body model (URDF -> kinematics and dynamics in MuJoCo's
conventions); ``wbc.robots`` gives the URDFs of the example-robot-data robots. Tasks
(``wbc.tasks``) and constraints (``wbc.constraints``) combine with OpenSoT's operators
(``+``, ``*``, ``%``, ``/``, ``<<``) into an ``AutoStack`` that ``iHQP`` or ``eHQP`` solves;
``wbc.solve_all`` updates and solves many ``iHQP`` in one call over threads (the GIL is
released while Rust works, in every call that does real work); ``wbc.QP`` is one QP
back-end on its own; ``wbc.opensot`` offers pyopensot's names and
argument orders over the same classes.

One signature rule holds for every task and constraint constructor:
``Class(model, required..., optional..., variable=None, ..., name=None)`` -- the model first
(none for the model-free ``GenericTask``, ``GenericConstraint``, ``Bounds``), then what the
class cannot do without, then options; ``variable`` (the ``AffineHelper`` the rows act on)
defaults to ``x`` itself and ``name`` is optional, last, defaulting to the class name
(``"<Class>_<frame>"`` for ``Cartesian``, ``Gaze``, ``Contact``). OpenSoT's positional order
with the name first, ``Cartesian("ee", model, "hand", "world", x)``, is accepted too (the
force constraints: ``FrictionCone("cone", f, model, mu)``). A wrong argument raises a
``TypeError`` naming the parameter and both orders.

Errors are typed: every one is a ``wbc.WbcError`` (a ``ValueError``), more precisely a
``ModelError``, ``UnknownNameError``, ``DimensionError``, ``NotFiniteError``,
``InvalidParameterError`` (``InvalidWeightError``, ``InvertedBoundsError``),
``FloatingBaseRequiredError``, ``UnsupportedError``, ``InvalidArgumentError`` or
``SolverError`` (``InfeasibleError``, ``IterationLimitError``, ``NumericalFailureError``, with
the failed ``level`` and its ``status``).
"""

from wbc import constraints, robots, tasks
from wbc._wbc import (
    QP,
    AffineHelper,
    AutoStack,
    Constraint,
    DimensionError,
    FloatingBaseRequiredError,
    InfeasibleError,
    InvalidArgumentError,
    InvalidParameterError,
    InvalidWeightError,
    InvertedBoundsError,
    IterationLimitError,
    Model,
    ModelError,
    NotFiniteError,
    NumericalFailureError,
    OptvarHelper,
    SolverError,
    Task,
    UnknownNameError,
    UnsupportedError,
    WbcError,
    computed_torque,
    eHQP,
    iHQP,
    solve_all,
)

__all__ = [
    "QP",
    "AffineHelper",
    "AutoStack",
    "Constraint",
    "DimensionError",
    "FloatingBaseRequiredError",
    "InfeasibleError",
    "InvalidArgumentError",
    "InvalidParameterError",
    "InvalidWeightError",
    "InvertedBoundsError",
    "IterationLimitError",
    "Model",
    "ModelError",
    "NotFiniteError",
    "NumericalFailureError",
    "OptvarHelper",
    "SolverError",
    "Task",
    "UnknownNameError",
    "UnsupportedError",
    "WbcError",
    "computed_torque",
    "constraints",
    "eHQP",
    "iHQP",
    "robots",
    "solve_all",
    "tasks",
]
