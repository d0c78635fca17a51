//! `wbc.constraints.velocity`: the velocity-level constraints (`x = qdot`, or any affine
//! variable of size `nv` holding `qdot`) as subclasses of `wbc.Constraint`.
//!
//! Like the tasks, every constraint keeps its `wbc.Model` object and is updated once at
//! construction, so its rows are readable at once.

use std::collections::HashMap;

use nalgebra::{DMatrix, DVector, Isometry3};
use numpy::PyArray1;
use pyo3::prelude::*;

use wbc::constraints::velocity::{
    Capsule, CartesianPosition, CollisionAvoidance, DamperParameters, JointLimits, Obstacle,
    VelocityLimits,
};
use wbc::constraints::Constraint;
use wbc::model::{Data, Model};
use wbc::variables::AffineHelper;

use crate::constraints::{
    constraint_kernel as with_kernel, model_of, new_constraint,
    try_constraint_kernel as try_with_kernel, PyConstraint,
};
use crate::convert::{optional_vec, py_to_mat, py_to_pose, py_to_vec, py_to_vector3, vec_to_py};
use crate::errors::{to_py_err, InvalidArgumentError, InvalidParameterError};
use crate::model::PyModel;
use crate::variables::{variable_or_identity, PyAffineHelper};

/// `JointLimits(model, dt, variable=None, q_min=None, q_max=None, name=None)`: joint
/// position limits as bounds on the joint velocities.
///
/// `gain (q_min − q) / dt ≤ qdot ≤ gain (q_max − q) / dt` on every movable joint (gain 1 by
/// default: one step `q + dt qdot` lands at most on the limit). `q_min` / `q_max` (one per
/// movable joint, ±inf for none) default to the URDF limits.
#[pyclass(name = "JointLimits", module = "wbc.constraints.velocity", extends = PyConstraint, subclass)]
pub struct PyJointLimits;

py_methods! {
    impl PyJointLimits;

    new(args: "(model, dt, variable=None, q_min=None, q_max=None, name=None)") {
        let model = args.model()?;
        let dt: f64 = args.get("dt")?;
        let (q_min, q_max) = (args.any("q_min"), args.any("q_max"));
        let kernel = {
            let m = &model.borrow().model;
            let mut k = JointLimits::new(m, dt).map_err(to_py_err)?;
            if q_min.is_some() || q_max.is_some() {
                let lo =
                    optional_vec(q_min, "JointLimits q_min")?.unwrap_or_else(|| m.q_min().clone());
                let hi =
                    optional_vec(q_max, "JointLimits q_max")?.unwrap_or_else(|| m.q_max().clone());
                k.set_limits(lo.as_slice(), hi.as_slice())
                    .map_err(to_py_err)?;
            }
            k
        };
        let base = new_constraint(&model, args.name()?, kernel, args.opt("variable")?)?;
        Ok(PyClassInitializer::from(base).add_subclass(Self))
    }

    kernel JointLimits in PyConstraint {
        /// Set the gain (`0 < gain ≤ 1`; below 1 the joints approach their limits geometrically).
        fn set_gain(gain: f64) => set_gain;
        /// Set the control period `dt` (`> 0`).
        fn set_dt(dt: f64) => set_dt;
        /// The lower limits (one per movable joint).
        #[getter]
        fn q_min() => q_min;
        /// The upper limits (one per movable joint).
        #[getter]
        fn q_max() => q_max;
    }

    /// Replace the limits (one per movable joint, `q_min ≤ q_max`, no NaN; ±inf for none).
    fn set_limits(
        slf: PyRef<'_, Self>,
        q_min: &Bound<'_, PyAny>,
        q_max: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let lo = py_to_vec(q_min, "JointLimits q_min")?;
        let hi = py_to_vec(q_max, "JointLimits q_max")?;
        try_with_kernel(slf.as_super(), |k: &mut JointLimits| {
            k.set_limits(lo.as_slice(), hi.as_slice())
        })
    }
}

