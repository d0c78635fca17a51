//! What iHQP does when a level cannot be solved: the failure policy (degrade to the levels
//! above, or raise), the fallback back-end, and the kept rows' basis at nearly dependent rows.

mod support;

use nalgebra::{DMatrix, DVector};
use support::model_fixtures::empty_robot;
use support::stack::{constraint, task};
use wbc::constraints::generic::{Bounds, GenericConstraint};
use wbc::constraints::ConstraintRef;
use wbc::solvers::backend::{
    create_backend, BackendKind, QpBackend, QpError, QpProblem, QpSolution, QpStatus,
};
use wbc::solvers::ihqp::{IHqp, OnFailure, Retry, OPTIMALITY_BAND};
use wbc::stack::AutoStack;
use wbc::WbcError;

/// `x₀ + x₁ ≥ lower` on two variables.
fn sum_at_least(lower: f64) -> ConstraintRef {
    let c = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
    let k = GenericConstraint::new(
        c,
        DVector::from_element(1, lower),
        DVector::from_element(1, f64::INFINITY),
    );
    constraint("sum", Box::new(k.unwrap()), 2)
}

/// Level 0: `x → (0.5, 0.25)` in the unit box; level 1: `x₀ → 1` under its own
/// (local) constraint `x₀ + x₁ ≥ level1_lower`; `level0_lower` likewise for level 0.
fn two_levels(level0_lower: Option<f64>, level1_lower: f64) -> AutoStack {
    let top = task(
        "top",
        DMatrix::identity(2, 2),
        DVector::from_row_slice(&[0.5, 0.25]),
    );
    if let Some(lower) = level0_lower {
        top.add_constraint(&sum_at_least(lower));
    }
    let low = task(
        "low",
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DVector::from_element(1, 1.0),
    );
    low.add_constraint(&sum_at_least(level1_lower));
    let mut stack = AutoStack::new(top).hard(AutoStack::new(low)).unwrap();
    let unit = Bounds::new(
        DVector::from_element(2, -1.0),
        DVector::from_element(2, 1.0),
    )
    .unwrap();
    stack
        .add_constraint(&constraint("box", Box::new(unit), 2))
        .unwrap();
    stack
}

fn solver(stack: &AutoStack, kind: BackendKind) -> IHqp {
    let (model, mut data) = empty_robot();
    stack.update(&model, &mut data).unwrap();
    IHqp::new(stack.clone(), 1e-10, &move |n, m| {
        create_backend(kind, n, m)
    })
    .unwrap()
}

#[test]
fn a_lower_level_failure_degrades_to_the_levels_above_by_default() {
    // x₀ + x₁ ≥ 3 cannot hold in the unit box: level 1 is infeasible, level 0 is not.
    for kind in [BackendKind::ActiveSet, BackendKind::Clarabel] {
        let mut s = solver(&two_levels(None, 3.0), kind);
        assert_eq!(s.on_failure(), OnFailure::Degrade);
        let x = s.solve().expect("degraded, not an error").clone();
        assert!(
            (x - DVector::from_row_slice(&[0.5, 0.25])).amax() < 1e-6,
            "{kind:?}"
        );
        assert_eq!(s.degraded_level(), Some(1));
        assert_eq!(
            s.statuses(),
            vec![Some(QpStatus::Optimal), Some(QpStatus::Infeasible)]
        );
        assert_eq!(s.solved_levels(), 1);
        // A feasible solve afterwards is no longer degraded.
        let mut ok = solver(&two_levels(None, 0.0), kind);
        ok.solve().unwrap();
        assert_eq!(ok.degraded_level(), None);
    }
}

#[test]
fn raise_keeps_the_error_and_the_solution_of_the_levels_above() {
    let mut s = solver(&two_levels(None, 3.0), BackendKind::ActiveSet);
    s.set_on_failure(OnFailure::Raise);
    match s.solve() {
        Err(WbcError::SolverFailed { level, status }) => {
            assert_eq!(level, 1);
            assert_eq!(status, "Infeasible");
        }
        other => panic!("expected SolverFailed at level 1, got {other:?}"),
    }
    assert_eq!(s.degraded_level(), None);
    let x = s.last_solution();
    assert!((x - DVector::from_row_slice(&[0.5, 0.25])).amax() < 1e-6);
}

