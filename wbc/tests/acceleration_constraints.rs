//! Acceleration-level constraints: the viability joint limits never cross and keep the joints
//! within their limits under semi-implicit Euler; velocity limits; torque rows against inverse
//! dynamics and through iHQP; collision rows against finite differences of the distances.

mod support;

use nalgebra::{DMatrix, DVector, Vector3};
use support::acceleration::*;
use support::velocity::*;
use support::{data_at_rest, set_qv};
use wbc::constraints::acceleration::{
    viable_acceleration_bounds, AccelerationDamper, Capsule, CollisionAvoidance, JointLimits,
    Obstacle, TorqueLimits, VelocityLimits,
};
use wbc::constraints::{velocity, ConstraintRef};
use wbc::model::{
    frame_jacobian, frame_jacobian_at, inverse_dynamics, mass_matrix, set_state, Data, Model,
};
use wbc::stack::AutoStack;
use wbc::tasks::acceleration::{computed_torque, Postural};
use wbc::variables::OptvarHelper;

/// (q_min, q_max, v_max, a_max, dt) of the sweeps.
const CASES: [(f64, f64, f64, f64, f64); 5] = [
    (-1.0, 1.0, 2.0, 10.0, 0.002),
    (-0.1, 3.7, 2.6, 5.0, 0.01),
    (0.0, 0.05, 1.0, 50.0, 0.002),
    (-1.0, 1.0, 2.0, f64::INFINITY, 0.002),
    (-0.5, 0.5, 3.0, 0.5, 0.05),
];

/// Viable: within the velocity limit and able to stop before both limits braking at `a`.
fn viable(q: f64, v: f64, (lo, hi, vmax, a, _): (f64, f64, f64, f64, f64)) -> bool {
    let brake = |s: f64| {
        if a.is_finite() {
            s * s / (2.0 * a)
        } else {
            0.0
        }
    };
    v.abs() <= vmax && q + brake(v.max(0.0)) <= hi && q - brake(v.min(0.0)) >= lo
}

fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
    // Denser near the ends: the limits are where the bounds bite.
    (0..=n).map(move |i| {
        let s = i as f64 / n as f64;
        let s = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
        lo + (hi - lo) * s
    })
}

#[test]
fn viability_bounds_never_cross_near_the_limits() {
    for case in CASES {
        let (lo, hi, vmax, a, dt) = case;
        let mut viable_states = 0;
        for q in grid(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo), 400) {
            for v in grid(-3.0 * vmax, 3.0 * vmax, 400) {
                let (l, u) = viable_acceleration_bounds(q, v, (lo, hi), vmax, a, dt);
                // Never crossed, viable or not.
                assert!(
                    l <= u,
                    "l = {l} > u = {u} at q = {q}, v = {v}, case {case:?}"
                );
                assert!(l.is_finite() || a.is_infinite(), "{l}");
                if viable(q, v, case) {
                    viable_states += 1;
                    // Not conservative: braking at a_max or the limits themselves are reached.
                    let w = v + dt * u;
                    let next = q + dt * w;
                    let tight = (u - a).abs() < 1e-9
                        || (w - vmax).abs() < 1e-9
                        || (next
                            + if a.is_finite() {
                                w.max(0.0).powi(2) / (2.0 * a)
                            } else {
                                0.0
                            }
                            - hi)
                            .abs()
                            < 1e-9;
                    assert!(
                        tight,
                        "u = {u} is not tight at q = {q}, v = {v}, case {case:?}"
                    );
                }
            }
        }
        assert!(viable_states > 1_000, "{viable_states}");
    }
}

