//! Fixtures of the velocity-level tests: small URDFs with known answers (a planar 3R chain,
//! a spatial chain), a seeded generator, and task/constraint plumbing on `x = qdot`.

use nalgebra::{DVector, UnitQuaternion, Vector3};
use wbc::constraints::{Constraint, ConstraintKernel, ConstraintOutput};
use wbc::model::{Data, Model, ModelOptions};
use wbc::tasks::{Task, TaskKernel, TaskOutput, TaskRef};
use wbc::variables::AffineHelper;

/// Link lengths of the planar chain.
pub const L: [f64; 3] = [1.0, 0.8, 0.5];

fn link(name: &str, mass: f64, com_x: f64) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="{com_x} 0 0"/><mass value="{mass}"/>
        <inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial></link>"#
    )
}

fn joint(name: &str, kind: &str, parent: &str, child: &str, xyz: &str, axis: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
        <origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>
        <limit lower="-2.5" upper="2.5" velocity="2.0" effort="{effort}"/></joint>"#,
        effort = 40.0
    )
}

/// A planar 3R chain in the x-y plane (axes z), links along x of lengths [`L`], and a tool
/// frame `ee` at the tip. Joint limits ±2.5 rad, 2 rad/s, 40 Nm.
pub fn planar_urdf() -> String {
    let mut s = String::from(r#"<robot name="planar">"#);
    s += &link("base", 2.0, 0.0);
    s += &link("link1", 1.0, L[0] / 2.0);
    s += &link("link2", 0.8, L[1] / 2.0);
    s += &link("link3", 0.5, L[2] / 2.0);
    s += r#"<link name="ee"/>"#;
    s += &joint("j1", "revolute", "base", "link1", "0 0 0", "0 0 1");
    s += &joint(
        "j2",
        "revolute",
        "link1",
        "link2",
        &format!("{} 0 0", L[0]),
        "0 0 1",
    );
    s += &joint(
        "j3",
        "revolute",
        "link2",
        "link3",
        &format!("{} 0 0", L[1]),
        "0 0 1",
    );
    s += &format!(
        r#"<joint name="tool" type="fixed"><parent link="link3"/><child link="ee"/>
        <origin xyz="{} 0 0"/></joint>"#,
        L[2]
    );
    s + "</robot>"
}

/// A 7-DoF spatial chain (axes z y z y z y z with lateral offsets), tool frame `tool`.
pub fn spatial_urdf() -> String {
    let axes = [
        "0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1",
    ];
    let offsets = [
        "0 0 0.1",
        "0 0 0.3",
        "0.05 0 0.25",
        "0 0.04 0.3",
        "0.03 0 0.2",
        "0 0 0.2",
        "0.02 0.01 0.1",
    ];
    let mut s = String::from(r#"<robot name="spatial">"#);
    s += &link("base", 3.0, 0.0);
    for i in 1..=7 {
        s += &link(&format!("l{i}"), 1.0 - 0.1 * i as f64, 0.05);
    }
    s += r#"<link name="tool"/>"#;
    for i in 1..=7 {
        let parent = if i == 1 {
            "base".to_string()
        } else {
            format!("l{}", i - 1)
        };
        s += &joint(
            &format!("j{i}"),
            "revolute",
            &parent,
            &format!("l{i}"),
            offsets[i - 1],
            axes[i - 1],
        );
    }
    s += r#"<joint name="tool_joint" type="fixed"><parent link="l7"/><child link="tool"/>
        <origin xyz="0.1 0 0.05" rpy="0.3 -0.2 0.5"/></joint>"#;
    s + "</robot>"
}

/// The planar chain, fixed base.
pub fn planar() -> Model {
    Model::from_urdf_str(&planar_urdf(), &ModelOptions::default()).expect("planar URDF")
}

/// The spatial chain, fixed or floating base.
pub fn spatial(floating_base: bool) -> Model {
    let options = ModelOptions {
        floating_base,
        ..ModelOptions::default()
    };
    Model::from_urdf_str(&spatial_urdf(), &options).expect("spatial URDF")
}

/// Seeded xorshift generator (tests must be reproducible).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }

    pub fn vector(&mut self, n: usize, lo: f64, hi: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.uniform(lo, hi))
    }

    pub fn vec3(&mut self, lo: f64, hi: f64) -> Vector3<f64> {
        Vector3::from_fn(|_, _| self.uniform(lo, hi))
    }

    /// A random configuration: joints within ±2, base anywhere near the origin.
    pub fn configuration(&mut self, model: &Model) -> DVector<f64> {
        let mut q = self.vector(model.nq(), -2.0, 2.0);
        if model.is_floating_base() {
            let quat = UnitQuaternion::from_scaled_axis(self.vec3(-1.0, 1.0));
            q[3] = quat.w;
            q[4] = quat.i;
            q[5] = quat.j;
            q[6] = quat.k;
        }
        q
    }
}

