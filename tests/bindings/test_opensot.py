"""``wbc.opensot``: the whole-body inverse-dynamics example of the OpenSoT slides (Mingo
Hoffman, CASE 2024 workshop; /work/shared/seed/000_b2e183821c7e58c4.txt) runs on the G1.

The slides' lines are kept verbatim except:

- the imports (``pyopensot`` -> ``wbc.opensot``, no ``xbot2_interface``);
- the model lines: ``xbi.ModelInterface2(urdf)`` -> a floating-base ``wbc.Model`` of the G1's
  URDF (``wbc.robots.urdf_text("g1")``) to which the frames the slides name are added as
  fixed links: ``base_link`` on the pelvis and the eight sole corners
  ``{left,right}_foot_{upper,lower}_{left,right}`` on the ankle-roll links;
  ``model.setJointPosition(q); model.setJointVelocity(dq); model.update()`` ->
  ``model.set_state(q, dq)``;
- the back-end argument, written in C++ on the slides
  (``be_solver=OpenSoT::solvers::solver_back_ends::qpOASES``), in Python
  (``be_solver=pysot.solver_back_ends.qpOASES``).

The slides elide parts with ``...``; what fills them is marked ``# [filled in]``.
The facade being thin, the solution equals, to the last bit, that of the same stack written
with wbc's own classes; the loop (500 steps of 2 ms, the state integrated from ``qddot``)
keeps the floating-base dynamics exact, the sole corners in place and brings the CoM to a
reference 2 cm to the side (to 12 µm after 1 s).
"""

from __future__ import annotations

import numpy as np

import wbc
import wbc.opensot as pysot
from wbc.opensot.constraints.acceleration import JointLimits, VelocityLimits
from wbc.opensot.constraints.force import FrictionCone
from wbc.opensot.tasks.acceleration import Cartesian, CoM, DynamicFeasibility, Postural
from wbc_envs.core.scene import home_configuration
from wbc_envs.robots.g1 import G1

#: The slides' sole-corner frames at the G1's sole points (ankle-roll frame; x forward, y left).
CORNERS = {
    "upper_right": (0.12, -0.03, -0.035),
    "lower_right": (-0.05, -0.025, -0.035),
    "upper_left": (0.12, 0.03, -0.035),
    "lower_left": (-0.05, 0.025, -0.035),
}
STEPS = 500


def g1_urdf_with_the_slides_frames() -> str:
    """The G1 URDF plus massless fixed links named as on the slides."""
    frames = [("base_link", "pelvis", (0.0, 0.0, 0.0))]
    for side in ("left", "right"):
        for corner, xyz in CORNERS.items():
            frames.append((f"{side}_foot_{corner}", f"{side}_ankle_roll_link", xyz))
    links = "".join(
        f'<link name="{name}"/><joint name="{name}_joint" type="fixed"><parent link="{parent}"/>'
        f'<child link="{name}"/><origin xyz="{x} {y} {z}" rpy="0 0 0"/></joint>'
        for name, parent, (x, y, z) in frames
    )
    return wbc.robots.urdf_text("g1").replace("</robot>", links + "</robot>")