/// `VelocityLimits(model, dt=None, variable=None, v_max=None, name=None)`:
/// `−v_max ≤ qdot ≤ v_max` on every movable joint.
///
/// `v_max` is a scalar (every joint) or one value per movable joint (`≥ 0`, inf for none) and
/// defaults to the URDF limits. Here `x = qdot` (not OpenSoT's `dq = qdot dt`), so the bounds
/// do not depend on `dt`: it is accepted for OpenSoT's signature, checked (`> 0`) and kept as
/// the attribute `dt`.
#[pyclass(name = "VelocityLimits", module = "wbc.constraints.velocity", extends = PyConstraint, subclass)]
pub struct PyVelocityLimits {
    dt: Option<f64>,
}

/// `v_max` as one value per joint: a scalar is broadcast.
fn v_max_values(v_max: &Bound<'_, PyAny>, joints: usize) -> PyResult<DVector<f64>> {
    match v_max.extract::<f64>() {
        Ok(s) => Ok(DVector::from_element(joints, s)),
        Err(_) => py_to_vec(v_max, "VelocityLimits v_max"),
    }
}

py_methods! {
    impl PyVelocityLimits;

    new(args: "(model, dt=None, variable=None, v_max=None, name=None)") {
        let model = args.model()?;
        let dt: Option<f64> = args.opt("dt")?;
        if let Some(dt) = dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(InvalidParameterError::new_err(format!(
                    "VelocityLimits dt must be finite and > 0, got {dt}"
                )));
            }
        }
        let kernel = {
            let m = &model.borrow().model;
            let mut k = VelocityLimits::new(m);
            if let Some(v) = args.any("v_max") {
                let v = v_max_values(v, m.joint_names().len())?;
                k.set_limits(v.as_slice()).map_err(to_py_err)?;
            }
            k
        };
        let base = new_constraint(&model, args.name()?, kernel, args.opt("variable")?)?;
        Ok(PyClassInitializer::from(base).add_subclass(Self { dt }))
    }

    kernel VelocityLimits in PyConstraint {
        /// Multiply every limit by `factor` (`> 0`, e.g. 0.8 for a margin).
        fn scale_limits(factor: f64) => scale_limits;
        /// The limits (one per movable joint).
        #[getter]
        fn v_max() => v_max;
    }

    /// Replace the limits: a scalar or one value per movable joint (`≥ 0`, inf for none).
    fn set_limits(slf: PyRef<'_, Self>, v_max: &Bound<'_, PyAny>) -> PyResult<()> {
        let joints = with_kernel(slf.as_super(), |k: &mut VelocityLimits| k.v_max().len())?;
        let v = v_max_values(v_max, joints)?;
        try_with_kernel(slf.as_super(), |k: &mut VelocityLimits| {
            k.set_limits(v.as_slice())
        })
    }

    /// The `dt` given at construction (None if none was given); it does not change the bounds.
    #[getter]
    fn dt(&self) -> Option<f64> {
        self.dt
    }
}

/// `CartesianPosition(model, frame, A, b, dt, variable=None, name=None)`: keep
/// the origin of `frame` inside the convex polytope `{p : A p ≤ b}` (world, `A` is k x 3).
///
/// One row per half-space: `A_i J_p qdot ≤ gain (b_i − A_i p) / dt` (the velocity damper of the
/// distance to each plane; gain 1 by default). A point outside is pulled back at that rate.
#[pyclass(
    name = "CartesianPosition",
    module = "wbc.constraints.velocity",
    extends = PyConstraint,
    subclass
)]
pub struct PyCartesianPosition {
    frame: String,
}

