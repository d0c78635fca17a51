//! Shared set-up of the control-step benches: the example-robot-data Panda with its fingers
//! locked, the `panda_diffik` target circle of `shared/bench/ANCHORS.md`, and the timing loop
//! (only the control step is timed, the plant and the references are not), which the G1 bench
//! `g1_anchor_cases` uses too.
#![allow(dead_code)]

#[path = "../robots/mod.rs"]
mod robots;

use std::time::{Duration, Instant};

use nalgebra::{DVector, Isometry3, Translation3, Vector3};
pub use robots::robots_dir;
use wbc::model::{Model, ModelOptions};

/// Control period (s).
pub const DT: f64 = 0.002;
/// The anchors' initial configuration.
pub const Q0: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
/// The hand frame.
pub const EE: &str = "panda_hand_tcp";
/// Radius (m) and period (s) of the target circle.
pub const RADIUS: f64 = 0.10;
pub const PERIOD: f64 = 2.0;

/// The 7-joint Panda (fingers locked at 0).
pub fn panda() -> Model {
    let options = ModelOptions {
        floating_base: false,
        locked_joints: vec![
            ("panda_finger_joint1".to_string(), 0.0),
            ("panda_finger_joint2".to_string(), 0.0),
        ],
    };
    Model::from_urdf_file(
        &robots_dir().join("panda_description/urdf/panda.urdf"),
        &options,
    )
    .expect("panda URDF loads")
}

/// The target of step `k`: `p0 + r [0, sin ωt, 1 − cos ωt]` at the initial orientation.
pub fn target(start: &Isometry3<f64>, k: usize) -> Isometry3<f64> {
    let w = 2.0 * std::f64::consts::PI / PERIOD;
    let t = k as f64 * DT;
    let offset = Vector3::new(0.0, RADIUS * (w * t).sin(), RADIUS * (1.0 - (w * t).cos()));
    Isometry3::from_parts(
        Translation3::from(start.translation.vector + offset),
        start.rotation,
    )
}

/// `q0` as a vector.
pub fn q0() -> DVector<f64> {
    DVector::from_column_slice(&Q0)
}

/// A closed control loop: the control step is timed, the plant is not.
pub trait ClosedLoop {
    /// Untimed: integrate the plant with the last command, advance the references to step `k`.
    fn plant(&mut self, k: usize);
    /// Timed: one control step at step `k`.
    fn control(&mut self, k: usize);
}

/// Run `iters` steps of `l`, timing only [`ClosedLoop::control`]; `k` continues across calls
/// so that the trajectory and the warm starts carry over between criterion's samples.
pub fn timed_loop(l: &mut impl ClosedLoop, iters: u64, k: &mut usize) -> Duration {
    let mut total = Duration::ZERO;
    for _ in 0..iters {
        l.plant(*k);
        let start = Instant::now();
        l.control(*k);
        total += start.elapsed();
        *k += 1;
    }
    total
}

/// Median and 90th percentile (µs) of `steps` individually timed control steps of `l`:
/// criterion reports means of batches, which on a shared machine carry every preemption.
pub fn per_step(l: &mut impl ClosedLoop, steps: usize, k: &mut usize) -> (f64, f64) {
    let mut times: Vec<f64> = (0..steps)
        .map(|_| timed_loop(l, 1, k).as_secs_f64() * 1e6)
        .collect();
    times.sort_by(f64::total_cmp);
    let at = |p: f64| times[((steps - 1) as f64 * p).round() as usize];
    (at(0.5), at(0.9))
}
