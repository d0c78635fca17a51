//! Collision avoidance at acceleration level: the pairs of the velocity constraint kept apart
//! by a second-order damper on their distances.

use std::any::Any;

use nalgebra::Isometry3;

use crate::constraints::collision_pairs::{CollisionPairs, Obstacle};
use crate::constraints::velocity::distance::{Capsule, Closest};
use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{Data, Model};

/// The second-order damper `d̈ ≥ −Kd ḋ − Kp (d − d_s)`, active when `d < d_i`, and the
/// one-step floor `d + dt ḋ + dt² d̈ ≥ d_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelerationDamper {
    /// Influence distance `d_i` (m): pairs farther apart are not constrained.
    pub influence_distance: f64,
    /// Safety distance `d_s` (m, `< d_i`).
    pub safety_distance: f64,
    /// Stiffness `Kp` (`s⁻²`, `≥ 0`).
    pub kp: f64,
    /// Damping `Kd` (`s⁻¹`, `≥ 0`); `2 √Kp` is critical damping.
    pub kd: f64,
    /// Control period `dt` (s, `> 0`) of the one-step floor.
    pub dt: f64,
}

impl AccelerationDamper {
    /// `d_i = 0.1 m`, `d_s = 0.01 m`, `Kp = 100 s⁻²`, `Kd = 2 √Kp = 20 s⁻¹` and the control
    /// period `dt`.
    pub fn with_dt(dt: f64) -> Self {
        Self {
            influence_distance: 0.1,
            safety_distance: 0.01,
            kp: 100.0,
            kd: 20.0,
            dt,
        }
    }

    fn check(&self) -> Result<(), WbcError> {
        let finite_non_negative = |x: f64| x.is_finite() && x >= 0.0;
        let ok = self.influence_distance.is_finite()
            && self.safety_distance.is_finite()
            && self.safety_distance < self.influence_distance
            && finite_non_negative(self.kp)
            && finite_non_negative(self.kd)
            && self.dt.is_finite()
            && self.dt > 0.0;
        if ok {
            Ok(())
        } else {
            Err(WbcError::InvalidArgument(format!(
                "CollisionAvoidance (acceleration): need finite safety distance < influence \
                 distance, Kp >= 0, Kd >= 0 and dt > 0, got {self:?}"
            )))
        }
    }

    /// The lower bound of `d̈` at distance `d` and rate `ḋ` (`-inf` beyond `d_i`).
    pub fn min_acceleration(&self, d: f64, d_dot: f64) -> f64 {
        if d >= self.influence_distance {
            return f64::NEG_INFINITY;
        }
        let ds = self.safety_distance;
        let damper = -self.kd * d_dot - self.kp * (d - ds);
        let floor = (ds - d - self.dt * d_dot) / (self.dt * self.dt);
        damper.max(floor)
    }
}

/// One row `n̂ᵀ (J_a − J_b) qddot ≥ d̈_min(d, ḋ) − n̂ᵀ (J̇_a v − J̇_b v)` per pair, with the
/// pairs, distances `d`, normals `n̂` and Jacobians of the velocity constraint
/// ([`CollisionPairs`]), `ḋ = n̂ᵀ (J_a − J_b) v`, and `d̈_min` the larger of
///
/// - the damper `−Kd ḋ − Kp (d − d_s)`: with `Kd = 2 √Kp` the distance of a double integrator
///   never goes below `d_s` if the pair enters the influence zone approaching at most at
///   `√Kp (d_i − d_s)` (0.9 m/s with the defaults);
/// - the one-step floor `(d_s − d − dt ḋ) / dt²`: under semi-implicit Euler
///   (`ḋ⁺ = ḋ + dt d̈`, `d⁺ = d + dt ḋ⁺`) the next distance is at least `d_s` to first order.
///
/// `d̈ = n̂ᵀ (J_a − J_b) qddot + n̂ᵀ (J̇_a v − J̇_b v)` is the acceleration of the closest points
/// as points fixed in their links, along a fixed normal. Neglected: the rotation of the
/// normal, `ṅᵀ (ṗ_a − ṗ_b)` — for pairs without sliding closest points (spheres) it is
/// `‖(I − n̂n̂ᵀ)(ṗ_a − ṗ_b)‖² / ‖p_a − p_b‖ ≥ 0`, so neglecting it is conservative — and the
/// sliding of the closest points along the capsules. Obstacles are static. A pair at
/// `d ≥ d_i` has an inactive row (zero, `−inf`), so the row count never changes.
pub struct CollisionAvoidance {
    params: AccelerationDamper,
    pairs: CollisionPairs,
}

