//! Relaxable constraints in iHQP: untouched when the level is feasible, relaxed by the least
//! amount (checked against the relaxation QP solved independently by Clarabel) when it is
//! not, hard rows kept, the relaxation kept by the levels below, clear errors.

mod support;

use nalgebra::{DMatrix, DVector};
use support::model_fixtures::empty_robot;
use support::qp::{clarabel_reference, Rng};
use support::stack::{constraint, task};
use wbc::constraints::generic::{Bounds, GenericConstraint};
use wbc::constraints::ConstraintRef;

use wbc::solvers::backend::{create_backend, BackendKind, QpProblem, QpStatus};
use wbc::solvers::ihqp::IHqp;
use wbc::stack::AutoStack;
use wbc::WbcError;

fn rows(name: &str, c: DMatrix<f64>, l: DVector<f64>, u: DVector<f64>) -> ConstraintRef {
    let n = c.ncols();
    constraint(name, Box::new(GenericConstraint::new(c, l, u).unwrap()), n)
}

fn unit_box(n: usize) -> ConstraintRef {
    let b = Bounds::new(
        DVector::from_element(n, -1.0),
        DVector::from_element(n, 1.0),
    )
    .unwrap();
    constraint("box", Box::new(b), n)
}

fn solver(stack: &AutoStack, kind: BackendKind) -> IHqp {
    let (model, mut data) = empty_robot();
    stack.update(&model, &mut data).unwrap();
    IHqp::new(stack.clone(), 1e-10, &move |n, m| {
        create_backend(kind, n, m)
    })
    .unwrap()
}

/// `min ‖x − (1, 1)‖²` in the unit box with `x₀ + x₁ ≥ target`.
fn two_by_two(target: f64, relaxable: bool) -> (AutoStack, ConstraintRef) {
    let mut stack = AutoStack::new(task(
        "goal",
        DMatrix::identity(2, 2),
        DVector::from_element(2, 1.0),
    ));
    let sum = rows(
        "sum",
        DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
        DVector::from_element(1, target),
        DVector::from_element(1, f64::INFINITY),
    );
    sum.set_relaxable(relaxable).unwrap();
    stack.add_constraint(&unit_box(2)).unwrap();
    stack.add_constraint(&sum).unwrap();
    (stack, sum)
}

#[test]
fn a_feasible_level_is_not_relaxed() {
    for kind in [BackendKind::ActiveSet, BackendKind::Clarabel] {
        let (stack, _) = two_by_two(1.5, true);
        let mut s = solver(&stack, kind);
        let x = s.solve().unwrap().clone();
        assert_eq!(s.relaxations(), vec![0.0]);
        let (hard, _) = two_by_two(1.5, false);
        let y = solver(&hard, kind).solve().unwrap().clone();
        assert!((x - y).amax() <= 1e-12, "{kind:?}");
    }
}

#[test]
fn an_unattainable_relaxable_row_is_relaxed_by_the_least_amount() {
    // the box allows x₀ + x₁ ≤ 2: the row asks 3, so it is relaxed by 1 and x = (1, 1)
    for kind in [BackendKind::ActiveSet, BackendKind::Clarabel] {
        let (stack, _) = two_by_two(3.0, true);
        let mut s = solver(&stack, kind);
        let x = s.solve().unwrap().clone();
        assert_eq!(s.statuses(), vec![Some(QpStatus::Optimal)]);
        assert!(
            (s.relaxations()[0] - 1.0).abs() <= 1e-6,
            "{kind:?}: {:?}",
            s.relaxations()
        );
        assert!(
            (&x - DVector::from_element(2, 1.0)).amax() <= 1e-6,
            "{kind:?}: {x}"
        );
    }
}

#[test]
fn a_hard_row_that_cannot_be_met_still_fails() {
    let (stack, _) = two_by_two(3.0, false);
    let err = solver(&stack, BackendKind::ActiveSet).solve().unwrap_err();
    assert!(
        matches!(err, WbcError::SolverFailed { level: 0, .. }),
        "{err}"
    );
}

#[test]
fn relaxation_fails_when_the_hard_rows_exclude_each_other() {
    let (mut stack, _) = two_by_two(3.0, true);
    // x₀ ≥ 5 against the box x₀ ≤ 1, not relaxable
    let hard = rows(
        "hard",
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DVector::from_element(1, 5.0),
        DVector::from_element(1, f64::INFINITY),
    );
    stack.add_constraint(&hard).unwrap();
    let mut s = solver(&stack, BackendKind::ActiveSet);
    assert!(matches!(
        s.solve().unwrap_err(),
        WbcError::SolverFailed { level: 0, .. }
    ));
    assert_eq!(s.statuses(), vec![Some(QpStatus::Infeasible)]);
}

#[test]
fn relaxable_rows_that_contradict_each_other_meet_half_way() {
    // x₀ ≥ 2 and x₀ ≤ −2 (both relaxable, no box): least squares puts x₀ at 0, each off by 2
    let mut stack = AutoStack::new(task(
        "goal",
        DMatrix::identity(1, 1),
        DVector::from_element(1, 0.5),
    ));
    let both = rows(
        "both",
        DMatrix::from_column_slice(2, 1, &[1.0, 1.0]),
        DVector::from_vec(vec![2.0, f64::NEG_INFINITY]),
        DVector::from_vec(vec![f64::INFINITY, -2.0]),
    );
    both.set_relaxable(true).unwrap();
    stack.add_constraint(&both).unwrap();
    let mut s = solver(&stack, BackendKind::ActiveSet);
    let x = s.solve().unwrap().clone();
    assert!(x[0].abs() <= 1e-6, "{x}");
    assert!((s.relaxations()[0] - 2.0).abs() <= 1e-6);
}

