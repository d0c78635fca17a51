//! Closed loop in pure Rust: the acceleration stack
//! `Cartesian / Postural << JointLimits << VelocityLimits << TorqueLimits` drives the 7-DoF
//! arm by torques (`q̈ = M⁻¹ (τ − h)`, semi-implicit Euler, dt = 2 ms) towards targets it
//! cannot reach and postures beyond its joint limits: no position, velocity or torque limit is
//! ever exceeded, and every QP is solved.
//!
//! The hand and the posture are combined by hard priority (`Cartesian / Postural`, or the
//! hand position only, `Cartesian % [0, 1, 2] / Postural`) and by soft priority (one level).
//! Under hard priority level 1 keeps level 0's optimum as equality rows, and once level 0
//! saturates the bounds level 1's optimum is a degenerate vertex (more active constraints than
//! unknowns) or a feasible set of almost no width: with the 6 hand rows kept, level 1 of
//! seed 21 at step 23 may move `x` along a segment of length 2.6e-8 only. The `active_set`
//! back-end solves every level of these loops (see `qp_regressions.rs`,
//! `implied_bound_at_a_degenerate_vertex_of_a_torque_loop_level`); Clarabel, an interior-point
//! method, needs a strict interior and reports level 1 of the hard loops `NumericalFailure`
//! (step 23 with the 6 hand rows, step 138 with the 3 position rows, seed 21, ε = 1e-9), so it
//! runs the soft loop only.

mod support;

use nalgebra::{DVector, Isometry3, Vector3};
use support::acceleration::*;
use support::velocity::*;
use support::{data_at_rest, set_qv};
use wbc::constraints::acceleration::{
    AccelerationDamper, Capsule, CollisionAvoidance, JointLimits, Obstacle, TorqueLimits,
    VelocityLimits,
};
use wbc::constraints::ConstraintRef;
use wbc::model::{bias_forces, mass_matrix, Data, Model};
use wbc::solvers::backend::QpStatus;
use wbc::solvers::ihqp::IHqp;
use wbc::stack::AutoStack;
use wbc::tasks::acceleration::{computed_torque, Cartesian, Postural};
use wbc::tasks::TaskRef;

const DT: f64 = 0.002;
const REL: f64 = 1e-6;
const EPS: f64 = 1e-6;

/// The forward dynamics of the plant: `q̈ = M⁻¹ (τ − h)`.
fn forward_dynamics(model: &Model, data: &mut Data, tau: &DVector<f64>) -> DVector<f64> {
    let h = bias_forces(model, data).clone();
    let m = mass_matrix(model, data).clone();
    m.cholesky()
        .expect("M is positive definite")
        .solve(&(tau - h))
}

struct Loop {
    model: Model,
    data: Data,
    cart: TaskRef,
    post: TaskRef,
    stack: AutoStack,
}

/// How the hand and the posture are combined.
#[derive(Clone, Copy)]
enum Priority {
    /// `Cartesian / Postural` (6 hand rows, then the posture).
    Hard,
    /// `Cartesian % position / Postural` (the hand's 3 position rows, then the posture).
    HardPosition,
    /// `Cartesian + 1e-3 Postural` (one level).
    Soft,
}

fn build(extra: Option<ConstraintRef>, priority: Priority) -> Loop {
    let model = arm();
    let mut data = data_at_rest(&model, &arm_home());
    let cart = task(
        &model,
        "cart",
        Cartesian::new(&model, &data, "hand", "world").unwrap(),
    );
    let post = task(&model, "post", Postural::new(&model, &data).unwrap());
    let joint_limits = ConstraintRef::new(constraint(
        &model,
        "joint_limits",
        JointLimits::new(&model, &mut data, DT).unwrap(),
    ));
    let velocity_limits = ConstraintRef::new(constraint(
        &model,
        "velocity_limits",
        VelocityLimits::new(&model, DT).unwrap(),
    ));
    let torque_limits = ConstraintRef::new(constraint(
        &model,
        "torque_limits",
        TorqueLimits::new(&model),
    ));
    let mut stack = match priority {
        Priority::Hard => (&cart / &post).unwrap(),
        Priority::HardPosition => (&(&cart % &[0usize, 1, 2][..]).unwrap() / &post).unwrap(),
        Priority::Soft => {
            post.scale_weight(1e-3).unwrap();
            AutoStack::new((&cart + &post).unwrap())
        }
    };
    for c in [joint_limits, velocity_limits, torque_limits]
        .into_iter()
        .chain(extra)
    {
        stack.add_constraint(&c).unwrap();
    }
    Loop {
        model,
        data,
        cart,
        post,
        stack,
    }
}