/// A shared task on `x = qdot`.
pub fn task(model: &Model, name: &str, kernel: impl TaskKernel) -> TaskRef {
    let task = Task::new(name, Box::new(kernel), AffineHelper::identity(model.nv())).expect("task");
    TaskRef::new(task)
}

/// Update `task` at the state of `data` and return its rows.
pub fn task_rows(task: &TaskRef, model: &Model, data: &mut Data) -> TaskOutput {
    task.update(model, data).expect("update");
    task.output()
}

/// A constraint on `x = qdot`.
pub fn constraint(model: &Model, name: &str, kernel: impl ConstraintKernel) -> Constraint {
    Constraint::new(name, Box::new(kernel), AffineHelper::identity(model.nv())).expect("constraint")
}

/// Update `c` at the state of `data` and return its rows.
pub fn constraint_rows(c: &mut Constraint, model: &Model, data: &mut Data) -> ConstraintOutput {
    c.update(model, data).expect("update");
    c.output().clone()
}

/// Assert `|a − b|∞ ≤ tol` with a readable message.
pub fn assert_close(a: &DVector<f64>, b: &DVector<f64>, tol: f64, what: &str) {
    let err = (a - b).amax();
    assert!(
        err <= tol,
        "{what}: |a - b| = {err:e} > {tol:e}\na = {a}\nb = {b}"
    );
}

/// The floating spatial chain held by a surface contact at its base and a point contact at
/// its tool, at a seeded random state: `x = [qddot, base wrench (6), tool force (3)]`.
pub struct HeldChain {
    pub model: Model,
    pub data: Data,
    pub points: Vec<wbc::contact::ContactPoint>,
    pub qddot: AffineHelper,
    /// The contact variables with their points (base, tool).
    pub forces: Vec<(AffineHelper, wbc::contact::ContactPoint)>,
}

impl HeldChain {
    pub fn new(seed: u64) -> Self {
        use wbc::contact::ContactPoint;
        let model = spatial(true);
        let points = vec![
            ContactPoint::surface(&model, "base").unwrap(),
            ContactPoint::point(&model, "tool").unwrap(),
        ];
        let vars =
            wbc::variables::OptvarHelper::new(&[("qddot", model.nv()), ("base", 6), ("tool", 3)])
                .unwrap();
        let qddot = vars.get_variable("qddot").unwrap();
        let forces = ["base", "tool"]
            .iter()
            .zip(&points)
            .map(|(n, p)| (vars.get_variable(n).unwrap(), *p))
            .collect();
        let mut rng = Rng::new(seed);
        let q = rng.configuration(&model);
        let v = rng.vector(model.nv(), -0.5, 0.5);
        let mut data = Data::new(&model);
        wbc::model::set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        Self {
            model,
            data,
            points,
            qddot,
            forces,
        }
    }

    /// A leaf task on `qddot`.
    pub fn task(&self, name: &str, kernel: Box<dyn TaskKernel>) -> TaskRef {
        TaskRef::new(Task::new(name, kernel, self.qddot.clone()).unwrap())
    }
}
