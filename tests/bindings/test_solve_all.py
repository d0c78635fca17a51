"""``wbc.solve_all`` and ``iHQP.solve(update=True)``: K Panda controllers (``Cartesian /
Postural << joint, velocity and torque limits``, each on its own model at its own state)
updated and solved in Rust threads, or by the fused call, give bit for bit what updating and
solving them one by one gives, statuses and warm starts included; bad batches get errors
naming the offending item.
"""

from __future__ import annotations

import numpy as np
import pytest

import wbc
from wbc.constraints import GenericConstraint
from wbc.constraints.acceleration import JointLimits, TorqueLimits, VelocityLimits
from wbc.tasks import GenericTask
from wbc.tasks.acceleration import Cartesian, Postural

DT = 0.002
HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
K = 5


class Controller:
    """A Panda hand-and-posture controller on its own model, at a random state and target."""

    def __init__(self, seed: int) -> None:
        self.model, self.solver = controller(seed)


def controller(seed: int) -> tuple[wbc.Model, wbc.iHQP]:
    """The model and solver of a :class:`Controller`."""
    rng = np.random.default_rng(seed)
    model = wbc.Model.from_urdf_string(
        wbc.robots.urdf_text("panda"), locked_joints={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}
    )
    model.set_state(HOME + rng.uniform(-0.3, 0.3, 7), rng.uniform(-0.5, 0.5, 7))
    hand = Cartesian(model, "panda_hand_tcp")
    position, rotation = model.frame_pose("panda_hand_tcp")
    hand.set_reference((position + rng.uniform(-0.2, 0.2, 3), rotation))
    stack = (wbc.AutoStack(hand) / Postural(model)) << JointLimits(model, DT)
    stack = stack << VelocityLimits(model, DT) << TorqueLimits(model)
    return model, wbc.iHQP(stack)


def move(controllers: list[Controller], seed: int) -> None:
    """A new state for every solver's model (the same for the same seed)."""
    rng = np.random.default_rng(seed)
    for c in controllers:
        c.model.set_state(HOME + rng.uniform(-0.3, 0.3, 7), rng.uniform(-0.5, 0.5, 7))


def one_by_one(controllers: list[Controller]) -> list[np.ndarray]:
    out = []
    for c in controllers:
        c.solver.stack.update()
        out.append(c.solver.solve().copy())
    return out


@pytest.mark.parametrize("threads", [1, 2, 3, None])
def test_a_batch_equals_solving_one_by_one_bit_for_bit(threads: int | None) -> None:
    sequential = [Controller(s) for s in range(K)]
    batched = [Controller(s) for s in range(K)]
    for step in range(3):  # warm starts carry over as in a control loop
        move(sequential, step)
        move(batched, step)
        expected = one_by_one(sequential)
        got = wbc.solve_all([c.solver for c in batched], threads=threads)
        assert len(got) == K
        for i in range(K):
            np.testing.assert_array_equal(got[i], expected[i], err_msg=f"step {step}, solver {i}")
            np.testing.assert_array_equal(batched[i].solver.last_solution, expected[i])
            assert batched[i].solver.status == sequential[i].solver.status == "optimal"


def test_without_update_the_stacks_are_solved_at_their_last_update() -> None:
    controllers = [Controller(s) for s in range(K)]
    twins = [Controller(s) for s in range(K)]
    move(controllers, 7)
    move(twins, 7)
    for c in controllers:
        c.solver.stack.update()
    expected = one_by_one(twins)
    got = wbc.solve_all([c.solver for c in controllers], update=False)
    for i in range(K):
        np.testing.assert_array_equal(got[i], expected[i])


def contradiction() -> wbc.iHQP:
    """A model-free solver whose level 0 is infeasible (x[0] = 1 and x[0] = -1)."""
    both = np.array([1.0, -1.0])
    rows = np.zeros((2, 7))
    rows[:, 0] = 1.0
    return wbc.iHQP(wbc.AutoStack(GenericTask("rest", np.eye(7), np.zeros(7))) << GenericConstraint(rows, both, both))


def test_a_failure_is_raised_with_its_index_after_every_solver_is_solved() -> None:
    solvers = [Controller(s).solver for s in range(K)]
    expected = one_by_one([Controller(s) for s in range(K)])
    batch = [*solvers[:2], contradiction(), *solvers[2:]]
    with pytest.raises(wbc.InfeasibleError) as raised:
        wbc.solve_all(batch)
    assert raised.value.level == 0
    assert "in wbc.solve_all: solvers[2]" in raised.value.__notes__
    assert batch[2].status == "priority level 0 could not be solved: Infeasible"
    for i, s in enumerate(solvers):
        np.testing.assert_array_equal(s.last_solution, expected[i])
        assert s.status == "optimal"


def test_bad_batches_name_the_offending_item() -> None:
    (model, a), (_, b) = controller(0), controller(1)
    with pytest.raises(wbc.InvalidArgumentError, match=r"solvers\[1\] must be a wbc.iHQP, got a eHQP"):
        wbc.solve_all([a, wbc.eHQP(wbc.AutoStack(GenericTask("t", np.eye(2), np.zeros(2))))])
    with pytest.raises(wbc.InvalidArgumentError, match=r"solvers\[2\] is already in use"):
        wbc.solve_all([a, b, a])
    shared = wbc.iHQP(wbc.AutoStack(Postural(model)))
    with pytest.raises(wbc.InvalidArgumentError, match=r"solvers\[0\] and solvers\[2\] read the same wbc.Model"):
        wbc.solve_all([a, b, shared])
    wbc.solve_all([a, b, shared], update=False)  # the user updated them: allowed
    with pytest.raises(wbc.InvalidParameterError, match="threads must be >= 1, got 0"):
        wbc.solve_all([a], threads=0)
    assert wbc.solve_all([]) == []


def test_solve_with_update_equals_update_then_solve_bit_for_bit() -> None:
    fused, twins = [Controller(s) for s in range(K)], [Controller(s) for s in range(K)]
    for step in range(3):
        move(fused, step)
        move(twins, step)
        expected = one_by_one(twins)
        for i, c in enumerate(fused):
            np.testing.assert_array_equal(c.solver.solve(update=True), expected[i], err_msg=f"step {step}, {i}")
            assert c.solver.status == twins[i].solver.status
