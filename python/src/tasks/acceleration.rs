//! `wbc.tasks.acceleration`: the acceleration-level tasks (`x = qddot`, or any affine variable
//! of size `nv` holding `qddot`) as subclasses of `wbc.Task`, and `wbc.computed_torque`.
//!
//! Every task keeps the `wbc.Model` object it was built on, so that `stack.update()` re-reads
//! the state of the user's last `model.set_state(q, v)`. A new task is updated once at
//! construction (its rows are readable at once) and holds the current state with zero
//! reference velocity and acceleration. Gains: `Kp = 100 s⁻²` and `Kd = 2 √Kp` (critically
//! damped) by default; `Kd` keeps following `Kp` until it is set itself.

use nalgebra::Vector6;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use wbc::tasks::acceleration::{
    computed_torque as torque_of, AngularMomentum, Cartesian, CoM, Contact, Gains, Postural,
};

use crate::contact::contact_point;
use crate::convert::{
    check_finite, fixed_or_zeros, mat_to_py, py_to_mat, py_to_pose, py_to_vec, py_to_vector3,
    vec_to_py, vector_or_zeros,
};
use crate::errors::{internal_error, to_py_err};
use crate::model::PyModel;
use crate::tasks::{
    cartesian_task, model_task, new_task, task_kernel as with_kernel,
    try_task_kernel as try_with_kernel, PyTask,
};

/// Set `Kp` from a scalar, a diagonal (1-D) or a full matrix (2-D).
fn set_gain(gains: &mut Gains, value: &Bound<'_, PyAny>, kp: bool, what: &str) -> PyResult<()> {
    let result = if let Ok(s) = value.extract::<f64>() {
        if kp {
            gains.set_kp(s)
        } else {
            gains.set_kd(s)
        }
    } else if let Ok(d) = py_to_vec(value, what) {
        if kp {
            gains.set_kp_diagonal(d.as_slice())
        } else {
            gains.set_kd_diagonal(d.as_slice())
        }
    } else {
        let m = py_to_mat(value, what)?;
        if kp {
            gains.set_kp_matrix(&m)
        } else {
            gains.set_kd_matrix(&m)
        }
    };
    result.map_err(to_py_err)
}

/// Which kernel an [`PyAccelerationTask`] holds (to reach its [`Gains`]).
#[derive(Clone, Copy)]
enum GainsOf {
    Cartesian,
    Postural,
    CoM,
    AngularMomentum,
    Contact,
}

/// Base class of the acceleration tasks: the PD gains `Kp`, `Kd` they all have.
#[pyclass(name = "AccelerationTask", module = "wbc.tasks.acceleration", extends = PyTask, subclass)]
pub struct PyAccelerationTask {
    kind: GainsOf,
}

impl PyAccelerationTask {
    /// Run `f` on the task's gains.
    fn with_gains<R>(slf: &PyRef<'_, Self>, f: impl FnOnce(&mut Gains) -> R) -> PyResult<R> {
        let task = slf.as_super();
        match slf.kind {
            GainsOf::Cartesian => with_kernel(task, |k: &mut Cartesian| f(k.gains_mut())),
            GainsOf::Postural => with_kernel(task, |k: &mut Postural| f(k.gains_mut())),
            GainsOf::CoM => with_kernel(task, |k: &mut CoM| f(k.gains_mut())),
            GainsOf::AngularMomentum => {
                with_kernel(task, |k: &mut AngularMomentum| f(k.gains_mut()))
            }
            GainsOf::Contact => with_kernel(task, |k: &mut Contact| f(k.gains_mut())),
        }
    }

    /// The initializer of a subclass: task `base` holding a `kind` kernel.
    fn init(base: PyTask, kind: GainsOf) -> PyClassInitializer<Self> {
        PyClassInitializer::from(base).add_subclass(Self { kind })
    }
}

#[pymethods]
impl PyAccelerationTask {
    /// Set the stiffness `Kp` (scalar, diagonal or symmetric PSD matrix). While `Kd` was never
    /// set it follows as `2 √Kp` (critical damping).
    fn set_kp(slf: PyRef<'_, Self>, kp: &Bound<'_, PyAny>) -> PyResult<()> {
        Self::with_gains(&slf, |g| set_gain(g, kp, true, "Kp"))?
    }

