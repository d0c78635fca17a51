//! The equality-eliminating back-end against Clarabel and the KKT conditions, on random
//! problems with equality rows (some duplicated or dependent), fixed variables and
//! inequalities; inconsistent equalities are infeasible; bad input is an error.

mod support;

use nalgebra::DVector;
use proptest::prelude::*;
use support::qp::{clarabel_reference, kkt, objective, Rng};
use wbc::solvers::backend::{BackendKind, QpBackend, QpError, QpProblem, QpStatus};
use wbc::solvers::elimination::EqualityElimination;

/// A strictly convex problem containing the point `x0`: `meq` equality rows (the last one a
/// combination of two others when `meq ≥ 3`), `mineq` two-sided or one-sided rows, box bounds
/// and `fixed` variables with `lb = ub`.
fn generate(n: usize, meq: usize, mineq: usize, fixed: usize, seed: u64) -> QpProblem {
    let mut r = Rng::new(seed);
    let x0 = DVector::from_fn(n, |_, _| r.range(-0.5, 0.5));
    let m = meq + mineq;
    let mut p = QpProblem::new(n, m);
    let j = r.mat(n + 2, n) / (n as f64).sqrt();
    p.h = j.transpose() * j + 0.05 * nalgebra::DMatrix::identity(n, n);
    p.g = 3.0 * r.vec(n);
    p.a = r.mat(m, n);
    if meq >= 3 {
        let dependent = 2.0 * p.a.row(0) - 0.5 * p.a.row(1);
        p.a.row_mut(meq - 1).copy_from(&dependent);
    }
    let ax0 = &p.a * &x0;
    for i in 0..m {
        if i < meq {
            p.l[i] = ax0[i];
            p.u[i] = ax0[i];
        } else {
            let e = r.uniform();
            p.l[i] = if e < 0.3 {
                f64::NEG_INFINITY
            } else {
                ax0[i] - r.range(0.0, 0.5)
            };
            p.u[i] = if e > 0.7 {
                f64::INFINITY
            } else {
                ax0[i] + r.range(0.0, 0.5)
            };
        }
    }
    for k in 0..n {
        if k < fixed {
            p.lb[k] = x0[k];
            p.ub[k] = x0[k];
        } else {
            p.lb[k] = x0[k] - r.range(0.05, 1.0);
            p.ub[k] = x0[k] + r.range(0.05, 1.0);
        }
    }
    p
}

fn solve(p: &QpProblem) -> wbc::solvers::backend::QpSolution {
    let mut b = EqualityElimination::new(p.n(), p.m(), BackendKind::ActiveSet);
    b.solve(p).unwrap().clone()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn matches_clarabel_and_meets_kkt(
        n in 2usize..40,
        meq_frac in 0.0f64..0.6,
        mineq in 0usize..60,
        fixed_frac in 0.0f64..0.3,
        seed in 0u64..1_000_000,
    ) {
        let meq = (meq_frac * n as f64) as usize;
        let fixed = ((fixed_frac * n as f64) as usize).min(n - meq.min(n));
        let p = generate(n, meq, mineq, fixed, seed);
        let s = solve(&p);
        let reference = clarabel_reference(&p);
        prop_assert_eq!(reference.status, QpStatus::Optimal);
        prop_assert_eq!(s.status, QpStatus::Optimal);
        let k = kkt(&p, &s);
        prop_assert!(k.max() <= 1e-8, "KKT {:?}", k);
        let (f, fr) = (objective(&p, &s.x), objective(&p, &reference.x));
        prop_assert!((f - fr).abs() <= 1e-7 * fr.abs().max(1.0), "objective {} vs {}", f, fr);
    }
}

#[test]
fn inconsistent_equalities_are_infeasible() {
    let mut p = generate(6, 3, 4, 0, 7);
    // Row 2 is 2·row 0 − 0.5·row 1; its value no longer is.
    p.l[2] += 1.0;
    p.u[2] += 1.0;
    assert_eq!(solve(&p).status, QpStatus::Infeasible);
}

#[test]
fn a_fixed_variable_and_an_equality_on_it_must_agree() {
    let mut p = generate(4, 0, 2, 1, 3);
    // An equality row x_0 = lb_0 + 0.1 against the fixed x_0 = lb_0.
    let mut q = QpProblem::new(4, 3);
    q.h = p.h.clone();
    q.g = p.g.clone();
    q.a.rows_mut(0, 2).copy_from(&p.a);
    q.l.rows_mut(0, 2).copy_from(&p.l);
    q.u.rows_mut(0, 2).copy_from(&p.u);
    q.a[(2, 0)] = 1.0;
    q.l[2] = p.lb[0] + 0.1;
    q.u[2] = p.lb[0] + 0.1;
    q.lb = p.lb.clone();
    q.ub = p.ub.clone();
    assert_eq!(solve(&q).status, QpStatus::Infeasible);
    // With the same value, the duplicate is harmless.
    q.l[2] = p.lb[0];
    q.u[2] = p.lb[0];
    p = q;
    let s = solve(&p);
    assert_eq!(s.status, QpStatus::Optimal);
    assert!(kkt(&p, &s).max() <= 1e-8);
}

#[test]
fn only_equalities_give_the_equality_constrained_optimum() {
    let mut p = generate(8, 5, 0, 0, 11);
    p.lb.fill(f64::NEG_INFINITY);
    p.ub.fill(f64::INFINITY);
    let s = solve(&p);
    assert_eq!(s.status, QpStatus::Optimal);
    assert!(kkt(&p, &s).max() <= 1e-10, "{:?}", kkt(&p, &s));
}

#[test]
fn wrong_sizes_and_cones_are_errors() {
    let p = generate(5, 2, 3, 0, 1);
    let mut b = EqualityElimination::new(6, 5, BackendKind::ActiveSet);
    assert!(matches!(b.solve(&p), Err(QpError::Dimension { .. })));
    let mut c = p.clone();
    c.cones.push(wbc::solvers::backend::SecondOrderCone {
        f: nalgebra::DMatrix::zeros(3, 5),
        f0: DVector::zeros(3),
        mu: 1.0,
    });
    let mut b = EqualityElimination::new(5, 5, BackendKind::ActiveSet);
    assert!(matches!(b.solve(&c), Err(QpError::Unsupported { .. })));
}

#[test]
fn equalities_that_fix_every_variable_leave_a_feasibility_check() {
    let mut p = generate(5, 5, 3, 0, 21);
    let s = solve(&p);
    assert_eq!(s.status, QpStatus::Optimal);
    assert!(kkt(&p, &s).max() <= 1e-10, "{:?}", kkt(&p, &s));
    // An inequality the fixed point violates.
    let v = p.a.row(5).transpose().dot(&s.x);
    p.l[5] = v + 1.0;
    p.u[5] = v + 2.0;
    assert_eq!(solve(&p).status, QpStatus::Infeasible);
}
