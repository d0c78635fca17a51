//! Fixtures of the model tests: URDFs the tests write themselves (a planar chain and a
//! tree), random configurations and finite differences along a motion.

use nalgebra::{DMatrix, DVector, Isometry3, Quaternion, UnitQuaternion, Vector3};
use wbc::model::{Data, Model, ModelOptions};

use super::{data_at, integrate};

/// A model with no joint (one link), and its data: for the stack and solver tests, whose
/// generic tasks and constraints read nothing from the model.
pub fn empty_robot() -> (Model, Data) {
    let model = Model::from_urdf_str(
        r#"<robot name="none"><link name="base"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#,
        &ModelOptions::default(),
    )
    .unwrap();
    let data = Data::new(&model);
    (model, data)
}

/// Link lengths, masses and rotational inertias (about y, the joint axis) of the planar chain.
pub const L1: f64 = 0.7;
pub const L2: f64 = 0.5;
pub const M1: f64 = 2.0;
pub const M2: f64 = 1.5;
pub const I1: f64 = M1 * L1 * L1 / 12.0;
pub const I2: f64 = M2 * L2 * L2 / 12.0;
pub const G: f64 = 9.81;

/// A two-link arm moving in the x-z plane (joints about y), rods with their CoM at mid-length,
/// and a massless tool frame at the tip.
pub fn planar_chain_urdf() -> String {
    format!(
        r#"<robot name="planar">
  <link name="base"/>
  <link name="link1">{}</link>
  <link name="link2">{}</link>
  <link name="tool"/>
  <joint name="j1" type="continuous">
    <parent link="base"/><child link="link1"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="j2" type="revolute">
    <origin xyz="{L1} 0 0"/>
    <parent link="link1"/><child link="link2"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <origin xyz="{L2} 0 0"/><parent link="link2"/><child link="tool"/>
  </joint>
</robot>"#,
        rod(M1, L1, I1),
        rod(M2, L2, I2)
    )
}

fn rod(mass: f64, length: f64, inertia: f64) -> String {
    format!(
        r#"<inertial><origin xyz="{} 0 0"/><mass value="{mass}"/>
        <inertia ixx="1e-4" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial>"#,
        length / 2.0
    )
}

/// A branching tree with every joint type, tilted axes, offset and rotated inertias, links
/// merged by fixed joints, and a massless link: meant for a floating base.
pub fn tree_urdf() -> String {
    let inertial = |x: f64, m: f64| {
        format!(
            r#"<inertial><origin xyz="{x} 0.02 -0.01" rpy="0.3 -0.2 0.1"/><mass value="{m}"/>
            <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.025"/></inertial>"#
        )
    };
    format!(
        r#"<robot name="tree">
  <link name="torso">{}</link>
  <link name="head">{}</link>
  <link name="arm">{}</link>
  <link name="forearm">{}</link>
  <link name="hand">{}</link>
  <link name="leg">{}</link>
  <link name="slider">{}</link>
  <link name="foot"/>
  <joint name="neck" type="continuous">
    <origin xyz="0 0 0.3" rpy="0.1 0 0"/><parent link="torso"/><child link="head"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <origin xyz="0.1 0.2 0.25" rpy="0.2 -0.3 0.5"/><parent link="torso"/><child link="arm"/>
    <axis xyz="1 1 0"/><limit lower="-1.5" upper="1.5" effort="20" velocity="4"/>
  </joint>
  <joint name="elbow" type="revolute">
    <origin xyz="0.3 0 0"/><parent link="arm"/><child link="forearm"/>
    <axis xyz="0 0.6 0.8"/><limit lower="-2" upper="0.5" effort="10" velocity="5"/>
  </joint>
  <joint name="wrist" type="fixed">
    <origin xyz="0.25 0 0" rpy="0 0.4 0"/><parent link="forearm"/><child link="hand"/>
  </joint>
  <joint name="hip" type="revolute">
    <origin xyz="0 -0.1 -0.2" rpy="-0.4 0 0.2"/><parent link="torso"/><child link="leg"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="30" velocity="6"/>
  </joint>
  <joint name="knee" type="prismatic">
    <origin xyz="0 0 -0.4"/><parent link="leg"/><child link="slider"/>
    <axis xyz="0.2 0 -1"/><limit lower="-0.1" upper="0.1" effort="100" velocity="1"/>
  </joint>
  <joint name="ankle" type="fixed">
    <origin xyz="0 0 -0.1"/><parent link="slider"/><child link="foot"/>
  </joint>
</robot>"#,
        inertial(0.0, 5.0),
        inertial(0.05, 1.0),
        inertial(0.15, 1.2),
        inertial(0.12, 0.8),
        inertial(0.03, 0.3),
        inertial(-0.05, 2.0),
        inertial(0.01, 0.5)
    )
}

/// Build a model (panics in tests only).
pub fn model(urdf: &str, floating_base: bool) -> Model {
    let options = ModelOptions {
        floating_base,
        ..Default::default()
    };
    Model::from_urdf_str(urdf, &options).expect("test URDF is valid")
}

/// A small deterministic generator (no test dependency needed for a few random numbers).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407))
    }

    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    pub fn vector(&mut self, n: usize, scale: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| scale * self.uniform())
    }
}

/// A random configuration: unit base quaternion, joints within [-1, 1] and their limits.
pub fn random_q(model: &Model, rng: &mut Rng) -> DVector<f64> {
    let mut q = model.neutral_configuration();
    if model.is_floating_base() {
        let quat = UnitQuaternion::from_quaternion(Quaternion::new(
            rng.uniform(),
            rng.uniform(),
            rng.uniform(),
            rng.uniform(),
        ));
        q[0] = rng.uniform();
        q[1] = rng.uniform();
        q[2] = rng.uniform();
        q.rows_mut(3, 4)
            .copy_from_slice(&[quat.w, quat.i, quat.j, quat.k]);
    }
    for j in 0..model.joint_names().len() {
        let (lo, hi) = (model.q_min()[j].max(-1.0), model.q_max()[j].min(1.0));
        q[model.joint_q_index(j)] = lo + (hi - lo) * 0.5 * (rng.uniform() + 1.0);
    }
    q
}

/// Central difference along the motion `q ⊕ v t` of a vector function of the workspace.
pub fn rate_along(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    f: impl Fn(&mut Data) -> DVector<f64>,
) -> DVector<f64> {
    let eps = 1e-6;
    let plus = f(&mut data_at(model, &integrate(model, q, v, eps), v));
    let minus = f(&mut data_at(model, &integrate(model, q, v, -eps), v));
    (plus - minus) / (2.0 * eps)
}

/// Angular velocity (world axes) from the change of an orientation, by central difference.
pub fn angular_rate(before: &Isometry3<f64>, after: &Isometry3<f64>, dt: f64) -> Vector3<f64> {
    (after.rotation * before.rotation.inverse()).scaled_axis() / dt
}

/// Largest absolute difference.
pub fn max_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    (a - b).abs().max()
}
