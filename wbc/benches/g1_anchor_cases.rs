//! The whole G1 inverse-dynamics control step in Rust on the two G1 cases of
//! `shared/bench/ANCHORS.md`, built as `bench/anchors_g1.py` builds its `wbc-4pt` and `wbc-6d`
//! jobs, so that the Rust and the Python numbers are of the same problem (issue 7).
//!
//! - `wbc-4pt` (`g1_tsid_stand`, TSID's problem): `x = [qddot (35), 8 point forces]`, 59
//!   variables; 4 sole points per foot, the pyramid `|f_x|, |f_y| ≤ μ f_n`, 1–1000 N on each
//!   foot's total normal force, TSID's force regularisation as a constant `GenericTask`.
//! - `wbc-6d` (`g1_placo_dyn`, placo's contact model): `x = [qddot, a 6D wrench per foot]`, 47
//!   variables; the same pyramid on the force, the CoP in the 0.17 x 0.05 sole rectangle,
//!   `f_n ≥ 0`.
//!
//! Both: one QP (`active_set`, regularisation 1e-8) of `CoM (Kp 20) + torso orientation (Kp
//! 20) + 1e-2 posture (Kp 10)`, critically damped, under the floating-base dynamics, torque
//! limits and each foot's 6D `Contact` (Kp 10) as equalities (`TaskToConstraint`). The CoM
//! follows `CoM0 + r [sin ωt, 1 − cos ωt, 0]` (r 2 cm, ω π) with feed-forward. The G1 has no
//! armature, as in the Python bench (`wbc.Model.from_urdf_string(..., floating_base=True)`
//! sets none).
//!
//! Timed: the control step (`set_state` + CoM reference + stack update + iHQP solve +
//! computed torque). Not timed: the integration `v += dv dt`, `q = q ⊕ (v_old + ½ dv dt) dt`
//! (the QP's own `dv`, as the Python bench), the CoM error after each step and the solver
//! status. Per case: 500 warm-up steps, 3000 steps timed one by one (median, p90, printed to
//! stdout with the CoM error max and the failed solves of those steps, the Python job's
//! steps 500..3499), then criterion's mean on the same loop, continued.
//!
//! Run: `cargo bench -p wbc --bench g1_anchor_cases` (URDF as the other benches: `.venv`'s
//! example-robot-data, or `WBC_ROBOTS_DIR`); compare with
//! `OMP_NUM_THREADS=1 .venv/bin/python bench/anchors_g1.py --job wbc-4pt` (and `wbc-6d`).
//! `WBC_G1_CASE=6d` (or `4pt`) runs one case only.

mod common;

use std::hint::black_box;

use common::{per_step, robots_dir, timed_loop, ClosedLoop, DT};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector, Matrix3, Point3, Vector3};
use wbc::constraints::acceleration::{dynamic_feasibility, DynamicFeasibility, TorqueLimits};
use wbc::constraints::force::{CoP, ConeApproximation, FrictionCone, Rectangle, WrenchLimits};
use wbc::constraints::task_to_constraint::TaskToConstraint;
use wbc::constraints::{Constraint, ConstraintKernel, ConstraintRef};
use wbc::contact::{ContactKind, ContactPoint};
use wbc::model::{center_of_mass, integrate, set_state, Data, Model, ModelOptions};
use wbc::solvers::backend::{create_backend, BackendKind};
use wbc::solvers::ihqp::IHqp;
use wbc::stack::{sub_task, AutoStack};
use wbc::tasks::acceleration::{Cartesian, CoM, Contact, Postural};
use wbc::tasks::generic::GenericTask;
use wbc::tasks::{Task, TaskKernel, TaskRef};
use wbc::variables::{AffineHelper, OptvarHelper};

/// Steps before the timed ones (the Python loop's `WARMUP`).
const WARMUP: usize = 500;
/// Steps timed one by one (the Python loop's `STEPS`).
const STEPS: usize = 3000;
const MU: f64 = 0.3;
const FEET: [&str; 2] = ["left_ankle_roll_link", "right_ankle_roll_link"];
/// ANCHORS.md's four contact points per foot (ankle-roll frame).
const SOLE: [[f64; 3]; 4] = [
    [-0.05, 0.025, -0.03],
    [-0.05, -0.025, -0.03],
    [0.12, 0.03, -0.03],
    [0.12, -0.03, -0.03],
];
/// placo's planar contact: 0.17 x 0.05 rectangle centred on the ankle-roll frame.
const RECT: Rectangle = Rectangle {
    x_min: -0.085,
    x_max: 0.085,
    y_min: -0.025,
    y_max: 0.025,
};
const STAND: [(&str, f64); 6] = [
    ("hip_pitch_joint", -0.312),
    ("knee_joint", 0.669),
    ("ankle_pitch_joint", -0.363),
    ("elbow_joint", 0.6),
    ("left_shoulder_roll_joint", 0.2),
    ("right_shoulder_roll_joint", -0.2),
];
const RADIUS: f64 = 0.02;
const OMEGA: f64 = std::f64::consts::PI;
/// TSID's force-regularisation weights on the foot wrench `[f; τ]`.
const FORCE_REG: [f64; 6] = [1.0, 1.0, 1e-3, 2.0, 2.0, 2.0];