py_methods! {
    impl PyCartesianPosition;

    new(args: "(model, frame, a, b, dt, variable=None, name=None)") {
        let model = args.model()?;
        let frame: String = args.get("frame")?;
        let (a, b) = (
            py_to_mat(&args.get::<Bound<'_, PyAny>>("a")?, "CartesianPosition A")?,
            py_to_vec(&args.get::<Bound<'_, PyAny>>("b")?, "CartesianPosition b")?,
        );
        let dt: f64 = args.get("dt")?;
        let kernel =
            CartesianPosition::new(&model.borrow().model, &frame, &a, &b, dt).map_err(to_py_err)?;
        let base = new_constraint(&model, args.name()?, kernel, args.opt("variable")?)?;
        Ok(PyClassInitializer::from(base).add_subclass(Self { frame }))
    }

    kernel CartesianPosition in PyConstraint {
        /// Set the gain (`0 < gain ≤ 1`).
        fn set_gain(gain: f64) => set_gain;
        /// Set the control period `dt` (`> 0`).
        fn set_dt(dt: f64) => set_dt;
    }

    /// Constrain the point at `offset` (3, frame axes) of the frame instead of its origin.
    fn set_offset(slf: PyRef<'_, Self>, offset: &Bound<'_, PyAny>) -> PyResult<()> {
        let o = py_to_vector3(offset, "CartesianPosition offset")?;
        try_with_kernel(slf.as_super(), |k: &mut CartesianPosition| k.set_offset(&o))
    }

    /// Replace the half-spaces (`A` k x 3 and `b` k, as many as before).
    fn set_half_spaces(
        slf: PyRef<'_, Self>,
        a: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let (a, b): (DMatrix<f64>, DVector<f64>) = (
            py_to_mat(a, "CartesianPosition A")?,
            py_to_vec(b, "CartesianPosition b")?,
        );
        try_with_kernel(slf.as_super(), |k: &mut CartesianPosition| {
            k.set_half_spaces(&a, &b)
        })
    }

    /// `b − A p` (k; negative outside a half-space) at the model's current state.
    fn get_slack<'py>(
        slf: PyRef<'_, Self>,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let model = model_of(py, slf.as_super())?;
        let m = model.borrow();
        with_kernel(slf.as_super(), |k: &mut CartesianPosition| {
            vec_to_py(py, &k.slack(&m.data))
        })
    }

    /// The frame's name.
    #[getter]
    fn frame(&self) -> String {
        self.frame.clone()
    }
}

/// `CollisionAvoidance(model, influence_distance=0.1, safety_distance=0.01, gain=1.0,
/// variable=None, name=None)`: link capsules kept apart from each other and
/// from environment obstacles by the velocity damper of Faverjon and Tournassoud.
///
/// One row per pair, `ḋ ≥ −gain (d − d_s) / (d_i − d_s)` while the pair's distance `d` is below
/// the influence distance `d_i` (an inactive row otherwise); `d_s` is the distance the pair
/// converges to at worst. Build it with `add_link_capsule`, `add_sphere` / `add_capsule` /
/// `add_box` (obstacles, world) and `add_pair` (link capsules and obstacles share one
/// namespace). Pairs fix the number of rows, so they must all be added before the constraint
/// goes into a task, a stack or an aggregate; obstacles can be moved (`set_obstacle_pose`) at
/// any time.
#[pyclass(
    name = "CollisionAvoidance",
    module = "wbc.constraints.velocity",
    extends = PyConstraint,
    subclass
)]
pub struct PyCollisionAvoidance {
    name: String,
    variable: AffineHelper,
    params: DamperParameters,
    links: Vec<(String, String, Capsule)>,
    obstacles: Vec<(String, Obstacle)>,
    pairs: Vec<(String, String)>,
}

impl PyCollisionAvoidance {
    /// A constraint holding the recorded capsules, obstacles and `pairs`, updated once.
    fn build(
        &self,
        model: &Model,
        data: &mut Data,
        pairs: &[(String, String)],
    ) -> Result<Constraint, wbc::WbcError> {
        let mut k = CollisionAvoidance::new(model, self.params)?;
        for (name, frame, capsule) in &self.links {
            k.add_link_capsule(model, name, frame, *capsule)?;
        }
        for (name, obstacle) in &self.obstacles {
            k.add_obstacle(name, *obstacle)?;
        }
        for (a, b) in pairs {
            k.add_pair(a, b)?;
        }
        let mut c = Constraint::new(self.name.clone(), Box::new(k), self.variable.clone())?;
        c.update(model, data)?;
        Ok(c)
    }

    fn add_obstacle(mut slf: PyRefMut<'_, Self>, name: &str, obstacle: Obstacle) -> PyResult<()> {
        try_with_kernel(slf.as_super(), |k: &mut CollisionAvoidance| {
            k.add_obstacle(name, obstacle)
        })?;
        slf.obstacles.push((name.into(), obstacle));
        Ok(())
    }
}

/// A capsule from Python arguments (radius `≥ 0`).
fn capsule(
    p0: &Bound<'_, PyAny>,
    p1: &Bound<'_, PyAny>,
    radius: f64,
    what: &str,
) -> PyResult<Capsule> {
    Ok(Capsule {
        p0: py_to_vector3(p0, &format!("{what} p0"))?,
        p1: py_to_vector3(p1, &format!("{what} p1"))?,
        radius,
    })
}

