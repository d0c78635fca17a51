"""``wbc.constraints.TaskToConstraint``: a task's rows as equalities ``A x = b``.

Checked against the task's own ``A``, ``b``, and on the G1 inverse-dynamics stack of
``bench/anchors_g1.py``'s ``g1_tsid_stand`` case: the contacts imposed as equalities in one QP
give the solution of the stack with the contacts a level above (two QPs), at several states.
The regularisation is 1e-12 here: with the bench's 1e-8 the upper level of the two-QP stack
leaves the contact rows 5e-6 off (its ``eps ||x||²`` pulls on them), which moves its solution
by 2.5e-5 from the one QP's, where the rows hold exactly.
"""

from __future__ import annotations

import numpy as np

import wbc
from wbc.constraints import TaskToConstraint
from wbc.constraints.acceleration import TorqueLimits
from wbc.constraints.force import FrictionCone, WrenchLimits
from wbc.tasks import GenericTask
from wbc.tasks.acceleration import CoM, Contact, DynamicFeasibility, Postural

FEET = ("left_ankle_roll_link", "right_ankle_roll_link")
SOLE = ((-0.05, 0.025, -0.03), (-0.05, -0.025, -0.03), (0.12, 0.03, -0.03), (0.12, -0.03, -0.03))
STAND = {"hip_pitch_joint": -0.312, "knee_joint": 0.669, "ankle_pitch_joint": -0.363, "elbow_joint": 0.6}


def test_rows_are_the_tasks_rows_as_equalities() -> None:
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(3, 5)), rng.normal(size=3)
    task = GenericTask("t", a, b)
    c = TaskToConstraint(task)
    assert c.name == "t_constraint" and c.task is task and not c.is_bound()
    np.testing.assert_array_equal(c.get_C(), a)
    np.testing.assert_array_equal(c.get_lower_bound(), b)
    np.testing.assert_array_equal(c.get_upper_bound(), b)
    a2, b2 = rng.normal(size=(3, 5)), rng.normal(size=3)
    task.set_A_b(a2, b2)
    c.update()
    np.testing.assert_array_equal(c.get_C(), a2)
    np.testing.assert_array_equal(c.get_upper_bound(), b2)
    assert TaskToConstraint(task, name="other").name == "other"


def g1() -> tuple[wbc.Model, np.ndarray]:
    model = wbc.Model.from_urdf_string(wbc.robots.urdf_text("g1"), floating_base=True)
    q = model.neutral_configuration()
    offset = model.nq - len(model.joint_names)
    for j, name in enumerate(model.joint_names):
        q[offset + j] = next((v for suffix, v in STAND.items() if name.endswith(suffix)), 0.0)
    model.set_state(q, np.zeros(model.nv))
    position, rotation = model.frame_pose(FEET[0])
    q[2] -= (position + rotation @ np.asarray(SOLE[0]))[2]
    model.set_state(q, np.zeros(model.nv))
    return model, q


def build(model: wbc.Model, q0: np.ndarray, one_level: bool) -> tuple[wbc.iHQP, CoM, list[Contact]]:
    specs = [(f, p) for f in FEET for p in SOLE]
    variables = wbc.OptvarHelper({"qddot": model.nv, **{f"f{i}": 3 for i in range(len(specs))}})
    qddot = variables.get_variable("qddot")
    forces = [variables.get_variable(f"f{i}") for i in range(len(specs))]
    contacts = []
    for foot in FEET:
        contact = Contact(f"contact_{foot}", model, foot, qddot, surface=True)
        contact.set_kp(10.0)
        contact.reset_reference()
        contacts.append(contact)
    com = CoM(model, qddot)
    com.set_kp(20.0)
    com.set_reference(model.com())
    posture = Postural(model, qddot)
    posture.set_kp(10.0)
    posture.set_reference(q0)
    soft = 1.0 * com + 1e-2 * posture
    for k in range(2):
        own = forces[4 * k : 4 * k + 4]
        stacked = own[0].vstack(own[1]).vstack(own[2]).vstack(own[3])
        soft = soft + 1e-5 * GenericTask(f"force_reg_{k}", np.eye(12), np.zeros(12), stacked)
    constraints: list[wbc.Constraint] = [DynamicFeasibility("dynamics", model, qddot, forces, specs)]
    constraints += [FrictionCone(f"cone{i}", f, model, 0.4) for i, f in enumerate(forces)]
    for k, foot in enumerate(FEET):
        own = forces[4 * k : 4 * k + 4]
        constraints.append(WrenchLimits(f"normal_{foot}", own[0] + own[1] + own[2] + own[3], model, f_min=1.0))
    constraints.append(TorqueLimits(model, qddot, forces=forces, contacts=specs))
    if one_level:
        stack = soft
        constraints += [TaskToConstraint(c) for c in contacts]
    else:
        stack = (contacts[0] + contacts[1]) / soft
    for c in constraints:
        stack = stack << c
    solver = wbc.iHQP(stack, eps_regularisation=1e-12)
    return solver, com, contacts


def test_one_qp_with_contact_equalities_equals_the_contacts_a_level_above() -> None:
    model, q0 = g1()
    com0 = model.com()
    one, com_one, contacts = build(model, q0, one_level=True)
    two, com_two, _ = build(model, q0, one_level=False)
    assert len(one.stack.levels) == 1 and len(two.stack.levels) == 2
    q, v = q0.copy(), np.zeros(model.nv)
    dt = 0.002
    for k in range(30):
        offset = 0.02 * np.array([np.sin(np.pi * k * dt * 20), 0.0, 0.0])
        model.set_state(q, v)
        for com in (com_one, com_two):
            com.set_reference(com0 + offset)
        one.stack.update()
        two.stack.update()
        x1, x2 = one.solve(), two.solve()
        assert one.status == two.status == "optimal"
        # The contact rows hold exactly in the one QP.
        for c in contacts:
            np.testing.assert_allclose(c.get_A() @ x1, c.get_b(), atol=1e-8)
        scale = max(1.0, np.abs(x2).max())
        np.testing.assert_allclose(x1, x2, atol=1e-7 * scale, rtol=0)
        dv = x1[: model.nv]
        q = model.integrate(q, v + 0.5 * dt * dv, dt)
        v = v + dt * dv