/// ANCHORS.md's q0: the stance, base at identity orientation, soles on z = 0.
fn initial_state(model: &Model, data: &mut Data) -> DVector<f64> {
    let mut q = model.neutral_configuration();
    for (j, name) in model.joint_names().iter().enumerate() {
        for (suffix, value) in STAND {
            if name.ends_with(suffix) {
                q[model.joint_q_index(j)] = value;
            }
        }
    }
    set_state(model, data, q.as_slice(), &vec![0.0; model.nv()]).expect("stance");
    let foot = model.frame_id(FEET[0]).expect("foot frame");
    let sole = data.frame_pose(foot) * Point3::from(SOLE[0]);
    q[2] -= sole.z;
    q
}

/// The CoM offset `r [sin ωt, 1 − cos ωt, 0]` of step `k` and its two derivatives.
fn circle(k: usize) -> [Vector3<f64>; 3] {
    let (s, c) = (OMEGA * k as f64 * DT).sin_cos();
    let (r, w) = (RADIUS, OMEGA);
    [
        r * Vector3::new(s, 1.0 - c, 0.0),
        r * w * Vector3::new(c, s, 0.0),
        r * w * w * Vector3::new(-s, c, 0.0),
    ]
}

fn leaf(name: &str, kernel: impl TaskKernel, variable: &AffineHelper) -> TaskRef {
    TaskRef::new(Task::new(name, Box::new(kernel), variable.clone()).expect("task"))
}

fn constraint(name: &str, kernel: impl ConstraintKernel, y: &AffineHelper) -> ConstraintRef {
    ConstraintRef::new(Constraint::new(name, Box::new(kernel), y.clone()).expect("constraint"))
}

/// `[I; [p]×]` per sole point side by side: the 6 x 12 map from a foot's four point forces to
/// its wrench about the ankle-roll frame.
fn sole_wrench_map() -> DMatrix<f64> {
    let mut g = DMatrix::zeros(6, 12);
    for (i, p) in SOLE.iter().enumerate() {
        g.view_mut((0, 3 * i), (3, 3))
            .copy_from(&Matrix3::identity());
        g.view_mut((3, 3 * i), (3, 3))
            .copy_from(&Vector3::from(*p).cross_matrix());
    }
    g
}

/// One case's controller and its plant.
struct G1 {
    model: Model,
    data: Data,
    /// The plant's own workspace, so that the untimed check leaves the controller's alone.
    plant: Data,
    com: TaskRef,
    dynamics: ConstraintRef,
    solver: IHqp,
    com0: Vector3<f64>,
    q: DVector<f64>,
    v: DVector<f64>,
    /// The step whose solution is not yet integrated.
    pending: Option<usize>,
    /// Largest CoM error (mm) after the steps from `WARMUP` on.
    com_error_max: f64,
    failures: usize,
}

impl G1 {
    /// `anchors_g1.py`'s `build(surface)`: 6D wrenches per foot (`wbc-6d`) or 4 point forces
    /// (`wbc-4pt`); the order of the tasks and constraints is the Python one.
    fn new(surface: bool) -> Self {
        let options = ModelOptions {
            floating_base: true,
            ..ModelOptions::default()
        };
        let file = robots_dir().join("g1_description/urdf/g1_29dof_rev_1_0.urdf");
        let model = Model::from_urdf_file(&file, &options).expect("g1 URDF loads");
        let nv = model.nv();
        let mut data = Data::new(&model);
        let q0 = initial_state(&model, &mut data);
        let v0 = DVector::zeros(nv);
        set_state(&model, &mut data, q0.as_slice(), v0.as_slice()).expect("q0");

        let points: Vec<ContactPoint> = if surface {
            FEET.iter()
                .map(|f| ContactPoint::new(&model, f, Vector3::zeros(), ContactKind::Surface))
                .collect::<Result<_, _>>()
        } else {
            FEET.iter()
                .flat_map(|f| SOLE.map(|p| (f, p)))
                .map(|(f, p)| ContactPoint::new(&model, f, Vector3::from(p), ContactKind::Point))
                .collect::<Result<_, _>>()
        }
        .expect("contact frames");
        let mut sizes = vec![("qddot".to_string(), nv)];
        sizes.extend(
            points
                .iter()
                .enumerate()
                .map(|(i, p)| (format!("f_{i}"), p.dim())),
        );
        let vars = OptvarHelper::new(&sizes).expect("variables");
        let qddot = vars.get_variable("qddot").expect("qddot");
        let forces: Vec<(AffineHelper, ContactPoint)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| (vars.get_variable(&format!("f_{i}")).expect("force"), *p))
            .collect();

