//! FrictionCone: the pyramid rows lie inside the exact cone (vertices on it, mid-faces just
//! outside the pyramid), the `active_set` solution of a QP pushing a force out of the cone is
//! feasible for the pyramid and inside the exact cone, the `clarabel` solution with the exact
//! second-order cone lies on the cone at the analytic projection, and bad input is refused.

mod support;

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector, Vector3};
use support::acceleration::*;
use support::velocity::*;
use wbc::constraints::force::{ConeApproximation, FrictionCone};
use wbc::constraints::{Constraint, ConstraintRef};
use wbc::model::Data;
use wbc::solvers::backend::{QpBackend, QpError};
use wbc::solvers::clarabel_backend::ClarabelBackend;
use wbc::solvers::ihqp::IHqp;
use wbc::stack::AutoStack;
use wbc::tasks::generic::GenericTask;
use wbc::tasks::{Task, TaskRef};
use wbc::variables::AffineHelper;
use wbc::WbcError;

const MU: f64 = 0.6;

fn normal() -> Vector3<f64> {
    Vector3::new(0.2, -0.3, 1.0).normalize()
}

/// Tangential norm and normal component of `f` about `n`.
fn split(f: &Vector3<f64>, n: &Vector3<f64>) -> (f64, f64) {
    let fnorm = f.dot(n);
    ((f - n * fnorm).norm(), fnorm)
}

fn cone_constraint(dim: usize, approx: ConeApproximation) -> Constraint {
    let k = FrictionCone::new(dim, MU, &normal(), approx).unwrap();
    Constraint::new("cone", Box::new(k), AffineHelper::identity(dim)).unwrap()
}

fn rows(c: &mut Constraint) -> (DMatrix<f64>, DVector<f64>) {
    let model = spatial(false);
    let mut data = Data::new(&model);
    c.update(&model, &mut data).unwrap();
    (c.output().c.clone(), c.output().u.clone())
}

#[test]
fn pyramid_is_inscribed_in_the_exact_cone() {
    let faces = 8;
    let mut c = cone_constraint(3, ConeApproximation::Pyramid { faces });
    let (a, u) = rows(&mut c);
    assert_eq!(a.nrows(), faces);
    assert!(u.iter().all(|&v| v == 0.0));
    let n = normal();
    let mut rng = Rng::new(4);
    let mut inside = 0;
    for _ in 0..5000 {
        let f = rng.vec3(-2.0, 2.0);
        let admitted = (&a * DVector::from_column_slice(f.as_slice())).max() <= 0.0;
        let (ft, fnorm) = split(&f, &n);
        if admitted {
            inside += 1;
            assert!(
                ft <= MU * fnorm + 1e-12,
                "pyramid admits a force outside the cone"
            );
        }
    }
    assert!(
        inside > 100,
        "the test sampled the pyramid ({inside} forces inside)"
    );
    // The pyramid's edges lie on the cone and its faces at the inscribed radius: scan the
    // largest admitted tangential force (f_n = 1) over the tangential directions.
    let tangent = |angle: f64| {
        let e = Vector3::new(angle.cos(), angle.sin(), 0.0);
        (e - n * n.dot(&e)).normalize()
    };
    let mut max_ratio: f64 = 0.0;
    for k in 0..3600 {
        let d = tangent(2.0 * PI * k as f64 / 3600.0);
        // Largest tangential force along d admitted with f_n = 1.
        let (mut lo, mut hi) = (0.0, 2.0 * MU);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let f = n + d * mid;
            if (&a * DVector::from_column_slice(f.as_slice())).max() <= 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        max_ratio = max_ratio.max(lo / MU);
        assert!(lo >= MU * (PI / faces as f64).cos() - 1e-9, "inner radius");
    }
    assert!(
        (max_ratio - 1.0).abs() < 1e-4,
        "vertices on the cone: {max_ratio}"
    );
}

/// Solve `min ‖f − target‖²` (plus a zero task on the rest of a wrench) under the cone.
fn project(
    target: &Vector3<f64>,
    dim: usize,
    approx: ConeApproximation,
    clarabel: bool,
) -> Result<DVector<f64>, WbcError> {
    let mut a = DMatrix::identity(dim, dim);
    let mut b = DVector::zeros(dim);
    b.rows_mut(0, 3).copy_from(target);
    if dim == 6 {
        a[(3, 3)] = 1.0;
    }
    let task = TaskRef::new(
        Task::new(
            "f",
            Box::new(GenericTask::new(a, b)?),
            AffineHelper::identity(dim),
        )
        .unwrap(),
    );
    let mut stack = AutoStack::new(task);
    stack.add_constraint(&ConstraintRef::new(cone_constraint(dim, approx)))?;
    let model = spatial(false);
    let mut data = Data::new(&model);
    stack.update(&model, &mut data)?;
    let mut solver = if clarabel {
        let tight = |n: usize, m: usize| -> Box<dyn QpBackend> {
            Box::new(ClarabelBackend::tight(n, m, 1e-10))
        };
        IHqp::new(stack, 1e-12, &tight)?
    } else {
        ihqp_active_set_eps(stack, 1e-12)
    };
    solver.solve().cloned()
}

