"""Type stubs of the compiled module wbc._wbc (QP section; the coordinator merges stubs)."""

import numpy as np
import numpy.typing as npt

class WbcError(ValueError):
    """Base class of every error raised by wbc (a ValueError)."""

class QP:
    """A QP solver for problems of ``n`` variables and ``m`` general rows.

    minimise ½ xᵀHx + gᵀx  subject to  l ≤ A x ≤ u,  lb ≤ x ≤ ub.
    Rows with ``l == u`` are equalities; ``±inf`` marks a missing side. Multipliers follow
    ``H x + g + Aᵀy + z = 0`` (``y[i] > 0``: row ``i`` at its upper limit).
    """

    def __init__(self, n: int, m: int, backend: str = "active_set") -> None: ...
    def solve(
        self,
        h: npt.NDArray[np.float64],
        g: npt.NDArray[np.float64],
        a: npt.NDArray[np.float64] | None = None,
        l: npt.NDArray[np.float64] | None = None,
        u: npt.NDArray[np.float64] | None = None,
        lb: npt.NDArray[np.float64] | None = None,
        ub: npt.NDArray[np.float64] | None = None,
    ) -> npt.NDArray[np.float64]:
        """Solve and return x (valid only when ``status == "optimal"``)."""
    @property
    def status(self) -> str:
        """"optimal", "infeasible", "iteration_limit" or "numerical_failure"."""
    @property
    def iterations(self) -> int: ...
    @property
    def y(self) -> npt.NDArray[np.float64]:
        """Row multipliers of the last solve (length m)."""
    @property
    def z(self) -> npt.NDArray[np.float64]:
        """Bound multipliers of the last solve (length n)."""
    @property
    def backend(self) -> str: ...
    @property
    def n(self) -> int: ...
    @property
    def m(self) -> int: ...
    def reset(self) -> None:
        """Forget the warm start."""