#[test]
fn a_lower_level_keeps_the_relaxation_of_the_level_above() {
    // level 1 pulls x towards (−1, −1): it may not make x₀ + x₁ smaller than level 0 left it
    let (stack, _) = two_by_two(3.0, true);
    let low = task(
        "low",
        DMatrix::identity(2, 2),
        DVector::from_element(2, -1.0),
    );
    let stack = stack.hard(AutoStack::new(low)).unwrap();
    let mut s = solver(&stack, BackendKind::ActiveSet);
    let x = s.solve().unwrap().clone();
    assert!((x.sum() - 2.0).abs() <= 1e-6, "{x}");
    assert!((s.relaxations()[0] - 1.0).abs() <= 1e-6);
    assert_eq!(s.relaxations()[1], 0.0);
}

#[test]
fn bounds_cannot_be_made_relaxable() {
    let b = unit_box(3);
    let err = b.set_relaxable(true).unwrap_err().to_string();
    assert!(err.contains("box") && err.contains("bound"), "{err}");
    // an aggregate with a bound in it is refused as a whole, and left unchanged
    let r = rows(
        "r",
        DMatrix::identity(1, 3),
        DVector::zeros(1),
        DVector::zeros(1),
    );
    let both = ConstraintRef::aggregate(&[r.clone(), b]).unwrap();
    assert!(both.set_relaxable(true).is_err());
    assert!(!r.with_leaf(|c| c.is_relaxable()).unwrap());
}

/// The relaxation QP of [`random_case`], built here independently (without the library's
/// `1e-9 ‖x‖²`) and solved by Clarabel: the least sum of squared violations the box leaves;
/// returns `max_k s_k`.
fn reference_relaxation(g: &DMatrix<f64>, l: &DVector<f64>) -> f64 {
    let (r, n) = g.shape();
    let mut p = QpProblem::new(n + r, r);
    for k in 0..r {
        p.h[(n + k, n + k)] = 2.0;
        for j in 0..n {
            p.a[(k, j)] = g[(k, j)];
        }
        p.a[(k, n + k)] = 1.0;
        p.l[k] = l[k];
    }
    for j in 0..n {
        p.lb[j] = -1.0;
        p.ub[j] = 1.0;
    }
    for k in 0..r {
        p.lb[n + k] = 0.0;
    }
    let sol = clarabel_reference(&p);
    assert_eq!(sol.status, QpStatus::Optimal);
    sol.x.rows(n, r).max().max(0.0)
}

/// Random rows `g x ≥ l` in the unit box, about half of them out of its reach.
fn random_case(rng: &mut Rng, n: usize) -> (DMatrix<f64>, DVector<f64>) {
    let r = 1 + rng.below(n + 2);
    let g = rng.mat(r, n);
    // the box's best for each row alone is ‖g_k‖₁: ask for up to 1.5 times that
    let l = DVector::from_fn(r, |k, _| g.row(k).abs().sum() * rng.range(0.2, 1.5));
    (g, l)
}

#[test]
fn random_relaxations_match_the_independent_relaxation_qp() {
    let mut rng = Rng::new(11);
    let mut relaxed = 0;
    for case in 0..60 {
        let n = 2 + rng.below(6);
        let (g, l) = random_case(&mut rng, n);
        let goal = task("goal", rng.mat(n, n), rng.vec(n));
        let mut stack = AutoStack::new(goal);
        let row = rows(
            "rows",
            g.clone(),
            l.clone(),
            DVector::from_element(g.nrows(), f64::INFINITY),
        );
        row.set_relaxable(true).unwrap();
        stack.add_constraint(&unit_box(n)).unwrap();
        stack.add_constraint(&row).unwrap();
        let expected = reference_relaxation(&g, &l);
        // feasibility: active_set's own; Clarabel's default tolerance is 1e-8 (relative)
        for (kind, feas) in [
            (BackendKind::ActiveSet, 1e-9),
            (BackendKind::Clarabel, 1e-7),
        ] {
            let mut s = solver(&stack, kind);
            let x = s.solve().unwrap().clone();
            let got = s.relaxations()[0];
            assert!(
                (got - expected).abs() <= 1e-6 * expected.max(1.0),
                "case {case} {kind:?}: relaxed by {got}, reference {expected}"
            );
            // the box is hard; every row is met up to its relaxation
            assert!(x.amax() <= 1.0 + feas, "case {case} {kind:?}: {x}");
            let worst = (&l - &g * &x).max();
            assert!(
                worst <= expected + 1e-6,
                "case {case} {kind:?}: violation {worst}"
            );
        }
        relaxed += usize::from(expected > 1e-6);
    }
    assert!(
        relaxed >= 20,
        "only {relaxed} of 60 cases needed a relaxation"
    );
}