/// Worst ratios seen (|v| / v_max, |τ| / τ_max) and the smallest distance to a position limit.
#[derive(Debug, Default)]
struct Margins {
    v_ratio: f64,
    tau_ratio: f64,
    q_margin: f64,
    saturated_steps: usize,
    limit_steps: usize,
}

/// Run `steps` steps, changing the references every 400 steps; check every limit each step.
fn run(l: &mut Loop, solver: &mut IHqp, steps: usize, seed: u64) -> Margins {
    let mut rng = Rng::new(seed);
    let (mut q, mut v) = (arm_home(), DVector::zeros(7));
    let mut margins = Margins {
        q_margin: f64::INFINITY,
        ..Margins::default()
    };
    for step in 0..steps {
        if step % 400 == 0 {
            // A hand target 1.5–2.5 m away (the arm is about 1.2 m long) and a posture that
            // pushes every joint 0.5 rad beyond one of its limits.
            let dir = rng.vec3(-1.0, 1.0).normalize();
            let target = Isometry3::new(
                dir * rng.uniform(1.5, 2.5) + Vector3::new(0.0, 0.0, 0.3),
                rng.vec3(-3.0, 3.0),
            );
            l.cart
                .with_leaf(|t| {
                    t.kernel_as::<Cartesian>()
                        .unwrap()
                        .set_pose_reference(&target)
                        .unwrap()
                })
                .unwrap();
            let q_ref: Vec<f64> = (0..7)
                .map(|j| {
                    let (lo, hi) = Q_LIMITS[j];
                    if rng.uniform(0.0, 1.0) < 0.5 {
                        lo - 0.5
                    } else {
                        hi + 0.5
                    }
                })
                .collect();
            l.post
                .with_leaf(|t| {
                    t.kernel_as::<Postural>()
                        .unwrap()
                        .set_position_reference(&q_ref)
                        .unwrap()
                })
                .unwrap();
        }
        set_qv(&l.model, &mut l.data, &q, &v);
        l.stack.update(&l.model, &mut l.data).unwrap();
        let x = match solver.solve() {
            Ok(x) => x.clone(),
            Err(e) => panic!(
                "step {step}: {e} (statuses {:?}) at q = {q}, v = {v}",
                solver.statuses()
            ),
        };
        assert!(
            solver
                .statuses()
                .iter()
                .all(|s| *s == Some(QpStatus::Optimal)),
            "step {step}: {:?}",
            solver.statuses()
        );
        let tau = computed_torque(&l.model, &mut l.data, x.as_slice()).unwrap();
        let mut saturated = false;
        for j in 0..7 {
            let ratio = tau[j].abs() / EFFORT[j];
            assert!(
                ratio <= 1.0 + REL,
                "step {step}: τ{j} = {} > {}",
                tau[j],
                EFFORT[j]
            );
            margins.tau_ratio = margins.tau_ratio.max(ratio);
            saturated |= ratio > 1.0 - 1e-6;
        }
        margins.saturated_steps += usize::from(saturated);
        let a = forward_dynamics(&l.model, &mut l.data, &tau);
        semi_implicit_euler(&mut q, &mut v, &a, DT);
        let mut at_limit = false;
        for j in 0..7 {
            let (lo, hi) = Q_LIMITS[j];
            let tol = REL * hi.abs().max(lo.abs()).max(1.0);
            assert!(
                q[j] <= hi + tol && q[j] >= lo - tol,
                "step {step}: q{j} = {} outside [{lo}, {hi}]",
                q[j]
            );
            let ratio = v[j].abs() / V_MAX[j];
            assert!(
                ratio <= 1.0 + REL,
                "step {step}: v{j} = {} > {}",
                v[j],
                V_MAX[j]
            );
            margins.v_ratio = margins.v_ratio.max(ratio);
            let margin = (hi - q[j]).min(q[j] - lo);
            margins.q_margin = margins.q_margin.min(margin);
            at_limit |= margin < 1e-3;
        }
        margins.limit_steps += usize::from(at_limit);
    }
    margins
}