def test_the_slides_inverse_dynamics_runs_on_the_g1() -> None:
    # model lines
    model = wbc.Model.from_urdf_string(g1_urdf_with_the_slides_frames(), floating_base=True)
    q = home_configuration(G1, model)  # [filled in] standing
    dq = np.zeros(model.nv)  # [filled in]
    model.set_state(q, dq)

    # Variables creation (verbatim)
    contact_frames = ["left_foot_upper_right", "left_foot_lower_right",
                     "left_foot_upper_left",  "left_foot_lower_left",
                     "right_foot_upper_right", "right_foot_lower_right",
                     "right_foot_upper_left",  "right_foot_lower_left"]  # fmt: skip

    variables_vec = dict()
    variables_vec["qddot"] = model.nv
    for contact_frame in contact_frames:
        variables_vec[contact_frame] = 3
    variables = pysot.OptvarHelper(variables_vec)

    # Tasks & Constraints creation (verbatim but the [filled in] lines)
    # Tasks
    com = CoM(model, variables.getVariable("qddot"))
    posture = Postural(model, variables.getVariable("qddot"))  # [filled in]
    base = Cartesian("base", model, "world", "base_link", variables.getVariable("qddot"))
    cartesian_contact_tasks_frames = contact_frames  # [filled in]: a position task per corner
    contact_tasks = [  # [filled in]
        Cartesian(f, model, f, "world", variables.getVariable("qddot")) % [0, 1, 2]
        for f in cartesian_contact_tasks_frames
    ]

    # Constraints
    force_variables = list()
    for c in contact_frames:
        force_variables.append(variables.getVariable(c))
    fb = DynamicFeasibility("floating_base_dynamics", model, variables.getVariable("qddot"),
    force_variables, contact_frames)  # fmt: skip
    qmax, qmin, dqmax, dt = model.q_max, model.q_min, model.v_max, 0.002  # [filled in]
    jlims = JointLimits(model, variables.getVariable("qddot"), qmax, qmin, dqmax, dt)

    # Stack & Solver creation (verbatim but the back-end, see the module)
    # Creates 1st priority level
    lv1 = (0.1*com + 0.1*(base%[3, 4, 5]))  # fmt: skip
    for i in range(len(cartesian_contact_tasks_frames)):
        lv1 = lv1 + 10.*contact_tasks[i]  # fmt: skip

    # Creates Stack
    stack = (lv1/posture) << fb << jlims << VelocityLimits(model,
    variables.getVariable("qddot"), dqmax, dt)  # fmt: skip
    for i, c in enumerate(contact_frames):  # [filled in]: the friction cones (FrictionCone import)
        stack = stack << FrictionCone(c, force_variables[i], model, (np.eye(3), 0.5))

    # Creates Solver
    solver = pysot.iHQP(stack, be_solver=pysot.solver_back_ends.qpOASES)

    # [filled in]: the loop's horizon, the CoM reference, the logs
    steps = iter(range(STEPS))

    def ok() -> bool:
        return next(steps, None) is not None

    com_ref = com.getReference() + np.array([0.0, 0.02, 0.0])
    corners0 = np.array([model.frame_pose(f)[0] for f in contact_frames])
    first_x = None
    residual = 0.0

    # Control loop (verbatim but the model lines)
    while ok():
        model.set_state(q, dq)

        com.setReference(com_ref)
        stack.update()

        x = solver.solve()
        qddot= variables.getVariable("qddot").getValue(x)  # fmt: skip
        # [filled in]: semi-implicit Euler, as MuJoCo
        first_x = x if first_x is None else first_x
        residual = max(residual, float(np.abs(fb.residual(x)).max()))
        dq = dq + dt * qddot
        q = model.integrate(q, dq, dt)

    model.set_state(q, dq)
    corner_drift = np.linalg.norm(np.array([model.frame_pose(f)[0] for f in contact_frames]) - corners0, axis=1)
    assert residual < 1e-6, f"floating-base dynamics residual {residual:.2e}"
    # measured: residual 9e-13, corners 3e-8 m, CoM 1.2e-5 m (from 2 cm) after 1 s
    assert corner_drift.max() < 1e-6, f"a sole corner moved {corner_drift.max() * 1e3:.4f} mm"
    com_error = np.linalg.norm(model.com() - com_ref)
    assert com_error < 1e-4, f"CoM {com_error * 1e3:.3f} mm from its reference after {STEPS * dt:.1f} s"
    assert first_x is not None
    np.testing.assert_array_equal(first_x, native_solution(model, contact_frames))