        let contacts: Vec<TaskRef> = FEET
            .iter()
            .map(|foot| {
                let point = ContactPoint::new(&model, foot, Vector3::zeros(), ContactKind::Surface)
                    .expect("foot frame");
                let mut contact = Contact::new(&model, &data, point).expect("contact task");
                contact.gains_mut().set_kp(10.0).expect("gain");
                leaf(&format!("contact_{foot}"), contact, &qddot)
            })
            .collect();
        let mut com = CoM::new(&model, &data).expect("CoM task");
        com.gains_mut().set_kp(20.0).expect("gain");
        let com0 = center_of_mass(&model, &data);
        let com = leaf("CoM", com, &qddot);
        let mut torso = Cartesian::new(&model, &data, "torso_link", "world").expect("torso task");
        torso.gains_mut().set_kp(20.0).expect("gain");
        let torso = leaf("torso", torso, &qddot);
        let mut posture = Postural::new(&model, &data).expect("posture task");
        posture.gains_mut().set_kp(10.0).expect("gain");
        let posture = leaf("Postural", posture, &qddot);
        // The tasks' references are the state they were built at (CoM0, the torso pose, q0),
        // with zero feed-forward: what the Python bench sets explicitly.
        posture.scale_weight(1e-2).expect("weight");
        let orientation = sub_task(&torso, &[3, 4, 5]).expect("rows");
        let mut soft = ((&com + &orientation) + &posture).expect("sum");

        let dynamics = ConstraintRef::new(
            DynamicFeasibility::constraint("dynamics", &model, &qddot, &forces).expect("dynamics"),
        );
        let mut constraints = vec![dynamics.clone()];
        // wbc's 4-face pyramid is inscribed (faces at μ cos(π/4)); TSID's and placo's pass
        // through the cone's edges (|f_x|, |f_y| ≤ μ f_n): the same rows with μ √2.
        let pyramid = ConeApproximation::Pyramid { faces: 4 };
        for (i, (f, p)) in forces.iter().enumerate() {
            let cone =
                FrictionCone::new(p.dim(), MU * 2f64.sqrt(), &Vector3::z(), pyramid).expect("cone");
            constraints.push(constraint(&format!("cone_{i}"), cone, f));
        }
        if surface {
            for (foot, (w, p)) in FEET.iter().zip(&forces) {
                let cop = CoP::kernel(*p, RECT).expect("CoP");
                constraints.push(constraint(&format!("cop_{foot}"), cop, w));
                let unilateral =
                    WrenchLimits::new(6, &Vector3::z(), 0.0, f64::INFINITY).expect("wrench limits");
                constraints.push(constraint(&format!("unilateral_{foot}"), unilateral, w));
            }
        } else {
            let weights = DMatrix::from_diagonal(&DVector::from_column_slice(&FORCE_REG));
            let a = weights * sole_wrench_map();
            for (foot, own) in FEET.iter().zip(forces.chunks(SOLE.len())) {
                let total = own[1..]
                    .iter()
                    .try_fold(own[0].0.clone(), |t, (f, _)| t.try_add(f))
                    .expect("total force");
                let normal =
                    WrenchLimits::new(3, &Vector3::z(), 1.0, 1000.0).expect("normal-force limits");
                constraints.push(constraint(&format!("normal_{foot}"), normal, &total));
                let stacked = own[1..]
                    .iter()
                    .try_fold(own[0].0.clone(), |s, (f, _)| s.vstack(f))
                    .expect("stacked forces");
                let kernel = GenericTask::new(a.clone(), DVector::zeros(6)).expect("generic");
                let regularisation = leaf(&format!("force_reg_{foot}"), kernel, &stacked);
                regularisation.scale_weight(1e-5).expect("weight");
                soft = (&soft + &regularisation).expect("sum");
            }
        }
        constraints.push(ConstraintRef::new(
            TorqueLimits::constraint_at("TorqueLimits", &model, &qddot, &forces)
                .expect("torque limits"),
        ));
        for c in &contacts {
            let equality = TaskToConstraint::constraint(c).expect("contact equalities");
            constraints.push(ConstraintRef::new(equality));
        }
        let mut stack = AutoStack::new(soft);
        for c in &constraints {
            stack.add_constraint(c).expect("constraint");
        }
        // As the Python `iHQP(...)`, which updates the stack before it sizes the levels.
        stack.update(&model, &mut data).expect("update");
        let factory = |n: usize, m: usize| create_backend(BackendKind::ActiveSet, n, m);
        let solver = IHqp::new(stack, 1e-8, &factory).expect("solver");
        let plant = data.clone();
        Self {
            model,
            data,
            plant,
            com,
            dynamics,
            solver,
            com0,
            q: q0,
            v: v0,
            pending: None,
            com_error_max: 0.0,
            failures: 0,
        }
    }
}

