"""The MuJoCo scene of the environments against its sources: URDF, meshes and wbc.Model.

* the capsules hold every vertex of the collision meshes (and the fingers' boxes);
* MuJoCo's mass matrix and bias forces equal wbc.Model's on the built scene (armature included);
* locking a joint at a non-zero position gives MuJoCo the same kinematics as wbc.Model;
* the scene has what the environments promise: torque motors at the effort limits, no damping
  or friction loss, capsule-only collision geometry, the self-collision exclusions.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from itertools import combinations

import mujoco
import numpy as np
import pytest

import wbc
from wbc_envs.core.geometry import (
    link_collision_points,
    point_segment_distance,
    read_stl,
    rounded_capsule,
    segment_segment_distance,
)
from wbc_envs.core.scene import build_model, build_spec, lock_joints
from wbc_envs.robots.panda import PANDA
from wbc_envs.tasks.panda_reach import add_task_objects

MARGIN = 1e-9  # the stored capsules were rounded outwards: they hold the vertices exactly
STATES = 20


@pytest.mark.parametrize("capsule", PANDA.capsules, ids=lambda c: c.link)
def test_capsules_hold_the_collision_geometry(capsule):
    points = link_collision_points(wbc.robots.urdf_text("panda"), capsule.link)
    p0, p1 = capsule.segment()
    excess = point_segment_distance(points, p0, p1) - capsule.radius
    assert excess.max() <= MARGIN, f"{capsule.link}: a vertex {excess.max():.2e} m outside"
    # and the stored capsule is the fit (python -m wbc_envs.core.geometry panda): tight, not hand-made
    fitted = rounded_capsule(capsule.link, points)
    np.testing.assert_allclose(fitted.p0, capsule.p0, atol=1.5e-3)
    np.testing.assert_allclose(fitted.p1, capsule.p1, atol=1.5e-3)
    assert fitted.radius == pytest.approx(capsule.radius, abs=1.5e-3)


def test_stl_reader_reads_binary_and_ascii(tmp_path):
    triangle = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    ascii_text = (
        "solid t\nfacet normal 0 0 1\nouter loop\n"
        + "".join(f"vertex {x} {y} {z}\n" for x, y, z in triangle)
        + "endloop\nendfacet\nendsolid t\n"
    )
    (tmp_path / "a.stl").write_text(ascii_text)
    record = np.zeros(1, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    record["v"][0] = triangle
    (tmp_path / "b.stl").write_bytes(b"\0" * 80 + np.uint32(1).tobytes() + record.tobytes())
    for name in ("a.stl", "b.stl"):
        np.testing.assert_array_equal(read_stl(tmp_path / name), np.unique(triangle, axis=0))
    (tmp_path / "c.stl").write_bytes(b"not an stl file at all")
    with pytest.raises(ValueError, match="STL"):
        read_stl(tmp_path / "c.stl")


def test_segment_distance_matches_sampling():
    rng = np.random.default_rng(1)
    s = np.linspace(0.0, 1.0, 201)
    for _ in range(200):
        p0, p1, q0, q1 = rng.normal(size=(4, 3))
        if rng.uniform() < 0.2:
            q1 = q0.copy()  # a point
        a = p0 + s[:, None] * (p1 - p0)
        b = q0 + s[:, None] * (q1 - q0)
        brute = np.linalg.norm(a[:, None] - b[None], axis=2).min()
        exact = segment_segment_distance(p0, p1, q0, q1)
        assert exact <= brute + 1e-12
        assert brute - exact < 0.02 * np.linalg.norm(p1 - p0) + 0.02 * np.linalg.norm(q1 - q0) + 1e-12


def compiled_scene(n_obstacles: int = 0) -> mujoco.MjModel:
    spec = build_spec(PANDA)
    add_task_objects(spec, n_obstacles)
    return spec.compile()


def test_mass_matrix_and_bias_equal_wbc_model():
    mj = compiled_scene(n_obstacles=3)
    data = mujoco.MjData(mj)
    model = build_model(PANDA)
    rng = np.random.default_rng(0)
    full = np.zeros((mj.nv, mj.nv))
    for _ in range(STATES):
        data.qpos[:] = rng.uniform(model.q_min, model.q_max)
        data.qvel[:] = rng.uniform(-model.v_max, model.v_max)
        mujoco.mj_forward(mj, data)
        model.set_state(data.qpos, data.qvel)
        mujoco.mj_fullM(mj, data, full)
        np.testing.assert_allclose(model.mass_matrix(), full, rtol=0, atol=1e-9 * np.abs(full).max())
        np.testing.assert_allclose(
            model.bias_forces(), data.qfrc_bias, rtol=0, atol=1e-9 * (1 + np.abs(data.qfrc_bias).max())
        )
        assert np.all(data.qfrc_passive == 0.0)


def test_locking_a_joint_off_zero_matches_wbc_model():
    locked = {"panda_joint7": 0.7, "panda_finger_joint1": 0.03, "panda_finger_joint2": 0.03}
    urdf = wbc.robots.urdf_text("panda")
    model = wbc.Model.from_urdf_string(urdf, locked_joints=locked)
    mj = mujoco.MjModel.from_xml_string(wbc.robots.with_mujoco_compiler(lock_joints(urdf, locked)))
    data = mujoco.MjData(mj)
    assert mj.nq == 6 and mj.neq == 0
    rng = np.random.default_rng(2)
    for _ in range(5):
        data.qpos[:] = rng.uniform(model.q_min, model.q_max)
        mujoco.mj_kinematics(mj, data)
        model.set_state(data.qpos, np.zeros(6))
        for frame in ("panda_hand_tcp", "panda_leftfinger", "panda_rightfinger", "panda_link7"):
            p, r = model.frame_pose(frame)
            np.testing.assert_allclose(p, data.body(frame).xpos, atol=1e-12)
            np.testing.assert_allclose(r, data.body(frame).xmat.reshape(3, 3), atol=1e-12)


def test_lock_joints_rejects_unknown_joints():
    with pytest.raises(ValueError, match="not in the URDF"):
        lock_joints(wbc.robots.urdf_text("panda"), {"no_such_joint": 0.0})


def test_scene_has_motors_capsules_and_no_passive_forces():
    mj = compiled_scene(n_obstacles=2)
    model = build_model(PANDA)
    assert mj.opt.timestep == 0.002 and mj.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    assert mj.nu == 7 and mj.nq == 7
    np.testing.assert_array_equal(mj.actuator_ctrlrange[:, 1], model.effort_max)
    np.testing.assert_array_equal(mj.actuator_ctrlrange[:, 0], -model.effort_max)
    assert np.all(mj.actuator_ctrllimited == 1)
    np.testing.assert_array_equal(mj.actuator_gear[:, 0], 1.0)
    np.testing.assert_array_equal(mj.dof_armature, PANDA.armature)
    np.testing.assert_array_equal(model.armature, PANDA.armature)
    assert np.all(mj.dof_damping == 0.0) and np.all(mj.dof_frictionloss == 0.0)
    assert mj.nmesh == 0
    robot_bodies = {mj.body(link).id for link in PANDA.links}
    for g in range(mj.ngeom):
        if mj.geom_bodyid[g] in robot_bodies:
            assert mj.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE
    for capsule in PANDA.capsules:
        geom = mj.geom(capsule.name)
        assert geom.size[0] == capsule.radius
        p0, p1 = capsule.segment()
        assert geom.size[1] == pytest.approx(0.5 * np.linalg.norm(p1 - p0))
    excluded = {
        frozenset((mj.body(mj.exclude_signature[i] >> 16).name, mj.body(mj.exclude_signature[i] & 0xFFFF).name))
        for i in range(mj.nexclude)
    }
    for pair in PANDA.self_collision_pairs:
        assert frozenset(pair) not in excluded


def test_self_collision_pairs_are_the_pairs_the_srdf_enables():
    srdf = ET.parse(wbc.robots.robots_dir() / "panda_description" / "srdf" / "panda.srdf").getroot()
    disabled = {frozenset((e.get("link1"), e.get("link2"))) for e in srdf.iter("disable_collisions")}
    enabled = {frozenset(p) for p in combinations(PANDA.links, 2)} - disabled
    assert {frozenset(p) for p in PANDA.self_collision_pairs} == enabled
    assert len(set(PANDA.self_collision_pairs)) == len(PANDA.self_collision_pairs)


def test_home_posture_is_collision_free_with_a_margin():
    mj = compiled_scene()
    data = mujoco.MjData(mj)
    data.qpos[:] = PANDA.home
    mujoco.mj_forward(mj, data)
    assert data.ncon == 0
    for a, b in PANDA.self_collision_pairs:
        ga, gb = mj.geom(PANDA.capsule(a).name).id, mj.geom(PANDA.capsule(b).name).id
        distance = mujoco.mj_geomDistance(mj, data, ga, gb, 1.0, None)
        assert distance > 0.02, (a, b, distance)