#[test]
fn a_failure_of_level_0_is_an_error_under_either_policy() {
    for policy in [OnFailure::Degrade, OnFailure::Raise] {
        let mut s = solver(&two_levels(Some(3.0), 0.0), BackendKind::ActiveSet);
        s.set_on_failure(policy);
        match s.solve() {
            Err(WbcError::SolverFailed { level: 0, .. }) => {}
            other => panic!("{policy:?}: expected SolverFailed at level 0, got {other:?}"),
        }
        assert_eq!(s.degraded_level(), None);
    }
}

/// A back-end that fails every problem with an equality row and solves the others with the
/// active-set back-end.
struct FailsWithEqualities {
    inner: Box<dyn QpBackend>,
    out: QpSolution,
}

impl QpBackend for FailsWithEqualities {
    fn name(&self) -> &'static str {
        "fails_with_equalities"
    }
    fn solve(&mut self, problem: &QpProblem) -> Result<&QpSolution, QpError> {
        self.out = self.inner.solve(problem)?.clone();
        if (0..problem.m()).any(|i| problem.l[i] == problem.u[i]) {
            self.out.status = QpStatus::NumericalFailure;
        }
        Ok(&self.out)
    }
    fn reset(&mut self) {}
}

/// A back-end that counts its solves and delegates to the active-set back-end.
struct Counting(
    Box<dyn QpBackend>,
    std::sync::Arc<std::sync::atomic::AtomicUsize>,
);

impl QpBackend for Counting {
    fn name(&self) -> &'static str {
        "counting"
    }
    fn solve(&mut self, problem: &QpProblem) -> Result<&QpSolution, QpError> {
        self.1.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.0.solve(problem)
    }
    fn reset(&mut self) {}
}

#[test]
fn a_level_its_back_end_fails_is_solved_exactly_with_its_equalities_eliminated() {
    let stack = two_levels(None, 0.0);
    let (model, mut data) = empty_robot();
    stack.update(&model, &mut data).unwrap();
    let failing = |n, m| {
        Box::new(FailsWithEqualities {
            inner: create_backend(BackendKind::ActiveSet, n, m),
            out: QpSolution::new(n, m),
        }) as Box<dyn QpBackend>
    };
    let mut s = IHqp::new(stack.clone(), 1e-10, &failing).unwrap();
    s.set_on_failure(OnFailure::Raise);
    let x = s
        .solve()
        .expect("the elimination retry solves level 1")
        .clone();
    // Level 0 has no equality: solved at once; level 1 keeps level 0's optimum.
    assert_eq!(s.retries(), vec![None, Some(Retry::Eliminated)]);
    assert_eq!(s.fallbacks(), vec![false, true]);
    let mut plain = solver(&stack, BackendKind::ActiveSet);
    let exact = plain.solve().unwrap().clone();
    assert_eq!(plain.retries(), vec![None, None]);
    assert!((&x - &exact).amax() < 1e-12, "{}", (&x - &exact).amax());
}

/// Level 1 asks `x₀ + x₁ ≥ 0.75 + gap` where level 0's optimum keeps `x₀ + x₁ = 0.75`.
fn just_past_level_0(gap: f64) -> AutoStack {
    two_levels(None, 0.75 / (1.0 + 1e-10) + gap)
}

#[test]
fn a_level_infeasible_only_by_less_than_the_band_is_solved_in_the_band() {
    let mut s = solver(&just_past_level_0(1e-7), BackendKind::ActiveSet);
    s.set_on_failure(OnFailure::Raise);
    let x = s.solve().expect("the band solves level 1").clone();
    assert_eq!(s.retries(), vec![None, Some(Retry::Banded)]);
    let above = DVector::from_row_slice(&[0.5, 0.25]) / (1.0 + 1e-10);
    // x₀ → 1 pulls x₀ to the band's edge; the sum meets level 1's constraint.
    assert!(
        (x[0] - above[0] - OPTIMALITY_BAND).abs() < 1e-12,
        "{}",
        x[0] - above[0]
    );
    assert!((x[1] - above[1]).abs() <= OPTIMALITY_BAND + 1e-12);
    assert!(x[0] + x[1] >= 0.75 / (1.0 + 1e-10) + 1e-7 - 1e-12);
}

