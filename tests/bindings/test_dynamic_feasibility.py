"""DynamicFeasibility, the floating-base computed torque and the torque-limit rows against
MuJoCo's inverse dynamics on the same URDF, at random states with given contact forces.

MuJoCo side: ``mj_inverse`` at ``qacc = qddot`` gives ``qfrc_inverse = M qddot + h`` (contacts,
joint damping and friction switched off, the same armature as the model), and ``mj_applyFT``
the generalised force of each contact force (a point force, or a force and a moment at the
contact point). Then ``qfrc_inverse - sum applyFT`` is, on the base rows, the residual of the
dynamics and, on the joint rows, the torques. A last check runs MuJoCo's forward dynamics with
those torques and forces and gets ``qddot`` back.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import wbc
from wbc import robots
from wbc.constraints.acceleration import TorqueLimits
from wbc.tasks.acceleration import DynamicFeasibility

TOL = 1e-8
STATES = 20

#: Per robot: (frame, offset or None, dim) of every contact (dim 3: force, 6: wrench).
SOLE = [(-0.05, 0.025, -0.035), (-0.05, -0.025, -0.035), (0.12, 0.03, -0.035), (0.12, -0.03, -0.035)]
CONTACTS = {
    "g1": [(f"{side}_ankle_roll_link", corner, 3) for side in ("left", "right") for corner in SOLE]
    + [("left_wrist_yaw_link", (0.05, 0.0, 0.01), 6)],
    "go2": [(f"{leg}_foot", None, 3) for leg in ("FL", "FR", "RL", "RR")] + [("base", (0.1, 0.0, 0.05), 6)],
}


def build(name: str) -> tuple[wbc.Model, mujoco.MjModel]:
    model = wbc.Model.from_urdf_string(robots.urdf_text(name), floating_base=True)
    spec = mujoco.MjSpec.from_string(robots.mujoco_urdf_text(name))
    spec.worldbody.first_body().add_freejoint()
    armature = np.linspace(0.01, 0.1, len(model.joint_names))
    model.set_armature(armature)
    by_name = dict(zip(model.joint_names, armature, strict=True))
    for joint in spec.joints:
        joint.armature = by_name.get(joint.name, 0.0)
    mj = spec.compile()
    mj.dof_damping[:] = 0.0
    mj.dof_frictionloss[:] = 0.0
    mj.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return model, mj


def stack_variables(model: wbc.Model, contacts) -> tuple[wbc.OptvarHelper, list]:
    names = [("qddot", model.nv)] + [(f"c{i}", dim) for i, (_, _, dim) in enumerate(contacts)]
    variables = wbc.OptvarHelper(names)
    forces = [variables.get_variable(f"c{i}") for i in range(len(contacts))]
    return variables, forces


def contact_specs(contacts) -> list:
    return [frame if offset is None else (frame, offset) for frame, offset, _ in contacts]


def applied(mj: mujoco.MjModel, data: mujoco.MjData, model: wbc.Model, contacts, wrenches) -> np.ndarray:
    """sum_i J_i^T w_i by MuJoCo (mj_applyFT at the contact points)."""
    total = np.zeros(mj.nv)
    for (frame, offset, dim), w in zip(contacts, wrenches, strict=True):
        body = mj.body(frame).id
        point = data.xpos[body] + data.xmat[body].reshape(3, 3) @ np.asarray(offset if offset else (0.0, 0.0, 0.0))
        torque = w[3:] if dim == 6 else np.zeros(3)
        mujoco.mj_applyFT(mj, data, np.asarray(w[:3], float), np.asarray(torque, float), point, body, total)
    return total


@pytest.mark.parametrize("name", CONTACTS)
def test_dynamics_and_torques_match_mj_inverse(name: str) -> None:
    model, mj = build(name)
    contacts = CONTACTS[name]
    variables, forces = stack_variables(model, contacts)
    qddot = variables.get_variable("qddot")
    dynamics = DynamicFeasibility("dynamics", model, qddot, forces, contact_specs(contacts))
    limits = TorqueLimits(model, qddot, forces=forces, contacts=contact_specs(contacts))
    data = mujoco.MjData(mj)
    rng = np.random.default_rng(3)
    worst = {"residual": 0.0, "rows": 0.0, "torque": 0.0, "limit_rows": 0.0, "forward": 0.0}
    for _ in range(STATES):
        lo = np.where(np.isfinite(model.q_min), model.q_min, -np.pi)
        hi = np.where(np.isfinite(model.q_max), model.q_max, np.pi)
        quat = rng.normal(size=4)
        q = np.concatenate([rng.uniform(-1, 1, 3), quat / np.linalg.norm(quat), rng.uniform(lo, hi)])
        v = rng.normal(scale=1.5, size=model.nv)
        qdd = rng.normal(scale=3.0, size=model.nv)
        wrenches = [rng.normal(scale=40.0, size=dim) for _, _, dim in contacts]
        x = np.concatenate([qdd, *wrenches])
        model.set_state(q, v)
        dynamics.update()
        limits.update()

        data.qpos[:], data.qvel[:], data.qacc[:] = q, v, qdd
        mujoco.mj_inverse(mj, data)
        generalised = data.qfrc_inverse - applied(mj, data, model, contacts, wrenches)

        worst["residual"] = max(worst["residual"], np.max(np.abs(dynamics.residual(x) - generalised[:6])))
        rows = dynamics.get_C() @ x - dynamics.get_lower_bound()
        assert np.array_equal(dynamics.get_lower_bound(), dynamics.get_upper_bound())
        worst["rows"] = max(worst["rows"], np.max(np.abs(rows - generalised[:6])))
        tau = dynamics.computed_torque(x)
        worst["torque"] = max(worst["torque"], np.max(np.abs(tau - generalised[6:])))
        tau_rows = limits.get_C() @ x - limits.get_lower_bound() - limits.tau_max
        worst["limit_rows"] = max(worst["limit_rows"], np.max(np.abs(tau_rows - generalised[6:])))

        # Forward dynamics with tau on the joints and the contact forces gives qddot back when
        # the base rows are zero: make them so by moving the base acceleration.
        mass = np.zeros((mj.nv, mj.nv))
        mujoco.mj_fullM(mj, data, mass)
        qdd_feasible = qdd.copy()
        qdd_feasible[:6] -= np.linalg.solve(mass[:6, :6], generalised[:6])
        x_feasible = np.concatenate([qdd_feasible, *wrenches])
        assert np.max(np.abs(dynamics.residual(x_feasible))) <= TOL
        tau = dynamics.computed_torque(x_feasible)
        data.qfrc_applied[:] = applied(mj, data, model, contacts, wrenches)
        data.qfrc_applied[6:] += tau
        mujoco.mj_forward(mj, data)
        worst["forward"] = max(worst["forward"], np.max(np.abs(data.qacc - qdd_feasible)))
        data.qfrc_applied[:] = 0.0
    print(name, worst)
    assert max(worst.values()) <= TOL, worst


def test_bad_input_is_refused() -> None:
    model, _ = build("go2")
    variables = wbc.OptvarHelper([("qddot", model.nv), ("f", 3), ("w", 6)])
    qddot, f, w = (variables.get_variable(n) for n in ("qddot", "f", "w"))
    with pytest.raises(wbc.WbcError, match="2 force variables for 1 contacts"):
        DynamicFeasibility("d", model, qddot, [f, w], ["FL_foot"])
    with pytest.raises(wbc.WbcError, match=r"qddot variable has size 3, expected 18 \(the model's nv\)"):
        DynamicFeasibility("d", model, f, [f], ["FL_foot"])
    with pytest.raises(wbc.WbcError, match="FL_fot"):
        DynamicFeasibility("d", model, qddot, [f], ["FL_fot"])
    with pytest.raises(wbc.WbcError, match="offset"):
        DynamicFeasibility("d", model, qddot, [f], [("FL_foot", (0.0, 1.0))])
    bad = wbc.AffineHelper(np.eye(4, variables.size))
    with pytest.raises(wbc.WbcError, match="dimension 4"):
        DynamicFeasibility("d", model, qddot, [bad], ["FL_foot"])
    fixed = wbc.Model.from_urdf_string(robots.urdf_text("go2"))
    fixed_vars = wbc.OptvarHelper([("qddot", fixed.nv), ("f", 3)])
    with pytest.raises(wbc.WbcError, match="floating-base"):
        DynamicFeasibility("d", fixed, fixed_vars.get_variable("qddot"), [fixed_vars.get_variable("f")], ["FL_foot"])
    dynamics = DynamicFeasibility("d", model, qddot, [f, w], ["FL_foot", ("base", (0.1, 0, 0))])
    with pytest.raises(wbc.WbcError, match="size"):
        dynamics.computed_torque(np.zeros(3))
    x = np.zeros(variables.size)
    x[0] = np.nan
    with pytest.raises(wbc.WbcError, match="not finite"):
        dynamics.computed_torque(x)
