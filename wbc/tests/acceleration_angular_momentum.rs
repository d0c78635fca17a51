//! Acceleration-level AngularMomentum task on a floating base: `A` is the angular part of the
//! centroidal momentum matrix and `A q̈ − b` (zero gains) the rate of the angular momentum
//! along a trajectory (finite differences); `Ȧ v` of the model against finite differences;
//! the damping feedback.

mod support;

use nalgebra::{DMatrix, DVector, Vector3};
use support::acceleration::*;
use support::velocity::*;
use wbc::model::{
    centroidal_momentum, centroidal_momentum_jdot_v, centroidal_momentum_matrix, set_state, Data,
};
use wbc::tasks::acceleration::{AngularMomentum, DEFAULT_MOMENTUM_KD};

fn with_kernel<R>(t: &wbc::tasks::TaskRef, f: impl FnOnce(&mut AngularMomentum) -> R) -> R {
    t.with_leaf(|t| f(t.kernel_as::<AngularMomentum>().unwrap()))
        .unwrap()
}

#[test]
fn centroidal_momentum_rate_bias_is_the_rate_at_zero_acceleration() {
    let model = spatial(true);
    let mut rng = Rng::new(11);
    for _ in 0..5 {
        let q = rng.configuration(&model);
        let v = rng.vector(model.nv(), -1.5, 1.5);
        let a = rng.vector(model.nv(), -2.0, 2.0);
        let mut data = Data::new(&model);
        set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        let mut cmm = DMatrix::zeros(6, model.nv());
        centroidal_momentum_matrix(&model, &mut data, &mut cmm);
        let bias = centroidal_momentum_jdot_v(&model, &mut data);
        let fd = rate(&model, &q, &v, &a, |d| {
            DVector::from_column_slice(centroidal_momentum(&model, d).as_slice())
        });
        let analytic = &cmm * &a + DVector::from_column_slice(bias.as_slice());
        assert_close(&analytic, &fd, 1e-6, "A q̈ + Ȧ v = ḣ_G");
    }
}

#[test]
fn rows_are_the_angular_momentum_rate() {
    let model = spatial(true);
    let mut rng = Rng::new(5);
    for _ in 0..4 {
        let q = rng.configuration(&model);
        let v = rng.vector(model.nv(), -1.0, 1.0);
        let a = rng.vector(model.nv(), -2.0, 2.0);
        let mut data = Data::new(&model);
        set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        let t = task(&model, "L", AngularMomentum::new(&model).unwrap());
        with_kernel(&t, |k| k.gains_mut().set_kd(0.0).unwrap());
        let out = task_rows(&t, &model, &mut data);
        let mut cmm = DMatrix::zeros(6, model.nv());
        centroidal_momentum_matrix(&model, &mut data, &mut cmm);
        assert!((&out.a - cmm.rows(3, 3)).amax() < 1e-12, "A = A_G,ang");
        let fd = rate(&model, &q, &v, &a, |d| {
            DVector::from_column_slice(&centroidal_momentum(&model, d).as_slice()[3..])
        });
        assert_close(&(&out.a * &a - &out.b), &fd, 1e-6, "A q̈ − b = L̇");
        let momentum = with_kernel(&t, |k| *k.actual_momentum());
        let expected = centroidal_momentum(&model, &mut data);
        assert_close(
            &DVector::from_column_slice(momentum.as_slice()),
            &DVector::from_column_slice(&expected.as_slice()[3..]),
            1e-12,
            "actual momentum",
        );
    }
}

#[test]
fn momentum_error_is_fed_back_through_kd() {
    let model = spatial(true);
    let mut rng = Rng::new(9);
    let q = rng.configuration(&model);
    let v = rng.vector(model.nv(), -1.0, 1.0);
    let mut data = Data::new(&model);
    set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
    let t = task(&model, "L", AngularMomentum::new(&model).unwrap());
    let kd = with_kernel(&t, |k| k.gains().kd()[(0, 0)]);
    assert_eq!(kd, DEFAULT_MOMENTUM_KD);
    let (l_ref, rate_ref) = (Vector3::new(0.3, -0.2, 0.1), Vector3::new(1.0, 2.0, -3.0));
    with_kernel(&t, |k| k.set_reference(&l_ref, &rate_ref).unwrap());
    let b = task_rows(&t, &model, &mut data).b;
    with_kernel(&t, |k| {
        k.gains_mut().set_kd(0.0).unwrap();
        k.set_reference(&Vector3::zeros(), &Vector3::zeros())
            .unwrap()
    });
    let b0 = task_rows(&t, &model, &mut data).b;
    let l = with_kernel(&t, |k| *k.actual_momentum());
    let expected = b0 + DVector::from_column_slice((rate_ref + (l_ref - l) * kd).as_slice());
    assert_close(&b, &expected, 1e-12, "b = L̇_ref + Kd (L_ref − L) − Ȧ v");
    // Bad references are refused.
    let bad = Vector3::new(f64::NAN, 0.0, 0.0);
    assert!(with_kernel(&t, |k| k.set_reference(&bad, &Vector3::zeros())).is_err());
}
