//! Criterion bench of the whole velocity-IK control step on the Panda, in Rust: the
//! `panda_diffik` case of `shared/bench/ANCHORS.md` as `examples/panda_ik.py` builds it.
//!
//! Stack `Cartesian / Postural << JointLimits << VelocityLimits` (hand gain `1/dt`, posture
//! gain `1/dt` towards `q0`, joint limits with gain 0.95, URDF velocity limits), default
//! regularisation. One step (timed) = `set_reference` + `set_state(q, 0)` + stack update +
//! iHQP solve + `q += dt qdot`, along the anchors' target circle.

mod common;

use std::hint::black_box;

use common::{panda, per_step, q0, target, timed_loop, ClosedLoop, DT, EE};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DVector, Isometry3};
use wbc::constraints::velocity::{JointLimits, VelocityLimits};
use wbc::constraints::{Constraint, ConstraintRef};
use wbc::model::{set_state, Data, Model};
use wbc::solvers::backend::{create_backend, BackendKind};
use wbc::solvers::ihqp::{IHqp, DEFAULT_EPS_REGULARISATION};
use wbc::tasks::velocity::{Cartesian, Postural};
use wbc::tasks::{Task, TaskRef};
use wbc::variables::AffineHelper;

struct Ik {
    model: Model,
    data: Data,
    hand: TaskRef,
    solver: IHqp,
    start: Isometry3<f64>,
    q: DVector<f64>,
    v: DVector<f64>,
    failures: usize,
}

impl Ik {
    fn new() -> Self {
        let model = panda();
        let nv = model.nv();
        let mut data = Data::new(&model);
        let (q, v) = (q0(), DVector::zeros(nv));
        set_state(&model, &mut data, q.as_slice(), v.as_slice()).expect("q0 is valid");
        let start = *data.frame_pose(model.frame_id(EE).expect("hand frame"));
        let x = AffineHelper::identity(nv);
        let hand = Cartesian::new(&model, &data, EE, "world").expect("hand task");
        let mut hand = Task::new("ee", Box::new(hand), x.clone()).expect("hand task");
        hand.set_lambda(1.0 / DT).expect("gain");
        let mut posture = Postural::new(&model, &data);
        posture
            .set_reference(q.as_slice())
            .expect("posture reference");
        let mut posture = Task::new("posture", Box::new(posture), x.clone()).expect("posture");
        posture.set_lambda(1.0 / DT).expect("gain");
        let (hand, posture) = (TaskRef::new(hand), TaskRef::new(posture));
        let mut joint_limits = JointLimits::new(&model, DT).expect("joint limits");
        joint_limits.set_gain(0.95).expect("gain");
        let joint_limits =
            Constraint::new("joint_limits", Box::new(joint_limits), x.clone()).expect("limits");
        let velocity_limits = VelocityLimits::new(&model);
        let velocity_limits =
            Constraint::new("velocity_limits", Box::new(velocity_limits), x).expect("limits");
        let mut stack = (&hand / &posture).expect("stack");
        for c in [joint_limits, velocity_limits] {
            stack
                .add_constraint(&ConstraintRef::new(c))
                .expect("constraint");
        }
        stack.update(&model, &mut data).expect("update");
        let factory = |n: usize, m: usize| create_backend(BackendKind::ActiveSet, n, m);
        let solver = IHqp::new(stack, DEFAULT_EPS_REGULARISATION, &factory).expect("solver");
        Self {
            model,
            data,
            hand,
            solver,
            start,
            q,
            v,
            failures: 0,
        }
    }
}

impl ClosedLoop for Ik {
    fn plant(&mut self, _k: usize) {}

    fn control(&mut self, k: usize) {
        let pose = target(&self.start, k);
        self.hand
            .with_leaf(|t| {
                t.kernel_as::<Cartesian>()
                    .map(|c| c.set_reference(&pose))
                    .transpose()
            })
            .expect("leaf task")
            .expect("finite target");
        set_state(
            &self.model,
            &mut self.data,
            self.q.as_slice(),
            self.v.as_slice(),
        )
        .expect("finite state");
        self.solver
            .stack()
            .update(&self.model, &mut self.data)
            .expect("update");
        match self.solver.solve() {
            Ok(qdot) => self.q.axpy(DT, qdot, 1.0),
            Err(_) => self.failures += 1,
        }
        black_box(&self.q);
    }
}

fn bench(c: &mut Criterion) {
    let mut ik = Ik::new();
    let mut k = 0;
    // The anchors' 500 warm-up steps.
    timed_loop(&mut ik, 500, &mut k);
    c.bench_function("panda_ik_step", |b| {
        b.iter_custom(|iters| timed_loop(&mut ik, iters, &mut k))
    });
    let (median, p90) = per_step(&mut ik, 3000, &mut k);
    eprintln!("panda_ik_step: 3000 steps timed one by one: median {median:.2} µs, p90 {p90:.2} µs");
    if ik.failures > 0 {
        eprintln!(
            "panda_ik_step: {} of {k} steps had a failed level",
            ik.failures
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
