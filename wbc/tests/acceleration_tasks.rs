//! Acceleration-level tasks: `A` and `b` against independently computed quantities (frame
//! velocities, finite differences of the velocity-level rows along a trajectory for `J̇ v`),
//! the gains' conventions, and closed loops on a double integrator `q̈ = x`.

mod support;

use nalgebra::{DMatrix, DVector, Isometry3, Vector3, Vector6};
use support::acceleration::*;
use support::velocity::*;
use support::{data_at_rest, set_qv};
use wbc::model::{com_jacobian, frame_jacobian, frame_velocity, set_state, Data, Model};
use wbc::stack::AutoStack;
use wbc::tasks::acceleration::{Cartesian, CoM, Gains, Postural};
use wbc::tasks::{velocity, TaskRef};

fn cartesian_kernel<R>(t: &TaskRef, f: impl FnOnce(&mut Cartesian) -> R) -> R {
    t.with_leaf(|t| f(t.kernel_as::<Cartesian>().unwrap()))
        .unwrap()
}

/// A, b of an acceleration Cartesian task with zero gains and references are `J`, `−J̇ v`,
/// where `J q̈ + J̇ v` is the time derivative of the velocity task's `J v` along a trajectory.
fn check_cartesian(model: &Model, distal: &str, base: &str, seed: u64) {
    let mut rng = Rng::new(seed);
    for _ in 0..3 {
        let q = rng.configuration(model);
        let v = rng.vector(model.nv(), -1.0, 1.0);
        let a = rng.vector(model.nv(), -2.0, 2.0);
        let mut data = Data::new(model);
        set_state(model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        let t = task(
            model,
            "cart",
            Cartesian::new(model, &data, distal, base).unwrap(),
        );
        cartesian_kernel(&t, |k| k.gains_mut().set_kp(0.0).unwrap());
        // Reference twist equal to zero and Kd = 0: b = −J̇ v.
        let out = task_rows(&t, model, &mut data);
        let vel = task(
            model,
            "vel",
            velocity::Cartesian::new(model, &data, distal, base).unwrap(),
        );
        let j = task_rows(&vel, model, &mut data).a;
        assert!((&out.a - &j).amax() < 1e-12, "A = J of the velocity task");
        let twist_rate = rate(model, &q, &v, &a, |d| {
            let jt = task_rows(&vel, model, d).a;
            jt * d.v()
        });
        assert_close(&(&out.a * &a - &out.b), &twist_rate, 1e-6, "J q̈ + J̇ v");
        let twist = cartesian_kernel(&t, |k| *k.actual_twist());
        let jv = &j * &v;
        assert_close(
            &DVector::from_column_slice(twist.as_slice()),
            &jv,
            1e-12,
            "twist = J v",
        );
        if base == "world" {
            let fv = frame_velocity(model, &data, model.frame_id(distal).unwrap());
            assert_close(
                &DVector::from_column_slice(fv.as_slice()),
                &jv,
                1e-12,
                "frame_velocity",
            );
        }
    }
}

#[test]
fn cartesian_world_rows_are_the_jacobian_and_minus_jdot_v() {
    check_cartesian(&spatial(false), "tool", "world", 1);
}

#[test]
fn cartesian_relative_to_a_moving_link_rows_are_the_jacobian_and_minus_jdot_v() {
    check_cartesian(&spatial(false), "tool", "l2", 2);
}

#[test]
fn cartesian_on_a_floating_base_rows_are_the_jacobian_and_minus_jdot_v() {
    check_cartesian(&spatial(true), "tool", "world", 3);
    check_cartesian(&spatial(true), "tool", "l3", 4);
}

#[test]
fn cartesian_b_is_the_pd_law_with_feed_forward() {
    let model = spatial(false);
    let mut rng = Rng::new(5);
    let q = rng.configuration(&model);
    let v = rng.vector(7, -1.0, 1.0);
    let mut data = Data::new(&model);
    set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
    let t = task(
        &model,
        "cart",
        Cartesian::new(&model, &data, "tool", "l1").unwrap(),
    );
    cartesian_kernel(&t, |k| k.gains_mut().set_kp(0.0).unwrap());
    let b0 = task_rows(&t, &model, &mut data).b;
    let pose = Isometry3::new(rng.vec3(-0.5, 0.5), rng.vec3(-1.0, 1.0));
    let twist = Vector6::from_fn(|_, _| rng.uniform(-1.0, 1.0));
    let acc = Vector6::from_fn(|_, _| rng.uniform(-1.0, 1.0));
    let kp = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0];
    let kd = DMatrix::from_fn(6, 6, |i, j| if i == j { 3.0 + i as f64 } else { 0.5 });
    cartesian_kernel(&t, |k| {
        k.set_reference(&pose, &twist, &acc).unwrap();
        k.gains_mut().set_kp_diagonal(&kp).unwrap();
        k.gains_mut().set_kd_matrix(&kd).unwrap();
    });
    t.with_leaf(|t| t.set_lambda(0.5).unwrap()).unwrap();
    let out = task_rows(&t, &model, &mut data);
    let (e, v_rel) = cartesian_kernel(&t, |k| (*k.error(), *k.actual_twist()));
    let expected = DVector::from_column_slice(acc.as_slice())
        + &kd * DVector::from_column_slice((twist - v_rel).as_slice())
        + DMatrix::from_diagonal(&DVector::from_column_slice(&kp))
            * DVector::from_column_slice(e.as_slice())
            * 0.5
        + &b0;
    assert_close(
        &out.b,
        &expected,
        1e-10,
        "b = a_ref + Kd (v_ref - v) + λ Kp e - J̇ v",
    );
    // The error is that of the velocity task (same convention).
    let vel = task(
        &model,
        "vel",
        velocity::Cartesian::new(&model, &data, "tool", "l1").unwrap(),
    );
    vel.with_leaf(|t| {
        t.kernel_as::<velocity::Cartesian>()
            .unwrap()
            .set_reference(&pose)
            .unwrap()
    })
    .unwrap();
    let b_vel = task_rows(&vel, &model, &mut data).b;
    assert_close(
        &b_vel,
        &DVector::from_column_slice(e.as_slice()),
        1e-14,
        "same error",
    );
}

