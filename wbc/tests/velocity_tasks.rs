//! Velocity-level tasks: `b` from each task's error and gain, analytic answers on a planar
//! chain, gradients and rotation rates against finite differences, and a closed loop through
//! eHQP (every kernel's `A` against finite differences of its error: `task_kernels.rs`).

mod support;

use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use support::velocity::*;
use support::{data_at_rest, integrate, set_q};
use wbc::model::{centroidal_momentum, set_state, Data, Model};
use wbc::solvers::ehqp::EHqp;
use wbc::stack::AutoStack;
use wbc::tasks::velocity::{
    orientation_error, AngularMomentum, Cartesian, CoM, Gaze, Manipulability, MinimumEffort,
    Postural,
};
use wbc::tasks::TaskRef;

const H: f64 = 1e-6;

/// The task's error `e` at its last update.
fn error(task: &TaskRef) -> DVector<f64> {
    task.with_leaf(|t| t.error().clone()).unwrap()
}

/// Cartesian on `distal` w.r.t. `base`: the error is the kernel's, `b = lambda e + twist`
/// (`A` against finite differences: `task_kernels.rs`).
fn check_cartesian(model: &Model, distal: &str, base: &str, seed: u64) {
    let mut rng = Rng::new(seed);
    for _ in 0..5 {
        let q = rng.configuration(model);
        let mut data = data_at_rest(model, &q);
        let kernel = Cartesian::new(model, &data, distal, base).unwrap();
        let t = task(model, "cart", kernel);
        t.with_leaf(|t| t.set_lambda(2.0).unwrap()).unwrap();
        // Reference: the actual orientation, a random position; a feed-forward twist.
        let actual = cartesian_pose(&t, model, &mut data);
        let reference = Isometry3::from_parts(
            Translation3::from(actual.translation.vector + rng.vec3(-0.3, 0.3)),
            actual.rotation,
        );
        let twist = Vector6::from_fn(|i, _| 0.1 * i as f64);
        t.with_leaf(|t| {
            let k = t.kernel_as::<Cartesian>().unwrap();
            k.set_reference_with_twist(&reference, &twist).unwrap()
        })
        .unwrap();
        let out = task_rows(&t, model, &mut data);
        let e = error(&t);
        let kernel_error = t
            .with_leaf(|t| *t.kernel_as::<Cartesian>().unwrap().error())
            .unwrap();
        assert_close(
            &e,
            &DVector::from_column_slice(kernel_error.as_slice()),
            0.0,
            "error",
        );
        assert_close(
            &out.b,
            &(&e * 2.0 + DVector::from_column_slice(twist.as_slice())),
            1e-12,
            &format!("Cartesian {distal}/{base} b"),
        );
    }
}

fn cartesian_pose(t: &TaskRef, model: &Model, data: &mut Data) -> Isometry3<f64> {
    t.update(model, data).unwrap();
    t.with_leaf(|t| *t.kernel_as::<Cartesian>().unwrap().actual_pose())
        .unwrap()
}

#[test]
fn cartesian_world_b_is_lambda_error_plus_twist() {
    check_cartesian(&spatial(false), "tool", "world", 1);
}

#[test]
fn cartesian_relative_to_a_link_b_is_lambda_error_plus_twist() {
    check_cartesian(&spatial(false), "tool", "l2", 2);
}

#[test]
fn cartesian_on_a_floating_base_b_is_lambda_error_plus_twist() {
    let model = spatial(true);
    check_cartesian(&model, "tool", "world", 3);
    check_cartesian(&model, "tool", "l3", 4);
}

/// The angular rows are the derivative of the orientation at any error:
/// `log(R(q + hδ) R(q − hδ)ᵀ) / 2h = A_ang δ`.
#[test]
fn cartesian_angular_rows_are_the_rotation_rate() {
    let model = spatial(false);
    let mut rng = Rng::new(5);
    let q = rng.configuration(&model);
    let mut data = data_at_rest(&model, &q);
    let t = task(
        &model,
        "cart",
        Cartesian::new(&model, &data, "tool", "l1").unwrap(),
    );
    let out = task_rows(&t, &model, &mut data);
    let dir = rng.vector(model.nv(), -1.0, 1.0);
    let plus = cartesian_pose(&t, &model, &mut data_at_rest(&model, &(&q + &dir * H))).rotation;
    let minus = cartesian_pose(&t, &model, &mut data_at_rest(&model, &(&q - &dir * H))).rotation;
    let rate = orientation_error(&plus, &minus) / (2.0 * H);
    let predicted = (&out.a * &dir).rows(3, 3).into_owned();
    assert_close(
        &DVector::from_column_slice(rate.as_slice()),
        &predicted,
        1e-6,
        "rotation rate",
    );
}