fn check_loop(priority: Priority, eps: f64) {
    let mut l = build(None, priority);
    let mut solver = ihqp_active_set_eps(l.stack.clone(), eps);
    let m = run(&mut l, &mut solver, 2000, 21);
    println!("active_set: {m:?}");
    // The limits were reached, so they were tested.
    assert!(m.saturated_steps > 100, "{m:?}");
    assert!(m.limit_steps > 100, "{m:?}");
    assert!(m.v_ratio > 0.9, "{m:?}");
}

#[test]
fn soft_priority_stack_stays_within_every_limit_for_2000_steps_active_set() {
    check_loop(Priority::Soft, 1e-9);
}

#[test]
fn hard_priority_stack_stays_within_every_limit_for_2000_steps_active_set() {
    check_loop(Priority::Hard, 1e-9);
    check_loop(Priority::Hard, 1e-6);
}

#[test]
fn hard_priority_position_stack_stays_within_every_limit_for_2000_steps_active_set() {
    check_loop(Priority::HardPosition, 1e-9);
    check_loop(Priority::HardPosition, 1e-6);
}

#[test]
fn soft_priority_stack_stays_within_every_limit_for_2000_steps_clarabel() {
    let mut l = build(None, Priority::Soft);
    let mut solver = ihqp_clarabel_eps(l.stack.clone(), EPS);
    let m = run(&mut l, &mut solver, 2000, 21);
    println!("clarabel: {m:?}");
    assert!(m.saturated_steps > 100 && m.limit_steps > 100, "{m:?}");
}

#[test]
fn the_hand_keeps_away_from_a_ball_in_its_way() {
    ball_in_the_way(Priority::Soft);
}

#[test]
fn the_hand_keeps_away_from_a_ball_in_its_way_hard_priority() {
    ball_in_the_way(Priority::Hard);
}

/// The hand aims behind a ball: it stops outside the safety distance, every QP solved.
fn ball_in_the_way(priority: Priority) {
    let model = arm();
    let mut ca = CollisionAvoidance::new(&model, AccelerationDamper::with_dt(DT)).unwrap();
    ca.add_link_capsule(
        &model,
        "hand",
        "hand",
        Capsule::sphere(Vector3::new(0.0, 0.0, 0.03), 0.05),
    )
    .unwrap();
    let ball = Vector3::new(0.45, 0.0, 0.55);
    ca.add_obstacle("ball", Obstacle::sphere(ball, 0.08))
        .unwrap();
    ca.add_pair("hand", "ball").unwrap();
    let ca = ConstraintRef::new(constraint(&model, "collision", ca));
    let mut l = build(Some(ca.clone()), priority);
    let mut solver = ihqp_active_set_eps(l.stack.clone(), EPS);
    // A target behind the ball.
    let target = Isometry3::translation(0.75, 0.0, 0.55);
    l.cart
        .with_leaf(|t| {
            t.kernel_as::<Cartesian>()
                .unwrap()
                .set_pose_reference(&target)
                .unwrap()
        })
        .unwrap();
    let (mut q, mut v) = (arm_home(), DVector::zeros(7));
    let mut closest = f64::INFINITY;
    for step in 0..1500 {
        set_qv(&l.model, &mut l.data, &q, &v);
        l.stack.update(&l.model, &mut l.data).unwrap();
        let d = ca
            .with_leaf(|c| c.kernel_as::<CollisionAvoidance>().unwrap().distances()[0])
            .unwrap();
        closest = closest.min(d);
        assert!(
            d >= 0.01 - 1e-4,
            "step {step}: distance {d} below the safety distance"
        );
        let x = match solver.solve() {
            Ok(x) => x.clone(),
            Err(e) => panic!("step {step}: {e} at q = {q}, v = {v}, distance {d}"),
        };
        let tau = computed_torque(&l.model, &mut l.data, x.as_slice()).unwrap();
        let a = forward_dynamics(&l.model, &mut l.data, &tau);
        semi_implicit_euler(&mut q, &mut v, &a, DT);
    }
    println!("closest approach {closest}");
    assert!(
        closest < 0.1,
        "the ball never came within the influence distance ({closest})"
    );
}