    /// Set the damping `Kd` (scalar, diagonal or symmetric PSD matrix); it then stays.
    fn set_kd(slf: PyRef<'_, Self>, kd: &Bound<'_, PyAny>) -> PyResult<()> {
        Self::with_gains(&slf, |g| set_gain(g, kd, false, "Kd"))?
    }

    /// Make `Kd = 2 √Kp` (critical damping) again, and keep it following `Kp`.
    fn set_critical_damping(slf: PyRef<'_, Self>) -> PyResult<()> {
        Self::with_gains(&slf, |g| g.set_critical_damping())
    }

    /// The stiffness matrix `Kp`.
    fn get_kp<'py>(slf: PyRef<'_, Self>, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Self::with_gains(&slf, |g| mat_to_py(py, g.kp()))
    }

    /// The damping matrix `Kd`.
    fn get_kd<'py>(slf: PyRef<'_, Self>, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Self::with_gains(&slf, |g| mat_to_py(py, g.kd()))
    }
}

/// `Cartesian(model, distal_link, base_link="world", variable=None, name=None)`: the 6D pose of
/// `distal_link` relative to `base_link` (or the world) at acceleration level.
///
/// Rows `A qddot ≈ b` with `A` the 6 x nv relative Jacobian (`[linear; angular]`, base-link
/// axes) and `b = a_ref + Kd (v_ref − v) + lambda Kp e − J̇ v`, `e = [p_ref − p; rotation
/// vector of R_ref Rᵀ]`. Use `task % [0, 1, 2]` and `task % [3, 4, 5]` for the position and
/// orientation parts. Poses are `(position[3], rotation[3, 3])` tuples or 4x4 matrices.
#[pyclass(name = "Cartesian", module = "wbc.tasks.acceleration", extends = PyAccelerationTask, subclass)]
pub struct PyCartesian {
    distal: String,
    base: String,
}

cartesian_py_methods! {
    impl PyCartesian;

    new(args: "(model, distal_link, base_link='world', variable=None, name=None)") {
        let (task, distal, base) = cartesian_task(&args, Cartesian::new)?;
        Ok(PyAccelerationTask::init(task, GainsOf::Cartesian).add_subclass(Self { distal, base }))
    }

    kernel Cartesian in PyTask {
        /// The twist `[v; ω]` (6) of the distal link relative to the base at the last update.
        fn get_actual_twist() => actual_twist;
    }

    /// Set the reference pose and optionally the reference twist `[v; ω]` and acceleration
    /// `[a; α]` (6 each, base-link axes; zero when omitted).
    #[pyo3(signature = (pose, twist = None, acceleration = None))]
    fn set_reference(
        slf: PyRef<'_, Self>,
        pose: &Bound<'_, PyAny>,
        twist: Option<&Bound<'_, PyAny>>,
        acceleration: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let pose = py_to_pose(pose, "Cartesian reference")?;
        let twist: Vector6<f64> = fixed_or_zeros(twist, "Cartesian reference twist")?;
        let acc: Vector6<f64> = fixed_or_zeros(acceleration, "Cartesian reference acceleration")?;
        try_with_kernel(slf.as_super().as_super(), |k: &mut Cartesian| {
            k.set_reference(&pose, &twist, &acc)
        })
    }

    /// Move only the reference position (3, base-link axes), keeping its orientation, with
    /// zero reference twist and acceleration.
    fn set_position_reference(slf: PyRef<'_, Self>, position: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = py_to_vector3(position, "Cartesian reference position")?;
        try_with_kernel(slf.as_super().as_super(), |k: &mut Cartesian| {
            let mut pose = *k.reference();
            pose.translation.vector = p;
            k.set_pose_reference(&pose)
        })
    }
}

/// `Postural(model, variable=None, name=None)`: every movable joint towards a reference
/// at acceleration level, `qddot_j ≈ qdd_ref + Kd (qd_ref − qd) + lambda Kp (q_ref − q)`.
#[pyclass(name = "Postural", module = "wbc.tasks.acceleration", extends = PyAccelerationTask, subclass)]
pub struct PyPostural {
    joints: usize,
}