impl CollisionAvoidance {
    /// An empty set of pairs with damper `params`.
    pub fn new(model: &Model, params: AccelerationDamper) -> Result<Self, WbcError> {
        params.check()?;
        Ok(Self {
            params,
            pairs: CollisionPairs::new(model),
        })
    }

    /// Attach the capsule `capsule` (its points in the axes of `frame`) to `frame` under the
    /// name `name`.
    pub fn add_link_capsule(
        &mut self,
        model: &Model,
        name: &str,
        frame: &str,
        capsule: Capsule,
    ) -> Result<(), WbcError> {
        self.pairs.add_link_capsule(model, name, frame, capsule)
    }

    /// Add an environment object named `name`.
    pub fn add_obstacle(&mut self, name: &str, obstacle: Obstacle) -> Result<(), WbcError> {
        self.pairs.add_obstacle(name, obstacle)
    }

    /// Constrain the link capsule `a` against `b` (a link capsule or an obstacle).
    pub fn add_pair(&mut self, a: &str, b: &str) -> Result<(), WbcError> {
        self.pairs.add_pair(a, b)
    }

    /// Replace the obstacle `name` (shape and pose).
    pub fn set_obstacle(&mut self, name: &str, obstacle: Obstacle) -> Result<(), WbcError> {
        self.pairs.set_obstacle(name, obstacle)
    }

    /// Move the obstacle `name` to `pose` (world).
    pub fn set_obstacle_pose(&mut self, name: &str, pose: &Isometry3<f64>) -> Result<(), WbcError> {
        self.pairs.set_obstacle_pose(name, pose)
    }

    /// The obstacle `name`.
    pub fn obstacle(&self, name: &str) -> Result<&Obstacle, WbcError> {
        self.pairs.obstacle(name)
    }

    /// Replace the damper parameters.
    pub fn set_parameters(&mut self, params: AccelerationDamper) -> Result<(), WbcError> {
        params.check()?;
        self.params = params;
        Ok(())
    }

    /// The damper parameters.
    pub fn parameters(&self) -> &AccelerationDamper {
        &self.params
    }

    /// The pairs `(a, b)` by name, in row order.
    pub fn pairs(&self) -> Vec<(String, String)> {
        self.pairs.pairs()
    }

    /// The signed distance of every pair at the last update (`inf` before the first).
    pub fn distances(&self) -> &[f64] {
        self.pairs.distances()
    }

    /// Closest points of pair `pair` (row index) at the state of `data`.
    pub fn closest_points(&self, data: &Data, pair: usize) -> Result<Closest, WbcError> {
        self.pairs.closest_points(data, pair)
    }
}

impl ConstraintKernel for CollisionAvoidance {
    fn kind(&self) -> &'static str {
        "CollisionAvoidance"
    }

    fn rows(&self) -> usize {
        self.pairs.len()
    }

    fn variable_size(&self) -> usize {
        self.pairs.nv()
    }

    fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        self.pairs.check_rows(rows.l.len())?;
        rows.c.fill(0.0);
        rows.u.fill(f64::INFINITY);
        for i in 0..self.pairs.len() {
            let closest = self.pairs.update_distance(data, i);
            if closest.distance >= self.params.influence_distance {
                rows.l[i] = f64::NEG_INFINITY;
                continue;
            }
            self.pairs
                .write_rate_row(model, data, i, &closest, rows.c, i);
            let d_dot: f64 = (0..self.pairs.nv())
                .map(|j| rows.c[(i, j)] * data.v()[j])
                .sum();
            let drift = self.pairs.normal_drift(model, data, i, &closest);
            rows.l[i] = self.params.min_acceleration(closest.distance, d_dot) - drift;
        }
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
