//! `Model::from_mujoco` on trees written by hand: the same tree as a URDF gives the same model
//! (kinematics and dynamics to 1e-12), several joints per body compose at their anchors as in
//! MuJoCo, passive forces enter the bias, and unsupported elements are refused by name.

use nalgebra::{DMatrix, DVector, UnitQuaternion};
use wbc::model::{
    bias_forces, frame_jacobian, gravity_forces, mass_matrix, set_state, Data, Model, ModelError,
    ModelOptions, MujocoActuator, MujocoBody, MujocoJoint, MujocoJointType, MujocoModel,
    MujocoSite,
};

const TOL: f64 = 1e-12;

/// A three-link arm: base, a hinge about z, a slide along x, a tool welded on; inertias with
/// rotated principal axes and offset centres of mass.
const URDF: &str = r#"<robot name="arm">
  <link name="base"><inertial><origin xyz="0.01 0 0.02" rpy="0 0 0"/><mass value="2"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial></link>
  <link name="upper"><inertial><origin xyz="0.1 0.02 0" rpy="0.3 -0.2 0.5"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>
  <link name="lower"><inertial><origin xyz="0.05 0 -0.01" rpy="-0.4 0.1 0.2"/><mass value="0.7"/>
    <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.006"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0 0.03" rpy="0 0 0"/><mass value="0.2"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.002"/></inertial></link>
  <joint name="shoulder" type="revolute"><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <joint name="slider" type="prismatic"><origin xyz="0.2 0 0" rpy="0.3 0 0"/>
    <parent link="upper"/><child link="lower"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.3" effort="5" velocity="1"/></joint>
  <joint name="mount" type="fixed"><origin xyz="0.1 0 0" rpy="0 0.5 0"/>
    <parent link="lower"/><child link="tool"/></joint>
</robot>"#;

fn quat(r: f64, p: f64, y: f64) -> [f64; 4] {
    let q = UnitQuaternion::from_euler_angles(r, p, y);
    [q.w, q.i, q.j, q.k]
}

fn body(name: &str, parent: usize, pos: [f64; 3], rpy: [f64; 3], mass: f64) -> MujocoBody {
    MujocoBody {
        name: name.to_string(),
        parent,
        pos,
        quat: quat(rpy[0], rpy[1], rpy[2]),
        mass,
        ipos: [0.0; 3],
        iquat: [1.0, 0.0, 0.0, 0.0],
        inertia: [0.0; 3],
        gravcomp: 0.0,
    }
}

fn inertial(mut b: MujocoBody, ipos: [f64; 3], rpy: [f64; 3], inertia: [f64; 3]) -> MujocoBody {
    b.ipos = ipos;
    b.iquat = quat(rpy[0], rpy[1], rpy[2]);
    b.inertia = inertia;
    b
}

fn joint(name: &str, kind: MujocoJointType, body: usize, q: usize, axis: [f64; 3]) -> MujocoJoint {
    MujocoJoint {
        name: name.to_string(),
        kind,
        body,
        qpos_address: q,
        dof_address: q,
        pos: [0.0; 3],
        axis,
        reference: 0.0,
        limited: false,
        range: [0.0; 2],
        stiffness: 0.0,
        actuator_force_limited: false,
        actuator_force_range: [0.0; 2],
    }
}

fn motor(name: &str, joint: usize, effort: f64) -> MujocoActuator {
    MujocoActuator {
        name: name.to_string(),
        joint: Some(joint),
        transmission: "joint".to_string(),
        gear: 1.0,
        motor_gain: Some(1.0),
        ctrl_limited: true,
        ctrl_range: [-effort, effort],
        force_limited: false,
        force_range: [0.0; 2],
    }
}