py_methods! {
    impl PyCollisionAvoidance;

    new(args: "(model, influence_distance=0.1, safety_distance=0.01, gain=1.0, variable=None, name=None)") {
        let model = args.model()?;
        let params = DamperParameters {
            influence_distance: args.or("influence_distance", 0.1)?,
            safety_distance: args.or("safety_distance", 0.01)?,
            gain: args.or("gain", 1.0)?,
        };
        let name = args.name()?;
        let nv = model.borrow().model.nv();
        let variable = variable_or_identity(args.opt("variable")?, nv);
        let kernel = CollisionAvoidance::new(&model.borrow().model, params).map_err(to_py_err)?;
        let base = new_constraint(
            &model,
            name.clone(),
            kernel,
            Some(PyAffineHelper {
                inner: variable.clone(),
            }),
        )?;
        Ok(PyClassInitializer::from(base).add_subclass(Self {
            name,
            variable,
            params,
            links: Vec::new(),
            obstacles: Vec::new(),
            pairs: Vec::new(),
        }))
    }

    kernel CollisionAvoidance in PyConstraint {
        /// The signed distance of every pair (row order) at the last update.
        fn get_distances() => distances;
    }

    /// Attach a capsule named `name` to the link `frame`: the segment `p0`–`p1` (3 each, link
    /// axes) swept by a sphere of `radius`.
    fn add_link_capsule(
        mut slf: PyRefMut<'_, Self>,
        py: Python<'_>,
        name: &str,
        frame: &str,
        p0: &Bound<'_, PyAny>,
        p1: &Bound<'_, PyAny>,
        radius: f64,
    ) -> PyResult<()> {
        let c = capsule(p0, p1, radius, &format!("link capsule '{name}'"))?;
        let model = model_of(py, slf.as_super())?;
        {
            let m = model.borrow();
            try_with_kernel(slf.as_super(), |k: &mut CollisionAvoidance| {
                k.add_link_capsule(&m.model, name, frame, c)
            })?;
        }
        slf.links.push((name.into(), frame.into(), c));
        Ok(())
    }

    /// Add a sphere obstacle named `name` at `center` (3, world).
    fn add_sphere(
        slf: PyRefMut<'_, Self>,
        name: &str,
        center: &Bound<'_, PyAny>,
        radius: f64,
    ) -> PyResult<()> {
        let center = py_to_vector3(center, &format!("obstacle '{name}' center"))?;
        Self::add_obstacle(slf, name, Obstacle::sphere(center, radius))
    }

    /// Add a capsule obstacle named `name`: the segment `p0`–`p1` (3 each, world) swept by a
    /// sphere of `radius`.
    fn add_capsule(
        slf: PyRefMut<'_, Self>,
        name: &str,
        p0: &Bound<'_, PyAny>,
        p1: &Bound<'_, PyAny>,
        radius: f64,
    ) -> PyResult<()> {
        let c = capsule(p0, p1, radius, &format!("obstacle '{name}'"))?;
        Self::add_obstacle(slf, name, Obstacle::capsule(c.p0, c.p1, c.radius))
    }

    /// Add a solid box obstacle named `name` at `pose` (a `(position, rotation)` tuple or a 4x4
    /// matrix, world) with half sizes `half_extents` (3) along its axes.
    fn add_box(
        slf: PyRefMut<'_, Self>,
        name: &str,
        pose: &Bound<'_, PyAny>,
        half_extents: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let pose = py_to_pose(pose, &format!("obstacle '{name}' pose"))?;
        let half = py_to_vector3(half_extents, &format!("obstacle '{name}' half extents"))?;
        Self::add_obstacle(slf, name, Obstacle::cuboid(pose, half))
    }

    /// Keep the link capsule `a` away from `b` (a link capsule or an obstacle): one more row.
    /// Raises `WbcError` once the constraint is in a task, a stack or an aggregate.
    fn add_pair(mut slf: PyRefMut<'_, Self>, py: Python<'_>, a: &str, b: &str) -> PyResult<()> {
        if slf.as_super().used {
            return Err(InvalidArgumentError::new_err(format!(
                "CollisionAvoidance '{}': pairs cannot be added once the constraint is in a \
                 task, a stack or an aggregate (its number of rows is fixed); add every pair \
                 first",
                slf.name
            )));
        }
        let mut pairs = slf.pairs.clone();
        pairs.push((a.into(), b.into()));
        let model = model_of(py, slf.as_super())?;
        let rebuilt = {
            let mut guard = model.borrow_mut();
            let PyModel { model, data } = &mut *guard;
            slf.build(model, data, &pairs).map_err(to_py_err)?
        };
        slf.as_super()
            .inner
            .with_leaf(|c| *c = rebuilt)
            .map_err(to_py_err)?;
        slf.pairs = pairs;
        Ok(())
    }

    /// Move the obstacle `name` to `pose` (a `(position, rotation)` tuple or a 4x4 matrix,
    /// world); a sphere's centre and a box's centre are the pose's position, a capsule's
    /// segment moves rigidly with it (its points were given at the identity pose).
    fn set_obstacle_pose(
        mut slf: PyRefMut<'_, Self>,
        name: &str,
        pose: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let pose: Isometry3<f64> = py_to_pose(pose, &format!("obstacle '{name}' pose"))?;
        try_with_kernel(slf.as_super(), |k: &mut CollisionAvoidance| {
            k.set_obstacle_pose(name, &pose)
        })?;
        if let Some((_, o)) = slf.obstacles.iter_mut().find(|(n, _)| n == name) {
            o.pose = pose;
        }
        Ok(())
    }

    /// Set the damper: any of the influence distance, safety distance (`< influence`) and
    /// gain (`> 0`, m/s); the others keep their values.
    #[pyo3(signature = (influence_distance = None, safety_distance = None, gain = None))]
    fn set_parameters(
        mut slf: PyRefMut<'_, Self>,
        influence_distance: Option<f64>,
        safety_distance: Option<f64>,
        gain: Option<f64>,
    ) -> PyResult<()> {
        let old = slf.params;
        let params = DamperParameters {
            influence_distance: influence_distance.unwrap_or(old.influence_distance),
            safety_distance: safety_distance.unwrap_or(old.safety_distance),
            gain: gain.unwrap_or(old.gain),
        };
        try_with_kernel(slf.as_super(), |k: &mut CollisionAvoidance| {
            k.set_parameters(params)
        })?;
        slf.params = params;
        Ok(())
    }

    /// The damper parameters as a dict (`influence_distance`, `safety_distance`, `gain`).
    fn get_parameters(&self) -> HashMap<&'static str, f64> {
        HashMap::from([
            ("influence_distance", self.params.influence_distance),
            ("safety_distance", self.params.safety_distance),
            ("gain", self.params.gain),
        ])
    }

    /// The pairs `(a, b)` in row order.
    fn get_pairs(&self) -> Vec<(String, String)> {
        self.pairs.clone()
    }

    /// The closest points of pair `index` at the model's current state:
    /// `(point_on_a[3], point_on_b[3], distance, normal[3])`. The points are on the shapes'
    /// cores (a capsule's segment, a sphere's centre, a box's surface), `distance` is the
    /// signed distance of the shapes (core distance minus the radii) and `normal` the unit
    /// direction from b to a.
    #[allow(clippy::type_complexity)]
    fn get_closest_points<'py>(
        slf: PyRef<'_, Self>,
        py: Python<'py>,
        index: usize,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        f64,
        Bound<'py, PyArray1<f64>>,
    )> {
        let model = model_of(py, slf.as_super())?;
        let m = model.borrow();
        let closest = try_with_kernel(slf.as_super(), |k: &mut CollisionAvoidance| {
            k.closest_points(&m.data, index)
        })?;
        Ok((
            PyArray1::from_slice(py, closest.on_a.as_slice()),
            PyArray1::from_slice(py, closest.on_b.as_slice()),
            closest.distance,
            PyArray1::from_slice(py, closest.normal.as_slice()),
        ))
    }
}

/// The submodule `wbc._wbc.constraints_velocity`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let sub = PyModule::new(m.py(), "constraints_velocity")?;
    sub.add_class::<PyJointLimits>()?;
    sub.add_class::<PyVelocityLimits>()?;
    sub.add_class::<PyCartesianPosition>()?;
    sub.add_class::<PyCollisionAvoidance>()?;
    m.add_submodule(&sub)
}
