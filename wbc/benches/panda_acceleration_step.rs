//! Criterion bench of the whole acceleration-level control step on the Panda, in Rust: the
//! stack of `wbc/PandaReach-v0`'s controller (`envs/wbc_envs/controller.py`) without its
//! collision constraint.
//!
//! Panda from example-robot-data, fingers locked, armature 0.1 on every joint (as the
//! environment's MuJoCo scene). Stack `Cartesian / Postural << JointLimits << VelocityLimits
//! << TorqueLimits` (hand `Kp = 100`, posture `Kp = 25` towards `q0`, both critically damped;
//! viability joint limits with the controller's braking decelerations; URDF velocity and effort
//! limits), regularisation 1e-4 (the controller's). One step (timed) = hand `set_reference`,
//! `set_state(q, v)`, stack update, iHQP solve and computed torque, along the `panda_diffik`
//! target circle. The plant (untimed) is `q̈ = M⁻¹(τ − h)` with semi-implicit Euler, dt 2 ms.

mod common;

use std::hint::black_box;

use common::{panda, per_step, q0, target, timed_loop, ClosedLoop, DT, EE};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DVector, Isometry3};
use wbc::constraints::acceleration::{JointLimits, TorqueLimits, VelocityLimits};
use wbc::constraints::{Constraint, ConstraintRef};
use wbc::model::{bias_forces, gravity_forces, mass_matrix, set_state, Data, Model};
use wbc::solvers::backend::{create_backend, BackendKind};
use wbc::solvers::ihqp::IHqp;
use wbc::tasks::acceleration::{computed_torque_into, Cartesian, Postural};
use wbc::tasks::{Task, TaskRef};
use wbc::variables::AffineHelper;

/// The controller's regularisation.
const EPS: f64 = 1e-4;
/// The controller's share of the torque left after gravity used for braking.
const BRAKING_FRACTION: f64 = 0.5;

/// The controller's `braking_accelerations`: `fraction (τ_max − max|g|) / max M_jj` over
/// `samples` joint positions drawn uniformly within the limits (here by a seeded xorshift).
fn braking_accelerations(model: &Model, samples: usize) -> Vec<f64> {
    let nv = model.nv();
    let mut data = Data::new(model);
    let (mut inertia, mut gravity) = (vec![0.0; nv], vec![0.0; nv]);
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let v = vec![0.0; nv];
    for _ in 0..samples {
        let q: Vec<f64> = (0..nv)
            .map(|j| {
                let (lo, hi) = (model.q_min()[j], model.q_max()[j]);
                lo + (hi - lo) * uniform()
            })
            .collect();
        set_state(model, &mut data, &q, &v).expect("q within the limits");
        let m = mass_matrix(model, &mut data);
        for j in 0..nv {
            inertia[j] = f64::max(inertia[j], m[(j, j)]);
        }
        let g = gravity_forces(model, &mut data);
        for j in 0..nv {
            gravity[j] = f64::max(gravity[j], g[j].abs());
        }
    }
    (0..nv)
        .map(|j| BRAKING_FRACTION * (model.effort_max()[j] - gravity[j]) / inertia[j])
        .collect()
}

struct Torque {
    model: Model,
    data: Data,
    plant: Data,
    hand: TaskRef,
    solver: IHqp,
    start: Isometry3<f64>,
    q: DVector<f64>,
    v: DVector<f64>,
    tau: DVector<f64>,
    failures: usize,
}

