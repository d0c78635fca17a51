//! `TaskToConstraint`: a task's rows `A x = b` as equality rows, checked against the task, and
//! a one-level stack using it against the two-level stack with the task a level above.

mod support;

use nalgebra::{DMatrix, DVector};
use wbc::constraints::generic::{Bounds, GenericConstraint};
use wbc::constraints::task_to_constraint::TaskToConstraint;
use wbc::constraints::{Constraint, ConstraintRef};
use wbc::model::{Data, Model};
use wbc::solvers::backend::{create_backend, BackendKind};
use wbc::solvers::ihqp::IHqp;
use wbc::stack::{sub_task, sum, AutoStack};
use wbc::tasks::generic::GenericTask;
use wbc::tasks::{Task, TaskRef};
use wbc::variables::AffineHelper;

use support::model_fixtures::empty_robot;

/// Deterministic pseudo-random entries in [-1, 1].
fn mat(rows: usize, cols: usize, seed: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |i, j| {
        let k = (i * 31 + j * 17 + seed * 101) % 97;
        (k as f64 / 48.0) - 1.0 + if i == j { 0.5 } else { 0.0 }
    })
}

fn vec(rows: usize, seed: usize) -> DVector<f64> {
    DVector::from_fn(rows, |i, _| ((i * 13 + seed * 7) % 11) as f64 / 5.0 - 1.0)
}

fn generic(name: &str, a: DMatrix<f64>, b: DVector<f64>, variable: AffineHelper) -> TaskRef {
    let kernel = GenericTask::new(a, b).unwrap();
    TaskRef::new(Task::new(name, Box::new(kernel), variable).unwrap())
}

fn set_a_b(task: &TaskRef, a: &DMatrix<f64>, b: &DVector<f64>) {
    task.with_leaf(|t| t.kernel_as::<GenericTask>().unwrap().set_a_b(a, b))
        .unwrap()
        .unwrap();
}

#[test]
fn rows_are_the_tasks_a_and_b_as_equalities() {
    let (model, mut data) = empty_robot();
    let n = 7;
    // A task on an affine variable y = M x + p (3 entries), with a gain: the constraint must
    // carry A = A_y M, b = b_y − A_y p, whatever the variable and the gain.
    let variable = AffineHelper::new(mat(3, n, 1), vec(3, 2)).unwrap();
    let t1 = generic("t1", mat(2, 3, 3), vec(2, 4), variable);
    let t2 = generic("t2", mat(3, n, 5), vec(3, 6), AffineHelper::identity(n));
    t1.with_leaf(|t| t.set_lambda(0.5)).unwrap().unwrap();
    let total = sum(&[t1.clone(), t2.clone()]).unwrap();
    let part = sub_task(&total, &[4, 0, 2]).unwrap();
    for (task, rows) in [(&t1, 2), (&total, 5), (&part, 3)] {
        let c = ConstraintRef::new(TaskToConstraint::constraint(task).unwrap());
        assert_eq!(c.name(), format!("{}_constraint", task.name()));
        for round in 0..2 {
            if round == 1 {
                // The task changes: the constraint's next update follows it.
                set_a_b(&t2, &mat(3, n, 9), &vec(3, 10));
            }
            c.update(&model, &mut data).unwrap();
            let o = task.output();
            c.with_leaf(|k| {
                assert_eq!(k.kind(), "TaskToConstraint");
                let out = k.output();
                assert_eq!(out.c.shape(), (rows, n));
                assert_eq!(out.bound_offset, None);
                assert_eq!(out.c, o.a);
                assert_eq!(out.l, o.b);
                assert_eq!(out.u, o.b);
            })
            .unwrap();
        }
    }
}

