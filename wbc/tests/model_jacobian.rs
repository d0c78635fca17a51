//! Frame Jacobians and `Jdot v` against the analytic planar chain and finite differences.

mod support;

use nalgebra::{DMatrix, DVector, Matrix6xX, Point3, Vector3};
use support::model_fixtures::*;
use support::{data_at, integrate};
use wbc::model::{
    frame_jacobian, frame_jacobian_at, frame_jdot_v, frame_jdot_v_at, frame_velocity,
    frame_velocity_at, point_jacobian, set_state, Data, Model,
};

fn jacobian(model: &Model, data: &Data, f: usize, offset: &Vector3<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(6, model.nv());
    frame_jacobian_at(model, data, f, offset, &mut out);
    out
}

#[test]
fn planar_tool_jacobian_is_analytic() {
    let model = model(&planar_chain_urdf(), false);
    let (q1, q2) = (0.3, 0.9);
    let data = data_at(&model, &DVector::from_vec(vec![q1, q2]), &DVector::zeros(2));
    let mut j = DMatrix::zeros(6, 2);
    frame_jacobian(&model, &data, model.frame_id("tool").unwrap(), &mut j);
    let (s1, s12, c1, c12) = (q1.sin(), (q1 + q2).sin(), q1.cos(), (q1 + q2).cos());
    #[rustfmt::skip]
    let expected = Matrix6xX::from_row_slice(&[
        -L1 * s1 - L2 * s12, -L2 * s12,
        0.0, 0.0,
        -L1 * c1 - L2 * c12, -L2 * c12,
        0.0, 0.0,
        1.0, 1.0,
        0.0, 0.0,
    ]);
    assert!(max_diff(&j, &DMatrix::from_iterator(6, 2, expected.iter().copied())) < 1e-14);
}

#[test]
fn jacobians_are_derivatives_of_poses() {
    for floating in [false, true] {
        let model = model(&tree_urdf(), floating);
        let mut rng = Rng::new(11);
        let offset = Vector3::new(0.1, -0.2, 0.05);
        for _ in 0..5 {
            let q = random_q(&model, &mut rng);
            let v = rng.vector(model.nv(), 1.0);
            let data = data_at(&model, &q, &v);
            let eps = 1e-6;
            let plus = data_at(&model, &integrate(&model, &q, &v, eps), &v);
            let minus = data_at(&model, &integrate(&model, &q, &v, -eps), &v);
            for f in 0..model.frame_names().len() {
                let jv = jacobian(&model, &data, f, &offset) * &v;
                let point = |d: &Data| (d.frame_pose(f) * Point3::from(offset)).coords;
                let linear = (point(&plus) - point(&minus)) / (2.0 * eps);
                let angular = angular_rate(minus.frame_pose(f), plus.frame_pose(f), 2.0 * eps);
                assert!((jv.rows(0, 3) - linear).norm() < 1e-7, "frame {f}");
                assert!((jv.rows(3, 3) - angular).norm() < 1e-7, "frame {f}");
                let at_origin = jacobian(&model, &data, f, &Vector3::zeros()) * &v;
                assert!((at_origin - frame_velocity(&model, &data, f)).norm() < 1e-12);
            }
        }
    }
}

#[test]
fn jdot_v_is_the_derivative_of_j_along_v() {
    for floating in [false, true] {
        let model = model(&tree_urdf(), floating);
        let mut rng = Rng::new(13);
        let offset = Vector3::new(-0.1, 0.3, 0.2);
        for _ in 0..5 {
            let q = random_q(&model, &mut rng);
            let v = rng.vector(model.nv(), 1.5);
            let data = data_at(&model, &q, &v);
            for f in 0..model.frame_names().len() {
                for (o, jdot_v) in [
                    (Vector3::zeros(), frame_jdot_v(&model, &data, f)),
                    (offset, frame_jdot_v_at(&model, &data, f, &offset)),
                ] {
                    let fd = rate_along(&model, &q, &v, |d| jacobian(&model, d, f, &o) * &v);
                    assert!(
                        (DVector::from_column_slice(jdot_v.as_slice()) - fd).norm() < 1e-6,
                        "frame {f}"
                    );
                }
            }
        }
    }
}

#[test]
fn root_frame_of_a_fixed_base_does_not_move() {
    let model = model(&tree_urdf(), false);
    let mut rng = Rng::new(1);
    let data = data_at(
        &model,
        &random_q(&model, &mut rng),
        &rng.vector(model.nv(), 1.0),
    );
    assert_eq!(
        jacobian(&model, &data, 0, &Vector3::zeros()).abs().max(),
        0.0
    );
    assert_eq!(frame_jdot_v(&model, &data, 0).abs().max(), 0.0);
}

#[test]
fn cached_point_jacobians_follow_the_state() {
    let model = model(&tree_urdf(), true);
    let frames = model.frame_names().len();
    let mut rng = Rng::new(17);
    let mut data = Data::new(&model);
    let points: Vec<(usize, Vector3<f64>)> = (0..4)
        .map(|i| (i % frames, Vector3::new(0.1 * i as f64, -0.05, 0.02)))
        .collect();
    // Each state asks for a different set of points in a different order (a point asked for
    // twice, points dropped and new ones), so that cached entries are read, recomputed and
    // reused for other points.
    let asked: [&[usize]; 5] = [&[0, 1], &[2, 0, 1, 1], &[3], &[1, 3, 0, 2], &[2, 2, 0]];
    for order in asked {
        let q = random_q(&model, &mut rng);
        let v = rng.vector(model.nv(), 1.0);
        set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        for &i in order {
            let (f, offset) = &points[i];
            let expected = jacobian(&model, &data, *f, offset);
            assert_eq!(
                point_jacobian(&model, &mut data, *f, offset),
                &expected,
                "point {i}"
            );
            let velocity = frame_velocity_at(&model, &data, *f, offset);
            let jv = &expected * &v;
            assert!((DVector::from_column_slice(velocity.as_slice()) - jv).norm() < 1e-12);
        }
    }
}