#[test]
fn extreme_admissible_accelerations_keep_the_joint_within_its_limits() {
    let mut rng = Rng::new(11);
    for case in CASES {
        let (lo, hi, vmax, a, dt) = case;
        let tol = 1e-9 * (1.0 + hi.abs().max(lo.abs()));
        for q0 in grid(lo, hi, 30) {
            for v0 in grid(-vmax, vmax, 30) {
                if !viable(q0, v0, case) {
                    continue;
                }
                // Policies: always the upper bound, always the lower bound, bang-bang, random.
                for policy in 0..4 {
                    let (mut q, mut v) = (q0, v0);
                    for k in 0..400 {
                        let (l, u) = viable_acceleration_bounds(q, v, (lo, hi), vmax, a, dt);
                        assert!(l <= u, "crossed after {k} steps at q = {q}, v = {v}");
                        let acc = match policy {
                            0 => u,
                            1 => l,
                            2 => {
                                if (k / 25) % 2 == 0 {
                                    u
                                } else {
                                    l
                                }
                            }
                            _ => l + (u - l) * rng.uniform(0.0, 1.0),
                        };
                        v += dt * acc;
                        q += dt * v;
                        assert!(
                            q <= hi + tol && q >= lo - tol && v.abs() <= vmax + tol,
                            "left the limits: q = {q}, v = {v} after {k} steps from \
                             ({q0}, {v0}), policy {policy}, case {case:?}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn joint_limits_kernel_gives_the_viability_bounds_of_each_joint() {
    let model = arm();
    let mut rng = Rng::new(12);
    let mut data = data_at_rest(&model, &arm_home());
    let mut c = constraint(
        &model,
        "jl",
        JointLimits::new(&model, &mut data, 0.002).unwrap(),
    );
    let m = mass_matrix(&model, &mut data).clone();
    let a_max = c.kernel_as::<JointLimits>().unwrap().a_max().clone();
    for j in 0..7 {
        let expected = 0.5 * EFFORT[j] / m[(j, j)];
        assert!((a_max[j] - expected).abs() < 1e-12, "default a_max");
    }
    for _ in 0..20 {
        let q = DVector::from_fn(7, |j, _| rng.uniform(Q_LIMITS[j].0, Q_LIMITS[j].1));
        let v = rng.vector(7, -2.0, 2.0);
        set_qv(&model, &mut data, &q, &v);
        let out = constraint_rows(&mut c, &model, &mut data);
        assert_eq!(out.bound_offset, Some(0));
        for j in 0..7 {
            let (l, u) =
                viable_acceleration_bounds(q[j], v[j], Q_LIMITS[j], V_MAX[j], a_max[j], 0.002);
            assert_eq!((out.l[j], out.u[j]), (l, u));
        }
    }
}

#[test]
fn velocity_limits_bound_the_next_velocity() {
    let model = spatial(true);
    let mut rng = Rng::new(13);
    let q = rng.configuration(&model);
    let v = rng.vector(model.nv(), -3.0, 3.0);
    let mut data = Data::new(&model);
    set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
    let dt = 0.004;
    let mut c = constraint(&model, "vl", VelocityLimits::new(&model, dt).unwrap());
    let out = constraint_rows(&mut c, &model, &mut data);
    for i in 0..6 {
        assert!(out.l[i] == f64::NEG_INFINITY && out.u[i] == f64::INFINITY);
    }
    for i in 6..13 {
        assert!((v[i] + dt * out.u[i] - 2.0).abs() < 1e-12);
        assert!((v[i] + dt * out.l[i] + 2.0).abs() < 1e-12);
    }
}

#[test]
fn torque_rows_reproduce_inverse_dynamics() {
    let model = arm();
    let mut rng = Rng::new(14);
    let mut data = Data::new(&model);
    let mut c = constraint(&model, "tl", TorqueLimits::new(&model));
    for _ in 0..10 {
        let (q, v, a) = (
            rng.vector(7, -2.0, 2.0),
            rng.vector(7, -2.0, 2.0),
            rng.vector(7, -5.0, 5.0),
        );
        set_qv(&model, &mut data, &q, &v);
        let out = constraint_rows(&mut c, &model, &mut data);
        let tau_max = DVector::from_column_slice(&EFFORT);
        // C a + h = M a + h with h = −l − τ_max.
        let tau = &out.c * &a - &out.l - &tau_max;
        let id = inverse_dynamics(&model, &mut data, a.as_slice())
            .unwrap()
            .clone();
        assert_close(&tau, &id, 1e-10, "torque rows");
        assert_close(
            &(&out.u - &out.l),
            &(tau_max * 2.0),
            1e-12,
            "u - l = 2 τ_max",
        );
        let ct = computed_torque(&model, &mut data, a.as_slice()).unwrap();
        assert_close(&ct, &id, 0.0, "computed_torque");
    }
}

#[test]
fn torque_rows_with_contact_forces_on_a_floating_base_keep_the_actuated_rows() {
    let model = spatial(true);
    let nv = model.nv();
    let vars = OptvarHelper::new(&[("qddot", nv), ("f", 3), ("w", 6)]).unwrap();
    let mut c = TorqueLimits::constraint(
        "tl",
        &model,
        &vars.get_variable("qddot").unwrap(),
        &[
            (vars.get_variable("f").unwrap(), "tool"),
            (vars.get_variable("w").unwrap(), "l3"),
        ],
    )
    .unwrap();
    let mut rng = Rng::new(15);
    let q = rng.configuration(&model);
    let v = rng.vector(nv, -1.0, 1.0);
    let x = rng.vector(nv + 9, -3.0, 3.0);
    let mut data = Data::new(&model);
    set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
    let out = constraint_rows(&mut c, &model, &mut data);
    assert_eq!(out.c.shape(), (7, nv + 9));
    let a = x.rows(0, nv).into_owned();
    let mut expected = inverse_dynamics(&model, &mut data, a.as_slice())
        .unwrap()
        .clone();
    let mut j = DMatrix::zeros(6, nv);
    frame_jacobian(&model, &data, model.frame_id("tool").unwrap(), &mut j);
    expected -= j.rows(0, 3).transpose() * x.rows(nv, 3);
    frame_jacobian(&model, &data, model.frame_id("l3").unwrap(), &mut j);
    expected -= j.transpose() * x.rows(nv + 3, 6);
    let tau = &out.c * &x - &out.l - DVector::from_element(7, 40.0);
    assert_close(
        &tau,
        &expected.rows(6, 7).into_owned(),
        1e-10,
        "actuated rows",
    );
}

#[test]
fn an_ihqp_solve_respects_the_torque_limits() {
    let model = arm();
    let mut rng = Rng::new(16);
    let mut data = data_at_rest(&model, &arm_home());
    let post = task(&model, "post", Postural::new(&model, &data).unwrap());
    post.with_leaf(|t| {
        t.kernel_as::<Postural>()
            .unwrap()
            .gains_mut()
            .set_kp(1e4)
            .unwrap()
    })
    .unwrap();
    let limits = ConstraintRef::new(constraint(&model, "tl", TorqueLimits::new(&model)));
    let mut stack = AutoStack::new(post.clone());
    stack.add_constraint(&limits).unwrap();
    let mut solver = ihqp_active_set(stack.clone());
    let mut saturated = 0;
    for _ in 0..50 {
        let q = rng.vector(7, -2.0, 2.0);
        let v = rng.vector(7, -2.0, 2.0);
        let q_ref = rng.vector(7, -2.0, 2.0);
        post.with_leaf(|t| {
            t.kernel_as::<Postural>()
                .unwrap()
                .set_position_reference(q_ref.as_slice())
                .unwrap()
        })
        .unwrap();
        set_qv(&model, &mut data, &q, &v);
        stack.update(&model, &mut data).unwrap();
        let a = solver.solve().unwrap().clone();
        let tau = computed_torque(&model, &mut data, a.as_slice()).unwrap();
        for j in 0..7 {
            assert!(
                tau[j].abs() <= EFFORT[j] + 1e-9,
                "τ{j} = {} > {}",
                tau[j],
                EFFORT[j]
            );
            if tau[j].abs() > EFFORT[j] - 1e-6 {
                saturated += 1;
            }
        }
    }
    assert!(
        saturated > 50,
        "the limits were hardly active ({saturated})"
    );
}

/// A link sphere on the arm's hand against a ball, and capsules against each other.
fn collision(model: &Model, params: AccelerationDamper) -> CollisionAvoidance {
    let mut ca = CollisionAvoidance::new(model, params).unwrap();
    ca.add_link_capsule(
        model,
        "hand",
        "hand",
        Capsule::sphere(Vector3::new(0.0, 0.0, 0.03), 0.04),
    )
    .unwrap();
    let capsule = Capsule {
        p0: Vector3::zeros(),
        p1: Vector3::new(0.0, 0.0, 0.25),
        radius: 0.05,
    };
    ca.add_link_capsule(model, "upper", "link2", capsule)
        .unwrap();
    ca.add_link_capsule(model, "fore", "link5", capsule)
        .unwrap();
    ca.add_obstacle("ball", Obstacle::sphere(Vector3::new(0.5, 0.1, 0.4), 0.1))
        .unwrap();
    ca.add_pair("hand", "ball").unwrap();
    ca.add_pair("fore", "upper").unwrap();
    ca
}

#[test]
fn collision_rows_are_those_of_the_velocity_constraint_and_the_sphere_acceleration_matches() {
    let model = arm();
    let params = AccelerationDamper {
        influence_distance: 10.0,
        ..AccelerationDamper::with_dt(0.002)
    };
    let mut acc = constraint(&model, "ca", collision(&model, params));
    // The velocity constraint on the same pairs.
    let mut vel_kernel = velocity::CollisionAvoidance::new(
        &model,
        velocity::DamperParameters {
            influence_distance: 10.0,
            ..Default::default()
        },
    )
    .unwrap();
    let sphere = Capsule::sphere(Vector3::new(0.0, 0.0, 0.03), 0.04);
    vel_kernel
        .add_link_capsule(&model, "hand", "hand", sphere)
        .unwrap();
    let capsule = Capsule {
        p0: Vector3::zeros(),
        p1: Vector3::new(0.0, 0.0, 0.25),
        radius: 0.05,
    };
    vel_kernel
        .add_link_capsule(&model, "upper", "link2", capsule)
        .unwrap();
    vel_kernel
        .add_link_capsule(&model, "fore", "link5", capsule)
        .unwrap();
    vel_kernel
        .add_obstacle("ball", Obstacle::sphere(Vector3::new(0.5, 0.1, 0.4), 0.1))
        .unwrap();
    vel_kernel.add_pair("hand", "ball").unwrap();
    vel_kernel.add_pair("fore", "upper").unwrap();
    let mut vel = constraint(&model, "cv", vel_kernel);
    let mut rng = Rng::new(17);
    let hand = model.frame_id("hand").unwrap();
    for _ in 0..5 {
        let q = &arm_home() + rng.vector(7, -0.3, 0.3);
        let v = rng.vector(7, -1.0, 1.0);
        let a = rng.vector(7, -3.0, 3.0);
        let mut data = Data::new(&model);
        set_qv(&model, &mut data, &q, &v);
        let out = constraint_rows(&mut acc, &model, &mut data);
        let out_v = constraint_rows(&mut vel, &model, &mut data);
        assert_close(
            &DVector::from_column_slice(out.c.as_slice()),
            &DVector::from_column_slice(out_v.c.as_slice()),
            0.0,
            "rows",
        );
        // Pair 0, a sphere on the hand against a ball: d̈ = C a + drift + ‖(I − n nᵀ) ṗ‖² / D.
        let ca = acc.kernel_as::<CollisionAvoidance>().unwrap();
        let closest = ca.closest_points(&data, 0).unwrap();
        let d_dot = out.c.row(0).dot(&v.transpose());
        let drift = params.min_acceleration(closest.distance, d_dot) - out.l[0];
        let mut j = DMatrix::zeros(6, 7);
        frame_jacobian_at(&model, &data, hand, &Vector3::new(0.0, 0.0, 0.03), &mut j);
        let p_dot: Vector3<f64> = (j.rows(0, 3) * &v).fixed_rows::<3>(0).into_owned();
        let n = closest.normal;
        let tangential = p_dot - n * n.dot(&p_dot);
        let core = closest.distance + 0.04 + 0.1;
        let predicted = out.c.row(0).dot(&a.transpose()) + drift + tangential.norm_squared() / core;
        let h = 1e-4;
        let distance_at = |t: f64| {
            let qt = &q + &v * t + &a * (t * t / 2.0);
            let d = data_at_rest(&model, &qt);
            ca.closest_points(&d, 0).unwrap().distance
        };
        let fd = (distance_at(h) - 2.0 * distance_at(0.0) + distance_at(-h)) / (h * h);
        assert!((predicted - fd).abs() < 1e-5, "d̈ = {predicted}, FD {fd}");
        assert!((closest.distance - ca.distances()[0]).abs() < 1e-15);
    }
}

#[test]
fn collision_rows_beyond_the_influence_distance_are_inactive() {
    let model = arm();
    let params = AccelerationDamper {
        influence_distance: 0.02,
        safety_distance: 0.01,
        ..AccelerationDamper::with_dt(0.002)
    };
    let mut c = constraint(&model, "ca", collision(&model, params));
    let mut data = data_at_rest(&model, &arm_home());
    let out = constraint_rows(&mut c, &model, &mut data);
    let distances = c
        .kernel_as::<CollisionAvoidance>()
        .unwrap()
        .distances()
        .to_vec();
    for (i, d) in distances.iter().enumerate() {
        if *d >= 0.02 {
            assert_eq!(out.l[i], f64::NEG_INFINITY);
            assert!(out.c.row(i).iter().all(|&x| x == 0.0));
        }
    }
    assert!(out.u.iter().all(|&u| u == f64::INFINITY));
}