/// Projection of `f` onto the cone `‖f_t‖ ≤ μ f_n` (closed form).
fn cone_projection(f: &Vector3<f64>, n: &Vector3<f64>) -> Vector3<f64> {
    let (ft, fnorm) = split(f, n);
    if ft <= MU * fnorm {
        return *f;
    }
    if MU * ft <= -fnorm {
        return Vector3::zeros();
    }
    let t = (f - n * fnorm) / ft;
    let s = (MU * ft + fnorm) / (1.0 + MU * MU); // normal component of the projection
    n * s + t * (MU * s)
}

#[test]
fn active_set_pyramid_and_clarabel_exact_cone_solutions() {
    let n = normal();
    let mut rng = Rng::new(17);
    for i in 0..20 {
        let dim = if i % 2 == 0 { 3 } else { 6 };
        // Targets outside the cone: a large tangential part.
        let r = rng.vec3(-1.0, 1.0);
        let t = (r - n * n.dot(&r)).normalize();
        let target = n * rng.uniform(1.0, 50.0) + t * rng.uniform(60.0, 120.0);
        for faces in [4, 8, 16] {
            let f = project(&target, dim, ConeApproximation::Pyramid { faces }, false)
                .unwrap_or_else(|e| panic!("case {i}, {faces} faces, dim {dim}: {e}"));
            let f3 = Vector3::new(f[0], f[1], f[2]);
            let (ft, fnorm) = split(&f3, &n);
            assert!(
                ft <= MU * fnorm * (1.0 + 1e-9) + 1e-9,
                "active_set: inside the exact cone"
            );
            let mut c = cone_constraint(dim, ConeApproximation::Pyramid { faces });
            let (a, _) = rows(&mut c);
            assert!((&a * &f).max() <= 1e-9, "active_set: pyramid rows hold");
            // On the pyramid's boundary, and inside the inscribed radius's guarantee.
            assert!(
                ft >= MU * (PI / faces as f64).cos() * fnorm - 1e-6,
                "on the pyramid"
            );
        }
        let f = project(&target, dim, ConeApproximation::Exact, true).unwrap();
        let f3 = Vector3::new(f[0], f[1], f[2]);
        let (ft, fnorm) = split(&f3, &n);
        assert!(
            ft - MU * fnorm <= 1e-8,
            "clarabel: on or inside the cone ({ft} vs {})",
            MU * fnorm
        );
        assert!(
            ft - MU * fnorm >= -1e-6,
            "clarabel: on the cone ({ft} vs {})",
            MU * fnorm
        );
        let expected = cone_projection(&target, &n);
        assert!(
            (f3 - expected).amax() < 1e-6,
            "clarabel = analytic projection: {f3} vs {expected}"
        );
    }
}

#[test]
fn the_exact_cone_needs_clarabel_and_bad_parameters_are_refused() {
    let err = project(
        &Vector3::new(5.0, 0.0, 1.0),
        3,
        ConeApproximation::Exact,
        false,
    )
    .unwrap_err();
    assert!(
        matches!(err, WbcError::Qp(QpError::Unsupported { .. })),
        "{err}"
    );
    assert!(err.to_string().contains("active_set"), "{err}");
    let n = normal();
    let bad = [
        FrictionCone::new(3, 0.0, &n, ConeApproximation::Exact).err(),
        FrictionCone::new(3, f64::NAN, &n, ConeApproximation::Exact).err(),
        FrictionCone::new(3, 0.5, &Vector3::zeros(), ConeApproximation::Exact).err(),
        FrictionCone::new(3, 0.5, &n, ConeApproximation::Pyramid { faces: 2 }).err(),
        FrictionCone::new(4, 0.5, &n, ConeApproximation::Exact).err(),
    ];
    for (i, e) in bad.into_iter().enumerate() {
        let e = e.unwrap_or_else(|| panic!("case {i} accepted"));
        assert!(
            matches!(
                e,
                WbcError::InvalidParameter { .. } | WbcError::ContactDimension { .. }
            ),
            "case {i}: {e}"
        );
    }
    let mut k = FrictionCone::new(3, 0.5, &n, ConeApproximation::Exact).unwrap();
    assert!(k.set_mu(-1.0).is_err());
    assert!(k
        .set_normal(&Vector3::new(f64::INFINITY, 0.0, 0.0))
        .is_err());
    assert_eq!(k.mu(), 0.5);
}
