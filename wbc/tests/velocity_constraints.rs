//! Velocity-level constraints: joint and velocity limits as bounds, Cartesian half-spaces and
//! collision avoidance rows against finite differences, and closed loops through iHQP.

mod support;

use nalgebra::{DMatrix, DVector, Isometry3, Vector3};
use support::velocity::*;
use support::{data_at_rest, integrate, set_q};
use wbc::constraints::velocity::{
    Capsule, CartesianPosition, CollisionAvoidance, DamperParameters, JointLimits, Obstacle,
    VelocityLimits,
};
use wbc::constraints::{Constraint, ConstraintRef};
use wbc::model::Model;
use wbc::solvers::active_set::ActiveSet;
use wbc::solvers::backend::QpBackend;
use wbc::solvers::ihqp::IHqp;
use wbc::stack::AutoStack;
use wbc::tasks::velocity::{Cartesian, Postural};

const H: f64 = 1e-6;

fn ihqp(stack: AutoStack) -> IHqp {
    let factory = |n: usize, m: usize| -> Box<dyn QpBackend> { Box::new(ActiveSet::new(n, m)) };
    IHqp::new(stack, 1e-9, &factory).unwrap()
}

#[test]
fn joint_limits_stop_the_joint_exactly_at_the_limit_after_one_step() {
    let model = spatial(false);
    let dt = 0.01;
    let (q_min, q_max) = (model.q_min().clone(), model.q_max().clone());
    let mut q = DVector::zeros(7);
    q[2] = q_max[2] - 1e-3;
    q[4] = q_min[4] + 2e-3;
    let mut data = data_at_rest(&model, &q);
    // A postural task that pulls both joints far beyond their limits.
    let post = task(&model, "post", Postural::new(&model, &data));
    let mut q_ref = q.clone();
    q_ref[2] = 10.0;
    q_ref[4] = -10.0;
    post.with_leaf(|t| {
        t.kernel_as::<Postural>()
            .unwrap()
            .set_reference(q_ref.as_slice())
            .unwrap()
    })
    .unwrap();
    post.with_leaf(|t| t.set_lambda(1.0 / dt).unwrap()).unwrap();
    let limits = ConstraintRef::new(constraint(
        &model,
        "limits",
        JointLimits::new(&model, dt).unwrap(),
    ));
    let mut stack = AutoStack::new(post);
    stack.add_constraint(&limits).unwrap();
    stack.update(&model, &mut data).unwrap();
    let mut solver = ihqp(stack);
    let qdot = solver.solve().unwrap().clone();
    let next = &q + &qdot * dt;
    assert!(
        (next[2] - q_max[2]).abs() < 1e-9,
        "joint 2 at {} (limit {})",
        next[2],
        q_max[2]
    );
    assert!(
        (next[4] - q_min[4]).abs() < 1e-9,
        "joint 4 at {} (limit {})",
        next[4],
        q_min[4]
    );
    assert!((0..7).all(|j| next[j] <= q_max[j] + 1e-12 && next[j] >= q_min[j] - 1e-12));
}

#[test]
fn joint_limit_bounds_scale_with_the_gain_and_leave_the_base_free() {
    let model = spatial(true);
    let dt = 0.002;
    let q = Rng::new(31).configuration(&model);
    let mut data = data_at_rest(&model, &q);
    let mut kernel = JointLimits::new(&model, dt).unwrap();
    kernel.set_gain(0.5).unwrap();
    let mut c = constraint(&model, "limits", kernel);
    let out = constraint_rows(&mut c, &model, &mut data);
    assert_eq!(out.bound_offset, Some(0));
    for i in 0..6 {
        assert!(out.l[i] == f64::NEG_INFINITY && out.u[i] == f64::INFINITY);
    }
    for j in 0..7 {
        let (vi, qj) = (model.joint_v_index(j), q[model.joint_q_index(j)]);
        assert!((out.u[vi] - 0.5 * (model.q_max()[j] - qj) / dt).abs() < 1e-9);
        assert!((out.l[vi] - 0.5 * (model.q_min()[j] - qj) / dt).abs() < 1e-9);
    }
}

