"""Type stub of ``wbc.constraints.force`` (constraints on contact forces and wrenches)."""

from typing import overload

from wbc._wbc import AffineHelper, Constraint, Model, _ArrayLike

class FrictionCone(Constraint):
    """``|f_t| <= mu f_n`` about ``normal`` (world, +z default): inscribed pyramid or exact SOC."""

    @overload
    def __init__(
        self,
        model: Model,
        variable: AffineHelper,
        mu: float,
        normal: _ArrayLike | None = None,
        faces: int = 4,
        exact: bool = False,
        name: str | None = None,
    ) -> None:
        """The name defaults to ``"FrictionCone"``; OpenSoT's order ``(name, variable, model, ...)`` is accepted."""
    @overload
    def __init__(
        self,
        name: str,
        variable: AffineHelper,
        model: Model,
        mu: float,
        normal: _ArrayLike | None = None,
        faces: int = 4,
        exact: bool = False,
    ) -> None: ...
    def set_mu(self, mu: float) -> None: ...
    def set_normal(self, normal: _ArrayLike) -> None: ...
    @property
    def mu(self) -> float: ...
    @property
    def exact(self) -> bool: ...

class CoP(Constraint):
    """Centre of pressure of a surface contact's wrench inside a rectangle of ``frame``."""

    @overload
    def __init__(
        self,
        model: Model,
        variable: AffineHelper,
        frame: str,
        x_min: float,
        x_max: float,
        y_min: float,
        y_max: float,
        offset: _ArrayLike | None = None,
        name: str | None = None,
    ) -> None:
        """The name defaults to ``"CoP"``; OpenSoT's order ``(name, variable, model, ...)`` is accepted."""
    @overload
    def __init__(
        self,
        name: str,
        variable: AffineHelper,
        model: Model,
        frame: str,
        x_min: float,
        x_max: float,
        y_min: float,
        y_max: float,
        offset: _ArrayLike | None = None,
    ) -> None: ...
    def set_rectangle(self, x_min: float, x_max: float, y_min: float, y_max: float) -> None: ...

class NormalTorque(Constraint):
    """Moment about the normal of a rectangular surface contact (Caron et al. 2015), 8 rows."""

    @overload
    def __init__(
        self,
        model: Model,
        variable: AffineHelper,
        frame: str,
        x: float,
        y: float,
        mu: float,
        offset: _ArrayLike | None = None,
        name: str | None = None,
    ) -> None:
        """The name defaults to ``"NormalTorque"``; OpenSoT's order ``(name, variable, model, ...)`` is accepted."""
    @overload
    def __init__(
        self,
        name: str,
        variable: AffineHelper,
        model: Model,
        frame: str,
        x: float,
        y: float,
        mu: float,
        offset: _ArrayLike | None = None,
    ) -> None: ...
    def set_parameters(self, x: float, y: float, mu: float) -> None: ...

class WrenchLimits(Constraint):
    """``f_min <= n.f <= f_max``; ``set_released(True)``: zero force."""

    @overload
    def __init__(
        self,
        model: Model,
        variable: AffineHelper,
        f_min: float = 0.0,
        f_max: float | None = None,
        normal: _ArrayLike | None = None,
        name: str | None = None,
    ) -> None:
        """``f_max=None``: no upper limit. The name defaults to ``"WrenchLimits"``; OpenSoT's
        order ``(name, variable, model, ...)`` is accepted."""
    @overload
    def __init__(
        self,
        name: str,
        variable: AffineHelper,
        model: Model,
        f_min: float = 0.0,
        f_max: float | None = None,
        normal: _ArrayLike | None = None,
    ) -> None: ...
    def set_limits(self, f_min: float, f_max: float) -> None: ...
    def set_released(self, released: bool) -> None: ...
    @property
    def released(self) -> bool: ...
    @property
    def limits(self) -> tuple[float, float]: ...
