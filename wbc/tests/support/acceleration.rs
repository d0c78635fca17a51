//! Fixtures of the acceleration-level tests: a 7-DoF arm with position, velocity and effort
//! limits, semi-implicit Euler, iHQP solvers and finite differences along a trajectory.

use nalgebra::DVector;
use wbc::model::{set_state, Data, Model, ModelOptions};
use wbc::solvers::active_set::ActiveSet;
use wbc::solvers::backend::QpBackend;
use wbc::solvers::clarabel_backend::ClarabelBackend;
use wbc::solvers::ihqp::IHqp;
use wbc::stack::AutoStack;

use super::integrate;

/// Position limits of the arm's joints (asymmetric, some narrow).
pub const Q_LIMITS: [(f64, f64); 7] = [
    (-2.8, 2.8),
    (-1.7, 1.7),
    (-2.8, 2.8),
    (-3.0, -0.07),
    (-2.8, 2.8),
    (-0.1, 3.7),
    (-2.8, 2.8),
];
/// Velocity limits (rad/s).
pub const V_MAX: [f64; 7] = [2.0, 2.0, 2.2, 2.2, 2.6, 2.6, 2.6];
/// Effort limits (N m): the proximal joints hold the arm against gravity with some margin.
pub const EFFORT: [f64; 7] = [60.0, 70.0, 40.0, 40.0, 12.0, 12.0, 8.0];

/// A 7-DoF arm (axes z y z y z y z, about 1 m long stretched) with the limits above and a
/// tool frame `hand`.
pub fn arm_urdf() -> String {
    let axes = [
        "0 0 1", "0 1 0", "0 0 1", "0 -1 0", "0 0 1", "0 -1 0", "0 0 1",
    ];
    let offsets = [
        "0 0 0.333",
        "0 0 0",
        "0 0 0.316",
        "0.0825 0 0",
        "-0.0825 0 0.384",
        "0 0 0",
        "0.088 0 0",
    ];
    let masses = [3.0, 3.0, 2.5, 2.5, 1.5, 1.2, 0.6];
    let coms = [
        "0 0 -0.05",
        "0 0 0.12",
        "0.03 0 -0.05",
        "-0.04 0 0.15",
        "0 0.03 -0.1",
        "0.04 0 0",
        "0 0 0.05",
    ];
    let mut s = String::from(r#"<robot name="arm">"#);
    s += r#"<link name="base"><inertial><origin xyz="0 0 0.05"/><mass value="4"/>
        <inertia ixx="0.02" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>"#;
    for i in 0..7 {
        s += &format!(
            r#"<link name="link{n}"><inertial><origin xyz="{com}"/><mass value="{m}"/>
            <inertia ixx="{ix}" iyy="{ix}" izz="{iz}" ixy="0" ixz="0" iyz="0"/></inertial></link>"#,
            n = i + 1,
            com = coms[i],
            m = masses[i],
            ix = 0.02 * masses[i],
            iz = 0.01 * masses[i],
        );
    }
    s += r#"<link name="hand"/>"#;
    for i in 0..7 {
        let parent = if i == 0 {
            "base".to_string()
        } else {
            format!("link{i}")
        };
        s += &format!(
            r#"<joint name="joint{n}" type="revolute"><parent link="{parent}"/>
            <child link="link{n}"/><origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>
            <limit lower="{lo}" upper="{hi}" velocity="{v}" effort="{e}"/></joint>"#,
            n = i + 1,
            xyz = offsets[i],
            axis = axes[i],
            lo = Q_LIMITS[i].0,
            hi = Q_LIMITS[i].1,
            v = V_MAX[i],
            e = EFFORT[i],
        );
    }
    s += r#"<joint name="hand_joint" type="fixed"><parent link="link7"/><child link="hand"/>
        <origin xyz="0 0 0.207" rpy="0 0 -0.785"/></joint>"#;
    s + "</robot>"
}

/// The arm, fixed base, with a small armature on every joint.
pub fn arm() -> Model {
    let mut model = Model::from_urdf_str(&arm_urdf(), &ModelOptions::default()).expect("arm URDF");
    model
        .set_armature(&[0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05])
        .expect("armature");
    model
}

/// A configuration inside the arm's limits.
pub fn arm_home() -> DVector<f64> {
    DVector::from_column_slice(&[0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
}

/// One step of MuJoCo's semi-implicit Euler on a fixed base: `v += dt a; q += dt v`.
pub fn semi_implicit_euler(q: &mut DVector<f64>, v: &mut DVector<f64>, a: &DVector<f64>, dt: f64) {
    *v += a * dt;
    *q += &*v * dt;
}

/// iHQP with the active-set back-end on every level (default regularisation 1e-9).
pub fn ihqp_active_set(stack: AutoStack) -> IHqp {
    ihqp_active_set_eps(stack, 1e-9)
}

/// iHQP with the active-set back-end on every level and regularisation `eps`.
pub fn ihqp_active_set_eps(stack: AutoStack, eps: f64) -> IHqp {
    let factory = |n: usize, m: usize| -> Box<dyn QpBackend> { Box::new(ActiveSet::new(n, m)) };
    IHqp::new(stack, eps, &factory).expect("solver")
}

/// iHQP with Clarabel on every level (the reference), regularisation 1e-9.
pub fn ihqp_clarabel(stack: AutoStack) -> IHqp {
    ihqp_clarabel_eps(stack, 1e-9)
}

/// iHQP with Clarabel on every level and regularisation `eps`.
pub fn ihqp_clarabel_eps(stack: AutoStack, eps: f64) -> IHqp {
    let factory =
        |n: usize, m: usize| -> Box<dyn QpBackend> { Box::new(ClarabelBackend::new(n, m)) };
    IHqp::new(stack, eps, &factory).expect("solver")
}

/// Step of the central differences along a trajectory.
pub const H: f64 = 1e-6;

/// The state at time `t` of the trajectory `q(0) = q, q̇(0) = v, q̈ = a` (second order).
pub fn state_at(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
    t: f64,
) -> Data {
    let qt = integrate(model, q, &(v + a * (t / 2.0)), t);
    let vt = v + a * t;
    let mut data = Data::new(model);
    set_state(model, &mut data, qt.as_slice(), vt.as_slice()).unwrap();
    data
}

/// `d/dt f(state(t))` at `t = 0` by central differences.
pub fn rate(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
    mut f: impl FnMut(&mut Data) -> DVector<f64>,
) -> DVector<f64> {
    let plus = f(&mut state_at(model, q, v, a, H));
    let minus = f(&mut state_at(model, q, v, a, -H));
    (plus - minus) / (2.0 * H)
}
