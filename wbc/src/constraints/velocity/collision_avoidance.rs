//! Collision avoidance: link capsules kept apart from each other and from environment shapes
//! by the velocity damper of Faverjon and Tournassoud.

use nalgebra::DMatrix;

use crate::checks::{check_damper_distances, check_positive};
use crate::constraints::collision_avoidance::{DampedCollisionAvoidance, Damper};
use crate::error::WbcError;
use crate::geometry::collision_pairs::CollisionPairs;
pub use crate::geometry::collision_pairs::{Obstacle, Shape};
use crate::geometry::distance::Closest;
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
        check_damper_distances(
            "CollisionAvoidance",
            self.influence_distance,
            self.safety_distance,
        )?;
        check_positive("CollisionAvoidance gain", self.gain)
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
/// The geometry is that of [`CollisionPairs`] and the construction that of
/// [`DampedCollisionAvoidance`], shared with the acceleration-level constraint.
pub type CollisionAvoidance = DampedCollisionAvoidance<DamperParameters>;

impl Damper for DamperParameters {
    fn validate(&self) -> Result<(), WbcError> {
        self.check()
    }

    fn influence_distance(&self) -> f64 {
        self.influence_distance
    }

    fn lower_bound(
        &self,
        _pairs: &CollisionPairs,
        _model: &Model,
        _data: &Data,
        _pair: usize,
        closest: &Closest,
        _c: &DMatrix<f64>,
    ) -> f64 {
        let (di, ds) = (self.influence_distance, self.safety_distance);
        -self.gain * (closest.distance - ds) / (di - ds)
    }
}