#[test]
fn default_damping_is_critical_and_follows_kp_until_set() {
    let mut g = Gains::new(3, 100.0).unwrap();
    assert!((g.kd()[(0, 0)] - 20.0).abs() < 1e-12 && g.is_critically_damped());
    g.set_kp_diagonal(&[4.0, 9.0, 16.0]).unwrap();
    assert_eq!(g.kd().diagonal().as_slice(), &[4.0, 6.0, 8.0]);
    // A full Kp: Kd = 2 √Kp with √Kp √Kp = Kp.
    let kp = DMatrix::from_row_slice(3, 3, &[5.0, 1.0, 0.0, 1.0, 4.0, 0.5, 0.0, 0.5, 3.0]);
    g.set_kp_matrix(&kp).unwrap();
    let half = g.kd() * 0.5;
    assert!((&half * &half - &kp).amax() < 1e-12);
    g.set_kd(7.0).unwrap();
    g.set_kp(1.0).unwrap();
    assert_eq!(g.kd()[(1, 1)], 7.0, "an explicit Kd is kept");
    g.set_critical_damping();
    assert_eq!(g.kd()[(1, 1)], 2.0);
}

#[test]
fn postural_rows_select_the_joints_and_b_is_the_pd_law() {
    for floating in [false, true] {
        let model = spatial(floating);
        let mut rng = Rng::new(6);
        let q = rng.configuration(&model);
        let v = rng.vector(model.nv(), -1.0, 1.0);
        let mut data = Data::new(&model);
        set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        let t = task(&model, "post", Postural::new(&model, &data).unwrap());
        let (q_ref, qd_ref, qdd_ref) = (
            rng.vector(7, -1.0, 1.0),
            rng.vector(7, -1.0, 1.0),
            rng.vector(7, -1.0, 1.0),
        );
        t.with_leaf(|t| {
            let k = t.kernel_as::<Postural>().unwrap();
            k.set_reference(q_ref.as_slice(), qd_ref.as_slice(), qdd_ref.as_slice())
                .unwrap();
            k.gains_mut().set_kp(25.0).unwrap();
        })
        .unwrap();
        let out = task_rows(&t, &model, &mut data);
        let base = if floating { 6 } else { 0 };
        let qb = if floating { 7 } else { 0 };
        let mut a = DMatrix::zeros(7, model.nv());
        a.view_mut((0, base), (7, 7)).fill_with_identity();
        assert_eq!(out.a, a);
        let qj = q.rows(qb, 7).into_owned();
        let vj = v.rows(base, 7).into_owned();
        let expected = &qdd_ref + (&qd_ref - vj) * 10.0 + (&q_ref - qj) * 25.0;
        assert_close(&out.b, &expected, 1e-12, "postural b");
    }
}