#[test]
fn the_fallback_back_end_gets_what_the_band_does_not_solve() {
    let calls = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let mut s = solver(&just_past_level_0(1e-3), BackendKind::ActiveSet);
    let counter = calls.clone();
    s.set_fallback(&move |n, m| {
        Box::new(Counting(
            create_backend(BackendKind::ActiveSet, n, m),
            counter.clone(),
        )) as Box<dyn QpBackend>
    });
    s.solve().expect("degraded, not an error");
    assert_eq!(calls.load(std::sync::atomic::Ordering::Relaxed), 1);
    assert_eq!(s.retries(), vec![None, Some(Retry::Fallback)]);
    assert_eq!(s.degraded_level(), Some(1));
    assert_eq!(s.statuses()[1], Some(QpStatus::Infeasible));
}

/// `‖(I − P) − (I − P_exact)‖` of the projector on the kept rows of level 1 (the equality
/// rows after the constraint rows in its QP) against the exact one from an SVD of `a`.
fn kept_projector_error(s: &IHqp, a: &DMatrix<f64>, first_kept: usize) -> (usize, f64, f64) {
    let p = s.level_problem(1).unwrap();
    let n = a.ncols();
    let kept: Vec<usize> = (first_kept..p.m()).filter(|&r| p.l[r] == p.u[r]).collect();
    let q = DMatrix::from_fn(kept.len(), n, |i, j| p.a[(kept[i], j)]);
    let orthonormality = (&q * q.transpose() - DMatrix::identity(kept.len(), kept.len())).amax();
    let svd = a.clone().svd(false, true);
    let vt = svd.v_t.unwrap();
    let sv = &svd.singular_values;
    let rank = sv.iter().filter(|&&v| v > 1e-9 * sv[0]).count();
    let exact: Vec<usize> = (0..sv.len()).filter(|&i| sv[i] > 1e-9 * sv[0]).collect();
    let v = DMatrix::from_fn(rank, n, |i, j| vt[(exact[i], j)]);
    let projector_gap = (q.transpose() * &q - v.transpose() * v).amax();
    (kept.len(), orthonormality, projector_gap)
}

#[test]
fn kept_rows_span_nearly_dependent_rows_accurately() {
    // Row 1 is row 0 plus 1e-7 of e₁, row 2 is e₁ plus a large part of row 0: the direction
    // e₁ taken from row 1's small remainder (Gram–Schmidt in row order) is accurate only to
    // round-off over 1e-7 (~1e-9); taken from row 2's large remainder, to round-off.
    let n = 6;
    let r0 = [0.3, -1.7, 2.2, 0.9, -0.4, 1.1];
    let mut a = DMatrix::zeros(4, n);
    for j in 0..n {
        a[(0, j)] = r0[j];
        a[(1, j)] = r0[j] + if j == 1 { 1e-7 } else { 0.0 };
        a[(2, j)] = 40.0 * r0[j] + if j == 1 { 1.0 } else { 0.0 };
        a[(3, j)] = (j as f64 - 2.5).powi(2);
    }
    let top = task("top", a.clone(), DVector::from_element(4, 0.1));
    let low = task("low", DMatrix::identity(n, n), DVector::zeros(n));
    let stack = AutoStack::new(top).hard(AutoStack::new(low)).unwrap();
    let mut s = solver(&stack, BackendKind::ActiveSet);
    s.solve().unwrap();
    let (kept, orthonormality, gap) = kept_projector_error(&s, &a, 0);
    assert_eq!(kept, 3);
    assert!(
        orthonormality < 1e-14,
        "kept rows not orthonormal: {orthonormality:e}"
    );
    assert!(gap < 1e-13, "kept row space off the rows' by {gap:e}");
}
