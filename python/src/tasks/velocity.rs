//! `wbc.tasks.velocity`: the velocity-level tasks (`x = qdot`, or any affine variable of size
//! `nv` holding `qdot`) as subclasses of `wbc.Task`.
//!
//! Every task keeps the `wbc.Model` object it was built on, so that `stack.update()` re-reads
//! the state of the user's last `model.set_state(q, v)`. A new task is updated once at
//! construction, so `get_A()` / `get_b()` are readable at once, and holds the current state
//! (its reference is the current pose, configuration, CoM, …).

use nalgebra::{DVector, Vector3, Vector6};
use pyo3::prelude::*;

use wbc::tasks::velocity::{
    AngularMomentum, Cartesian, CoM, Gaze, Manipulability, MinimumEffort, Postural,
};

use crate::convert::{fixed_or_zeros, optional_vec, py_to_pose, py_to_vec, py_to_vector3};
use crate::errors::to_py_err;
use crate::tasks::{
    cartesian_task, model_task, new_task, task_kernel as with_kernel,
    try_task_kernel as try_with_kernel, PyTask,
};

/// `Cartesian(model, distal_link, base_link="world", variable=None, name=None)`: the 6D pose of
/// `distal_link` relative to `base_link` (or the world).
///
/// Rows `A qdot ≈ b` with `A` the 6 x nv relative Jacobian (`[linear; angular]`, in the base
/// link's axes) and `b = lambda · error + twist_ref`; error `[p_ref − p; orientation error]`,
/// the orientation error being the rotation vector of `R_ref Rᵀ`. A new task holds the current
/// pose. Poses are `(position[3], rotation[3, 3])` tuples (as `Model.frame_pose` returns) or
/// 4x4 homogeneous matrices; getters return tuples.
#[pyclass(subclass, name = "Cartesian", module = "wbc.tasks.velocity", extends = PyTask)]
pub struct PyCartesian {
    distal: String,
    base: String,
}

cartesian_py_methods! {
    impl PyCartesian;

    new(args: "(model, distal_link, base_link='world', variable=None, name=None)") {
        let (task, distal, base) = cartesian_task(&args, Cartesian::new)?;
        Ok(PyClassInitializer::from(task).add_subclass(Self { distal, base }))
    }

    kernel Cartesian in PyTask {
        /// The feed-forward twist `[v; ω]` (6).
        fn get_reference_twist() => reference_twist;
        /// `p_ref − p` (3) at the last update.
        fn get_position_error() => position_error;
        /// The orientation error (3, rotation vector of `R_ref Rᵀ`) at the last update.
        fn get_orientation_error() => orientation_error;
    }

    /// Set the reference pose (base-link axes) and optionally the feed-forward twist
    /// `[v; ω]` (6, base-link axes; zero when omitted).
    #[pyo3(signature = (pose, twist = None))]
    fn set_reference(
        slf: PyRef<'_, Self>,
        pose: &Bound<'_, PyAny>,
        twist: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let pose = py_to_pose(pose, "Cartesian reference")?;
        let twist: Vector6<f64> = fixed_or_zeros(twist, "Cartesian reference twist")?;
        try_with_kernel(slf.as_super(), |k: &mut Cartesian| {
            k.set_reference_with_twist(&pose, &twist)
        })
    }
}

/// `Postural(model, variable=None, name=None)`: every movable joint towards a reference.
///
/// One row per movable joint: `qdot_j ≈ lambda (q_ref,j − q_j) + qdot_ref,j` (`A = I` on a fixed
/// base; on a floating base the base stays free). A new task holds the current joint positions.
#[pyclass(subclass, name = "Postural", module = "wbc.tasks.velocity", extends = PyTask)]
pub struct PyPostural;