#[test]
fn com_rows_are_the_com_jacobian_and_minus_its_jdot_v() {
    for floating in [false, true] {
        let model = spatial(floating);
        let mut rng = Rng::new(7);
        let q = rng.configuration(&model);
        let v = rng.vector(model.nv(), -1.0, 1.0);
        let a = rng.vector(model.nv(), -2.0, 2.0);
        let mut data = Data::new(&model);
        set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        let t = task(&model, "com", CoM::new(&model, &data).unwrap());
        t.with_leaf(|t| {
            t.kernel_as::<CoM>()
                .unwrap()
                .gains_mut()
                .set_kp(0.0)
                .unwrap()
        })
        .unwrap();
        let out = task_rows(&t, &model, &mut data);
        let mut jc = DMatrix::zeros(3, model.nv());
        com_jacobian(&model, &mut data, &mut jc);
        assert!((&out.a - &jc).amax() < 1e-14);
        let com_rate = rate(&model, &q, &v, &a, |d| {
            let mut j = DMatrix::zeros(3, model.nv());
            com_jacobian(&model, d, &mut j);
            j * d.v()
        });
        assert_close(&(&out.a * &a - &out.b), &com_rate, 1e-6, "J_c q̈ + J̇_c v");
        // With gains and references: b = a_ref + Kd (v_ref − J_c v) + Kp (c_ref − c) − J̇_c v.
        let (c_ref, v_ref, a_ref) = (
            rng.vec3(-1.0, 1.0),
            rng.vec3(-1.0, 1.0),
            rng.vec3(-1.0, 1.0),
        );
        t.with_leaf(|t| {
            let k = t.kernel_as::<CoM>().unwrap();
            k.set_reference(&c_ref, &v_ref, &a_ref).unwrap();
            k.gains_mut().set_kp(16.0).unwrap();
        })
        .unwrap();
        let b = task_rows(&t, &model, &mut data).b;
        let c = t
            .with_leaf(|t| *t.kernel_as::<CoM>().unwrap().actual_position())
            .unwrap();
        let cdot: Vector3<f64> = (&jc * &v).fixed_rows::<3>(0).into_owned();
        let expected = a_ref + (v_ref - cdot) * 8.0 + (c_ref - c) * 16.0;
        let expected = DVector::from_column_slice(expected.as_slice()) + &out.b;
        assert_close(&b, &expected, 1e-12, "CoM b");
    }
}