#[test]
fn velocity_limits_are_the_urdf_limits_on_the_joints() {
    let model = spatial(true);
    let mut data = data_at_rest(&model, &model.neutral_configuration());
    let mut kernel = VelocityLimits::new(&model);
    kernel.scale_limits(0.5).unwrap();
    let mut c = constraint(&model, "vlim", kernel);
    let out = constraint_rows(&mut c, &model, &mut data);
    assert!(out.u.rows(0, 6).iter().all(|&u| u == f64::INFINITY));
    assert_close(
        &out.u.rows(6, 7).into_owned(),
        &DVector::from_element(7, 1.0),
        0.0,
        "0.5 * 2 rad/s",
    );
    assert_close(
        &out.l.rows(6, 7).into_owned(),
        &DVector::from_element(7, -1.0),
        0.0,
        "lower",
    );
}

#[test]
fn cartesian_position_rows_are_the_rate_of_the_plane_distances() {
    for floating in [false, true] {
        let model = spatial(floating);
        let mut rng = Rng::new(32);
        let q = rng.configuration(&model);
        let mut data = data_at_rest(&model, &q);
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 0.0, 2.0, 1.0, -0.5, 0.3, 1.0]);
        let d = DVector::from_vec(vec![0.5, 1.0, 0.2]);
        let dt = 0.01;
        let mut kernel = CartesianPosition::new(&model, "tool", &a, &d, dt).unwrap();
        kernel.set_offset(&Vector3::new(0.02, 0.0, 0.1)).unwrap();
        let mut c = constraint(&model, "box", kernel);
        let out = constraint_rows(&mut c, &model, &mut data);
        let slack = |c: &mut Constraint, q: &DVector<f64>| {
            let data = data_at_rest(&model, q);
            c.kernel_as::<CartesianPosition>().unwrap().slack(&data)
        };
        let dir = rng.vector(model.nv(), -1.0, 1.0);
        let fd = (slack(&mut c, &integrate(&model, &q, &dir, H))
            - slack(&mut c, &integrate(&model, &q, &dir, -H)))
            / (2.0 * H);
        assert_close(&fd, &(-(&out.c * &dir)), 1e-6, "d slack = -C qdot");
        assert_close(&out.u, &(slack(&mut c, &q) / dt), 1e-9, "u = slack / dt");
        assert!(out.l.iter().all(|&l| l == f64::NEG_INFINITY));
    }
}

/// A collision model of the spatial chain with every kind of pair.
fn collision_model(model: &Model, params: DamperParameters) -> CollisionAvoidance {
    let mut ca = CollisionAvoidance::new(model, params).unwrap();
    let capsule = |r| Capsule {
        p0: Vector3::zeros(),
        p1: Vector3::new(0.05, 0.0, 0.2),
        radius: r,
    };
    ca.add_link_capsule(model, "upper", "l2", capsule(0.05))
        .unwrap();
    ca.add_link_capsule(model, "forearm", "l5", capsule(0.04))
        .unwrap();
    ca.add_link_capsule(
        model,
        "hand",
        "tool",
        Capsule::sphere(Vector3::new(0.0, 0.0, 0.05), 0.03),
    )
    .unwrap();
    ca.add_obstacle("ball", Obstacle::sphere(Vector3::new(0.4, 0.1, 0.6), 0.1))
        .unwrap();
    ca.add_obstacle(
        "pole",
        Obstacle::capsule(
            Vector3::new(-0.3, 0.3, 0.0),
            Vector3::new(-0.3, 0.4, 1.2),
            0.05,
        ),
    )
    .unwrap();
    let table = Isometry3::new(Vector3::new(0.3, -0.4, 0.2), Vector3::new(0.2, -0.1, 0.4));
    ca.add_obstacle(
        "table",
        Obstacle::cuboid(table, Vector3::new(0.3, 0.2, 0.05)),
    )
    .unwrap();
    for (a, b) in [
        ("hand", "ball"),
        ("forearm", "pole"),
        ("hand", "table"),
        ("forearm", "table"),
        ("upper", "hand"),
        ("hand", "upper"),
    ] {
        ca.add_pair(a, b).unwrap();
    }
    ca
}