/// The URDF's tree as MuJoCo compiles it, with a free joint on the base if `floating`.
fn arm(floating: bool) -> MujocoModel {
    let base = if floating { 7 } else { 0 };
    let mut shoulder = joint("shoulder", MujocoJointType::Hinge, 2, base, [0.0, 0.0, 1.0]);
    shoulder.limited = true;
    shoulder.range = [-2.0, 2.0];
    let mut slider = joint(
        "slider",
        MujocoJointType::Slide,
        3,
        base + 1,
        [1.0, 0.0, 0.0],
    );
    slider.limited = true;
    slider.range = [-0.1, 0.3];
    let mut joints = vec![shoulder, slider];
    if floating {
        joints.insert(
            0,
            joint("root", MujocoJointType::Free, 1, 0, [0.0, 0.0, 1.0]),
        );
        joints[1].dof_address = 6;
        joints[2].dof_address = 7;
    }
    let nv = if floating { 8 } else { 2 };
    let nq = if floating { 9 } else { 2 };
    let mut qpos_spring = vec![0.0; nq];
    if floating {
        qpos_spring[3] = 1.0;
    }
    MujocoModel {
        bodies: vec![
            body("world", 0, [0.0; 3], [0.0; 3], 0.0),
            inertial(
                body("base", 0, [0.0; 3], [0.0; 3], 2.0),
                [0.01, 0.0, 0.02],
                [0.0; 3],
                [0.1, 0.2, 0.3],
            ),
            inertial(
                body("upper", 1, [0.0, 0.0, 0.1], [0.0; 3], 1.5),
                [0.1, 0.02, 0.0],
                [0.3, -0.2, 0.5],
                [0.01, 0.02, 0.03],
            ),
            inertial(
                body("lower", 2, [0.2, 0.0, 0.0], [0.3, 0.0, 0.0], 0.7),
                [0.05, 0.0, -0.01],
                [-0.4, 0.1, 0.2],
                [0.004, 0.005, 0.006],
            ),
            inertial(
                body("tool", 3, [0.1, 0.0, 0.0], [0.0, 0.5, 0.0], 0.2),
                [0.0, 0.0, 0.03],
                [0.0; 3],
                [0.001, 0.001, 0.002],
            ),
        ],
        joints,
        sites: vec![MujocoSite {
            name: "tip".to_string(),
            body: 4,
            pos: [0.0, 0.0, 0.05],
            quat: [1.0, 0.0, 0.0, 0.0],
        }],
        actuators: vec![motor("shoulder_motor", usize::from(floating), 10.0)],
        dof_armature: vec![0.0; nv],
        dof_damping: vec![0.0; nv],
        dof_frictionloss: vec![0.0; nv],
        qpos_spring,
        gravity: [0.0, 0.0, -9.81],
        ..MujocoModel::default()
    }
}

/// A few states of `model` (deterministic).
fn states(model: &Model) -> Vec<(DVector<f64>, DVector<f64>)> {
    (0..5)
        .map(|k| {
            let t = k as f64 + 0.37;
            let mut q = DVector::from_fn(model.nq(), |i, _| (1.3 * t + 0.7 * i as f64).sin() * 0.8);
            let v = DVector::from_fn(model.nv(), |i, _| (0.9 * t - 1.1 * i as f64).cos() * 1.5);
            if model.is_floating_base() {
                let n = q.rows(3, 4).norm();
                q.rows_mut(3, 4).unscale_mut(n);
            }
            (q, v)
        })
        .collect()
}

fn max_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).abs().max()
}

/// `a` and `b` agree on every state: M, h, g and every frame they share (pose and Jacobian).
fn assert_same(a: &Model, b: &Model) {
    let (mut da, mut db) = (Data::new(a), Data::new(b));
    let mut worst: f64 = 0.0;
    for (q, v) in states(b) {
        set_state(a, &mut da, q.as_slice(), v.as_slice()).unwrap();
        set_state(b, &mut db, q.as_slice(), v.as_slice()).unwrap();
        worst = worst.max(max_diff(mass_matrix(a, &mut da), mass_matrix(b, &mut db)));
        worst = worst.max(
            (bias_forces(a, &mut da) - bias_forces(b, &mut db))
                .abs()
                .max(),
        );
        worst = worst.max(
            (gravity_forces(a, &mut da) - gravity_forces(b, &mut db))
                .abs()
                .max(),
        );
        let (mut ja, mut jb) = (DMatrix::zeros(6, a.nv()), DMatrix::zeros(6, b.nv()));
        for (fa, name) in a.frame_names().iter().enumerate() {
            let Ok(fb) = b.frame_id(name) else { continue };
            frame_jacobian(a, &da, fa, &mut ja);
            frame_jacobian(b, &db, fb, &mut jb);
            worst = worst.max(max_diff(&ja, &jb));
            let (pa, pb) = (da.frame_pose(fa), db.frame_pose(fb));
            worst = worst.max((pa.translation.vector - pb.translation.vector).abs().max());
            worst = worst.max(
                (pa.rotation.to_rotation_matrix().matrix()
                    - pb.rotation.to_rotation_matrix().matrix())
                .abs()
                .max(),
            );
        }
    }
    assert!(worst <= TOL, "worst difference {worst:e}");
}