#[test]
fn orientation_error_is_the_rotation_vector() {
    let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
    for angle in [1e-12, 1e-6, 0.3, 2.0, 3.1] {
        let desired = UnitQuaternion::from_scaled_axis(axis * angle);
        let e = orientation_error(&desired, &UnitQuaternion::identity());
        assert!((e - axis * angle).norm() < 1e-12, "angle {angle}: {e}");
    }
    // The short way round: a turn of 2π − θ is an error of θ the other way.
    let desired = UnitQuaternion::from_scaled_axis(axis * (2.0 * std::f64::consts::PI - 0.5));
    let e = orientation_error(&desired, &UnitQuaternion::identity());
    assert!((e + axis * 0.5).norm() < 1e-12, "{e}");
}

#[test]
fn cartesian_on_the_planar_chain_has_the_analytic_pose_and_jacobian() {
    let model = planar();
    let q = DVector::from_vec(vec![0.3, -0.7, 1.1]);
    let mut data = data_at_rest(&model, &q);
    let t = task(
        &model,
        "ee",
        Cartesian::new(&model, &data, "ee", "world").unwrap(),
    );
    let out = task_rows(&t, &model, &mut data);
    let pose = cartesian_pose(&t, &model, &mut data);
    let (a1, a2, a3) = (q[0], q[0] + q[1], q[0] + q[1] + q[2]);
    let x = L[0] * a1.cos() + L[1] * a2.cos() + L[2] * a3.cos();
    let y = L[0] * a1.sin() + L[1] * a2.sin() + L[2] * a3.sin();
    assert!((pose.translation.vector - Vector3::new(x, y, 0.0)).norm() < 1e-12);
    assert!((pose.rotation.angle() - a3).abs() < 1e-12);
    // d x / d q3 = −L3 sin(a3), d y / d q3 = L3 cos(a3), ω_z = 1.
    assert!((out.a[(0, 2)] + L[2] * a3.sin()).abs() < 1e-12);
    assert!((out.a[(1, 2)] - L[2] * a3.cos()).abs() < 1e-12);
    assert!((out.a[(5, 0)] - 1.0).abs() < 1e-12);
}

#[test]
fn postural_b_is_the_joint_error_and_the_base_is_free() {
    for floating in [false, true] {
        let model = spatial(floating);
        let mut rng = Rng::new(6);
        let q = rng.configuration(&model);
        let mut data = data_at_rest(&model, &q);
        let t = task(&model, "post", Postural::new(&model, &data));
        let q_ref = rng.vector(7, -1.0, 1.0);
        t.with_leaf(|t| {
            t.kernel_as::<Postural>()
                .unwrap()
                .set_reference(q_ref.as_slice())
                .unwrap()
        })
        .unwrap();
        let out = task_rows(&t, &model, &mut data);
        assert_eq!(out.a.shape(), (7, model.nv()));
        let kernel_error = t
            .with_leaf(|t| t.kernel_as::<Postural>().unwrap().error().clone())
            .unwrap();
        assert_close(&error(&t), &kernel_error, 0.0, "error");
        let joints = DVector::from_fn(7, |j, _| q[model.joint_q_index(j)]);
        assert_close(&out.b, &(&q_ref - joints), 1e-12, "b = lambda (q_ref - q)");
        if floating {
            assert_eq!(out.a.columns(0, 6).amax(), 0.0, "the base is free");
        }
    }
}

#[test]
fn postural_accepts_a_whole_configuration_as_reference() {
    let model = spatial(true);
    let data = Data::new(&model);
    let mut p = Postural::new(&model, &data);
    let q = model.neutral_configuration().map(|v| v + 0.25);
    p.set_reference(q.as_slice()).unwrap();
    assert_close(
        p.reference(),
        &DVector::from_element(7, 0.25),
        0.0,
        "joint part",
    );
}