fn pair_distances(c: &mut Constraint, model: &Model, q: &DVector<f64>) -> DVector<f64> {
    let data = data_at_rest(model, q);
    let ca = c.kernel_as::<CollisionAvoidance>().unwrap();
    let n = ca.pairs().len();
    DVector::from_fn(n, |i, _| ca.closest_points(&data, i).unwrap().distance)
}

#[test]
fn collision_rows_are_the_rate_of_the_distances() {
    for floating in [false, true] {
        let model = spatial(floating);
        let params = DamperParameters {
            influence_distance: 100.0,
            safety_distance: 0.01,
            gain: 0.5,
        };
        let mut c = constraint(&model, "collisions", collision_model(&model, params));
        let mut rng = Rng::new(33);
        for _ in 0..10 {
            let q = rng.configuration(&model);
            let mut data = data_at_rest(&model, &q);
            let out = constraint_rows(&mut c, &model, &mut data);
            let dir = rng.vector(model.nv(), -1.0, 1.0);
            let plus = pair_distances(&mut c, &model, &integrate(&model, &q, &dir, H));
            let minus = pair_distances(&mut c, &model, &integrate(&model, &q, &dir, -H));
            let fd = (plus - minus) / (2.0 * H);
            assert_close(&fd, &(&out.c * &dir), 1e-5, "d distance = C qdot");
            let d = pair_distances(&mut c, &model, &q);
            let expected = d.map(|d| -0.5 * (d - 0.01) / (100.0 - 0.01));
            assert_close(&out.l, &expected, 1e-12, "damper lower bound");
            let kernel = c.kernel_as::<CollisionAvoidance>().unwrap();
            assert_close(
                &DVector::from_column_slice(kernel.distances()),
                &d,
                0.0,
                "distances",
            );
        }
    }
}

#[test]
fn pairs_beyond_the_influence_distance_are_inactive_rows() {
    let model = spatial(false);
    let params = DamperParameters {
        influence_distance: 0.05,
        safety_distance: 0.01,
        gain: 1.0,
    };
    let mut kernel = collision_model(&model, params);
    // Far from everything; then bring the ball onto the hand.
    let q = DVector::zeros(7);
    let data = data_at_rest(&model, &q);
    kernel
        .set_obstacle_pose("ball", &Isometry3::translation(5.0, 5.0, 5.0))
        .unwrap();
    assert_eq!(kernel.pairs()[0], ("hand".to_string(), "ball".to_string()));
    let hand = kernel.closest_points(&data, 0).unwrap().on_a;
    let mut c = constraint(&model, "collisions", kernel);
    let mut data = data_at_rest(&model, &q);
    let out = constraint_rows(&mut c, &model, &mut data);
    assert_eq!(out.c.nrows(), 6, "one row per pair");
    assert_eq!(out.l[0], f64::NEG_INFINITY);
    assert_eq!(out.c.row(0).amax(), 0.0);
    let at = hand + Vector3::new(0.0, 0.0, 0.03 + 0.1 + 0.02);
    c.kernel_as::<CollisionAvoidance>()
        .unwrap()
        .set_obstacle_pose("ball", &Isometry3::translation(at.x, at.y, at.z))
        .unwrap();
    let out = constraint_rows(&mut c, &model, &mut data);
    let d = c.kernel_as::<CollisionAvoidance>().unwrap().distances()[0];
    assert!((d - 0.02).abs() < 1e-9, "distance {d}");
    assert!((out.l[0] + (0.02 - 0.01) / (0.05 - 0.01)).abs() < 1e-9);
    assert!(out.u.iter().all(|&u| u == f64::INFINITY));
}

#[test]
fn adding_a_pair_after_building_the_constraint_is_an_error() {
    let model = spatial(false);
    let mut c = constraint(
        &model,
        "collisions",
        collision_model(&model, DamperParameters::default()),
    );
    c.kernel_as::<CollisionAvoidance>()
        .unwrap()
        .add_pair("upper", "ball")
        .unwrap();
    let mut data = data_at_rest(&model, &DVector::zeros(7));
    let err = c.update(&model, &mut data).unwrap_err();
    assert!(err.to_string().contains("pairs cannot be added"), "{err}");
}