py_methods! {
    impl PyPostural;

    new(args: "(model, variable=None, name=None)") {
        let base = model_task(&args, Postural::new)?;
        let joints = with_kernel(&base, |k: &mut Postural| k.reference().len())?;
        Ok(PyAccelerationTask::init(base, GainsOf::Postural).add_subclass(Self { joints }))
    }

    kernel Postural in PyTask {
        /// The reference joint positions.
        fn get_reference() => reference;
        /// `q_ref − q` on the movable joints at the last update.
        fn get_error() => error;
    }

    /// Set the reference joint positions (one per movable joint, or a whole configuration of
    /// size nq) and optionally velocities and accelerations (one per movable joint).
    #[pyo3(signature = (q, qd = None, qdd = None))]
    fn set_reference(
        slf: PyRef<'_, Self>,
        q: &Bound<'_, PyAny>,
        qd: Option<&Bound<'_, PyAny>>,
        qdd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let q = py_to_vec(q, "Postural reference")?;
        let qd = vector_or_zeros(qd, "Postural reference velocity", slf.joints)?;
        let qdd = vector_or_zeros(qdd, "Postural reference acceleration", slf.joints)?;
        try_with_kernel(slf.as_super().as_super(), |k: &mut Postural| {
            k.set_reference(q.as_slice(), qd.as_slice(), qdd.as_slice())
        })
    }
}

/// `CoM(model, variable=None, name=None)`: the centre of mass (world) at acceleration level,
/// `J_com qddot ≈ a_ref + Kd (v_ref − v) + lambda Kp (c_ref − c) − J̇ v`.
#[pyclass(name = "CoM", module = "wbc.tasks.acceleration", extends = PyAccelerationTask, subclass)]
pub struct PyCoM;

py_methods! {
    impl PyCoM;

    new(args: "(model, variable=None, name=None)") {
        let base = model_task(&args, CoM::new)?;
        Ok(PyAccelerationTask::init(base, GainsOf::CoM).add_subclass(Self))
    }

    kernel CoM in PyTask {
        /// The reference position.
        fn get_reference() => reference;
        /// `c_ref − c` (3) at the last update.
        fn get_error() => error;
    }

    /// Set the reference position (3, world) and optionally velocity and acceleration (3 each).
    #[pyo3(signature = (position, velocity = None, acceleration = None))]
    fn set_reference(
        slf: PyRef<'_, Self>,
        position: &Bound<'_, PyAny>,
        velocity: Option<&Bound<'_, PyAny>>,
        acceleration: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let p = py_to_vector3(position, "CoM reference")?;
        let v = fixed_or_zeros(velocity, "CoM reference velocity")?;
        let a = fixed_or_zeros(acceleration, "CoM reference acceleration")?;
        try_with_kernel(slf.as_super().as_super(), |k: &mut CoM| {
            k.set_reference(&p, &v, &a)
        })
    }
}

/// `AngularMomentum(model, variable=None, name=None)`: the centroidal angular
/// momentum `L` (world axes, about the CoM) at acceleration level,
/// `A_ang qddot ≈ L̇_ref + Kd (L_ref − L) − Ȧ_ang v`.
///
/// The momentum is a velocity-level quantity: only the damping `Kd` is used (default 10 1/s;
/// set it with `set_kd`); a new task tracks zero angular momentum.
#[pyclass(name = "AngularMomentum", module = "wbc.tasks.acceleration", extends = PyAccelerationTask, subclass)]
pub struct PyAngularMomentum;

