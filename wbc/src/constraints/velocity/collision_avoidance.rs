//! Collision avoidance: link capsules kept apart from each other and from environment shapes
//! by the velocity damper of Faverjon and Tournassoud.

use std::any::Any;

use nalgebra::Isometry3;

use super::distance::{Capsule, Closest};
use crate::constraints::collision_pairs::CollisionPairs;
pub use crate::constraints::collision_pairs::{Obstacle, Shape};
use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{Data, Model};

/// The velocity damper `ḋ ≥ −gain (d − d_s) / (d_i − d_s)` active when `d < d_i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DamperParameters {
    /// Influence distance `d_i` (m): pairs farther apart are not constrained.
    pub influence_distance: f64,
    /// Safety distance `d_s` (m, `< d_i`): the distance the pair converges to at worst.
    pub safety_distance: f64,
    /// Gain `ξ` (m/s, `> 0`): the approach speed allowed at `d = d_i`.
    pub gain: f64,
}

impl Default for DamperParameters {
    /// `d_i = 0.1 m`, `d_s = 0.01 m`, `ξ = 1 m/s`.
    fn default() -> Self {
        Self {
            influence_distance: 0.1,
            safety_distance: 0.01,
            gain: 1.0,
        }
    }
}

impl DamperParameters {
    fn check(&self) -> Result<(), WbcError> {
        let ok = self.influence_distance.is_finite()
            && self.safety_distance.is_finite()
            && self.safety_distance < self.influence_distance
            && self.gain.is_finite()
            && self.gain > 0.0;
        if ok {
            Ok(())
        } else {
            Err(WbcError::InvalidArgument(format!(
                "CollisionAvoidance: need finite safety distance < influence distance and \
                 gain > 0, got {self:?}"
            )))
        }
    }
}

/// One row `n̂ᵀ (J_a − J_b) qdot ≥ −ξ (d − d_s) / (d_i − d_s)` per pair, with `d` the signed
/// distance of the pair, `n̂` the unit direction between its closest points (from `b` to `a`)
/// and `J_a`, `J_b` the linear Jacobians of those points (zero for obstacles, which are
/// static during a step): `n̂ᵀ (J_a − J_b) qdot` is `ḋ`.
///
/// The damper (Faverjon and Tournassoud 1987) lets a pair approach at most at speed `ξ` at the
/// influence distance, slower and slower down to zero at the safety distance, and pushes it
/// apart below. A pair at `d ≥ d_i` has an inactive row (zero, bounds `±inf`): the number of
/// rows is always the number of pairs, so the QP keeps its size.
///
/// Build it with [`CollisionAvoidance::new`], then `add_link_capsule`, `add_obstacle` and
/// `add_pair` (link capsules and obstacles share one namespace), then wrap it in a
/// [`Constraint`](crate::constraints::Constraint). After that, obstacles can be moved or
/// replaced, but pairs cannot be added (the constraint's size is fixed). The geometry is that
/// of [`CollisionPairs`], shared with the acceleration-level constraint.
pub struct CollisionAvoidance {
    params: DamperParameters,
    pairs: CollisionPairs,
}

impl CollisionAvoidance {
    /// An empty set of pairs with damper `params`.
    pub fn new(model: &Model, params: DamperParameters) -> Result<Self, WbcError> {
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
    pub fn set_parameters(&mut self, params: DamperParameters) -> Result<(), WbcError> {
        params.check()?;
        self.params = params;
        Ok(())
    }

    /// The damper parameters.
    pub fn parameters(&self) -> &DamperParameters {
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
        let DamperParameters {
            influence_distance: di,
            safety_distance: ds,
            gain,
        } = self.params;
        rows.c.fill(0.0);
        rows.u.fill(f64::INFINITY);
        for i in 0..self.pairs.len() {
            let closest = self.pairs.update_distance(data, i);
            if closest.distance >= di {
                rows.l[i] = f64::NEG_INFINITY;
                continue;
            }
            self.pairs
                .write_rate_row(model, data, i, &closest, rows.c, i);
            rows.l[i] = -gain * (closest.distance - ds) / (di - ds);
        }
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
