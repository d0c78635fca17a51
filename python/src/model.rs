//! `wbc.Model`: the rigid-body model and its workspace, with NumPy float64 arrays in and out.

use std::collections::HashMap;
use std::path::PathBuf;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{
    filled_matrix as matrix, pose_to_py, py_to_vec, row_major_to_py, slice_to_py as vector, Pose,
};
use crate::errors::to_py_err;
use wbc::model as m;

/// A rigid-body model read from URDF or a compiled MuJoCo model, with its state (MuJoCo's conventions).
///
/// Call `set_state(q, v)` once per state, then any query. With a floating base
/// `q = [p(3), quat(w, x, y, z), joints]` and `v = [linear velocity of the base origin (world
/// axes), angular velocity (base axes), joint rates]`, so MuJoCo's `qpos`/`qvel` pass
/// straight in. Jacobians are `[linear; angular]` in world axes, of the frame origin.
#[pyclass(name = "Model", module = "wbc")]
pub struct PyModel {
    /// The kinematic tree.
    pub model: m::Model,
    /// Its workspace, holding the state of the last `set_state`.
    pub data: m::Data,
}

impl PyModel {
    fn build(model: Result<m::Model, m::ModelError>) -> PyResult<PyModel> {
        let model = model.map_err(to_py_err)?;
        let data = m::Data::new(&model);
        Ok(PyModel { model, data })
    }

    fn frame(&self, name: &str) -> PyResult<m::FrameId> {
        self.model.frame_id(name).map_err(to_py_err)
    }
}

/// Options from the Python arguments.
fn options(floating_base: bool, locked_joints: Option<HashMap<String, f64>>) -> m::ModelOptions {
    let mut locked: Vec<(String, f64)> = locked_joints.unwrap_or_default().into_iter().collect();
    locked.sort_by(|a, b| a.0.cmp(&b.0));
    m::ModelOptions {
        floating_base,
        locked_joints: locked,
    }
}

#[pymethods]
impl PyModel {
    /// Read a URDF file. `locked_joints` maps joint names to the positions at which they
    /// become fixed joints (a reduced model). Raises `WbcError` on bad input.
    #[staticmethod]
    #[pyo3(signature = (path, floating_base = false, locked_joints = None))]
    fn from_urdf(
        path: PathBuf,
        floating_base: bool,
        locked_joints: Option<HashMap<String, f64>>,
    ) -> PyResult<PyModel> {
        PyModel::build(m::Model::from_urdf_file(
            &path,
            &options(floating_base, locked_joints),
        ))
    }

    /// Read a URDF from its text (see `from_urdf`).
    #[staticmethod]
    #[pyo3(signature = (xml, floating_base = false, locked_joints = None))]
    fn from_urdf_string(
        xml: &str,
        floating_base: bool,
        locked_joints: Option<HashMap<String, f64>>,
    ) -> PyResult<PyModel> {
        PyModel::build(m::Model::from_urdf_str(
            xml,
            &options(floating_base, locked_joints),
        ))
    }

    /// The model of a compiled `mujoco.MjModel`, with MuJoCo's joint order and coordinates:
    /// bodies then sites as frames, hinge and slide joints (several per body, at their
    /// anchors), a free joint, armature, joint ranges, damping and springs (in the bias
    /// forces), effort limits and the actuator map from the actuators. Raises
    /// `UnsupportedError` naming what it cannot represent (ball joints, equality
    /// constraints, tendons with forces, non-joint transmissions, ...). `root` (a body name)
    /// takes the subtree of that body only (welded to the world where it is); `qpos_indices`,
    /// `dof_indices` and `actuator_indices` then map the model to MuJoCo's arrays.
    #[staticmethod]
    #[pyo3(signature = (mj_model, root = None))]
    fn from_mujoco(mj_model: &Bound<'_, PyAny>, root: Option<&str>) -> PyResult<PyModel> {
        let mut arrays = crate::mujoco::read(mj_model)?;
        if let Some(root) = root {
            arrays = arrays.subtree(root).map_err(to_py_err)?;
        }
        PyModel::build(m::Model::from_mujoco(&arrays))
    }

    /// Index in MuJoCo's `qpos` of each entry of `q` (`q = qpos[qpos_indices]`).
    #[getter]
    fn qpos_indices(&self) -> Vec<usize> {
        self.model.qpos_indices().to_vec()
    }

    /// Index in MuJoCo's `qvel` of each entry of `v` (`v = qvel[dof_indices]`).
    #[getter]
    fn dof_indices(&self) -> Vec<usize> {
        self.model.dof_indices().to_vec()
    }

