//! The collision-avoidance constraint of every level: one row per pair of
//! [`CollisionPairs`], the rate row `n̂ᵀ (J_a − J_b)` bounded below by a damper on the
//! pair's distance.
//!
//! The levels differ only in the damper ([`Damper`]): the velocity damper
//! ([`velocity::DamperParameters`](crate::constraints::velocity::DamperParameters)) bounds
//! `ḋ`, the second-order one
//! ([`acceleration::AccelerationDamper`](crate::constraints::acceleration::AccelerationDamper))
//! bounds `d̈`. The users' names are the aliases
//! [`velocity::CollisionAvoidance`](crate::constraints::velocity::CollisionAvoidance) and
//! [`acceleration::CollisionAvoidance`](crate::constraints::acceleration::CollisionAvoidance).

use std::fmt::Debug;

use nalgebra::{DMatrix, Isometry3};

use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::geometry::collision_pairs::{CollisionPairs, Obstacle};
use crate::geometry::distance::{Capsule, Closest};
use crate::model::{Data, Model};

/// The lower bound a collision-avoidance level puts on the rate row of a pair.
pub trait Damper: Copy + Debug + Send + 'static {
    /// An error naming the parameters when they are not usable.
    fn validate(&self) -> Result<(), WbcError>;

    /// Pairs at this distance (m) or farther get an inactive row.
    fn influence_distance(&self) -> f64;

    /// The lower bound of row `pair`, whose rate row `n̂ᵀ (J_a − J_b)` is already written in
    /// row `pair` of `c`, for the closest points `closest` at the state of `data`.
    fn lower_bound(
        &self,
        pairs: &CollisionPairs,
        model: &Model,
        data: &Data,
        pair: usize,
        closest: &Closest,
        c: &DMatrix<f64>,
    ) -> f64;
}

/// Link capsules kept apart from each other and from environment shapes by the damper `D`.
///
/// Build it with `new`, then `add_link_capsule`, `add_obstacle` and `add_pair` (link capsules
/// and obstacles share one namespace), then wrap it in a
/// [`Constraint`](crate::constraints::Constraint). After that, obstacles can be moved or
/// replaced, but pairs cannot be added (the constraint's size is fixed). A pair at
/// `d ≥ d_i` has an inactive row (zero, `−inf`), so the row count never changes.
pub struct DampedCollisionAvoidance<D: Damper> {
    params: D,
    pairs: CollisionPairs,
}

impl<D: Damper> DampedCollisionAvoidance<D> {
    /// An empty set of pairs with damper `params`.
    pub fn new(model: &Model, params: D) -> Result<Self, WbcError> {
        params.validate()?;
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
    pub fn set_parameters(&mut self, params: D) -> Result<(), WbcError> {
        params.validate()?;
        self.params = params;
        Ok(())
    }

    /// The damper parameters.
    pub fn parameters(&self) -> &D {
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

impl<D: Damper> ConstraintKernel for DampedCollisionAvoidance<D> {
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
        let influence = self.params.influence_distance();
        for i in 0..self.pairs.len() {
            let closest = self.pairs.update_distance(data, i);
            if closest.distance >= influence {
                rows.l[i] = f64::NEG_INFINITY;
                continue;
            }
            self.pairs
                .write_rate_row(model, data, i, &closest, rows.c, i);
            rows.l[i] = self
                .params
                .lower_bound(&self.pairs, model, data, i, &closest, rows.c);
        }
        Ok(())
    }
}