impl Torque {
    fn new() -> Self {
        let mut model = panda();
        model.set_armature(&[0.1; 7]).expect("armature");
        let nv = model.nv();
        let a_max = braking_accelerations(&model, 500);
        let mut data = Data::new(&model);
        let (q, v) = (q0(), DVector::zeros(nv));
        set_state(&model, &mut data, q.as_slice(), v.as_slice()).expect("q0 is valid");
        let start = *data.frame_pose(model.frame_id(EE).expect("hand frame"));
        let x = AffineHelper::identity(nv);
        let mut hand = Cartesian::new(&model, &data, EE, "world").expect("hand task");
        hand.gains_mut().set_kp(100.0).expect("gain");
        let hand = TaskRef::new(Task::new("hand", Box::new(hand), x.clone()).expect("task"));
        let mut posture = Postural::new(&model, &data).expect("posture task");
        posture.gains_mut().set_kp(25.0).expect("gain");
        let posture =
            TaskRef::new(Task::new("posture", Box::new(posture), x.clone()).expect("task"));
        let mut joint_limits = JointLimits::new(&model, &mut data, DT).expect("joint limits");
        joint_limits
            .set_acceleration_limits(&a_max)
            .expect("braking decelerations");
        let velocity_limits = VelocityLimits::new(&model, DT).expect("velocity limits");
        let torque_limits = TorqueLimits::new(&model);
        let constraints = [
            Constraint::new("joint_limits", Box::new(joint_limits), x.clone()),
            Constraint::new("velocity_limits", Box::new(velocity_limits), x.clone()),
            Constraint::new("torque_limits", Box::new(torque_limits), x),
        ];
        let mut stack = (&hand / &posture).expect("stack");
        for c in constraints {
            stack
                .add_constraint(&ConstraintRef::new(c.expect("constraint")))
                .expect("constraint");
        }
        stack.update(&model, &mut data).expect("update");
        let factory = |n: usize, m: usize| create_backend(BackendKind::ActiveSet, n, m);
        let solver = IHqp::new(stack, EPS, &factory).expect("solver");
        let plant = data.clone();
        Self {
            model,
            data,
            plant,
            hand,
            solver,
            start,
            q,
            v,
            tau: DVector::zeros(nv),
            failures: 0,
        }
    }
}

impl ClosedLoop for Torque {
    /// Semi-implicit Euler of `q̈ = M⁻¹(τ − h)` under the last torque.
    fn plant(&mut self, _k: usize) {
        let (model, data) = (&self.model, &mut self.plant);
        set_state(model, data, self.q.as_slice(), self.v.as_slice()).expect("finite state");
        let rhs = &self.tau - bias_forces(model, data);
        let qdd = mass_matrix(model, data)
            .clone()
            .cholesky()
            .expect("M is positive definite")
            .solve(&rhs);
        self.v.axpy(DT, &qdd, 1.0);
        self.q.axpy(DT, &self.v, 1.0);
    }

    fn control(&mut self, k: usize) {
        let pose = target(&self.start, k);
        self.hand
            .with_leaf(|t| {
                t.kernel_as::<Cartesian>()
                    .map(|c| c.set_pose_reference(&pose))
                    .transpose()
            })
            .expect("leaf task")
            .expect("finite target");
        let (model, data) = (&self.model, &mut self.data);
        set_state(model, data, self.q.as_slice(), self.v.as_slice()).expect("finite state");
        self.solver.stack().update(model, data).expect("update");
        let qddot = match self.solver.solve() {
            Ok(x) => x.as_slice(),
            Err(_) => {
                // As the controller: the levels above a failed level hold every constraint.
                self.failures += 1;
                self.solver.last_solution().as_slice()
            }
        };
        computed_torque_into(model, data, qddot, self.tau.as_mut_slice()).expect("torque");
        black_box(&self.tau);
    }
}

fn bench(c: &mut Criterion) {
    let mut l = Torque::new();
    let mut k = 0;
    timed_loop(&mut l, 500, &mut k);
    c.bench_function("panda_acceleration_step", |b| {
        b.iter_custom(|iters| timed_loop(&mut l, iters, &mut k))
    });
    let (median, p90) = per_step(&mut l, 3000, &mut k);
    eprintln!("panda_acceleration_step: 3000 steps timed one by one: median {median:.2} µs, p90 {p90:.2} µs");
    if l.failures > 0 {
        eprintln!(
            "panda_acceleration_step: {} of {k} steps had a failed level",
            l.failures
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