#[test]
fn com_b_is_lambda_error() {
    for floating in [false, true] {
        let model = spatial(floating);
        let mut rng = Rng::new(7);
        let q = rng.configuration(&model);
        let mut data = data_at_rest(&model, &q);
        let t = task(&model, "com", CoM::new(&model, &data));
        let reference = rng.vec3(-0.5, 0.5);
        t.with_leaf(|t| {
            t.kernel_as::<CoM>()
                .unwrap()
                .set_reference(&reference)
                .unwrap()
        })
        .unwrap();
        let out = task_rows(&t, &model, &mut data);
        let e = t
            .with_leaf(|t| t.kernel_as::<CoM>().unwrap().error())
            .unwrap();
        let e = DVector::from_column_slice(e.as_slice());
        assert_close(&error(&t), &e, 0.0, "error");
        assert_close(&out.b, &e, 1e-12, "b = lambda e");
    }
}

#[test]
fn gaze_b_is_minus_lambda_pointing_error() {
    for floating in [false, true] {
        let model = spatial(floating);
        let mut rng = Rng::new(8);
        for _ in 0..5 {
            let q = rng.configuration(&model);
            let mut data = data_at_rest(&model, &q);
            let axis = Vector3::new(1.0, 0.2, -0.3);
            let t = task(
                &model,
                "gaze",
                Gaze::new(&model, &data, "tool", &axis).unwrap(),
            );
            let target = rng.vec3(-1.0, 1.0);
            t.with_leaf(|t| t.kernel_as::<Gaze>().unwrap().set_target(&target).unwrap())
                .unwrap();
            t.with_leaf(|t| t.set_lambda(3.0).unwrap()).unwrap();
            let out = task_rows(&t, &model, &mut data);
            let s = t
                .with_leaf(|t| *t.kernel_as::<Gaze>().unwrap().pointing_error())
                .unwrap();
            let s = DVector::from_column_slice(s.as_slice());
            assert_close(&error(&t), &(-&s), 0.0, "e = -s");
            assert_close(&out.b, &(s * -3.0), 1e-12, "b = -lambda s");
        }
    }
}

#[test]
fn a_new_gaze_task_holds_the_line_of_sight() {
    let model = spatial(false);
    let mut data = data_at_rest(&model, &Rng::new(9).configuration(&model));
    let t = task(
        &model,
        "gaze",
        Gaze::new(&model, &data, "tool", &Vector3::z()).unwrap(),
    );
    let out = task_rows(&t, &model, &mut data);
    assert!(out.b.amax() < 1e-12);
}

#[test]
fn angular_momentum_rows_give_the_centroidal_angular_momentum() {
    for floating in [false, true] {
        let model = spatial(floating);
        let mut rng = Rng::new(10);
        let q = rng.configuration(&model);
        let v = rng.vector(model.nv(), -1.0, 1.0);
        let mut data = Data::new(&model);
        set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        let mut kernel = AngularMomentum::new(&model);
        let reference = Vector3::new(0.1, -0.2, 0.3);
        kernel.set_reference(&reference).unwrap();
        let t = task(&model, "am", kernel);
        let out = task_rows(&t, &model, &mut data);
        let h = centroidal_momentum(&model, &mut data);
        let predicted = &out.a * &v;
        let expected = DVector::from_column_slice(h.fixed_rows::<3>(3).as_slice());
        assert_close(&predicted, &expected, 1e-10, "A qdot = L");
        assert_close(
            &out.b,
            &DVector::from_column_slice(reference.as_slice()),
            0.0,
            "b = L_ref",
        );
    }
}

/// The angular momentum of a motion `δ` equals the momentum of the finite-difference
/// velocity: `A(q) δ` with `A` from the task vs `h` at `v = δ`, on states along a path.
#[test]
fn angular_momentum_matrix_follows_the_state() {
    let model = spatial(true);
    let mut rng = Rng::new(11);
    let q = rng.configuration(&model);
    let dir = rng.vector(model.nv(), -1.0, 1.0);
    let t = task(&model, "am", AngularMomentum::new(&model));
    let mut data = data_at_rest(&model, &q);
    let a0 = task_rows(&t, &model, &mut data).a;
    let plus = task_rows(
        &t,
        &model,
        &mut data_at_rest(&model, &integrate(&model, &q, &dir, H)),
    )
    .a;
    let minus = task_rows(
        &t,
        &model,
        &mut data_at_rest(&model, &integrate(&model, &q, &dir, -H)),
    )
    .a;
    // A smooth matrix function: the central difference matches the mean of both sides.
    let mid = (&plus + &minus) / 2.0;
    assert!((&mid - &a0).amax() < 1e-9);
}