py_methods! {
    impl PyAngularMomentum;

    new(args: "(model, variable=None, name=None)") {
        let base = model_task(&args, |m, _| AngularMomentum::new(m))?;
        Ok(PyAccelerationTask::init(base, GainsOf::AngularMomentum).add_subclass(Self))
    }

    kernel AngularMomentum in PyTask {
        /// The reference angular momentum.
        fn get_reference() => reference;
        /// The angular momentum (3) at the last update.
        fn get_momentum() => actual_momentum;
    }

    /// Set the reference angular momentum (3) and optionally its rate (3, zero if omitted).
    #[pyo3(signature = (momentum, rate = None))]
    fn set_reference(
        slf: PyRef<'_, Self>,
        momentum: &Bound<'_, PyAny>,
        rate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let l = py_to_vector3(momentum, "AngularMomentum reference")?;
        let r = fixed_or_zeros(rate, "AngularMomentum reference rate")?;
        try_with_kernel(slf.as_super().as_super(), |k: &mut AngularMomentum| {
            k.set_reference(&l, &r)
        })
    }
}

/// `Contact(model, frame, variable=None, offset=None, surface=False, name=None)`: a contact that
/// does not accelerate, `J_c qddot + J̇_c v = 0` (world axes).
///
/// A point contact (default) has 3 rows, the linear acceleration of the point at `offset`
/// (frame axes) from the frame's origin; `surface=True` gives 6 rows `[linear; angular]` (a
/// foot sole held flat). Gains are zero by default; `Kd` damps a contact velocity and `Kp`
/// pulls the contact back to the pose it had at construction (or at `reset_reference()`).
#[pyclass(name = "Contact", module = "wbc.tasks.acceleration", extends = PyAccelerationTask, subclass)]
pub struct PyContact {
    frame: String,
}

py_methods! {
    impl PyContact;

    new(args: "(model, frame, variable=None, offset=None, surface=False, name=None)") {
        let model = args.model()?;
        let frame: String = args.get("frame")?;
        let kernel = {
            let m = model.borrow();
            let surface = args.or("surface", false)?;
            let point = contact_point(&m.model, &frame, args.any("offset"), surface)?;
            Contact::new(&m.model, &m.data, point).map_err(to_py_err)?
        };
        let name = args.name_or(|| format!("Contact_{frame}"))?;
        let base = new_task(&model, name, kernel, args.opt("variable")?)?;
        Ok(PyAccelerationTask::init(base, GainsOf::Contact).add_subclass(Self { frame }))
    }

    kernel Contact in PyTask {
        /// The contact's velocity `J_c v` (3 or 6) at the last update.
        fn get_velocity() => velocity;
    }

    /// Hold the contact's pose at the model's current state (the reference of `Kp`).
    fn reset_reference(slf: PyRef<'_, Self>, py: Python<'_>) -> PyResult<()> {
        let task = slf.as_super().as_super();
        let model = task
            .model
            .as_ref()
            .ok_or_else(|| internal_error("the task has no model"))?
            .clone_ref(py);
        let guard = model.bind(py).borrow();
        with_kernel(task, |k: &mut Contact| k.reset_reference(&guard.data))
    }

    /// The frame's name.
    #[getter]
    fn frame(&self) -> String {
        self.frame.clone()
    }
}

/// `computed_torque(model, qddot)`: the torques of the movable joints (`joint_names` order)
/// that realise the acceleration `qddot` (nv) at the model's state: the joint rows of
/// `M(q) qddot + h(q, v)`, armature included (the floating-base rows are left out). With
/// contact forces in `x`, use `DynamicFeasibility.computed_torque(x)` (it subtracts `Jᵢᵀ fᵢ`).
#[pyfunction]
fn computed_torque<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyModel>,
    qddot: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let qddot = py_to_vec(qddot, "qddot")?;
    check_finite("qddot", qddot.as_slice())?;
    let mut guard = model.borrow_mut();
    let PyModel { model, data } = &mut *guard;
    let tau = torque_of(model, data, qddot.as_slice()).map_err(to_py_err)?;
    Ok(vec_to_py(py, &tau))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let sub = PyModule::new(m.py(), "tasks_acceleration")?;
    sub.add_class::<PyAccelerationTask>()?;
    sub.add_class::<PyCartesian>()?;
    sub.add_class::<PyPostural>()?;
    sub.add_class::<PyCoM>()?;
    sub.add_class::<PyAngularMomentum>()?;
    sub.add_class::<PyContact>()?;
    m.add_submodule(&sub)?;
    m.add_function(wrap_pyfunction!(computed_torque, m)?)?;
    Ok(())
}