py_methods! {
    impl PyPostural;

    new(args: "(model, variable=None, name=None)") {
        let base = model_task(&args, |m, d| Ok(Postural::new(m, d)))?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    kernel Postural in PyTask {
        /// The reference joint positions (one per movable joint).
        fn get_reference() => reference;
        /// `q_ref − q` on the movable joints at the last update.
        fn get_error() => error;
    }

    /// Set the reference: the movable joints' positions (in `Model.joint_names` order) or a
    /// whole configuration `q` (size nq; its base part is ignored), and optionally the
    /// feed-forward joint velocities (one per movable joint, zero when omitted).
    #[pyo3(signature = (q_ref, qdot_ref = None))]
    fn set_reference(
        slf: PyRef<'_, Self>,
        q_ref: &Bound<'_, PyAny>,
        qdot_ref: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let q_ref = py_to_vec(q_ref, "Postural reference")?;
        let joints = with_kernel(slf.as_super(), |k: &mut Postural| k.reference().len())?;
        let qdot_ref = optional_vec(qdot_ref, "Postural reference velocity")?
            .unwrap_or_else(|| DVector::zeros(joints));
        try_with_kernel(slf.as_super(), |k: &mut Postural| {
            k.set_reference_with_velocity(q_ref.as_slice(), qdot_ref.as_slice())
        })
    }
}

/// `CoM(model, variable=None, name=None)`: the centre of mass towards a reference (world).
///
/// Rows `J_com qdot ≈ lambda (c_ref − c) + ċ_ref` (3). The CoM is that of every body (MuJoCo's
/// `subtree_com[0]`). A new task holds the current CoM.
#[pyclass(subclass, name = "CoM", module = "wbc.tasks.velocity", extends = PyTask)]
pub struct PyCoM;

py_methods! {
    impl PyCoM;

    new(args: "(model, variable=None, name=None)") {
        let base = model_task(&args, |m, d| Ok(CoM::new(m, d)))?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    kernel CoM in PyTask {
        /// The reference position (3).
        fn get_reference() => reference;
        /// The CoM (3, world) at the last update.
        fn get_actual_position() => actual_position;
        /// `c_ref − c` (3) at the last update.
        fn get_error() => error;
    }

    /// Set the reference position (3, world) and optionally the feed-forward velocity (3).
    #[pyo3(signature = (position, velocity = None))]
    fn set_reference(
        slf: PyRef<'_, Self>,
        position: &Bound<'_, PyAny>,
        velocity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let p = py_to_vector3(position, "CoM reference")?;
        let v = fixed_or_zeros(velocity, "CoM reference velocity")?;
        try_with_kernel(slf.as_super(), |k: &mut CoM| {
            k.set_reference_with_velocity(&p, &v)
        })
    }
}

/// `Gaze(model, frame, axis=(1, 0, 0), variable=None, name=None)`: point `axis` (frame axes) of
/// `frame` at a target point (world).
///
/// Two rows: the sines of the pointing error about two axes perpendicular to `axis` and their
/// Jacobian (`b = −lambda s`); the roll about the axis and the distance stay free. A new task
/// targets the point 1 m along the axis, so it holds the current line of sight.
#[pyclass(subclass, name = "Gaze", module = "wbc.tasks.velocity", extends = PyTask)]
pub struct PyGaze {
    frame: String,
}

py_methods! {
    impl PyGaze;

    new(args: "(model, frame, axis=None, variable=None, name=None)") {
        let model = args.model()?;
        let frame: String = args.get("frame")?;
        let axis = match args.any("axis") {
            Some(a) => py_to_vector3(a, "Gaze axis")?,
            None => Vector3::x(),
        };
        let kernel = {
            let m = model.borrow();
            Gaze::new(&m.model, &m.data, &frame, &axis).map_err(to_py_err)?
        };
        let name = args.name_or(|| format!("Gaze_{frame}"))?;
        let base = new_task(&model, name, kernel, args.opt("variable")?)?;
        Ok(PyClassInitializer::from(base).add_subclass(Self { frame }))
    }

    kernel Gaze in PyTask {
        /// The target point (3, world).
        fn get_reference() => target;
        /// The pointing error `s` (2; zero when the axis points at the target) at the last update.
        fn get_error() => pointing_error;
        /// The unit axis (3, frame axes).
        #[getter]
        fn axis() => axis;
    }

    /// Set the target point (3, world).
    fn set_reference(slf: PyRef<'_, Self>, target: &Bound<'_, PyAny>) -> PyResult<()> {
        let t = py_to_vector3(target, "Gaze target")?;
        try_with_kernel(slf.as_super(), |k: &mut Gaze| k.set_target(&t))
    }

    /// Same as `set_reference`.
    fn set_target(slf: PyRef<'_, Self>, target: &Bound<'_, PyAny>) -> PyResult<()> {
        Self::set_reference(slf, target)
    }

    /// The frame's name.
    #[getter]
    fn frame(&self) -> String {
        self.frame.clone()
    }
}

/// `AngularMomentum(model, variable=None, name=None)`: the centroidal angular
/// momentum (about the CoM, world axes) towards a reference (zero by default).
///
/// Rows: the angular rows of the centroidal momentum matrix, `b = L_ref` (3). The momentum is
/// linear in `qdot`, so `lambda` is not used.
#[pyclass(subclass, name = "AngularMomentum", module = "wbc.tasks.velocity", extends = PyTask)]
pub struct PyAngularMomentum;

py_methods! {
    impl PyAngularMomentum;

    new(args: "(model, variable=None, name=None)") {
        let base = model_task(&args, |m, _| Ok(AngularMomentum::new(m)))?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    kernel AngularMomentum in PyTask {
        /// The reference angular momentum (3).
        fn get_reference() => reference;
    }

    /// Set the reference angular momentum (3, world axes, about the CoM).
    fn set_reference(slf: PyRef<'_, Self>, momentum: &Bound<'_, PyAny>) -> PyResult<()> {
        let l = py_to_vector3(momentum, "AngularMomentum reference")?;
        try_with_kernel(slf.as_super(), |k: &mut AngularMomentum| {
            k.set_reference(&l)
        })
    }
}

/// `MinimumEffort(model, variable=None, name=None)`: the joints down the gradient of
/// the gravity effort `E(q) = Σ_j (g_j(q) / τmax_j)²`.
///
/// One row per movable joint, `qdot_j ≈ −lambda ∂E/∂q_j` (gradient by central differences,
/// `2 nj` gravity evaluations per update).
#[pyclass(subclass, name = "MinimumEffort", module = "wbc.tasks.velocity", extends = PyTask)]
pub struct PyMinimumEffort;

py_methods! {
    impl PyMinimumEffort;

    new(args: "(model, variable=None, name=None)") {
        let base = model_task(&args, |m, _| MinimumEffort::new(m))?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    kernel MinimumEffort in PyTask {
        /// The effort `E` at the last update.
        fn get_effort() => last_effort;
        /// `∂E/∂q` (nv, zero on a floating base) at the last update.
        fn get_gradient() => gradient;
    }
}

/// `Manipulability(model, frame, variable=None, name=None)`: the joints up the
/// gradient of Yoshikawa's manipulability `w = sqrt(det(J Jᵀ))` of `frame`.
///
/// One row per movable joint, `qdot_j ≈ lambda ∂w/∂q_j` (gradient by central differences).
#[pyclass(subclass, name = "Manipulability", module = "wbc.tasks.velocity", extends = PyTask)]
pub struct PyManipulability {
    frame: String,
}

py_methods! {
    impl PyManipulability;

    new(args: "(model, frame, variable=None, name=None)") {
        let model = args.model()?;
        let frame: String = args.get("frame")?;
        let kernel = Manipulability::new(&model.borrow().model, &frame).map_err(to_py_err)?;
        let base = new_task(&model, args.name()?, kernel, args.opt("variable")?)?;
        Ok(PyClassInitializer::from(base).add_subclass(Self { frame }))
    }

    kernel Manipulability in PyTask {
        /// The manipulability `w` at the last update.
        fn get_manipulability() => last_manipulability;
        /// `∂w/∂q` (nv, zero on a floating base) at the last update.
        fn get_gradient() => gradient;
    }

    /// The frame's name.
    #[getter]
    fn frame(&self) -> String {
        self.frame.clone()
    }
}

/// The submodule `wbc._wbc.tasks_velocity`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let sub = PyModule::new(m.py(), "tasks_velocity")?;
    sub.add_class::<PyCartesian>()?;
    sub.add_class::<PyPostural>()?;
    sub.add_class::<PyCoM>()?;
    sub.add_class::<PyGaze>()?;
    sub.add_class::<PyAngularMomentum>()?;
    sub.add_class::<PyMinimumEffort>()?;
    sub.add_class::<PyManipulability>()?;
    m.add_submodule(&sub)
}