impl ClosedLoop for G1 {
    /// The Python bench's integration of the pending step's `dv`, then the CoM error after it
    /// against that step's reference.
    fn plant(&mut self, _k: usize) {
        let Some(step) = self.pending.take() else {
            return;
        };
        let model = &self.model;
        let dv = self.solver.last_solution().rows(0, model.nv());
        let mut q = self.q.clone();
        let half = &self.v + 0.5 * DT * dv;
        integrate(
            model,
            self.q.as_slice(),
            half.as_slice(),
            DT,
            q.as_mut_slice(),
        )
        .expect("finite state");
        self.v += DT * dv;
        self.q = q;
        if step >= WARMUP {
            set_state(model, &mut self.plant, self.q.as_slice(), self.v.as_slice())
                .expect("finite state");
            let reference = self.com0 + circle(step)[0];
            let error = (center_of_mass(model, &self.plant) - reference).norm() * 1e3;
            self.com_error_max = self.com_error_max.max(error);
        }
    }

    fn control(&mut self, k: usize) {
        let (model, data) = (&self.model, &mut self.data);
        set_state(model, data, self.q.as_slice(), self.v.as_slice()).expect("finite state");
        let [offset, velocity, acceleration] = circle(k);
        self.com
            .with_leaf(|t| {
                t.kernel_as::<CoM>()
                    .map(|c| c.set_reference(&(self.com0 + offset), &velocity, &acceleration))
                    .transpose()
            })
            .expect("leaf task")
            .expect("finite reference");
        self.solver.stack().update(model, data).expect("update");
        let x = match self.solver.solve() {
            Ok(x) => x,
            Err(_) => {
                // Counted and reported; the step goes on with the previous solution.
                self.failures += 1;
                self.solver.last_solution()
            }
        };
        let tau = self
            .dynamics
            .with_leaf(|c| dynamic_feasibility::computed_torque(c, model, data, x))
            .expect("leaf constraint")
            .expect("torque");
        black_box(tau);
        self.pending = Some(k);
    }
}

fn bench(c: &mut Criterion) {
    for (surface, name) in [
        (false, "wbc-4pt g1_tsid_stand"),
        (true, "wbc-6d g1_placo_dyn"),
    ] {
        // `WBC_G1_CASE=6d` (any part of a name) runs that case alone, e.g. under a profiler.
        if std::env::var("WBC_G1_CASE").is_ok_and(|only| !name.contains(&only)) {
            continue;
        }
        let mut l = G1::new(surface);
        let mut k = 0;
        // The one-by-one steps first, so that they are the Python job's steps 500..3499 and
        // their CoM errors compare one to one.
        timed_loop(&mut l, WARMUP as u64, &mut k);
        let (median, p90) = per_step(&mut l, STEPS, &mut k);
        l.plant(k); // the last step's CoM error (untimed)
        println!(
            "{name}: {STEPS} steps timed one by one: median {median:.2} µs, p90 {p90:.2} µs; \
             CoM error max {:.6} mm; {} of {k} solves not optimal",
            l.com_error_max, l.failures
        );
        c.bench_function(name, |b| {
            b.iter_custom(|iters| timed_loop(&mut l, iters, &mut k))
        });
        if l.failures > 0 {
            println!("{name}: {} of {k} solves not optimal", l.failures);
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
