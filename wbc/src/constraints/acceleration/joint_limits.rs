//! Joint position limits at acceleration level that stay feasible: the viability bounds of
//! Del Prete (RA-L 2018) for MuJoCo's semi-implicit Euler integrator.

use nalgebra::DVector;

use crate::checks::{check_limits, check_non_negative, check_positive};
use crate::constraints::joint_bounds::{BoundRule, JointBounds};
use crate::error::WbcError;
use crate::model::{mass_matrix, Data, Model};

/// Fraction of `τ_max / M_jj` taken as the default maximum deceleration `a_max` of joint `j`
/// (the rest of the torque is left for gravity and the coupling with the other joints).
pub const DEFAULT_ACCELERATION_FRACTION: f64 = 0.5;

/// Bounds `l ≤ qddot ≤ u` on every movable joint such that, with `v⁺ = v + dt·qddot` and
/// `q⁺ = q + dt·v⁺` (MuJoCo's semi-implicit Euler):
///
/// 1. the next position is within `[q_min, q_max]`;
/// 2. the next velocity is within `±v_max`;
/// 3. from the next state the joint can still stop before either limit with the deceleration
///    `a_max`: `q⁺ + max(v⁺, 0)² / (2 a_max) ≤ q_max` and `q⁺ − min(v⁺, 0)² / (2 a_max) ≥ q_min`;
/// 4. `|qddot| ≤ a_max`.
///
/// Condition 3 is increasing in `v⁺`, so it is `v⁺ ≤ w(q_max − q)` with the root of the
/// quadratic `dt w + w² / (2 a_max) = g` (`g` the gap to the limit), written without
/// cancellation as [`max_next_velocity`] `w(g) = 2 g / (dt + √(dt² + 2 g / a_max))`; it
/// implies condition 1. Braking at `a_max` under semi-implicit Euler travels less than
/// `v² / (2 a_max)`, so a state that satisfies 2 and 3 (a *viable* state) can always be kept
/// within its limits.
///
/// **Feasibility.** For a viable state the four intervals always intersect (`l ≤ u`): braking
/// (`qddot = −a_max`, or less when `v ≤ a_max dt`) satisfies them all (tests sweep the states
/// near the limits). A state that is not viable (started outside, or pushed out by a
/// disturbance) still gets `l ≤ u`: the next velocity is clamped to `±v_max` first (a joint
/// beyond a limit comes back at most at `v_max`, without endangering the other limit), then
/// the acceleration to `±a_max`.
///
/// `a_max` must be a deceleration the torque limits can deliver at any state, else the
/// constraint is feasible on its own but not together with
/// [`TorqueLimits`](super::TorqueLimits). By default it is
/// [`DEFAULT_ACCELERATION_FRACTION`]` · τ_max / M_jj` at the state given to
/// [`JointLimits::new`] (`inf` for joints without an effort limit); set measured values
/// with [`JointLimits::set_acceleration_limits`]. `a_max = inf` keeps only conditions 1 and 2.
/// Unlimited joints get infinite position bounds; the floating base is unbounded.
pub type JointLimits = JointBounds<Viability>;

/// The rule of [`JointLimits`]: [`viable_acceleration_bounds`] from the joint's limits.
pub struct Viability {
    q_min: DVector<f64>,
    q_max: DVector<f64>,
    v_max: DVector<f64>,
    a_max: DVector<f64>,
    dt: f64,
}

impl BoundRule for Viability {
    const KIND: &'static str = "JointLimits";

    fn bounds(&self, j: usize, q: f64, v: f64) -> (f64, f64) {
        viable_acceleration_bounds(
            q,
            v,
            (self.q_min[j], self.q_max[j]),
            self.v_max[j],
            self.a_max[j],
            self.dt,
        )
    }
}

/// The largest next velocity `w` from which a joint at gap `gap = q_max − q` to its limit
/// can still stop in time under semi-implicit Euler with step `dt` and deceleration `a_max`:
/// the largest `w` with `dt w + max(w, 0)² / (2 a_max) ≤ gap`.
///
/// `gap < 0` (beyond the limit) gives `gap / dt` (back on the limit in one step); `gap = inf`
/// gives `inf`; `a_max = inf` gives `gap / dt` (position condition only).
pub fn max_next_velocity(gap: f64, dt: f64, a_max: f64) -> f64 {
    if gap == f64::INFINITY {
        f64::INFINITY
    } else if gap <= 0.0 {
        gap / dt
    } else {
        2.0 * gap / (dt + (dt * dt + 2.0 * gap / a_max).sqrt())
    }
}

