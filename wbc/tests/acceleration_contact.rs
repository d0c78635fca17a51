//! Acceleration-level Contact task on a floating base: point contacts (with an offset in their
//! frame) and surface contacts. `A v` is the contact point's velocity (finite differences of
//! its position and orientation), `A q̈ − b` with zero gains its acceleration along a
//! trajectory (finite differences of `A v`), and the gains' feedback.

mod support;

use nalgebra::{DVector, UnitQuaternion, Vector3};
use support::acceleration::*;
use support::integrate;
use support::velocity::*;
use wbc::contact::{ContactKind, ContactPoint};
use wbc::model::{set_state, Data, Model};
use wbc::tasks::acceleration::Contact;
use wbc::tasks::TaskRef;
use wbc::WbcError;

fn with_kernel<R>(t: &TaskRef, f: impl FnOnce(&mut Contact) -> R) -> R {
    t.with_leaf(|t| f(t.kernel_as::<Contact>().unwrap()))
        .unwrap()
}

fn data(model: &Model, q: &DVector<f64>, v: &DVector<f64>) -> Data {
    let mut d = Data::new(model);
    set_state(model, &mut d, q.as_slice(), v.as_slice()).unwrap();
    d
}

/// Position and rotation vector (relative to `reference`) of the contact at `q ⊕ h v`.
fn pose_along(
    model: &Model,
    point: &ContactPoint,
    q: &DVector<f64>,
    v: &DVector<f64>,
    h: f64,
    reference: &UnitQuaternion<f64>,
) -> DVector<f64> {
    let d = data(model, &integrate(model, q, v, h), v);
    let r = UnitQuaternion::from_matrix(&point.rotation(&d));
    let w = (r * reference.inverse()).scaled_axis();
    let p = point.position(&d);
    DVector::from_column_slice(&[p.x, p.y, p.z, w.x, w.y, w.z])
}

fn check(kind: ContactKind, frame: &str, offset: Vector3<f64>, seed: u64) {
    let model = spatial(true);
    let mut rng = Rng::new(seed);
    for _ in 0..3 {
        let q = rng.configuration(&model);
        let v = rng.vector(model.nv(), -1.0, 1.0);
        let a = rng.vector(model.nv(), -2.0, 2.0);
        let mut d = data(&model, &q, &v);
        let point = ContactPoint::new(&model, frame, offset, kind).unwrap();
        let t = task(&model, "contact", Contact::new(&model, &d, point).unwrap());
        let out = task_rows(&t, &model, &mut d);
        let dim = kind.dim();
        assert_eq!(out.a.nrows(), dim);
        // A v = velocity of the point (and angular velocity), by finite differences.
        let r0 = UnitQuaternion::from_matrix(&point.rotation(&d));
        let fd = (pose_along(&model, &point, &q, &v, H, &r0)
            - pose_along(&model, &point, &q, &v, -H, &r0))
            / (2.0 * H);
        assert_close(&(&out.a * &v), &fd.rows(0, dim).into_owned(), 1e-6, "A v");
        // A q̈ − b = d/dt (A v) with zero gains.
        let acc = rate(&model, &q, &v, &a, |dd| {
            let o = task_rows(&t, &model, dd);
            o.a * dd.v()
        });
        assert_close(&(&out.a * &a - &out.b), &acc, 1e-6, "A q̈ + J̇ v");
        task_rows(&t, &model, &mut d);
        let velocity = with_kernel(&t, |k| k.velocity().to_vec());
        assert_close(
            &DVector::from_vec(velocity),
            &(&out.a * &v),
            1e-12,
            "reported velocity",
        );
    }
}

#[test]
fn point_contact_rows_are_the_point_acceleration() {
    check(ContactKind::Point, "l7", Vector3::new(0.03, -0.02, 0.05), 1);
    check(ContactKind::Point, "tool", Vector3::zeros(), 2);
}

#[test]
fn surface_contact_rows_are_the_frame_acceleration() {
    check(
        ContactKind::Surface,
        "l4",
        Vector3::new(0.0, 0.01, -0.04),
        3,
    );
    check(ContactKind::Surface, "base", Vector3::zeros(), 4);
}

#[test]
fn gains_pull_back_to_the_held_pose_and_damp_the_velocity() {
    let model = spatial(true);
    let mut rng = Rng::new(21);
    let q = rng.configuration(&model);
    let v = rng.vector(model.nv(), -1.0, 1.0);
    let mut d = data(&model, &q, &v);
    let point = ContactPoint::new(
        &model,
        "l5",
        Vector3::new(0.01, 0.0, 0.02),
        ContactKind::Surface,
    )
    .unwrap();
    let t = task(&model, "contact", Contact::new(&model, &d, point).unwrap());
    let b0 = task_rows(&t, &model, &mut d).b;
    // Zero gains by default: b = −J̇ v; at the held pose the Kp term is zero too.
    with_kernel(&t, |k| k.gains_mut().set_kp(50.0).unwrap());
    let out = task_rows(&t, &model, &mut d);
    let kd = 2.0 * 50f64.sqrt();
    let expected = &b0 - &out.a * &v * kd;
    assert_close(
        &out.b,
        &expected,
        1e-9,
        "b = −J̇ v − Kd J v at the held pose",
    );
    // Moved away from the held pose: the Kp term is the pose error.
    let q2 = integrate(&model, &q, &rng.vector(model.nv(), -1.0, 1.0), 0.01);
    let zero = DVector::zeros(model.nv());
    let mut d2 = data(&model, &q2, &zero);
    with_kernel(&t, |k| k.gains_mut().set_kd(0.0).unwrap());
    let b_kp = task_rows(&t, &model, &mut d2).b;
    with_kernel(&t, |k| k.gains_mut().set_kp(0.0).unwrap());
    let b_none = task_rows(&t, &model, &mut d2).b;
    let p_ref = with_kernel(&t, |k| *k.reference_position());
    let p_err = p_ref - point.position(&d2);
    let r_ref = UnitQuaternion::from_matrix(&point.rotation(&d));
    let r = UnitQuaternion::from_matrix(&point.rotation(&d2));
    let w_err = (r_ref * r.inverse()).scaled_axis();
    let e = DVector::from_column_slice(&[p_err.x, p_err.y, p_err.z, w_err.x, w_err.y, w_err.z]);
    assert_close(&(b_kp - b_none), &(e * 50.0), 1e-9, "Kp e");
}

#[test]
fn bad_contacts_are_refused() {
    let model = spatial(true);
    let err = ContactPoint::new(&model, "l9", Vector3::zeros(), ContactKind::Point).unwrap_err();
    assert!(matches!(err, WbcError::Model(_)), "{err}");
    let err = ContactPoint::new(
        &model,
        "l1",
        Vector3::new(f64::NAN, 0.0, 0.0),
        ContactKind::Point,
    )
    .unwrap_err();
    assert!(matches!(err, WbcError::NotFinite { .. }), "{err}");
    let err = ContactPoint::with_dim(&model, "l1", 4).unwrap_err();
    assert!(
        matches!(err, WbcError::ContactDimension { got: 4, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("3 entries"), "{err}");
}
