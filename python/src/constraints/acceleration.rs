//! `wbc.constraints.acceleration`: the acceleration-level constraints (`x = qddot`, or any
//! affine variable holding `qddot`) as subclasses of `wbc.Constraint`.
//!
//! Discrete-time limits are written for MuJoCo's semi-implicit Euler integrator (`v⁺ = v +
//! dt qddot`, `q⁺ = q + dt v⁺`) with the control period `dt`. Like the tasks, every constraint
//! keeps its `wbc.Model` object and is updated once at construction.

use std::collections::HashMap;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use wbc::constraints::acceleration::{
    dynamic_feasibility, AccelerationDamper, Capsule, CollisionAvoidance, DynamicFeasibility,
    JointLimits, Obstacle, TorqueLimits, VelocityLimits,
};

use crate::constraints::{
    constraint_kernel as with_kernel, model_of, new_constraint,
    try_constraint_kernel as try_with_kernel, updated_leaf, PyConstraint,
};
use crate::contact::contact_forces;
use crate::convert::{optional_vec, py_to_pose, py_to_vec, py_to_vector3, vec_to_py};
use crate::errors::{to_py_err, DimensionError, InvalidArgumentError};
use crate::model::PyModel;
use crate::variables::PyAffineHelper;

/// `JointLimits(model, dt, variable=None, q_min=None, q_max=None, a_max=None,
/// name=None)`: joint position limits as viability bounds on the joint accelerations (Del
/// Prete, RA-L 2018), for MuJoCo's semi-implicit Euler with step `dt`.
///
/// The bounds keep the next position within the limits, the next velocity within the URDF
/// velocity limits, and the joint able to stop before either limit with the deceleration
/// `a_max`; they never cross for a viable state. `a_max` defaults to `0.5 τ_max / M_jj` at the
/// model's current state; `q_min` / `q_max` default to the URDF limits.
#[pyclass(name = "JointLimits", module = "wbc.constraints.acceleration", extends = PyConstraint, subclass)]
pub struct PyJointLimits;

