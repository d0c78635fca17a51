//! Criterion bench of one whole inverse-dynamics control step of the G1 humanoid in Rust:
//! `set_state` + stack update + iHQP solve (`active_set`) + computed torque, on the stack of
//! `examples/g1_inverse_dynamics.py` (8 sole points, 59 variables). The state moves a little
//! at every iteration (a slow sway), as in a control loop, so the warm start is realistic.
//!
//! URDF: as the model bench (`.venv`'s example-robot-data, or `WBC_ROBOTS_DIR`).

mod robots;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DVector, Vector3};
use robots::robots_dir;
use wbc::constraints::acceleration::{
    dynamic_feasibility, DynamicFeasibility, JointLimits, TorqueLimits, VelocityLimits,
};
use wbc::constraints::force::{ConeApproximation, FrictionCone, WrenchLimits};
use wbc::constraints::{Constraint, ConstraintRef};
use wbc::contact::{ContactKind, ContactPoint};
use wbc::model::{set_state, Data, Model, ModelOptions};
use wbc::solvers::backend::{create_backend, BackendKind};
use wbc::solvers::ihqp::IHqp;
use wbc::stack::{sub_task, sum, AutoStack};
use wbc::tasks::acceleration::{Cartesian, CoM, Contact, Postural};
use wbc::tasks::{Task, TaskKernel, TaskRef};
use wbc::variables::{AffineHelper, OptvarHelper};

const DT: f64 = 0.002;
/// Lateral sway of the base (m) from one iteration to the next.
const SWAY: f64 = 0.01;
const SOLE: [[f64; 3]; 4] = [
    [-0.05, 0.025, -0.035],
    [-0.05, -0.025, -0.035],
    [0.12, 0.03, -0.035],
    [0.12, -0.03, -0.035],
];
const STANCE: [(&str, f64); 4] = [
    ("hip_pitch_joint", -0.2),
    ("knee_joint", 0.42),
    ("ankle_pitch_joint", -0.22),
    ("elbow_joint", 0.3),
];

fn stance(model: &Model) -> DVector<f64> {
    let mut q = model.neutral_configuration();
    for (j, name) in model.joint_names().iter().enumerate() {
        for (suffix, value) in STANCE {
            if name.ends_with(suffix) {
                q[model.joint_q_index(j)] = value;
            }
        }
    }
    q[2] = 0.78;
    q
}

fn leaf(name: &str, kernel: impl TaskKernel, qddot: &AffineHelper) -> TaskRef {
    TaskRef::new(Task::new(name, Box::new(kernel), qddot.clone()).expect("task"))
}

fn bench(c: &mut Criterion) {
    let options = ModelOptions {
        floating_base: true,
        ..ModelOptions::default()
    };
    let file = robots_dir().join("g1_description/urdf/g1_29dof_rev_1_0.urdf");
    let mut model = Model::from_urdf_file(&file, &options).expect("g1 URDF loads");
    let nj = model.joint_names().len();
    model.set_armature(&vec![0.01; nj]).expect("armature");
    let mut data = Data::new(&model);
    let q0 = stance(&model);
    let zero = vec![0.0; model.nv()];
    set_state(&model, &mut data, q0.as_slice(), &zero).expect("state");

    let mut points = Vec::new();
    for side in ["left", "right"] {
        for p in SOLE {
            let frame = format!("{side}_ankle_roll_link");
            let offset = Vector3::from(p);
            points.push(ContactPoint::new(&model, &frame, offset, ContactKind::Point).unwrap());
        }
    }
    let mut vars: Vec<(String, usize)> = vec![("qddot".into(), model.nv())];
    vars.extend((0..points.len()).map(|i| (format!("c{i}"), 3)));
    let vars = OptvarHelper::new(&vars).unwrap();
    let qddot = vars.get_variable("qddot").unwrap();
    let forces: Vec<(AffineHelper, ContactPoint)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| (vars.get_variable(&format!("c{i}")).unwrap(), *p))
        .collect();

    let com = leaf("com", CoM::new(&model, &data).unwrap(), &qddot);
    let base = leaf(
        "base",
        Cartesian::new(&model, &data, "pelvis", "world").unwrap(),
        &qddot,
    );
    let orientation = sub_task(&base, &[3, 4, 5]).unwrap();
    com.scale_weight(0.1).unwrap();
    orientation.scale_weight(0.1).unwrap();
    let mut parts = vec![com, orientation];
    for (i, p) in points.iter().enumerate() {
        let t = leaf(
            &format!("contact{i}"),
            Contact::new(&model, &data, *p).unwrap(),
            &qddot,
        );
        t.scale_weight(10.0).unwrap();
        parts.push(t);
    }
    let level0 = sum(&parts).unwrap();
    let posture = leaf("posture", Postural::new(&model, &data).unwrap(), &qddot);
    let mut stack = AutoStack::new(level0)
        .hard(AutoStack::new(posture))
        .unwrap();
    let dynamics = ConstraintRef::new(
        DynamicFeasibility::constraint("dynamics", &model, &qddot, &forces).unwrap(),
    );
    let mut constraints = vec![
        dynamics.clone(),
        ConstraintRef::new(
            Constraint::new(
                "joint_limits",
                Box::new(JointLimits::new(&model, &mut data, DT).unwrap()),
                qddot.clone(),
            )
            .unwrap(),
        ),
        ConstraintRef::new(
            Constraint::new(
                "velocity_limits",
                Box::new(VelocityLimits::new(&model, DT).unwrap()),
                qddot.clone(),
            )
            .unwrap(),
        ),
        ConstraintRef::new(TorqueLimits::constraint_at("torque", &model, &qddot, &forces).unwrap()),
    ];
    for (i, (f, _)) in forces.iter().enumerate() {
        let z = Vector3::z();
        let cone = FrictionCone::new(3, 0.5, &z, ConeApproximation::Pyramid { faces: 4 }).unwrap();
        let pressed = WrenchLimits::new(3, &z, 5.0, f64::INFINITY).unwrap();
        constraints.push(ConstraintRef::new(
            Constraint::new(format!("cone{i}"), Box::new(cone), f.clone()).unwrap(),
        ));
        constraints.push(ConstraintRef::new(
            Constraint::new(format!("pressed{i}"), Box::new(pressed), f.clone()).unwrap(),
        ));
    }
    for c in &constraints {
        stack.add_constraint(c).unwrap();
    }
    let factory = |n: usize, m: usize| create_backend(BackendKind::ActiveSet, n, m);
    let mut solver = IHqp::new(stack.clone(), 1e-6, &factory).unwrap();

    let mut k = 0u64;
    c.bench_function("g1 inverse-dynamics step (59 variables, active_set)", |b| {
        b.iter(|| {
            k += 1;
            let t = k as f64 * DT;
            let mut q = q0.clone();
            let mut v = DVector::zeros(model.nv());
            q[1] = SWAY * (t * 3.0).sin();
            v[1] = 3.0 * SWAY * (t * 3.0).cos();
            set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
            stack.update(&model, &mut data).unwrap();
            let x = solver.solve().unwrap().clone();
            let tau = dynamics
                .with_leaf(|c| dynamic_feasibility::computed_torque(c, &model, &mut data, &x))
                .unwrap()
                .unwrap();
            black_box(tau);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