#[test]
fn a_task_may_carry_its_own_constraint() {
    // `T << TaskToConstraint(T)` must not lock the constraint twice while it updates.
    let (model, mut data) = empty_robot();
    let t = generic("t", mat(2, 4, 1), vec(2, 2), AffineHelper::identity(4));
    let c = ConstraintRef::new(TaskToConstraint::constraint(&t).unwrap());
    t.add_constraint(&c);
    t.update(&model, &mut data).unwrap();
    let stack = AutoStack::new(t.clone());
    stack.update(&model, &mut data).unwrap();
    c.with_leaf(|k| assert_eq!(k.output().c, t.output().a))
        .unwrap();
}

/// The constraints shared by both stacks: a box and two general inequality rows, all
/// satisfied by a point that also meets `A₁ x = b₁` (so both stacks are feasible).
fn constraints(n: usize, x0: &DVector<f64>) -> Vec<ConstraintRef> {
    let box_ = Bounds::new(x0.map(|v| v - 0.3), x0.map(|v| v + 0.25)).unwrap();
    let c = mat(2, n, 7);
    let value = &c * x0;
    let rows = GenericConstraint::new(
        c,
        value.map(|v| v - 0.05),
        DVector::from_element(2, f64::INFINITY),
    )
    .unwrap();
    vec![
        ConstraintRef::new(
            Constraint::new("box", Box::new(box_), AffineHelper::identity(n)).unwrap(),
        ),
        ConstraintRef::new(
            Constraint::new("rows", Box::new(rows), AffineHelper::identity(n)).unwrap(),
        ),
    ]
}

fn solve(stack: AutoStack, model: &Model, data: &mut Data, backend: BackendKind) -> DVector<f64> {
    stack.update(model, data).unwrap();
    let factory = move |n: usize, m: usize| create_backend(backend, n, m);
    let mut solver = IHqp::new(stack, 1e-10, &factory).unwrap();
    solver.solve().unwrap().clone()
}

#[test]
fn one_level_with_the_constraint_equals_the_task_a_level_above() {
    let (model, mut data) = empty_robot();
    let n = 9;
    let mut active = 0;
    for seed in 0..6 {
        // Level 1: 4 rows that a point x0 inside the box meets exactly; level 2: a full cost.
        let a1 = mat(4, n, 10 + seed);
        let x0 = vec(n, 20 + seed) * 0.5;
        let b1 = &a1 * &x0;
        let a2 = mat(n + 2, n, 30 + seed);
        let b2 = vec(n + 2, 40 + seed) * 3.0;
        for backend in [BackendKind::ActiveSet, BackendKind::Clarabel] {
            let top = generic("top", a1.clone(), b1.clone(), AffineHelper::identity(n));
            let rest = generic("rest", a2.clone(), b2.clone(), AffineHelper::identity(n));
            let mut two = AutoStack::new(top.clone())
                .hard(AutoStack::new(rest.clone()))
                .unwrap();
            let mut one = AutoStack::new(rest.clone());
            let eq = ConstraintRef::new(TaskToConstraint::constraint(&top).unwrap());
            one.add_constraint(&eq).unwrap();
            for c in constraints(n, &x0) {
                two.add_constraint(&c).unwrap();
                one.add_constraint(&c).unwrap();
            }
            let x_two = solve(two, &model, &mut data, backend);
            let x_one = solve(one, &model, &mut data, backend);
            let tol = if backend == BackendKind::Clarabel {
                1e-6
            } else {
                1e-7
            };
            assert!(
                (&x_two - &x_one).amax() < tol,
                "seed {seed} {backend:?}: two levels {x_two} one level {x_one}"
            );
            assert!((&a1 * &x_one - &b1).amax() < 1e-8, "equalities held");
            let lo = x0.map(|v| v - 0.3);
            let hi = x0.map(|v| v + 0.25);
            active += (0..n)
                .filter(|&i| (x_one[i] - lo[i]).abs() < 1e-6 || (x_one[i] - hi[i]).abs() < 1e-6)
                .count();
        }
    }
    // The box shapes the solutions (otherwise this would only test equality-only QPs).
    assert!(active >= 6, "{active} active bounds");
}