    /// Index in MuJoCo's `ctrl` of each actuator.
    #[getter]
    fn actuator_indices(&self) -> Vec<usize> {
        self.model.actuators().iter().map(|a| a.index).collect()
    }

    /// Viscous damping per dof [nv] (MuJoCo's `dof_damping`; in `bias_forces`).
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.model.damping().as_slice())
    }

    /// Spring stiffness per movable joint (MuJoCo's `jnt_stiffness`; in `bias_forces` and
    /// `gravity_forces`).
    #[getter]
    fn stiffness<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.model.stiffness().as_slice())
    }

    /// Spring rest position per movable joint (MuJoCo's `qpos_spring`).
    #[getter]
    fn spring_reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.model.spring_reference().as_slice())
    }

    /// Names of the actuators (MuJoCo's order; empty for a URDF model).
    #[getter]
    fn actuator_names(&self) -> Vec<String> {
        self.model
            .actuators()
            .iter()
            .map(|a| a.name.clone())
            .collect()
    }

    /// Index in `joint_names` of the joint each actuator drives.
    #[getter]
    fn actuator_to_joint(&self) -> Vec<usize> {
        self.model.actuators().iter().map(|a| a.joint).collect()
    }

    /// Index in `v` of the dof each actuator drives: `ctrl[actuator_indices] =
    /// tau[actuator_dof] / actuator_gear` (unit-gain motors, one actuator per joint).
    #[getter]
    fn actuator_dof(&self) -> Vec<usize> {
        let model = &self.model;
        model
            .actuators()
            .iter()
            .map(|a| model.joint_v_index(a.joint))
            .collect()
    }

    /// Gear of each actuator (`actuator_gear[:, 0]`): joint torque = gear * actuator force.
    #[getter]
    fn actuator_gear<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let gear: Vec<f64> = self.model.actuators().iter().map(|a| a.gear).collect();
        vector(py, &gear)
    }

    /// Number of position coordinates.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }

    /// Number of velocity coordinates.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// Whether the root link has a free joint.
    #[getter]
    fn floating_base(&self) -> bool {
        self.model.is_floating_base()
    }

    /// Movable joints (not the free joint), in q order (MuJoCo's order).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names().to_vec()
    }

    /// Every URDF link, in MuJoCo's body order (from MuJoCo: the bodies but the world, then
    /// the sites).
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frame_names().to_vec()
    }

    /// Total mass.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// Lower position limits per movable joint (-inf if unlimited).
    #[getter]
    fn q_min<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.model.q_min().as_slice())
    }

    /// Upper position limits per movable joint (inf if unlimited).
    #[getter]
    fn q_max<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.model.q_max().as_slice())
    }

    /// Velocity limits per movable joint (inf if absent).
    #[getter]
    fn v_max<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.model.v_max().as_slice())
    }

    /// Effort limits per movable joint (inf if absent).
    #[getter]
    fn effort_max<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.model.effort_max().as_slice())
    }

    /// Armature per movable joint.
    #[getter]
    fn armature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.model.armature().as_slice())
    }

    /// Zero joint positions, identity base quaternion.
    fn neutral_configuration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.model.neutral_configuration().as_slice())
    }

    /// Set the armature (rotor inertia on the diagonal of M) of every movable joint.
    fn set_armature(&mut self, values: &Bound<'_, PyAny>) -> PyResult<()> {
        let values = py_to_vec(values, "armature")?;
        // The mass matrix cached per state remembers its armature and is recomputed on a change.
        self.model
            .set_armature(values.as_slice())
            .map_err(to_py_err)
    }

    /// Set the state (q: nq, v: nv) and run the forward kinematics. A base quaternion within
    /// 1e-3 of unit norm is normalised; others, wrong lengths and NaN/inf raise `WbcError`.
    fn set_state(&mut self, q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let (q, v) = (py_to_vec(q, "q")?, py_to_vec(v, "v")?);
        m::set_state(&self.model, &mut self.data, q.as_slice(), v.as_slice()).map_err(to_py_err)
    }

    /// `q ⊕ v dt` (nq), as MuJoCo's `mj_integratePos`: joint positions advance by `v dt`; a
    /// floating base moves by its world linear velocity and turns its quaternion by its
    /// body-frame angular velocity (normalised). The model's state is not changed. Wrong
    /// lengths, NaN/inf and a bad base quaternion raise `WbcError`.
    fn integrate<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v) = (py_to_vec(q, "q")?, py_to_vec(v, "v")?);
        let mut out = vec![0.0; q.len()];
        m::integrate(&self.model, q.as_slice(), v.as_slice(), dt, &mut out).map_err(to_py_err)?;
        Ok(vector(py, &out))
    }

    /// The state of the last `set_state` (q, v), quaternion normalised.
    fn state<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        (
            vector(py, self.data.q().as_slice()),
            vector(py, self.data.v().as_slice()),
        )
    }

    /// World pose of a frame: (position [3], rotation matrix [3, 3]).
    fn frame_pose<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Pose<'py>> {
        pose_to_py(py, self.data.frame_pose(self.frame(name)?))
    }

    /// Jacobian [6, nv] (`[linear; angular]`, world axes) of a frame's origin.
    fn frame_jacobian<'py>(
        &self,
        py: Python<'py>,
        name: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = self.frame(name)?;
        let offset = nalgebra::Vector3::zeros();
        matrix(py, 6, self.model.nv(), |out| {
            m::frame_jacobian_into(&self.model, &self.data, f, &offset, out)
        })
    }

    /// Velocity [6] (`[linear; angular]`, world axes) of a frame's origin.
    fn frame_velocity<'py>(
        &self,
        py: Python<'py>,
        name: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let f = self.frame(name)?;
        Ok(vector(
            py,
            m::frame_velocity(&self.model, &self.data, f).as_slice(),
        ))
    }

    /// `Jdot v` [6] of a frame's origin (its acceleration at zero joint acceleration).
    fn frame_jdot_v<'py>(
        &self,
        py: Python<'py>,
        name: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let f = self.frame(name)?;
        Ok(vector(
            py,
            m::frame_jdot_v(&self.model, &self.data, f).as_slice(),
        ))
    }

    /// Centre of mass [3] in world coordinates.
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, m::center_of_mass(&self.model, &self.data).as_slice())
    }

    /// Jacobian [3, nv] of the centre of mass.
    fn com_jacobian<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (model, data) = (&self.model, &mut self.data);
        matrix(py, 3, model.nv(), |out| {
            m::com_jacobian_into(model, data, out)
        })
    }

    /// `Jdot v` [3] of the centre of mass.
    fn com_jdot_v<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, m::com_jdot_v(&self.model, &mut self.data).as_slice())
    }

    /// Joint-space mass matrix [nv, nv] (armature on the diagonal), as MuJoCo's `mj_fullM`.
    fn mass_matrix<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let nv = self.model.nv();
        let mass = m::mass_matrix(&self.model, &mut self.data);
        // M is symmetric: its column-major buffer is also its row-major buffer.
        row_major_to_py(py, nv, nv, mass.as_slice())
    }

    /// Bias forces [nv] `C(q, v) v + g(q)`, as MuJoCo's `qfrc_bias`.
    fn bias_forces<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, m::bias_forces(&self.model, &mut self.data).as_slice())
    }

    /// Gravity forces [nv] `g(q)`.
    fn gravity_forces<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(
            py,
            m::gravity_forces(&self.model, &mut self.data).as_slice(),
        )
    }

    /// Joint forces [nv] `M(q) qdd + h(q, v)` for the acceleration `qdd` [nv].
    fn inverse_dynamics<'py>(
        &mut self,
        py: Python<'py>,
        qdd: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let qdd = py_to_vec(qdd, "qdd")?;
        let tau =
            m::inverse_dynamics(&self.model, &mut self.data, qdd.as_slice()).map_err(to_py_err)?;
        Ok(vector(py, tau.as_slice()))
    }

    /// Centroidal momentum [6]: `[linear; angular about the CoM]`, world axes.
    fn centroidal_momentum<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(
            py,
            m::centroidal_momentum(&self.model, &mut self.data).as_slice(),
        )
    }

    /// Centroidal momentum matrix [6, nv] (`h = A v`).
    fn centroidal_momentum_matrix<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (model, data) = (&self.model, &mut self.data);
        matrix(py, 6, model.nv(), |out| {
            m::centroidal_momentum_matrix_into(model, data, out)
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(nq={}, nv={}, floating_base={}, joints={}, frames={})",
            self.model.nq(),
            self.model.nv(),
            if self.model.is_floating_base() {
                "True"
            } else {
                "False"
            },
            self.model.joint_names().len(),
            self.model.frame_names().len()
        )
    }
}

/// Add `Model` to the extension module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()
}