#[test]
fn a_tree_built_by_hand_equals_its_urdf() {
    for floating in [false, true] {
        let options = ModelOptions {
            floating_base: floating,
            ..ModelOptions::default()
        };
        let urdf = Model::from_urdf_str(URDF, &options).unwrap();
        let mj = Model::from_mujoco(&arm(floating)).unwrap();
        assert_eq!(mj.joint_names(), urdf.joint_names());
        assert_eq!(&mj.frame_names()[..4], urdf.frame_names());
        assert_eq!(mj.frame_names()[4], "tip");
        assert_eq!((mj.nq(), mj.nv()), (urdf.nq(), urdf.nv()));
        assert_eq!(mj.q_min(), urdf.q_min());
        assert_eq!(mj.q_max(), urdf.q_max());
        assert!((mj.total_mass() - urdf.total_mass()).abs() <= TOL);
        // The shoulder's motor gives its effort limit; the slider has no actuator.
        assert_eq!(mj.effort_max().as_slice(), &[10.0, 0.0]);
        assert_eq!(mj.actuators()[0].joint, 0);
        assert_same(&mj, &urdf);
    }
}

#[test]
fn joints_compose_at_their_anchors() {
    // One body with a hinge at an anchor and a slide equals a URDF chain through the anchor:
    // joint frame at body_pos + anchor, the link shifted back by the anchor.
    let urdf = r#"<robot name="r">
      <link name="world_link"/>
      <link name="h"/>
      <link name="s"><inertial><mass value="1"/>
        <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial></link>
      <link name="b"/>
      <joint name="hinge" type="continuous"><origin xyz="0.3 0.1 0.2"/>
        <parent link="world_link"/><child link="h"/><axis xyz="0 1 0"/></joint>
      <joint name="slide" type="prismatic"><origin xyz="0 0 -0.2"/>
        <parent link="h"/><child link="s"/><axis xyz="1 0 0"/>
        <limit lower="0" upper="0" effort="0" velocity="0"/></joint>
      <joint name="back" type="fixed"><origin xyz="0 -0.1 0"/>
        <parent link="s"/><child link="b"/></joint>
    </robot>"#;
    let reference = Model::from_urdf_str(urdf, &ModelOptions::default()).unwrap();
    let mut hinge = joint("hinge", MujocoJointType::Hinge, 1, 0, [0.0, 1.0, 0.0]);
    hinge.pos = [0.0, 0.1, 0.2];
    let mut slide = joint("slide", MujocoJointType::Slide, 1, 1, [1.0, 0.0, 0.0]);
    slide.dof_address = 1;
    slide.pos = [0.0, 0.1, 0.0];
    let mut b = body("b", 0, [0.3, 0.0, 0.0], [0.0; 3], 1.0);
    b.ipos = [0.0, 0.1, 0.0];
    b.inertia = [0.1, 0.2, 0.3];
    let mj = MujocoModel {
        bodies: vec![body("world", 0, [0.0; 3], [0.0; 3], 0.0), b],
        joints: vec![hinge, slide],
        dof_armature: vec![0.0; 2],
        dof_damping: vec![0.0; 2],
        dof_frictionloss: vec![0.0; 2],
        qpos_spring: vec![0.0; 2],
        gravity: [0.0, 0.0, -9.81],
        ..MujocoModel::default()
    };
    let model = Model::from_mujoco(&mj).unwrap();
    assert_eq!(model.frame_names(), &["b".to_string()]);
    assert_same(&model, &reference);
}

#[test]
fn damping_and_springs_are_in_the_bias() {
    let mut arm_mj = arm(false);
    arm_mj.dof_damping = vec![0.5, 2.0];
    arm_mj.joints[0].stiffness = 3.0;
    arm_mj.qpos_spring = vec![0.4, 0.0];
    let with = Model::from_mujoco(&arm_mj).unwrap();
    let without = Model::from_mujoco(&arm(false)).unwrap();
    let (mut dw, mut d0) = (Data::new(&with), Data::new(&without));
    let (q, v) = (
        DVector::from_vec(vec![1.0, 0.2]),
        DVector::from_vec(vec![-0.7, 0.3]),
    );
    set_state(&with, &mut dw, q.as_slice(), v.as_slice()).unwrap();
    set_state(&without, &mut d0, q.as_slice(), v.as_slice()).unwrap();
    let passive = DVector::from_vec(vec![0.5 * -0.7 + 3.0 * (1.0 - 0.4), 2.0 * 0.3]);
    let h = bias_forces(&with, &mut dw).clone();
    assert!((h - bias_forces(&without, &mut d0) - &passive).abs().max() <= TOL);
    let g = gravity_forces(&with, &mut dw).clone();
    let spring = DVector::from_vec(vec![3.0 * (1.0 - 0.4), 0.0]);
    assert!((g - gravity_forces(&without, &mut d0) - spring).abs().max() <= TOL);
}

