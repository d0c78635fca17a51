//! Criterion benches of the model algorithms on panda (fixed base), go2 (floating base) and g1
//! (floating-base humanoid).
//!
//! The URDFs come from the example-robot-data wheel in the project's `.venv` (`make venv`), or
//! from the folder named by `WBC_ROBOTS_DIR` (the `robots` folder of example-robot-data).

mod robots;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector};
use robots::robots_dir;
use wbc::model::{
    bias_forces, center_of_mass, com_jacobian, frame_jacobian, mass_matrix, set_state, Data, Model,
    ModelOptions,
};

struct Robot {
    name: &'static str,
    model: Model,
    frame: usize,
    q: DVector<f64>,
    v: DVector<f64>,
}

fn robot(
    name: &'static str,
    file: &str,
    floating_base: bool,
    locked: &[&str],
    frame: &str,
) -> Robot {
    let options = ModelOptions {
        floating_base,
        locked_joints: locked.iter().map(|j| (j.to_string(), 0.0)).collect(),
    };
    let model =
        Model::from_urdf_file(&robots_dir().join(file), &options).expect("robot URDF loads");
    let frame = model.frame_id(frame).expect("bench frame exists");
    let mut q = model.neutral_configuration();
    for j in 0..model.joint_names().len() {
        q[model.joint_q_index(j)] = 0.1 * (j as f64 + 1.0).sin();
    }
    let v = DVector::from_fn(model.nv(), |i, _| (i as f64).cos());
    Robot {
        name,
        model,
        frame,
        q,
        v,
    }
}

fn bench(c: &mut Criterion) {
    let robots = [
        robot(
            "panda",
            "panda_description/urdf/panda.urdf",
            false,
            &["panda_finger_joint1", "panda_finger_joint2"],
            "panda_hand_tcp",
        ),
        robot("go2", "go2_description/urdf/go2.urdf", true, &[], "FL_foot"),
        robot(
            "g1",
            "g1_description/urdf/g1_29dof_rev_1_0.urdf",
            true,
            &[],
            "left_rubber_hand",
        ),
    ];
    for r in &robots {
        let (model, q, v) = (&r.model, r.q.as_slice(), r.v.as_slice());
        let mut data = Data::new(model);
        let mut jac = DMatrix::zeros(6, model.nv());
        let mut com_jac = DMatrix::zeros(3, model.nv());
        let mut group = c.benchmark_group(r.name);
        group.bench_function("fk (set_state)", |b| {
            b.iter(|| set_state(model, &mut data, black_box(q), black_box(v)).unwrap())
        });
        group.bench_function("set_state + crba", |b| {
            b.iter(|| {
                set_state(model, &mut data, black_box(q), v).unwrap();
                black_box(mass_matrix(model, &mut data));
            })
        });
        group.bench_function("set_state + rnea (bias forces)", |b| {
            b.iter(|| {
                set_state(model, &mut data, black_box(q), v).unwrap();
                black_box(bias_forces(model, &mut data));
            })
        });
        group.bench_function("frame jacobian", |b| {
            b.iter(|| frame_jacobian(model, &data, black_box(r.frame), &mut jac))
        });
        group.bench_function("center of mass", |b| {
            b.iter(|| black_box(center_of_mass(model, &data)))
        });
        group.bench_function("set_state + com jacobian", |b| {
            b.iter(|| {
                set_state(model, &mut data, black_box(q), v).unwrap();
                com_jacobian(model, &mut data, &mut com_jac);
            })
        });
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