py_methods! {
    impl PyJointLimits;

    new(args: "(model, dt, variable=None, q_min=None, q_max=None, a_max=None, name=None)") {
        let model = args.model()?;
        let dt: f64 = args.get("dt")?;
        let mut kernel = {
            let mut guard = model.borrow_mut();
            let PyModel { model, data } = &mut *guard;
            JointLimits::new(model, data, dt).map_err(to_py_err)?
        };
        let lo =
            optional_vec(args.any("q_min"), "q_min")?.unwrap_or_else(|| kernel.q_min().clone());
        let hi =
            optional_vec(args.any("q_max"), "q_max")?.unwrap_or_else(|| kernel.q_max().clone());
        kernel
            .set_limits(lo.as_slice(), hi.as_slice())
            .map_err(to_py_err)?;
        if let Some(a) = optional_vec(args.any("a_max"), "a_max")? {
            kernel
                .set_acceleration_limits(a.as_slice())
                .map_err(to_py_err)?;
        }
        let base = new_constraint(&model, args.name()?, kernel, args.opt("variable")?)?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    kernel JointLimits in PyConstraint {
        /// The maximum decelerations `a_max`.
        #[getter]
        fn a_max() => a_max;
        /// The lower position limits.
        #[getter]
        fn q_min() => q_min;
        /// The upper position limits.
        #[getter]
        fn q_max() => q_max;
    }

    /// Replace the position limits (one per movable joint; ±inf for none).
    fn set_limits(
        slf: PyRef<'_, Self>,
        q_min: &Bound<'_, PyAny>,
        q_max: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let (lo, hi) = (py_to_vec(q_min, "q_min")?, py_to_vec(q_max, "q_max")?);
        try_with_kernel(slf.as_super(), |k: &mut JointLimits| {
            k.set_limits(lo.as_slice(), hi.as_slice())
        })
    }

    /// Replace the velocity limits (one per movable joint, each >= 0).
    fn set_velocity_limits(slf: PyRef<'_, Self>, v_max: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = py_to_vec(v_max, "v_max")?;
        try_with_kernel(slf.as_super(), |k: &mut JointLimits| {
            k.set_velocity_limits(v.as_slice())
        })
    }

    /// Replace the maximum decelerations (one per movable joint, each > 0, inf for none).
    fn set_acceleration_limits(slf: PyRef<'_, Self>, a_max: &Bound<'_, PyAny>) -> PyResult<()> {
        let a = py_to_vec(a_max, "a_max")?;
        try_with_kernel(slf.as_super(), |k: &mut JointLimits| {
            k.set_acceleration_limits(a.as_slice())
        })
    }

    /// Whether joint `j` at `(q, v)` is viable (within its velocity limit and able to stop
    /// before both position limits).
    fn is_viable(slf: PyRef<'_, Self>, j: usize, q: f64, v: f64) -> PyResult<bool> {
        with_kernel(slf.as_super(), |k: &mut JointLimits| {
            (j < k.q_min().len()).then(|| k.is_viable(j, q, v))
        })?
        .ok_or_else(|| DimensionError::new_err(format!("joint index {j} out of range")))
    }
}

/// `VelocityLimits(model, dt, variable=None, v_max=None, name=None)`:
/// `−v_max ≤ v + dt qddot ≤ v_max` on every movable joint (URDF limits by default).
#[pyclass(name = "VelocityLimits", module = "wbc.constraints.acceleration", extends = PyConstraint, subclass)]
pub struct PyVelocityLimits;

py_methods! {
    impl PyVelocityLimits;

    new(args: "(model, dt, variable=None, v_max=None, name=None)") {
        let model = args.model()?;
        let dt: f64 = args.get("dt")?;
        let mut kernel = VelocityLimits::new(&model.borrow().model, dt).map_err(to_py_err)?;
        if let Some(v) = optional_vec(args.any("v_max"), "v_max")? {
            kernel.set_limits(v.as_slice()).map_err(to_py_err)?;
        }
        let base = new_constraint(&model, args.name()?, kernel, args.opt("variable")?)?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    kernel VelocityLimits in PyConstraint {
        /// The limits.
        #[getter]
        fn v_max() => v_max;
    }

    /// Replace the limits (one per movable joint, each >= 0).
    fn set_limits(slf: PyRef<'_, Self>, v_max: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = py_to_vec(v_max, "v_max")?;
        try_with_kernel(slf.as_super(), |k: &mut VelocityLimits| {
            k.set_limits(v.as_slice())
        })
    }
}

/// `TorqueLimits(model, variable=None, tau_max=None, contacts=None, forces=None,
/// name=None)`: `|M qddot + h − Σ Jᵢᵀ fᵢ| ≤ τ_max` on the movable joints (URDF effort limits
/// by default; on a floating base the six base rows are left to `DynamicFeasibility`).
///
/// Without contacts the variable is `qddot` (nv). With `forces` (a list of force variables,
/// e.g. from an `OptvarHelper`), `variable` is `qddot` and `contacts` lists, per force, its
/// frame or `(frame, offset[3])` (a 3-entry variable is a point force at that point, a
/// 6-entry one a wrench about it; world axes). Without `forces`, `contacts` lists `(frame,
/// dim)` pairs at the frames' origins and `variable` is the whole `[qddot; f₁; …]`.
#[pyclass(name = "TorqueLimits", module = "wbc.constraints.acceleration", extends = PyConstraint, subclass)]
pub struct PyTorqueLimits;

py_methods! {
    impl PyTorqueLimits;

    new(args: "(model, variable=None, tau_max=None, contacts=None, forces=None, name=None)") {
        let model = args.model()?;
        let name = args.name()?;
        let variable: Option<PyAffineHelper> = args.opt("variable")?;
        let contacts: Vec<Bound<'_, PyAny>> = args.opt("contacts")?.unwrap_or_default();
        let forces: Option<Vec<PyAffineHelper>> = args.opt("forces")?;
        if !contacts.is_empty() && variable.is_none() {
            return Err(InvalidArgumentError::new_err(
                "TorqueLimits with contacts needs the variable (qddot with forces=..., else \
                 [qddot; forces...])",
            ));
        }
        let tau_max = optional_vec(args.any("tau_max"), "tau_max")?;
        let set = |k: &mut TorqueLimits| match &tau_max {
            Some(t) => k.set_limits(t.as_slice()),
            None => Ok(()),
        };
        let base = match (forces, variable) {
            (Some(forces), Some(qddot)) => {
                let mut c = {
                    let m = model.borrow();
                    let pairs = contact_forces(&m.model, &forces, &contacts)?;
                    TorqueLimits::constraint_at(&name, &m.model, &qddot.inner, &pairs)
                        .map_err(to_py_err)?
                };
                if let Some(k) = c.kernel_as::<TorqueLimits>() {
                    set(k).map_err(to_py_err)?;
                }
                updated_leaf(&model, c)?
            }
            (_, variable) => {
                let pairs: Vec<(String, usize)> = contacts
                    .iter()
                    .map(|c| c.extract::<(String, usize)>())
                    .collect::<PyResult<_>>()
                    .map_err(|_| {
                        InvalidArgumentError::new_err(
                            "without forces=..., contacts are (frame, dim) pairs",
                        )
                    })?;
                let refs: Vec<(&str, usize)> =
                    pairs.iter().map(|(f, d)| (f.as_str(), *d)).collect();
                let mut kernel =
                    TorqueLimits::with_contacts(&model.borrow().model, &refs).map_err(to_py_err)?;
                set(&mut kernel).map_err(to_py_err)?;
                new_constraint(&model, name, kernel, variable)?
            }
        };
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    kernel TorqueLimits in PyConstraint {
        /// The effort limits.
        #[getter]
        fn tau_max() => tau_max;
    }

    /// Replace the effort limits (one per movable joint, each >= 0).
    fn set_limits(slf: PyRef<'_, Self>, tau_max: &Bound<'_, PyAny>) -> PyResult<()> {
        let t = py_to_vec(tau_max, "tau_max")?;
        try_with_kernel(slf.as_super(), |k: &mut TorqueLimits| {
            k.set_limits(t.as_slice())
        })
    }
}

/// `DynamicFeasibility(model, qddot, forces, contacts, name=None)`: the six floating-base rows of
/// `M qddot + h = Sᵀτ + Σ Jᵢᵀ fᵢ` as equalities (no motor acts on the base: only the contact
/// forces can accelerate it). Use it as a constraint: `stack << dynamics`.
///
/// `qddot` and `forces` are variables of `x` (e.g. `OptvarHelper.get_variable`); `contacts`
/// gives, per force, its frame or `(frame, offset[3])` (offset in the frame's axes): a 3-entry
/// variable is a point force at that point, a 6-entry one a wrench `[f; τ]` about it, world
/// axes. `computed_torque(x)` returns the joint torques that realise a solution `x`.
#[pyclass(name = "DynamicFeasibility", module = "wbc.constraints.acceleration", extends = PyConstraint, subclass)]
pub struct PyDynamicFeasibility;

py_methods! {
    impl PyDynamicFeasibility;

    new(args: "(model, qddot, forces, contacts, name=None)") {
        let model = args.model()?;
        let qddot: PyAffineHelper = args.get("qddot")?;
        let forces: Vec<PyAffineHelper> = args.get("forces")?;
        let contacts: Vec<Bound<'_, PyAny>> = args.get("contacts")?;
        let c = {
            let m = model.borrow();
            let pairs = contact_forces(&m.model, &forces, &contacts)?;
            DynamicFeasibility::constraint(&args.name()?, &m.model, &qddot.inner, &pairs)
                .map_err(to_py_err)?
        };
        Ok(PyClassInitializer::from(updated_leaf(&model, c)?).add_subclass(Self))
    }

    /// The joint torques (`joint_names` order) realising the solution `x` at the model's
    /// state: the joint rows of `M qddot + h − Σ Jᵢᵀ fᵢ`.
    fn computed_torque<'py>(
        slf: PyRef<'_, Self>,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = py_to_vec(x, "x")?;
        let tau = Self::with_model(&slf, py, |c, model, data| {
            dynamic_feasibility::computed_torque(c, model, data, &x)
        })?;
        Ok(vec_to_py(py, &tau))
    }

    /// The base rows `(M qddot + h − Σ Jᵢᵀ fᵢ)[0:6]` at the solution `x` (zero when feasible).
    fn residual<'py>(
        slf: PyRef<'_, Self>,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = py_to_vec(x, "x")?;
        let r = Self::with_model(&slf, py, |c, model, data| {
            let y = c.variable().value(&x)?;
            match c.kernel_as::<DynamicFeasibility>() {
                Some(k) => k.residual(model, data, y.as_slice()),
                None => Err(wbc::WbcError::InvalidArgument(
                    "not DynamicFeasibility".into(),
                )),
            }
        })?;
        Ok(vec_to_py(py, &r))
    }
}

impl PyDynamicFeasibility {
    /// Run `f` on the constraint with the robot of its model.
    fn with_model<R>(
        slf: &PyRef<'_, Self>,
        py: Python<'_>,
        f: impl FnOnce(
            &mut wbc::constraints::Constraint,
            &wbc::model::Model,
            &mut wbc::model::Data,
        ) -> Result<R, wbc::WbcError>,
    ) -> PyResult<R> {
        let base = slf.as_super();
        let model = model_of(py, base)?;
        let mut guard = model.borrow_mut();
        let PyModel { model, data } = &mut *guard;
        base.inner
            .with_leaf(|c| f(c, model, data))
            .map_err(to_py_err)?
            .map_err(to_py_err)
    }
}

/// An obstacle from its Python description: `("sphere", center, radius)`,
/// `("capsule", p0, p1, radius)` or `("box", position, rotation[3, 3], half_extents)` (world).
fn obstacle_from_py(spec: &Bound<'_, PyAny>, what: &str) -> PyResult<Obstacle> {
    let items = spec.cast::<PyTuple>().map_err(|_| {
        InvalidArgumentError::new_err(format!(
            "{what} must be a tuple ('sphere', center, radius), ('capsule', p0, p1, radius) or \
             ('box', position, rotation, half_extents)"
        ))
    })?;
    let kind: String = items.get_item(0)?.extract()?;
    let n = items.len();
    let arity = |expected: usize| -> PyResult<()> {
        if n == expected {
            Ok(())
        } else {
            Err(InvalidArgumentError::new_err(format!(
                "{what}: a {kind} takes {} values, got {}",
                expected - 1,
                n - 1
            )))
        }
    };
    match kind.as_str() {
        "sphere" => {
            arity(3)?;
            Ok(Obstacle::sphere(
                py_to_vector3(&items.get_item(1)?, &format!("{what} center"))?,
                items.get_item(2)?.extract()?,
            ))
        }
        "capsule" => {
            arity(4)?;
            Ok(Obstacle::capsule(
                py_to_vector3(&items.get_item(1)?, &format!("{what} p0"))?,
                py_to_vector3(&items.get_item(2)?, &format!("{what} p1"))?,
                items.get_item(3)?.extract()?,
            ))
        }
        "box" => {
            arity(4)?;
            let placement = PyTuple::new(spec.py(), [items.get_item(1)?, items.get_item(2)?])?;
            let pose = py_to_pose(placement.as_any(), &format!("{what} pose"))?;
            Ok(Obstacle::cuboid(
                pose,
                py_to_vector3(&items.get_item(3)?, &format!("{what} half extents"))?,
            ))
        }
        other => Err(InvalidArgumentError::new_err(format!(
            "{what}: unknown obstacle kind {other:?} (expected 'sphere', 'capsule' or 'box')"
        ))),
    }
}

/// A link capsule from Python: `(name, link, p0[3], p1[3], radius)`.
type LinkCapsule<'py> = (String, String, Bound<'py, PyAny>, Bound<'py, PyAny>, f64);

/// `CollisionAvoidance(model, dt, link_capsules, obstacles, pairs, influence_distance=0.1,
/// safety_distance=0.01, kp=100.0, kd=None, variable=None, name=None)`: link
/// capsules kept apart from each other and from obstacles by a second-order damper.
///
/// One row per pair, `d̈ ≥ max(−Kd ḋ − Kp (d − d_s), (d_s − d − dt ḋ) / dt²)` while the pair's
/// distance `d` is below the influence distance (an inactive row otherwise); `Kd` defaults to
/// `2 √Kp`. The pairs fix the number of rows, so everything is given at construction:
/// `link_capsules` is a list of `(name, link, p0[3], p1[3], radius)` (segment in the link's
/// axes), `obstacles` a dict `name -> ("sphere", center, radius) | ("capsule", p0, p1, radius)
/// | ("box", position, rotation, half_extents)` (world), `pairs` a list of `(capsule, capsule
/// or obstacle)` names. Obstacles can be moved or re-shaped afterwards with `set_obstacle`.
#[pyclass(name = "CollisionAvoidance", module = "wbc.constraints.acceleration", extends = PyConstraint, subclass)]
pub struct PyCollisionAvoidance;

py_methods! {
    impl PyCollisionAvoidance;

    new(args: "(model, dt, link_capsules, obstacles, pairs, influence_distance=0.1, safety_distance=0.01, kp=100.0, kd=None, variable=None, name=None)") {
        let model = args.model()?;
        let link_capsules: Vec<LinkCapsule<'_>> = args.get("link_capsules")?;
        let obstacles: Vec<(String, Bound<'_, PyAny>)> = args.get("obstacles")?;
        let pairs: Vec<(String, String)> = args.get("pairs")?;
        let kp: f64 = args.or("kp", 100.0)?;
        let params = AccelerationDamper {
            influence_distance: args.or("influence_distance", 0.1)?,
            safety_distance: args.or("safety_distance", 0.01)?,
            kp,
            kd: args.or("kd", 2.0 * kp.max(0.0).sqrt())?,
            dt: args.get("dt")?,
        };
        let kernel = {
            let m = model.borrow();
            let mut k = CollisionAvoidance::new(&m.model, params).map_err(to_py_err)?;
            for (capsule, link, p0, p1, radius) in &link_capsules {
                let what = format!("link capsule '{capsule}'");
                let c = Capsule {
                    p0: py_to_vector3(p0, &format!("{what} p0"))?,
                    p1: py_to_vector3(p1, &format!("{what} p1"))?,
                    radius: *radius,
                };
                k.add_link_capsule(&m.model, capsule, link, c)
                    .map_err(to_py_err)?;
            }
            for (obstacle, spec) in &obstacles {
                let o = obstacle_from_py(spec, &format!("obstacle '{obstacle}'"))?;
                k.add_obstacle(obstacle, o).map_err(to_py_err)?;
            }
            for (a, b) in &pairs {
                k.add_pair(a, b).map_err(to_py_err)?;
            }
            k
        };
        let base = new_constraint(&model, args.name()?, kernel, args.opt("variable")?)?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    kernel CollisionAvoidance in PyConstraint {
        /// The pairs `(a, b)` in row order.
        #[getter]
        fn pairs() => pairs;
        /// The signed distance of every pair at the last update (row order).
        fn distances() => distances;
    }

    /// Replace the obstacle `name` (same description as at construction); the rows stay.
    fn set_obstacle(slf: PyRef<'_, Self>, name: &str, obstacle: &Bound<'_, PyAny>) -> PyResult<()> {
        let o = obstacle_from_py(obstacle, &format!("obstacle '{name}'"))?;
        try_with_kernel(slf.as_super(), |k: &mut CollisionAvoidance| {
            k.set_obstacle(name, o)
        })
    }

    /// The damper parameters as a dict.
    #[getter]
    fn parameters(slf: PyRef<'_, Self>) -> PyResult<HashMap<&'static str, f64>> {
        with_kernel(slf.as_super(), |k: &mut CollisionAvoidance| {
            let p = k.parameters();
            HashMap::from([
                ("influence_distance", p.influence_distance),
                ("safety_distance", p.safety_distance),
                ("kp", p.kp),
                ("kd", p.kd),
                ("dt", p.dt),
            ])
        })
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let sub = PyModule::new(m.py(), "constraints_acceleration")?;
    sub.add_class::<PyJointLimits>()?;
    sub.add_class::<PyVelocityLimits>()?;
    sub.add_class::<PyTorqueLimits>()?;
    sub.add_class::<PyDynamicFeasibility>()?;
    sub.add_class::<PyCollisionAvoidance>()?;
    m.add_submodule(&sub)?;
    Ok(())
}