/// The bounds `(l, u)` of the acceleration of one joint at `(q, v)` (see [`JointLimits`]);
/// always `l ≤ u` for `q_min ≤ q_max`, `v_max ≥ 0`, `a_max > 0`, `dt > 0`.
pub fn viable_acceleration_bounds(
    q: f64,
    v: f64,
    limits: (f64, f64),
    v_max: f64,
    a_max: f64,
    dt: f64,
) -> (f64, f64) {
    let (q_min, q_max) = limits;
    let w_hi = max_next_velocity(q_max - q, dt, a_max).clamp(-v_max, v_max);
    let w_lo = (-max_next_velocity(q - q_min, dt, a_max)).clamp(-v_max, v_max);
    // Only a state beyond a limit can cross: come back as fast as the other side allows.
    let (w_lo, w_hi) = if w_lo <= w_hi {
        (w_lo, w_hi)
    } else if q > q_max {
        (w_lo, w_lo)
    } else {
        (w_hi, w_hi)
    };
    let lo = ((w_lo - v) / dt).clamp(-a_max, a_max);
    let hi = ((w_hi - v) / dt).clamp(-a_max, a_max);
    (lo, hi)
}

impl JointBounds<Viability> {
    /// The URDF position and velocity limits of `model`, control period `dt` (`> 0`), and
    /// the default `a_max` from the effort limits and the mass matrix at the state of `data`.
    pub fn new(model: &Model, data: &mut Data, dt: f64) -> Result<Self, WbcError> {
        check_positive("JointLimits dt", dt)?;
        let nj = model.joint_names().len();
        let v_index = model.joint_v_indices();
        let m = mass_matrix(model, data);
        let a_max = DVector::from_fn(nj, |j, _| {
            let (effort, inertia) = (model.effort_max()[j], m[(v_index[j], v_index[j])]);
            if effort.is_finite() && inertia > 0.0 {
                DEFAULT_ACCELERATION_FRACTION * effort / inertia
            } else {
                f64::INFINITY
            }
        });
        let rule = Viability {
            q_min: model.q_min().clone(),
            q_max: model.q_max().clone(),
            v_max: model.v_max().clone(),
            a_max,
            dt,
        };
        Ok(Self::with_rule(model, rule))
    }

    /// Replace the position limits (one per movable joint, `q_min ≤ q_max`, no NaN; ±inf for
    /// none), e.g. to keep a margin inside the URDF limits.
    pub fn set_limits(&mut self, q_min: &[f64], q_max: &[f64]) -> Result<(), WbcError> {
        check_limits("JointLimits", q_min, q_max, self.joint_count())?;
        self.rule.q_min.copy_from_slice(q_min);
        self.rule.q_max.copy_from_slice(q_max);
        Ok(())
    }

    /// Replace the velocity limits (one per movable joint, each `≥ 0`, `+inf` for none).
    pub fn set_velocity_limits(&mut self, v_max: &[f64]) -> Result<(), WbcError> {
        check_non_negative("JointLimits velocity limits", v_max, self.joint_count())?;
        self.rule.v_max.copy_from_slice(v_max);
        Ok(())
    }

    /// Replace the maximum decelerations `a_max` (one per movable joint, each `> 0`, `+inf`
    /// for none).
    pub fn set_acceleration_limits(&mut self, a_max: &[f64]) -> Result<(), WbcError> {
        check_non_negative("JointLimits acceleration limits", a_max, self.joint_count())?;
        if let Some(j) = a_max.iter().position(|&a| a == 0.0) {
            return Err(WbcError::InvalidParameter {
                what: format!("JointLimits acceleration limit of joint {j}"),
                value: 0.0,
                requirement: "> 0",
            });
        }
        self.rule.a_max.copy_from_slice(a_max);
        Ok(())
    }

    /// Set the control period `dt` (`> 0`).
    pub fn set_dt(&mut self, dt: f64) -> Result<(), WbcError> {
        check_positive("JointLimits dt", dt)?;
        self.rule.dt = dt;
        Ok(())
    }

    /// The control period.
    pub fn dt(&self) -> f64 {
        self.rule.dt
    }

    /// The lower position limits.
    pub fn q_min(&self) -> &DVector<f64> {
        &self.rule.q_min
    }

    /// The upper position limits.
    pub fn q_max(&self) -> &DVector<f64> {
        &self.rule.q_max
    }

    /// The velocity limits.
    pub fn v_max(&self) -> &DVector<f64> {
        &self.rule.v_max
    }

    /// The maximum decelerations `a_max`.
    pub fn a_max(&self) -> &DVector<f64> {
        &self.rule.a_max
    }

    /// Whether joint `j` (movable-joint index) at `(q, v)` is viable: within its velocity
    /// limit and able to stop before both position limits (conditions 2 and 3).
    pub fn is_viable(&self, j: usize, q: f64, v: f64) -> bool {
        let a = self.rule.a_max[j];
        let brake = |s: f64| {
            if a.is_finite() {
                s * s / (2.0 * a)
            } else {
                0.0
            }
        };
        v.abs() <= self.rule.v_max[j]
            && q + brake(v.max(0.0)) <= self.rule.q_max[j]
            && q - brake(v.min(0.0)) >= self.rule.q_min[j]
    }
}