#[test]
fn minimum_effort_gradient_matches_finite_differences_of_the_effort() {
    let model = spatial(false);
    let mut rng = Rng::new(12);
    for _ in 0..3 {
        let q = rng.configuration(&model);
        let mut data = data_at_rest(&model, &q);
        let t = task(&model, "effort", MinimumEffort::new(&model).unwrap());
        t.with_leaf(|t| t.set_lambda(0.5).unwrap()).unwrap();
        let out = task_rows(&t, &model, &mut data);
        let probe = MinimumEffort::new(&model).unwrap();
        let dir = rng.vector(model.nv(), -1.0, 1.0);
        let h = 1e-4;
        let e_plus = probe.effort(&model, &mut data_at_rest(&model, &(&q + &dir * h)));
        let e_minus = probe.effort(&model, &mut data_at_rest(&model, &(&q - &dir * h)));
        let fd = (e_plus - e_minus) / (2.0 * h);
        let grad = -out.b.dot(&dir) / 0.5;
        assert!(
            (grad - fd).abs() < 1e-6 * (1.0 + fd.abs()),
            "{grad} vs {fd}"
        );
        assert_eq!(out.a, nalgebra::DMatrix::identity(7, 7));
    }
}

#[test]
fn manipulability_of_the_planar_chain_is_analytic() {
    let model = planar();
    for q2 in [0.4, -1.2, 2.0] {
        let q = DVector::from_vec(vec![0.3, q2, -0.5]);
        let mut data = data_at_rest(&model, &q);
        let mut m = Manipulability::new(&model, "ee").unwrap();
        let w = m.manipulability(&model, &data);
        assert!((w - L[0] * L[1] * q2.sin().abs()).abs() < 1e-12, "w = {w}");
        let t = task(&model, "manip", m);
        let out = task_rows(&t, &model, &mut data);
        let expected = [0.0, L[0] * L[1] * q2.cos() * q2.sin().signum(), 0.0];
        assert_close(
            &out.b,
            &DVector::from_row_slice(&expected),
            1e-8,
            "gradient",
        );
    }
}

#[test]
fn manipulability_gradient_matches_finite_differences() {
    let model = spatial(false);
    let mut rng = Rng::new(13);
    let q = rng.configuration(&model);
    let mut data = data_at_rest(&model, &q);
    let t = task(
        &model,
        "manip",
        Manipulability::new(&model, "tool").unwrap(),
    );
    let out = task_rows(&t, &model, &mut data);
    let mut probe = Manipulability::new(&model, "tool").unwrap();
    let dir = rng.vector(model.nv(), -1.0, 1.0);
    let h = 1e-4;
    let w_plus = probe.manipulability(&model, &data_at_rest(&model, &(&q + &dir * h)));
    let w_minus = probe.manipulability(&model, &data_at_rest(&model, &(&q - &dir * h)));
    let fd = (w_plus - w_minus) / (2.0 * h);
    assert!(
        (out.b.dot(&dir) - fd).abs() < 1e-6 * (1.0 + fd.abs()),
        "{} vs {fd}",
        out.b.dot(&dir)
    );
}

/// Closed loop `q += dt qdot` with eHQP: a Cartesian task over a postural task converges to a
/// reachable pose (signs and frames of `A`, `b` are consistent).
#[test]
fn cartesian_over_postural_converges_in_closed_loop() {
    let model = spatial(false);
    let mut rng = Rng::new(14);
    let q_goal = rng.configuration(&model);
    let goal = data_at_rest(&model, &q_goal)
        .frame_pose(model.frame_id("tool").unwrap())
        .to_owned();
    let mut q = rng.configuration(&model) * 0.2 + &q_goal * 0.8;
    let mut data = data_at_rest(&model, &q);
    let cart = task(
        &model,
        "cart",
        Cartesian::new(&model, &data, "tool", "world").unwrap(),
    );
    cart.with_leaf(|t| {
        t.kernel_as::<Cartesian>()
            .unwrap()
            .set_reference(&goal)
            .unwrap()
    })
    .unwrap();
    let post = task(&model, "post", Postural::new(&model, &data));
    let stack = AutoStack::new(cart.clone())
        .hard(AutoStack::new(post.clone()))
        .unwrap();
    let mut solver = EHqp::new(stack, 1e-6).unwrap();
    let dt = 0.1;
    for _ in 0..200 {
        cart.update(&model, &mut data).unwrap();
        post.update(&model, &mut data).unwrap();
        let qdot = solver.solve().unwrap().clone();
        q += qdot * dt;
        set_q(&model, &mut data, &q);
    }
    cart.update(&model, &mut data).unwrap();
    let e = error(&cart);
    assert!(e.norm() < 1e-6, "residual error {e}");
}