def native_solution(model: wbc.Model, contact_frames: list[str]) -> np.ndarray:
    """The first solution of the same stack written with wbc's classes, at the first state."""
    from wbc.constraints.acceleration import JointLimits, VelocityLimits
    from wbc.constraints.force import FrictionCone
    from wbc.tasks.acceleration import Cartesian, CoM, DynamicFeasibility, Postural

    q = home_configuration(G1, model)
    model.set_state(q, np.zeros(model.nv))
    variables = wbc.OptvarHelper({"qddot": model.nv, **{c: 3 for c in contact_frames}})
    qddot = variables.get_variable("qddot")
    forces = [variables.get_variable(c) for c in contact_frames]
    com = CoM(model, qddot)
    com.set_reference(com.get_reference() + np.array([0.0, 0.02, 0.0]))
    posture = Postural(model, qddot)
    base = Cartesian(model, "base_link", "world", qddot, name="base")
    lv1 = 0.1 * com + 0.1 * (base % [3, 4, 5])
    for f in contact_frames:
        lv1 = lv1 + 10.0 * (Cartesian(model, f, "world", qddot, name=f) % [0, 1, 2])
    dt = 0.002
    stack = (
        (lv1 / posture)
        << DynamicFeasibility(model, qddot, forces, contact_frames, name="floating_base_dynamics")
        << JointLimits(model, dt, qddot, q_min=model.q_min, q_max=model.q_max, a_max=model.v_max)
        << VelocityLimits(model, dt, qddot, v_max=model.v_max)
    )
    for c, f in zip(contact_frames, forces, strict=True):
        stack = stack << FrictionCone(model, f, 0.5, normal=[0.0, 0.0, 1.0], name=c)
    stack.update()
    return wbc.iHQP(stack, backend="active_set").solve()


def test_the_facade_names_and_orders() -> None:
    model = wbc.Model.from_urdf_string(g1_urdf_with_the_slides_frames(), floating_base=True)
    model.set_state(model.neutral_configuration(), np.zeros(model.nv))
    variables = pysot.OptvarHelper([("qddot", model.nv), ("f", 3)])
    qddot = variables.getVariable("qddot")
    assert variables.getSize() == model.nv + 3
    assert [v.getOutputSize() for v in variables.getAllVariables()] == [model.nv, 3]
    np.testing.assert_array_equal(qddot.getValue(np.arange(model.nv + 3.0)), np.arange(model.nv + 0.0))
    # "world" as the distal link: the world seen from base_link
    base = Cartesian("base", model, "world", "base_link", qddot)
    assert (base.getDistalLink(), base.getBaseLink(), base.baseLinkIsWorld()) == ("world", "base_link", False)
    p, r = model.frame_pose("base_link")
    pelvis = np.eye(4)
    pelvis[:3, :3], pelvis[:3, 3] = r, p
    np.testing.assert_allclose(base.getActualPose() @ pelvis, np.eye(4), atol=1e-12)
    target = np.eye(4)
    target[:3, 3] = [0.1, 0.0, -0.5]
    base.setReference(target)
    np.testing.assert_allclose(base.getReference(), target, atol=1e-12)
    try:
        base.setReference(target, np.zeros(6))
    except wbc.InvalidArgumentError as e:
        assert "pose reference only" in str(e)
    else:
        raise AssertionError("a twist reference on a 'world' distal link must be refused")
    base.setLambda(0.5)
    assert base.getLambda() == 0.5 and base.getTaskID() == "base" and base.getTaskSize() == 6
    base.setActive(False)
    assert not base.isActive() and not base.is_active()
    base.setActive(True)
    base.setGains(50.0, 10.0)
    np.testing.assert_allclose(np.diag(base.getKp()), 50.0)
    np.testing.assert_allclose(np.diag(base.getKd()), 10.0)
    jl = JointLimits(model, qddot, model.q_max, model.q_min, 10.0, 0.002)
    assert jl.getConstraintID() == "JointLimits"
    assert jl.isBound() == jl.is_bound()
    jl.setActive(False)
    assert not jl.isActive()
    jl.setActive(True)
    np.testing.assert_array_equal(jl.getLowerBound(), jl.get_lower_bound())
    np.testing.assert_array_equal(jl.getbUpperBound(), jl.get_upper_bound())
    np.testing.assert_allclose(jl.a_max, 10.0)
    vl = VelocityLimits(model, qddot, np.full(model.nv, 2.0), 0.002)  # nv values: base entries dropped
    np.testing.assert_allclose(vl.v_max, 2.0)
    assert vl.v_max.shape == (len(model.joint_names),)
    assert pysot.solver_back_ends.qpOASES.value == "active_set"
    assert pysot.iHQP(Postural(model, qddot), be_solver=pysot.solver_back_ends.OSQP).solve().shape == (model.nv + 3,)