/// Closed loop: the hand is sent through a ball; the damper keeps it outside (at the safety
/// distance at worst) while joint and velocity limits hold. (With the `clarabel` back-end the
/// same loop stops at a level-1 `NumericalFailure` around step 100: the cascade's degenerate
/// faces leave the interior-point method no strictly feasible point; see the README.)
///
/// Its level-1 (postural) QPs are degenerate: the level-0 optimum fixes the hand, the collision row and two velocity bounds
/// are active there, and each of those rows lies in the span of the others plus the kept
/// level-0 rows; the back-end must recognise them as implied, not as a conflict.
#[test]
fn the_hand_never_enters_an_obstacle_in_its_way_active_set() {
    hand_through_a_ball(ihqp);
}

fn hand_through_a_ball(make_solver: fn(AutoStack) -> IHqp) {
    let model = spatial(false);
    let dt = 0.01;
    let mut q = DVector::from_vec(vec![0.1, 0.5, 0.0, 0.6, 0.0, 0.4, 0.0]);
    let mut data = data_at_rest(&model, &q);
    let cart = task(
        &model,
        "hand",
        Cartesian::new(&model, &data, "tool", "world").unwrap(),
    );
    let start = *data.frame_pose(model.frame_id("tool").unwrap());
    let goal = Isometry3::from_parts(
        (start.translation.vector + Vector3::new(0.0, 0.4, 0.0)).into(),
        start.rotation,
    );
    cart.with_leaf(|t| {
        t.kernel_as::<Cartesian>()
            .unwrap()
            .set_reference(&goal)
            .unwrap()
    })
    .unwrap();
    cart.with_leaf(|t| t.set_lambda(5.0).unwrap()).unwrap();
    let params = DamperParameters {
        influence_distance: 0.1,
        safety_distance: 0.02,
        gain: 0.5,
    };
    let mut ca = CollisionAvoidance::new(&model, params).unwrap();
    ca.add_link_capsule(
        &model,
        "hand",
        "tool",
        Capsule::sphere(Vector3::zeros(), 0.03),
    )
    .unwrap();
    let middle = start.translation.vector + Vector3::new(0.0, 0.2, 0.0);
    ca.add_obstacle("ball", Obstacle::sphere(middle, 0.05))
        .unwrap();
    ca.add_pair("hand", "ball").unwrap();
    let collisions = ConstraintRef::new(constraint(&model, "collisions", ca));
    let limits = ConstraintRef::new(constraint(
        &model,
        "limits",
        JointLimits::new(&model, dt).unwrap(),
    ));
    let vlim = ConstraintRef::new(constraint(&model, "vlim", VelocityLimits::new(&model)));
    let post = task(&model, "post", Postural::new(&model, &data));
    let mut stack = AutoStack::new(cart).hard(AutoStack::new(post)).unwrap();
    for c in [&collisions, &limits, &vlim] {
        stack.add_constraint(c).unwrap();
    }
    stack.update(&model, &mut data).unwrap();
    let mut solver = make_solver(stack);
    let mut closest = f64::INFINITY;
    for step in 0..300 {
        solver.stack().update(&model, &mut data).unwrap();
        let qdot = match solver.solve() {
            Ok(x) => x.clone(),
            Err(e) => {
                let x = solver.last_solution().clone();
                let out = collisions.with_leaf(|c| c.output().clone()).unwrap();
                panic!(
                    "step {step}: {e}; level-0 x = {x}; C x = {} l = {}",
                    &out.c * &x,
                    out.l
                );
            }
        };
        assert!((0..7).all(|j| qdot[j].abs() <= model.v_max()[j] * (1.0 + 1e-6)));
        q += qdot * dt;
        set_q(&model, &mut data, &q);
        let d = collisions
            .with_leaf(|c| {
                c.kernel_as::<CollisionAvoidance>()
                    .unwrap()
                    .closest_points(&data, 0)
                    .unwrap()
                    .distance
            })
            .unwrap();
        closest = closest.min(d);
        assert!((0..7).all(|j| q[j] <= model.q_max()[j] + 1e-6 && q[j] >= model.q_min()[j] - 1e-6));
    }
    assert!(
        closest > 0.015,
        "the hand came too close to the ball (distance {closest})"
    );
    assert!(
        closest < 0.1,
        "the test must bring the hand near the ball (closest {closest})"
    );
}
