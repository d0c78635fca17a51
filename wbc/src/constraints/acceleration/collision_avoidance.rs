//! Collision avoidance at acceleration level: the pairs of the velocity constraint kept apart
//! by a second-order damper on their distances.

use nalgebra::DMatrix;

use crate::checks::{check_damper_distances, check_parameter, check_positive};
use crate::constraints::collision_avoidance::{DampedCollisionAvoidance, Damper};
use crate::error::WbcError;
use crate::geometry::collision_pairs::CollisionPairs;
use crate::geometry::distance::Closest;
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
        const WHAT: &str = "CollisionAvoidance (acceleration)";
        check_damper_distances(WHAT, self.influence_distance, self.safety_distance)?;
        check_parameter(&format!("{WHAT} Kp"), self.kp, true)?;
        check_parameter(&format!("{WHAT} Kd"), self.kd, true)?;
        check_positive(&format!("{WHAT} dt"), self.dt)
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
/// sliding of the closest points along the capsules. Obstacles are static. The construction is
/// that of [`DampedCollisionAvoidance`].
pub type CollisionAvoidance = DampedCollisionAvoidance<AccelerationDamper>;

impl Damper for AccelerationDamper {
    fn validate(&self) -> Result<(), WbcError> {
        self.check()
    }

    fn influence_distance(&self) -> f64 {
        self.influence_distance
    }

    fn lower_bound(
        &self,
        pairs: &CollisionPairs,
        model: &Model,
        data: &Data,
        pair: usize,
        closest: &Closest,
        c: &DMatrix<f64>,
    ) -> f64 {
        let d_dot: f64 = (0..pairs.nv()).map(|j| c[(pair, j)] * data.v()[j]).sum();
        let drift = pairs.normal_drift(model, data, pair, closest);
        self.min_acceleration(closest.distance, d_dot) - drift
    }
}