#[test]
fn unsupported_elements_are_refused_by_name() {
    let refused = |mj: MujocoModel, what: &str| match Model::from_mujoco(&mj) {
        Err(e @ ModelError::UnsupportedMujoco { .. }) => {
            assert!(e.to_string().contains(what), "{e}")
        }
        other => panic!("expected a refusal naming {what}, got {other:?}"),
    };
    let mut ball = arm(false);
    ball.joints[0].kind = MujocoJointType::Ball;
    refused(ball, "joint `shoulder`");
    let mut equality = arm(false);
    equality.equalities = vec!["weld".to_string()];
    refused(equality, "equality constraint `weld`");
    let mut tendon_actuator = arm(false);
    tendon_actuator.actuators[0].joint = None;
    tendon_actuator.actuators[0].transmission = "tendon".to_string();
    refused(
        tendon_actuator,
        "actuator `shoulder_motor` with a tendon transmission",
    );
    let mut friction = arm(false);
    friction.dof_frictionloss[1] = 0.1;
    refused(friction, "friction loss on joint `slider`");
    let mut free_elsewhere = arm(false);
    free_elsewhere.joints[1].kind = MujocoJointType::Free;
    refused(free_elsewhere, "joint `slider`");
}

#[test]
fn inconsistent_arrays_are_rejected() {
    let mut short = arm(false);
    short.dof_damping.pop();
    assert!(matches!(
        Model::from_mujoco(&short),
        Err(ModelError::InvalidMujoco(_))
    ));
    let mut order = arm(false);
    order.bodies[2].parent = 3;
    assert!(matches!(
        Model::from_mujoco(&order),
        Err(ModelError::InvalidMujoco(_))
    ));
}

#[test]
fn a_subtree_is_the_model_of_its_bodies_with_maps_to_the_full_model() {
    // The arm plus a sliding box beside it, driven by a second motor (MuJoCo order: the box's
    // joint and actuator come after the arm's).
    let mut scene = arm(false);
    scene
        .bodies
        .push(body("box", 0, [1.0, 0.0, 0.0], [0.0; 3], 1.0));
    scene.joints.push(joint(
        "box_x",
        MujocoJointType::Slide,
        5,
        2,
        [1.0, 0.0, 0.0],
    ));
    scene.actuators.insert(0, motor("box_motor", 2, 3.0));
    for array in [
        &mut scene.dof_armature,
        &mut scene.dof_damping,
        &mut scene.dof_frictionloss,
        &mut scene.qpos_spring,
    ] {
        array.push(0.0);
    }
    let whole = Model::from_mujoco(&scene.subtree("world").unwrap()).unwrap();
    assert_eq!(whole.nv(), 3);
    let sub = scene.subtree("base").unwrap();
    let model = Model::from_mujoco(&sub).unwrap();
    assert_eq!(model.joint_names(), &["shoulder", "slider"]);
    assert_eq!(model.qpos_indices(), &[0, 1]);
    assert_eq!(model.dof_indices(), &[0, 1]);
    assert_eq!(model.actuators().len(), 1);
    assert_eq!(model.actuators()[0].index, 1);
    assert_same(&model, &Model::from_mujoco(&arm(false)).unwrap());
    // A root moved by a joint above it has no constant pose.
    assert!(matches!(
        scene.subtree("lower"),
        Err(ModelError::InvalidMujoco(_))
    ));
    assert!(matches!(
        scene.subtree("nope"),
        Err(ModelError::UnknownFrame { .. })
    ));
}

#[test]
fn effort_limits_come_from_the_actuators() {
    let effort = |edit: &dyn Fn(&mut MujocoModel)| {
        let mut mj = arm(false);
        edit(&mut mj);
        Model::from_mujoco(&mj).unwrap().effort_max()[0]
    };
    // A motor: |gear| * gain * max |ctrlrange|.
    assert_eq!(effort(&|mj| mj.actuators[0].gear = -2.0), 20.0);
    assert_eq!(effort(&|mj| mj.actuators[0].motor_gain = Some(0.5)), 5.0);
    // forcerange and jnt_actfrcrange cap it.
    assert_eq!(
        effort(&|mj| {
            mj.actuators[0].force_limited = true;
            mj.actuators[0].force_range = [-4.0, 3.0];
        }),
        4.0
    );
    assert_eq!(
        effort(&|mj| {
            mj.joints[0].actuator_force_limited = true;
            mj.joints[0].actuator_force_range = [-1.5, 1.5];
        }),
        1.5
    );
    // Not a motor (e.g. a position servo): ctrlrange says nothing about the force.
    assert_eq!(
        effort(&|mj| mj.actuators[0].motor_gain = None),
        f64::INFINITY
    );
    // Two actuators on one joint add up.
    assert_eq!(
        effort(&|mj| mj.actuators.push(motor("second", 0, 1.0))),
        11.0
    );
}
