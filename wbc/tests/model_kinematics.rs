//! Forward kinematics and set_state: analytic poses of the planar chain, frame velocities by
//! finite differences, and the validation of q and v.

mod support;

use nalgebra::{DVector, Vector3};
use support::model_fixtures::*;
use support::{data_at, integrate};
use wbc::model::{frame_velocity, set_state, Data, ModelError};

#[test]
fn planar_chain_poses_are_analytic() {
    let model = model(&planar_chain_urdf(), false);
    let (q1, q2) = (0.4, -1.1);
    let data = data_at(&model, &DVector::from_vec(vec![q1, q2]), &DVector::zeros(2));
    let tool = data.frame_pose(model.frame_id("tool").unwrap());
    let expected = Vector3::new(
        L1 * q1.cos() + L2 * (q1 + q2).cos(),
        0.0,
        -(L1 * q1.sin() + L2 * (q1 + q2).sin()),
    );
    assert!((tool.translation.vector - expected).norm() < 1e-14);
    let angle = tool.rotation.scaled_axis();
    assert!((angle - Vector3::new(0.0, q1 + q2, 0.0)).norm() < 1e-14);
    let link2 = data.frame_pose(model.frame_id("link2").unwrap());
    assert!(
        (link2.translation.vector - Vector3::new(L1 * q1.cos(), 0.0, -L1 * q1.sin())).norm()
            < 1e-14
    );
}

#[test]
fn frame_velocities_are_derivatives_of_poses() {
    for floating in [false, true] {
        let model = model(&tree_urdf(), floating);
        let mut rng = Rng::new(3);
        for _ in 0..5 {
            let q = random_q(&model, &mut rng);
            let v = rng.vector(model.nv(), 1.0);
            let data = data_at(&model, &q, &v);
            let eps = 1e-6;
            let plus = data_at(&model, &integrate(&model, &q, &v, eps), &v);
            let minus = data_at(&model, &integrate(&model, &q, &v, -eps), &v);
            for f in 0..model.frame_names().len() {
                let velocity = frame_velocity(&model, &data, f);
                let (a, b) = (minus.frame_pose(f), plus.frame_pose(f));
                let linear = (b.translation.vector - a.translation.vector) / (2.0 * eps);
                let angular = angular_rate(a, b, 2.0 * eps);
                assert!(
                    (velocity.fixed_rows::<3>(0) - linear).norm() < 1e-7,
                    "frame {f}"
                );
                assert!(
                    (velocity.fixed_rows::<3>(3) - angular).norm() < 1e-7,
                    "frame {f}"
                );
            }
        }
    }
}

#[test]
fn fixed_frames_keep_their_placement() {
    let model = model(&tree_urdf(), true);
    let mut rng = Rng::new(5);
    let data = data_at(
        &model,
        &random_q(&model, &mut rng),
        &DVector::zeros(model.nv()),
    );
    let (forearm, hand) = (
        model.frame_id("forearm").unwrap(),
        model.frame_id("hand").unwrap(),
    );
    assert_eq!(model.frame_parent(hand), Some(forearm));
    let relative = data.frame_pose(forearm).inverse() * data.frame_pose(hand);
    assert!((relative.translation.vector - Vector3::new(0.25, 0.0, 0.0)).norm() < 1e-14);
    assert!((relative.rotation.scaled_axis() - Vector3::new(0.0, 0.4, 0.0)).norm() < 1e-14);
}

#[test]
fn wrong_lengths_are_rejected() {
    let model = model(&tree_urdf(), true);
    let mut data = Data::new(&model);
    let q = model.neutral_configuration();
    let err = set_state(
        &model,
        &mut data,
        &q.as_slice()[1..],
        &vec![0.0; model.nv()],
    )
    .unwrap_err();
    assert_eq!(
        err,
        ModelError::DimensionMismatch {
            what: "q",
            expected: model.nq(),
            got: model.nq() - 1
        }
    );
    assert_eq!(
        err.to_string(),
        format!("q has length {}, expected {}", model.nq() - 1, model.nq())
    );
    let err = set_state(&model, &mut data, q.as_slice(), &[0.0; 3]).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!("v has length 3, expected {}", model.nv())
    );
}

#[test]
fn non_finite_entries_are_rejected_and_the_state_kept() {
    let model = model(&tree_urdf(), true);
    let mut data = Data::new(&model);
    let mut rng = Rng::new(9);
    let q = random_q(&model, &mut rng);
    let v = vec![0.0; model.nv()];
    set_state(&model, &mut data, q.as_slice(), &v).unwrap();
    let before = *data.frame_pose(3);
    let mut bad = q.clone();
    bad[8] = f64::NAN;
    let err = set_state(&model, &mut data, bad.as_slice(), &v).unwrap_err();
    assert!(matches!(
        err,
        ModelError::NonFinite {
            what: "q",
            index: 8,
            ..
        }
    ));
    assert_eq!(err.to_string(), "q[8] is not finite (NaN)");
    let mut bad_v = v.clone();
    bad_v[2] = f64::INFINITY;
    let err = set_state(&model, &mut data, q.as_slice(), &bad_v).unwrap_err();
    assert_eq!(err.to_string(), "v[2] is not finite (inf)");
    assert_eq!(data.q(), &q);
    assert_eq!(*data.frame_pose(3), before);
}

#[test]
fn nearly_unit_quaternions_are_normalised_and_others_rejected() {
    let model = model(&tree_urdf(), true);
    let mut data = Data::new(&model);
    let v = vec![0.0; model.nv()];
    let mut q = model.neutral_configuration();
    q.rows_mut(3, 4).copy_from_slice(&[0.5, 0.5, 0.5, 0.5005]);
    set_state(&model, &mut data, q.as_slice(), &v).unwrap();
    assert!((data.q().rows(3, 4).norm() - 1.0).abs() < 1e-15);
    q.rows_mut(3, 4).copy_from_slice(&[0.0, 0.0, 0.0, 0.0]);
    let err = set_state(&model, &mut data, q.as_slice(), &v).unwrap_err();
    assert!(matches!(err, ModelError::InvalidQuaternion { norm, .. } if norm == 0.0));
    assert!(
        err.to_string().contains("must be a unit quaternion"),
        "{err}"
    );
    q.rows_mut(3, 4).copy_from_slice(&[2.0, 0.0, 0.0, 0.0]);
    assert!(set_state(&model, &mut data, q.as_slice(), &v).is_err());
}

#[test]
fn library_integrate_is_the_exponential_map_and_checks_its_input() {
    for floating in [false, true] {
        let model = model(&tree_urdf(), floating);
        let mut rng = Rng::new(11);
        for _ in 0..5 {
            let q = random_q(&model, &mut rng);
            let v = rng.vector(model.nv(), 2.0);
            let mut out = vec![0.0; model.nq()];
            wbc::model::integrate(&model, q.as_slice(), v.as_slice(), 0.01, &mut out)
                .expect("valid input");
            let expected = integrate(&model, &q, &v, 0.01);
            assert!((DVector::from_vec(out) - expected).amax() < 1e-14);
        }
        let (q, v) = (model.neutral_configuration(), DVector::zeros(model.nv()));
        let mut out = vec![0.0; model.nq()];
        let bad = wbc::model::integrate(&model, q.as_slice(), v.as_slice(), f64::NAN, &mut out);
        assert!(matches!(bad, Err(ModelError::NonFinite { what: "dt", .. })));
        let short = wbc::model::integrate(&model, q.as_slice(), &[0.0], 0.01, &mut out);
        assert!(short.is_err());
    }
}
