//! Bad input is an error, never a wrong answer, for every back-end.

use nalgebra::{DMatrix, DVector};
use wbc::solvers::backend::{create_backend, BackendKind, QpError, QpProblem, SecondOrderCone};

fn good() -> QpProblem {
    let mut p = QpProblem::new(2, 1);
    p.h = DMatrix::identity(2, 2);
    p.g = DVector::from_vec(vec![1.0, -1.0]);
    p.a = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
    p.l[0] = -1.0;
    p.u[0] = 1.0;
    p
}

fn each(check: impl Fn(&QpProblem) -> Option<QpError>, p: &QpProblem) {
    for kind in BackendKind::ALL {
        let mut b = create_backend(kind, 2, 1);
        let e = b.solve(p).err();
        assert_eq!(e.clone(), check(p), "{}: {e:?}", b.name());
    }
}

#[test]
fn good_problem_solves() {
    for kind in BackendKind::ALL {
        let mut b = create_backend(kind, 2, 1);
        assert!(b.solve(&good()).is_ok());
    }
}

#[test]
fn nan_and_inf_in_h_or_g_are_errors() {
    for (which, v) in [
        ("H", f64::NAN),
        ("H", f64::INFINITY),
        ("g", f64::NAN),
        ("g", f64::NEG_INFINITY),
    ] {
        let mut p = good();
        if which == "H" {
            p.h[(1, 0)] = v;
        } else {
            p.g[1] = v;
        }
        let mut b = create_backend(BackendKind::ActiveSet, 2, 1);
        let e = b.solve(&p).unwrap_err();
        assert!(
            matches!(e, QpError::NotFinite { name, .. } if name == which),
            "{e}"
        );
        assert!(e.to_string().contains("not finite"), "{e}");
        let mut c = create_backend(BackendKind::Clarabel, 2, 1);
        assert_eq!(c.solve(&p).unwrap_err().to_string(), e.to_string());
    }
}

#[test]
fn nan_in_a_or_limits_is_an_error_but_inf_limits_are_fine() {
    let mut p = good();
    p.a[(0, 1)] = f64::NAN;
    let mut b = create_backend(BackendKind::ActiveSet, 2, 1);
    assert!(matches!(
        b.solve(&p).unwrap_err(),
        QpError::NotFinite { name: "A", .. }
    ));
    let mut p = good();
    p.u[0] = f64::NAN;
    assert!(matches!(
        b.solve(&p).unwrap_err(),
        QpError::NotFinite { name: "u", .. }
    ));
    let mut p = good();
    p.l[0] = f64::INFINITY;
    assert!(matches!(
        b.solve(&p).unwrap_err(),
        QpError::NotFinite { name: "l", .. }
    ));
    let mut p = good();
    p.l[0] = f64::NEG_INFINITY;
    p.ub[0] = f64::INFINITY;
    assert!(b.solve(&p).is_ok());
}

#[test]
fn wrong_sizes_are_errors() {
    let mut p = good();
    p.g = DVector::zeros(3);
    let mut b = create_backend(BackendKind::ActiveSet, 2, 1);
    let e = b.solve(&p).unwrap_err();
    assert_eq!(
        e,
        QpError::Dimension {
            name: "g",
            got: "3".into(),
            expected: "2".into()
        }
    );
    let mut p = good();
    p.a = DMatrix::zeros(2, 2);
    assert!(matches!(
        b.solve(&p).unwrap_err(),
        QpError::Dimension { name: "A", .. }
    ));
    let mut c = create_backend(BackendKind::Clarabel, 3, 1);
    assert!(matches!(
        c.solve(&good()).unwrap_err(),
        QpError::Dimension { name: "H", .. }
    ));
}

#[test]
fn inverted_limits_are_errors() {
    let mut p = good();
    p.l[0] = 2.0;
    p.u[0] = 1.0;
    each(
        |_| {
            Some(QpError::InvertedBounds {
                name: "l/u",
                index: 0,
                lower: 2.0,
                upper: 1.0,
            })
        },
        &p,
    );
    let mut p = good();
    p.lb[1] = 0.5;
    p.ub[1] = 0.0;
    each(
        |_| {
            Some(QpError::InvertedBounds {
                name: "lb/ub",
                index: 1,
                lower: 0.5,
                upper: 0.0,
            })
        },
        &p,
    );
    assert!(QpError::InvertedBounds {
        name: "l/u",
        index: 0,
        lower: 2.0,
        upper: 1.0
    }
    .to_string()
    .contains("lower bound 2 > upper bound 1"));
}

#[test]
fn cones_are_unsupported_by_active_set_but_solved_by_clarabel() {
    let mut p = good();
    // ‖x₁‖ ≤ 0.5·x₀  with y = x.
    p.cones.push(SecondOrderCone {
        f: DMatrix::identity(2, 2),
        f0: DVector::zeros(2),
        mu: 0.5,
    });
    p.g = DVector::from_vec(vec![-1.0, -1.0]);
    let mut a = create_backend(BackendKind::ActiveSet, 2, 1);
    assert!(matches!(
        a.solve(&p).unwrap_err(),
        QpError::Unsupported {
            backend: "active_set",
            ..
        }
    ));
    let mut c = create_backend(BackendKind::Clarabel, 2, 1);
    let s = c.solve(&p).unwrap();
    assert_eq!(s.status, wbc::solvers::backend::QpStatus::Optimal);
    let x = &s.x;
    assert!(x[1].abs() <= 0.5 * x[0] + 1e-7, "{x}");
    // The cone is active: x₁ = 0.5 x₀ at the optimum (the cost pulls x₁ up).
    assert!((x[1] - 0.5 * x[0]).abs() < 1e-6, "{x}");
}

#[test]
fn unknown_backend_lists_the_known_ones() {
    let e = BackendKind::from_name("osqp").unwrap_err().to_string();
    assert!(e.contains("active_set") && e.contains("clarabel"), "{e}");
    assert_eq!(
        BackendKind::from_name("clarabel").unwrap(),
        BackendKind::Clarabel
    );
}
