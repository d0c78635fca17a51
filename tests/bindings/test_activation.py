"""``Task.set_active`` / ``Constraint.set_active`` (OpenSoT's ``setActive``) from Python: the
Go2 standing on four feet with one foot switched off (contact task inactive, force released)
solves like the stack built without that foot, on both back-ends (1e-9 relative with
``active_set``; Clarabel at its default tolerances to 1e-6); back on, like the full one."""

from __future__ import annotations

import numpy as np
import pytest

import wbc
from wbc import robots
from wbc.constraints.acceleration import TorqueLimits
from wbc.constraints.force import FrictionCone, WrenchLimits
from wbc.tasks.acceleration import CoM, Contact, DynamicFeasibility, Postural

FEET = ("FL_foot", "FR_foot", "RL_foot", "RR_foot")


class Go2Stance:
    """The Go2 near its stance, a 3D force per foot, the contacts in level 0."""

    def __init__(self) -> None:
        self.model = m = wbc.Model.from_urdf_string(robots.urdf_text("go2"), floating_base=True)
        q = m.neutral_configuration()
        q[2] = 0.3
        q[7:] = np.tile([0.0, 0.9, -1.8], 4)
        m.set_state(q, np.random.default_rng(2).normal(scale=0.1, size=m.nv))
        variables = wbc.OptvarHelper({"qddot": m.nv, **{f: 3 for f in FEET}})
        self.qddot = variables.get_variable("qddot")
        self.forces = [variables.get_variable(f) for f in FEET]
        self.points = [(f, [0.0, 0.0, 0.0]) for f in FEET]
        self.contacts = [Contact(f"contact_{f}", m, f, self.qddot) for f in FEET]
        self.pressed = [WrenchLimits(f"pressed_{f}", v, m, f_min=0.0) for f, v in zip(FEET, self.forces, strict=True)]
        self.com = CoM(m, self.qddot)
        self.posture = Postural(m, self.qddot)
        # Weights set once: ``a * task`` scales the task's own weight (OpenSoT), so composing
        # with it in every ``stack()`` would compound.
        self.com.set_weight(0.1)
        for c in self.contacts:
            c.set_weight(10.0)

    def stack(self, feet: list[int]) -> wbc.AutoStack:
        level = self.com
        for i in feet:
            level = level + self.contacts[i]
        dynamics = DynamicFeasibility("dynamics", self.model, self.qddot, self.forces, self.points)
        stack = (level / self.posture) << dynamics
        for i, f in enumerate(self.forces):
            stack = stack << FrictionCone(f"cone_{i}", f, self.model, 0.6) << self.pressed[i]
        return stack << TorqueLimits(self.model, self.qddot, forces=self.forces, contacts=self.points)


def solve(stack: wbc.AutoStack, backend: str) -> np.ndarray:
    stack.update()
    return np.asarray(wbc.iHQP(stack, backend=backend, eps_regularisation=1e-10).solve()).copy()


@pytest.mark.parametrize(("backend", "tol"), [("active_set", 1e-9), ("clarabel", 1e-6)])
def test_a_foot_switched_off_solves_like_the_stack_without_it(backend: str, tol: float) -> None:
    scene = Go2Stance()
    full = scene.stack([0, 1, 2, 3])
    x_full = solve(full, backend)
    solver = wbc.iHQP(full, backend=backend, eps_regularisation=1e-10)
    scene.contacts[1].set_active(False)
    scene.pressed[1].set_released(True)
    assert not scene.contacts[1].is_active()
    full.update()
    x_off = np.asarray(solver.solve()).copy()
    x_without = solve(scene.stack([0, 2, 3]), backend)
    scale = max(1.0, np.abs(x_full).max())
    assert np.abs(x_off - x_without).max() <= tol * scale
    assert np.abs(x_off[scene.model.nv + 3 : scene.model.nv + 6]).max() <= 1e-12  # released
    assert np.abs(x_off - x_full).max() > 1e-3
    scene.contacts[1].set_active(True)
    scene.pressed[1].set_released(False)
    full.update()
    assert np.abs(np.asarray(solver.solve()) - x_full).max() <= tol * scale


def test_an_inactive_task_has_zero_rows_of_the_same_shape() -> None:
    scene = Go2Stance()
    task = scene.contacts[0]
    task.update()
    shape = task.get_A().shape
    task.set_active(False)
    task.update()
    assert task.get_A().shape == shape and not task.get_A().any() and not task.get_b().any()
    cone = FrictionCone("cone", scene.forces[0], scene.model, 0.6)
    cone.update()
    cone.set_active(False)
    assert not cone.is_active()
    assert np.all(np.isinf(cone.get_upper_bound())) and not cone.get_C().any()
    sum_task = scene.contacts[0] + scene.contacts[1]
    assert sum_task.is_active()  # contact 1 is still on
    sum_task.set_active(False)
    assert not scene.contacts[1].is_active()
