//! iHQP checked level by level against the same cascade solved by Clarabel, and eHQP against
//! iHQP on equality-only stacks.

mod support;

use nalgebra::{DMatrix, DVector};
use support::model_fixtures::empty_robot;
use support::stack::{constraint, task};
use wbc::constraints::generic::{Bounds, GenericConstraint};

use wbc::solvers::backend::{
    create_backend, BackendKind, QpBackend, QpError, QpProblem, QpSolution, QpStatus,
};
use wbc::solvers::clarabel_backend::ClarabelBackend;
use wbc::solvers::ehqp::EHqp;
use wbc::solvers::ihqp::IHqp;
use wbc::stack::AutoStack;
use wbc::tasks::TaskRef;
use wbc::WbcError;

/// The tests' splitmix64 generator with the draws of these tests, so failures replay exactly.
struct Rng(support::qp::Rng);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as usize
    }
    fn mat(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.uniform(-1.0, 1.0))
    }
    fn vec(&mut self, r: usize, lo: f64, hi: f64) -> DVector<f64> {
        DVector::from_fn(r, |_, _| self.uniform(lo, hi))
    }
}

/// A random stack of 2–4 levels on `n` variables, with a box and general rows that a random
/// point satisfies (so every level is feasible).
fn random_stack(rng: &mut Rng, n: usize, with_constraints: bool) -> AutoStack {
    let levels = rng.int(2, 4);
    let tasks: Vec<TaskRef> = (0..levels)
        .map(|i| {
            let rows = rng.int(1, n);
            let t = task(
                &format!("level{i}"),
                rng.mat(rows, n),
                rng.vec(rows, -3.0, 3.0),
            );
            if rng.int(0, 1) == 1 {
                let w = rng.vec(rows, 0.1, 10.0);
                t.set_weight(&DMatrix::from_diagonal(&w)).unwrap();
            }
            t
        })
        .collect();
    let mut stack = AutoStack::new(tasks[0].clone());
    for t in &tasks[1..] {
        stack = stack.hard(AutoStack::new(t.clone())).unwrap();
    }
    if with_constraints {
        let x0 = rng.vec(n, -0.5, 0.5);
        let bounds = Bounds::new(
            DVector::from_element(n, -1.0),
            DVector::from_element(n, 1.0),
        )
        .unwrap();
        let g = rng.mat(n / 2 + 1, n);
        let gx0 = &g * &x0;
        let slack = rng.vec(g.nrows(), 0.05, 0.5);
        let rows = GenericConstraint::new(g, &gx0 - &slack, &gx0 + &slack).unwrap();
        for (name, kernel) in [
            (
                "box",
                Box::new(bounds) as Box<dyn wbc::constraints::ConstraintKernel>,
            ),
            ("rows", Box::new(rows)),
        ] {
            stack.add_constraint(&constraint(name, kernel, n)).unwrap();
        }
    }
    stack
}

/// Clarabel as the reference: tight tolerances first, the defaults when it stalls there
/// (interior points lose accuracy on the degenerate faces a cascade creates).
struct Reference {
    tight: ClarabelBackend,
    default: ClarabelBackend,
}

impl QpBackend for Reference {
    fn name(&self) -> &'static str {
        "clarabel reference"
    }
    fn solve(&mut self, p: &QpProblem) -> Result<&QpSolution, QpError> {
        if self.tight.solve(p)?.status == QpStatus::Optimal {
            return self.tight.solve(p);
        }
        self.default.solve(p)
    }
    fn reset(&mut self) {
        self.tight.reset();
        self.default.reset();
    }
}

/// iHQP with the given back-end (Clarabel as [`Reference`]).
fn solve_with(stack: &AutoStack, kind: BackendKind, eps: f64) -> Result<DVector<f64>, WbcError> {
    let factory = move |n, m| match kind {
        BackendKind::Clarabel => Box::new(Reference {
            tight: ClarabelBackend::tight(n, m, 1e-10),
            default: ClarabelBackend::new(n, m),
        }) as Box<dyn QpBackend>,
        _ => create_backend(kind, n, m),
    };
    let mut solver = IHqp::new(stack.clone(), eps, &factory)?;
    solver.solve().cloned()
}

fn level_costs(stack: &AutoStack, x: &DVector<f64>) -> Vec<f64> {
    stack
        .levels()
        .iter()
        .map(|t| t.with_output(|o| o.cost(x)))
        .collect()
}

