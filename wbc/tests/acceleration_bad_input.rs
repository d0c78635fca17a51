//! Bad input to the acceleration-level tasks and constraints: clear `WbcError`s, never a panic
//! or a silently wrong answer.

mod support;

use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use support::acceleration::*;
use support::data_at_rest;
use support::velocity::*;
use wbc::constraints::acceleration::{
    AccelerationDamper, CollisionAvoidance, JointLimits, Obstacle, TorqueLimits, VelocityLimits,
};
use wbc::constraints::Constraint;
use wbc::model::{Data, ModelError};
use wbc::tasks::acceleration::{computed_torque, Cartesian, CoM, Gains, Postural};
use wbc::tasks::Task;
use wbc::variables::AffineHelper;
use wbc::WbcError;

fn message(e: WbcError) -> String {
    e.to_string()
}

#[test]
fn nan_and_negative_gains_are_refused_and_leave_the_gains_unchanged() {
    let mut g = Gains::new(6, 100.0).unwrap();
    let before = g.clone();
    for bad in [f64::NAN, f64::INFINITY, -1.0] {
        assert!(message(g.set_kp(bad).unwrap_err()).contains("Kp"));
        assert!(message(g.set_kd(bad).unwrap_err()).contains("Kd"));
    }
    let e = g.set_kp_diagonal(&[1.0; 5]).unwrap_err();
    assert!(matches!(e, WbcError::Dimension { .. }), "{e}");
    let e = g
        .set_kd_diagonal(&[1.0, 1.0, 1.0, f64::NAN, 1.0, 1.0])
        .unwrap_err();
    assert!(matches!(e, WbcError::NotFinite { .. }), "{e}");
    let e = g
        .set_kp_diagonal(&[1.0, 1.0, -1.0, 1.0, 1.0, 1.0])
        .unwrap_err();
    assert!(message(e).contains(">= 0"));
    let e = g.set_kp_matrix(&DMatrix::identity(3, 3)).unwrap_err();
    assert!(message(e).contains("6x6"));
    let mut asym = DMatrix::identity(6, 6);
    asym[(0, 1)] = 1.0;
    assert!(message(g.set_kd_matrix(&asym).unwrap_err()).contains("symmetric"));
    let indefinite = DMatrix::from_diagonal(&DVector::from_column_slice(&[
        1.0, 1.0, 1.0, 1.0, 1.0, -1.0,
    ])) + DMatrix::from_element(6, 6, 0.1);
    assert!(message(g.set_kp_matrix(&indefinite).unwrap_err()).contains("semidefinite"));
    assert_eq!(g, before);
    assert!(Gains::new(3, f64::NAN).is_err());
}

