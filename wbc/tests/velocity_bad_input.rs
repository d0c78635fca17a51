//! Bad input to the velocity-level tasks and constraints: clear `WbcError`s, never a panic or
//! a silently wrong answer.

mod support;

use nalgebra::{DMatrix, DVector, Isometry3, Vector3, Vector6};
use support::velocity::*;
use wbc::constraints::velocity::{
    Capsule, CartesianPosition, CollisionAvoidance, DamperParameters, JointLimits, Obstacle,
    VelocityLimits,
};
use wbc::constraints::Constraint;
use wbc::model::{Data, ModelError};
use wbc::tasks::velocity::{Cartesian, CoM, Gaze, Manipulability, Postural};
use wbc::tasks::Task;
use wbc::variables::AffineHelper;
use wbc::WbcError;

#[test]
fn unknown_frames_name_the_closest_frames() {
    let model = spatial(false);
    let data = Data::new(&model);
    let err = Cartesian::new(&model, &data, "tol", "world").err().unwrap();
    match &err {
        WbcError::Model(ModelError::UnknownFrame { name, closest }) => {
            assert_eq!(name, "tol");
            assert!(closest.contains(&"tool".to_string()), "{closest:?}");
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(err.to_string().contains("unknown frame `tol`"), "{err}");
    assert!(err.to_string().contains("tool"), "{err}");
    assert!(Cartesian::new(&model, &data, "tool", "l22").is_err());
    assert!(matches!(
        Gaze::new(&model, &data, "head", &Vector3::x()),
        Err(WbcError::Model(ModelError::UnknownFrame { .. }))
    ));
    assert!(Manipulability::new(&model, "nope").is_err());
    let a = DMatrix::from_element(1, 3, 1.0);
    assert!(CartesianPosition::new(&model, "l9", &a, &DVector::zeros(1), 0.01).is_err());
    let mut ca = CollisionAvoidance::new(&model, DamperParameters::default()).unwrap();
    let err = ca.add_link_capsule(&model, "c", "link5", Capsule::sphere(Vector3::zeros(), 0.1));
    assert!(err.unwrap_err().to_string().contains("closest frames"));
}

#[test]
fn nan_references_are_refused() {
    let model = spatial(false);
    let data = Data::new(&model);
    let mut cart = Cartesian::new(&model, &data, "tool", "world").unwrap();
    let bad = Isometry3::translation(f64::NAN, 0.0, 0.0);
    let err = cart.set_reference(&bad).unwrap_err();
    assert!(
        matches!(err, WbcError::NotFinite { index: 0, .. }),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains("Cartesian reference translation[0] is not finite"),
        "{err}"
    );
    let mut twist = Vector6::zeros();
    twist[4] = f64::INFINITY;
    let err = cart
        .set_reference_with_twist(&Isometry3::identity(), &twist)
        .unwrap_err();
    assert!(
        matches!(err, WbcError::NotFinite { index: 4, .. }),
        "{err:?}"
    );
    let mut post = Postural::new(&model, &data);
    let mut q = vec![0.0; 7];
    q[3] = f64::NAN;
    let err = post.set_reference(&q).unwrap_err();
    assert!(
        matches!(err, WbcError::NotFinite { index: 3, .. }),
        "{err:?}"
    );
    let mut com = CoM::new(&model, &data);
    assert!(matches!(
        com.set_reference(&Vector3::new(0.0, f64::NAN, 0.0)),
        Err(WbcError::NotFinite { index: 1, .. })
    ));
    let mut gaze = Gaze::new(&model, &data, "tool", &Vector3::x()).unwrap();
    assert!(gaze.set_target(&Vector3::new(f64::NAN, 0.0, 0.0)).is_err());
    assert!(Gaze::new(&model, &data, "tool", &Vector3::zeros()).is_err());
    // The task keeps its previous reference after a refused one.
    assert!(post.reference().iter().all(|v| v.is_finite()));
}

#[test]
fn wrong_sizes_are_refused() {
    let model = spatial(true);
    let data = Data::new(&model);
    let mut post = Postural::new(&model, &data);
    let err = post.set_reference(&[0.0; 5]).unwrap_err();
    assert!(matches!(err, WbcError::Dimension { .. }), "{err:?}");
    assert!(
        err.to_string()
            .contains("expected 7 (movable joints) or 14 (nq)"),
        "{err}"
    );
    assert!(
        post.set_reference(&[0.0; 14]).is_ok(),
        "a whole configuration is fine"
    );
    assert!(post
        .set_reference_with_velocity(&[0.0; 7], &[0.0; 3])
        .is_err());
    // A task on a variable of the wrong size.
    let err = Task::new("post", Box::new(post), AffineHelper::identity(7))
        .err()
        .unwrap();
    assert!(matches!(err, WbcError::Dimension { .. }), "{err:?}");
    assert!(err.to_string().contains("13 (Postural task)"), "{err}");
    let mut limits = JointLimits::new(&model, 0.01).unwrap();
    assert!(matches!(
        limits.set_limits(&[0.0; 6], &[1.0; 7]),
        Err(WbcError::Dimension { .. })
    ));
    let err = limits.set_limits(&[1.0; 7], &[0.0; 7]).unwrap_err();
    assert!(
        err.to_string()
            .contains("lower limit 1 > upper limit 0 at joint 0"),
        "{err}"
    );
    let err = Constraint::new("l", Box::new(limits), AffineHelper::identity(12))
        .err()
        .unwrap();
    assert!(matches!(err, WbcError::Dimension { .. }), "{err:?}");
    let mut vlim = VelocityLimits::new(&model);
    assert!(matches!(
        vlim.set_limits(&[1.0; 8]),
        Err(WbcError::Dimension { .. })
    ));
    assert!(vlim.set_limits(&[-1.0; 7]).is_err());
    let a = DMatrix::from_element(2, 2, 1.0);
    let err = CartesianPosition::new(&model, "tool", &a, &DVector::zeros(2), 0.01)
        .err()
        .unwrap();
    assert!(err.to_string().contains("expected 2x3, 2"), "{err}");
}

#[test]
fn bad_parameters_are_refused() {
    let model = spatial(false);
    assert!(JointLimits::new(&model, 0.0).is_err());
    assert!(JointLimits::new(&model, f64::NAN).is_err());
    let mut limits = JointLimits::new(&model, 0.01).unwrap();
    assert!(limits.set_gain(1.5).is_err());
    assert!(limits.set_gain(0.0).is_err());
    let zero_normal = DMatrix::zeros(1, 3);
    assert!(
        CartesianPosition::new(&model, "tool", &zero_normal, &DVector::zeros(1), 0.01).is_err()
    );
    let params = DamperParameters {
        influence_distance: 0.01,
        safety_distance: 0.05,
        gain: 1.0,
    };
    assert!(CollisionAvoidance::new(&model, params).is_err());
    let mut ca = CollisionAvoidance::new(&model, DamperParameters::default()).unwrap();
    ca.add_link_capsule(
        &model,
        "hand",
        "tool",
        Capsule::sphere(Vector3::zeros(), 0.05),
    )
    .unwrap();
    assert!(ca
        .add_link_capsule(
            &model,
            "hand",
            "l3",
            Capsule::sphere(Vector3::zeros(), 0.05)
        )
        .is_err());
    assert!(ca
        .add_obstacle("ball", Obstacle::sphere(Vector3::zeros(), -1.0))
        .is_err());
    ca.add_obstacle("ball", Obstacle::sphere(Vector3::zeros(), 0.1))
        .unwrap();
    let err = ca.add_pair("hand", "wall").unwrap_err();
    assert!(
        matches!(
            err,
            WbcError::UnknownName {
                kind: "obstacle",
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("known: ball"), "{err}");
    assert!(matches!(
        ca.add_pair("ball", "hand"),
        Err(WbcError::UnknownName {
            kind: "link capsule",
            ..
        })
    ));
    assert!(ca.add_pair("hand", "hand").is_err());
    assert!(ca
        .set_obstacle_pose("wall", &Isometry3::identity())
        .is_err());
    assert!(ca
        .set_obstacle_pose("ball", &Isometry3::translation(f64::NAN, 0.0, 0.0))
        .is_err());
    assert!(ca.closest_points(&Data::new(&model), 3).is_err());
}