#[test]
fn ihqp_is_lexicographically_optimal_level_by_level() {
    let mut rng = Rng(support::qp::Rng::from_state(42));
    let (model, mut data) = empty_robot();
    for case in 0..60 {
        let n = rng.int(3, 12);
        let stack = random_stack(&mut rng, n, true);
        stack.update(&model, &mut data).unwrap();
        let x_as = solve_with(&stack, BackendKind::ActiveSet, 1e-10).unwrap();
        let x_cl = solve_with(&stack, BackendKind::Clarabel, 1e-10).unwrap();
        let (c_as, c_cl) = (level_costs(&stack, &x_as), level_costs(&stack, &x_cl));
        for (i, (a, c)) in c_as.iter().zip(&c_cl).enumerate() {
            assert!(
                (a - c).abs() <= 1e-6 * c.abs().max(1.0),
                "case {case}, level {i}: active_set cost {a}, clarabel cost {c}"
            );
        }
    }
}

#[test]
fn a_lower_level_never_degrades_a_higher_one() {
    let mut rng = Rng(support::qp::Rng::from_state(7));
    let (model, mut data) = empty_robot();
    for _ in 0..30 {
        let n = rng.int(3, 10);
        let stack = random_stack(&mut rng, n, true);
        stack.update(&model, &mut data).unwrap();
        let full = solve_with(&stack, BackendKind::ActiveSet, 1e-10).unwrap();
        let top_only = AutoStack::new(stack.levels()[0].clone());
        let mut top_only = top_only;
        for c in stack.global_constraints() {
            top_only.add_constraint(c).unwrap();
        }
        let x_top = solve_with(&top_only, BackendKind::Clarabel, 1e-10).unwrap();
        let (c_full, c_top) = (
            level_costs(&stack, &full)[0],
            level_costs(&top_only, &x_top)[0],
        );
        assert!(
            (c_full - c_top).abs() <= 1e-6 * c_top.abs().max(1.0),
            "{c_full} vs {c_top}"
        );
    }
}

#[test]
fn ehqp_equals_ihqp_on_equality_only_stacks() {
    let mut rng = Rng(support::qp::Rng::from_state(3));
    let (model, mut data) = empty_robot();
    for case in 0..40 {
        let n = rng.int(3, 12);
        let stack = random_stack(&mut rng, n, false);
        stack.update(&model, &mut data).unwrap();
        let x_i = solve_with(&stack, BackendKind::ActiveSet, 1e-12).unwrap();
        let x_e = EHqp::new(stack.clone(), 0.0)
            .unwrap()
            .solve()
            .unwrap()
            .clone();
        let (ci, ce) = (level_costs(&stack, &x_i), level_costs(&stack, &x_e));

        for (i, (a, e)) in ci.iter().zip(&ce).enumerate() {
            assert!(
                (a - e).abs() <= 1e-6 * e.abs().max(1.0),
                "case {case} level {i}: {a} vs {e}"
            );
        }
        assert!(
            (&x_i - &x_e).amax() <= 1e-6 * x_e.amax().max(1.0),
            "case {case}: x differs"
        );
    }
}

#[test]
fn infeasible_constraints_are_reported_with_the_level() {
    let (model, mut data) = empty_robot();
    let t = task("t", DMatrix::identity(2, 2), DVector::zeros(2));
    let mut stack = AutoStack::new(t);
    let c = |lo: f64, hi: f64| {
        let k = GenericConstraint::new(
            DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
            DVector::from_element(1, lo),
            DVector::from_element(1, hi),
        )
        .unwrap();
        constraint("c", Box::new(k), 2)
    };
    stack.add_constraint(&c(1.0, 2.0)).unwrap();
    stack.add_constraint(&c(-2.0, -1.0)).unwrap();
    stack.update(&model, &mut data).unwrap();
    for kind in [BackendKind::ActiveSet, BackendKind::Clarabel] {
        let err = solve_with(&stack, kind, 1e-9).unwrap_err();
        assert!(
            matches!(err, WbcError::SolverFailed { level: 0, .. }),
            "{kind:?}: {err}"
        );
        assert!(err.to_string().contains("Infeasible"), "{err}");
    }
}

#[test]
fn ehqp_refuses_inequalities() {
    let mut rng = Rng(support::qp::Rng::from_state(5));
    let (model, mut data) = empty_robot();
    let stack = random_stack(&mut rng, 4, true);
    stack.update(&model, &mut data).unwrap();
    let err = EHqp::new(stack, 0.0).unwrap().solve().unwrap_err();
    assert!(
        err.to_string().contains("equality constraints only"),
        "{err}"
    );
}