/// Simulate `q̈ = x` (semi-implicit Euler) under `stack` for `steps` steps.
fn double_integrator(
    model: &Model,
    stack: AutoStack,
    q: &mut DVector<f64>,
    v: &mut DVector<f64>,
    dt: f64,
    steps: usize,
) {
    let mut data = Data::new(model);
    let mut solver = ihqp_active_set(stack.clone());
    for _ in 0..steps {
        set_qv(model, &mut data, q, v);
        stack.update(model, &mut data).unwrap();
        let a = solver.solve().unwrap().clone();
        semi_implicit_euler(q, v, &a, dt);
    }
    set_qv(model, &mut data, q, v);
    stack.update(model, &mut data).unwrap();
}

#[test]
fn cartesian_over_postural_converges_on_a_double_integrator() {
    let model = spatial(false);
    let mut rng = Rng::new(8);
    let q_goal = rng.configuration(&model);
    let goal = *data_at_rest(&model, &q_goal).frame_pose(model.frame_id("tool").unwrap());
    let mut q = rng.configuration(&model) * 0.2 + &q_goal * 0.8;
    let mut v = DVector::zeros(7);
    let data = data_at_rest(&model, &q);
    let cart = task(
        &model,
        "cart",
        Cartesian::new(&model, &data, "tool", "world").unwrap(),
    );
    cartesian_kernel(&cart, |k| k.set_pose_reference(&goal).unwrap());
    let post = task(&model, "post", Postural::new(&model, &data).unwrap());
    let stack = AutoStack::new(cart.clone())
        .hard(AutoStack::new(post))
        .unwrap();
    double_integrator(&model, stack, &mut q, &mut v, 0.002, 2000);
    let e = cartesian_kernel(&cart, |k| *k.error());
    assert!(e.norm() < 1e-6, "residual error {e}");
    assert!(cartesian_kernel(&cart, |k| k.actual_twist().norm()) < 1e-5);
}

#[test]
fn postural_and_com_converge_on_a_double_integrator() {
    let model = spatial(false);
    let mut rng = Rng::new(9);
    let mut q = rng.configuration(&model);
    let mut v = rng.vector(7, -1.0, 1.0);
    let data = data_at_rest(&model, &q);
    let q_ref = rng.configuration(&model);
    let post = task(&model, "post", Postural::new(&model, &data).unwrap());
    post.with_leaf(|t| {
        t.kernel_as::<Postural>()
            .unwrap()
            .set_position_reference(q_ref.as_slice())
            .unwrap()
    })
    .unwrap();
    double_integrator(
        &model,
        AutoStack::new(post.clone()),
        &mut q,
        &mut v,
        0.002,
        2000,
    );
    assert!((&q - &q_ref).amax() < 1e-6 && v.amax() < 1e-5, "q = {q}");

    let com_goal = wbc::model::center_of_mass(&model, &data_at_rest(&model, &(&q_ref * 0.9)));
    let com = task(&model, "com", CoM::new(&model, &data).unwrap());
    com.with_leaf(|t| {
        t.kernel_as::<CoM>()
            .unwrap()
            .set_position_reference(&com_goal)
            .unwrap()
    })
    .unwrap();
    let post2 = task(
        &model,
        "post2",
        Postural::new(&model, &data_at_rest(&model, &q)).unwrap(),
    );
    let stack = AutoStack::new(com.clone())
        .hard(AutoStack::new(post2))
        .unwrap();
    double_integrator(&model, stack, &mut q, &mut v, 0.002, 2000);
    let c = com
        .with_leaf(|t| t.kernel_as::<CoM>().unwrap().error())
        .unwrap();
    assert!(c.norm() < 1e-6, "CoM error {c}");
}

#[test]
fn the_arm_frames_have_jacobians() {
    // The test arm is well formed: its hand Jacobian has full rank at home.
    let model = arm();
    let data = data_at_rest(&model, &arm_home());
    let mut j = DMatrix::zeros(6, 7);
    frame_jacobian(&model, &data, model.frame_id("hand").unwrap(), &mut j);
    assert_eq!(j.rank(1e-9), 6);
}