#[test]
fn nan_references_are_refused() {
    let model = spatial(false);
    let data = Data::new(&model);
    let mut cart = Cartesian::new(&model, &data, "tool", "world").unwrap();
    let before = *cart.reference();
    let bad_pose = Isometry3::from_parts(
        Translation3::new(f64::NAN, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
    assert!(matches!(
        cart.set_pose_reference(&bad_pose),
        Err(WbcError::NotFinite { .. })
    ));
    let mut twist = Vector6::zeros();
    twist[4] = f64::NAN;
    let e = cart
        .set_reference(&Isometry3::identity(), &twist, &Vector6::zeros())
        .unwrap_err();
    assert!(message(e).contains("twist"));
    let e = cart
        .set_reference(&Isometry3::identity(), &Vector6::zeros(), &(twist * 2.0))
        .unwrap_err();
    assert!(message(e).contains("acceleration"));
    assert_eq!(
        *cart.reference(),
        before,
        "a refused reference changes nothing"
    );

    let mut post = Postural::new(&model, &data).unwrap();
    let ok = [0.0; 7];
    let mut bad = [0.0; 7];
    bad[3] = f64::NAN;
    assert!(post.set_reference(&bad, &ok, &ok).is_err());
    assert!(post.set_reference(&ok, &bad, &ok).is_err());
    let e = post.set_reference(&ok, &ok, &bad).unwrap_err();
    assert!(message(e).contains("Postural reference acceleration"));
    let e = post.set_reference(&ok, &[0.0; 6], &ok).unwrap_err();
    assert!(matches!(e, WbcError::Dimension { .. }), "{e}");
    assert!(post.set_position_reference(&[0.0; 5]).is_err());

    let mut com = CoM::new(&model, &data).unwrap();
    let nan = Vector3::new(0.0, f64::NAN, 0.0);
    assert!(com
        .set_reference(&nan, &Vector3::zeros(), &Vector3::zeros())
        .is_err());
    assert!(com
        .set_reference(&Vector3::zeros(), &Vector3::zeros(), &nan)
        .is_err());
}

#[test]
fn unknown_frames_and_wrong_variable_sizes_are_refused() {
    let model = spatial(false);
    let data = Data::new(&model);
    assert!(matches!(
        Cartesian::new(&model, &data, "tol", "world"),
        Err(WbcError::Model(ModelError::UnknownFrame { .. }))
    ));
    let kernel = Postural::new(&model, &data).unwrap();
    let e = Task::new("post", Box::new(kernel), AffineHelper::identity(6))
        .err()
        .unwrap();
    assert!(matches!(e, WbcError::Dimension { .. }), "{e}");
    let e = Constraint::new(
        "tl",
        Box::new(TorqueLimits::new(&model)),
        AffineHelper::identity(8),
    )
    .err()
    .unwrap();
    assert!(message(e).contains("TorqueLimits"));
    assert!(TorqueLimits::with_contacts(&model, &[("tool", 4)]).is_err());
    assert!(TorqueLimits::with_contacts(&model, &[("nope", 3)]).is_err());
    let mut data = Data::new(&model);
    let e = computed_torque(&model, &mut data, &[0.0; 6]).unwrap_err();
    assert!(e.to_string().contains("qdd"), "{e}");
    assert!(computed_torque(&model, &mut data, &[f64::NAN; 7]).is_err());
}

#[test]
fn non_positive_dt_and_bad_limits_are_refused() {
    let model = arm();
    let mut data = data_at_rest(&model, &arm_home());
    for dt in [0.0, -0.002, f64::NAN, f64::INFINITY] {
        let e = JointLimits::new(&model, &mut data, dt).err().unwrap();
        assert!(message(e).contains("dt"));
        assert!(VelocityLimits::new(&model, dt).is_err());
        assert!(CollisionAvoidance::new(&model, AccelerationDamper::with_dt(dt)).is_err());
    }
    let mut jl = JointLimits::new(&model, &mut data, 0.002).unwrap();
    assert!(jl.set_dt(0.0).is_err());
    assert!(jl
        .set_acceleration_limits(&[1.0; 7].map(|x| x * 0.0))
        .is_err());
    assert!(jl.set_acceleration_limits(&[1.0; 6]).is_err());
    assert!(jl.set_acceleration_limits(&[f64::NAN; 7]).is_err());
    assert!(jl.set_velocity_limits(&[-1.0; 7]).is_err());
    assert!(jl.set_limits(&[1.0; 7], &[0.0; 7]).is_err());
    let mut vl = VelocityLimits::new(&model, 0.002).unwrap();
    assert!(vl.set_limits(&[f64::NAN; 7]).is_err());
    let mut tl = TorqueLimits::new(&model);
    assert!(tl.set_limits(&[-1.0; 7]).is_err());
    let damper = AccelerationDamper {
        kp: f64::NAN,
        ..AccelerationDamper::with_dt(0.002)
    };
    assert!(CollisionAvoidance::new(&model, damper).is_err());
    let inverted = AccelerationDamper {
        safety_distance: 0.2,
        ..AccelerationDamper::with_dt(0.002)
    };
    assert!(CollisionAvoidance::new(&model, inverted).is_err());
    let mut ca = CollisionAvoidance::new(&model, AccelerationDamper::with_dt(0.002)).unwrap();
    assert!(ca
        .add_obstacle("ball", Obstacle::sphere(Vector3::zeros(), -0.1))
        .is_err());
    assert!(ca.add_pair("hand", "ball").is_err());
}

#[test]
fn pairs_added_after_building_the_constraint_are_an_error() {
    let model = arm();
    let mut data = data_at_rest(&model, &arm_home());
    let ca = CollisionAvoidance::new(&model, AccelerationDamper::with_dt(0.002)).unwrap();
    let mut c = constraint(&model, "ca", ca);
    let k = c.kernel_as::<CollisionAvoidance>().unwrap();
    k.add_link_capsule(
        &model,
        "hand",
        "hand",
        wbc::constraints::acceleration::Capsule::sphere(Vector3::zeros(), 0.05),
    )
    .unwrap();
    k.add_obstacle("ball", Obstacle::sphere(Vector3::new(0.5, 0.0, 0.5), 0.1))
        .unwrap();
    k.add_pair("hand", "ball").unwrap();
    let e = c.update(&model, &mut data).unwrap_err();
    assert!(message(e).contains("cannot be added"));
}
