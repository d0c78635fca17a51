"""pyopensot's names and argument orders over wbc's classes: an OpenSoT script ports by
changing its imports (``import wbc.opensot as pysot``, ``from wbc.opensot.tasks.acceleration
import ...``) and its model lines (a ``wbc.Model``, ``model.set_state(q, dq)``).

A thin layer: every class here is a subclass of the wbc class of the same name (so the
operators, stacks and solvers are wbc's own) with pyopensot's constructor order and its
camelCase methods (``getVariable``, ``getValue``, ``setReference``, ``setLambda``, ``getA``,
``getb``, ...; ``update`` and ``solve`` are wbc's). Objects made by the operators
(``0.1 * com + base % [3, 4, 5]``) are plain ``wbc.Task`` objects with wbc's snake_case
methods.

What is offered: ``OptvarHelper``, ``AffineHelper``, ``AutoStack``, ``iHQP``, ``eHQP``,
``solver_back_ends``; ``tasks.acceleration`` (``Cartesian``, ``CoM``, ``Postural``,
``AngularMomentum``, ``DynamicFeasibility``); ``constraints.acceleration`` (``JointLimits``,
``VelocityLimits``, ``TorqueLimits``); ``constraints.force`` (``FrictionCone``). OpenSoT's
velocity level solves for ``dq = qdot dt`` where wbc solves for ``qdot``, so its classes are
not mirrored here (use ``wbc.tasks.velocity``).
"""

from __future__ import annotations

import enum
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

import wbc

__all__ = ["AffineHelper", "AutoStack", "OptvarHelper", "eHQP", "iHQP", "solver_back_ends"]

AutoStack = wbc.AutoStack


class solver_back_ends(enum.Enum):
    """OpenSoT's QP back-ends, each served by the wbc back-end of its family: the active-set
    solvers (qpOASES, eiQuadProg) by ``"active_set"``, the others (OSQP, proxQP, qpSWIFT) by
    the interior-point ``"clarabel"``. GLPK (LP/MIP) has no counterpart."""

    qpOASES = "active_set"
    eiQuadProg = "active_set"
    OSQP = "clarabel"
    proxQP = "clarabel"
    qpSWIFT = "clarabel"


class AffineHelper(wbc.AffineHelper):
    """``y = M x + q`` (OpenSoT's AffineHelper; wbc calls the offset ``p``)."""

    @staticmethod
    def of(variable: wbc.AffineHelper) -> AffineHelper:
        """The same map as an ``opensot.AffineHelper``."""
        return AffineHelper(variable.M, variable.p)

    @staticmethod
    def Identity(size: int) -> AffineHelper:
        """``y = x`` on an ``size``-vector ``x``."""
        return AffineHelper.of(wbc.AffineHelper.identity(size))

    def getValue(self, x: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``M x + q``."""
        return self.get_value(x)

    def getM(self) -> npt.NDArray[np.float64]:
        return self.M

    def getq(self) -> npt.NDArray[np.float64]:
        return self.p

    def getInputSize(self) -> int:
        return self.input_size

    def getOutputSize(self) -> int:
        return self.output_size


class OptvarHelper(wbc.OptvarHelper):
    """Named slices of the QP variable: ``OptvarHelper({"qddot": nv, "f1": 3, ...})``."""

    def getVariable(self, name: str) -> AffineHelper:
        """The variable ``name`` as an AffineHelper of ``x``."""
        return AffineHelper.of(self.get_variable(name))

    def getAllVariables(self) -> list[AffineHelper]:
        """Every variable, in ``x`` order."""
        return [self.getVariable(n) for n in self.names]

    def getSize(self) -> int:
        """Size of ``x``."""
        return self.size


def iHQP(
    stack: wbc.AutoStack | wbc.Task,
    eps_regularisation: float | None = None,
    be_solver: solver_back_ends | str = solver_back_ends.qpOASES,
) -> wbc.iHQP:
    """``iHQP(stack, eps_regularisation=..., be_solver=solver_back_ends.qpOASES)``: wbc's iHQP
    on the back-end of ``be_solver`` (a ``solver_back_ends`` or a wbc back-end name); the
    regularisation defaults to wbc's."""
    backend = be_solver.value if isinstance(be_solver, solver_back_ends) else be_solver
    if eps_regularisation is None:
        return wbc.iHQP(stack, backend=backend)
    return wbc.iHQP(stack, backend=backend, eps_regularisation=eps_regularisation)


def eHQP(stack: wbc.AutoStack | wbc.Task) -> wbc.eHQP:
    """wbc's eHQP of the stack."""
    return wbc.eHQP(stack)


class TaskMethods:
    """pyopensot's camelCase methods of every task (mixed into the task classes)."""

    def _task(self) -> wbc.Task:
        assert isinstance(self, wbc.Task)
        return self

    def getA(self) -> npt.NDArray[np.float64]:
        return self._task().get_A()

    def getb(self) -> npt.NDArray[np.float64]:
        return self._task().get_b()

    def getc(self) -> npt.NDArray[np.float64]:
        return self._task().get_c()

    def getWeight(self) -> npt.NDArray[np.float64]:
        return self._task().get_weight()

    def setWeight(self, weight: float | npt.ArrayLike) -> None:
        self._task().set_weight(weight)

    def getLambda(self) -> float:
        return self._task().get_lambda()

    def setLambda(self, value: float) -> None:
        self._task().set_lambda(value)

    def getTaskID(self) -> str:
        return self._task().name

    def getTaskSize(self) -> int:
        return int(self._task().get_A().shape[0])

    def getXSize(self) -> int:
        return int(self._task().get_A().shape[1])

    def getActiveJointsMask(self) -> list[bool]:
        return self._task().get_active_joints_mask()

    def setActiveJointsMask(self, mask: Sequence[bool]) -> None:
        self._task().set_active_joints_mask(mask)

    def setActive(self, active: bool) -> None:
        self._task().set_active(active)

    def isActive(self) -> bool:
        return self._task().is_active()


class ConstraintMethods:
    """pyopensot's camelCase methods of every constraint (mixed into the constraint classes).
    wbc keeps one pair of bounds per constraint: ``getLowerBound``/``getbLowerBound`` (and the
    upper ones) read the same rows, ``getAineq`` is ``C`` (0 rows for a bound)."""

    def _constraint(self) -> wbc.Constraint:
        assert isinstance(self, wbc.Constraint)
        return self

    def getAineq(self) -> npt.NDArray[np.float64]:
        return self._constraint().get_C()

    def getLowerBound(self) -> npt.NDArray[np.float64]:
        return self._constraint().get_lower_bound()

    def getUpperBound(self) -> npt.NDArray[np.float64]:
        return self._constraint().get_upper_bound()

    def getbLowerBound(self) -> npt.NDArray[np.float64]:
        return self._constraint().get_lower_bound()

    def getbUpperBound(self) -> npt.NDArray[np.float64]:
        return self._constraint().get_upper_bound()

    def isBound(self) -> bool:
        return self._constraint().is_bound()

    def getConstraintID(self) -> str:
        return self._constraint().name

    def setActive(self, active: bool) -> None:
        self._constraint().set_active(active)

    def isActive(self) -> bool:
        return self._constraint().is_active()
