//! Generic tasks and constraints on the whole of `x`, for the stack and solver tests.

use nalgebra::{DMatrix, DVector};
use wbc::constraints::{Constraint, ConstraintKernel, ConstraintRef};
use wbc::tasks::generic::GenericTask;
use wbc::tasks::{Task, TaskRef};
use wbc::variables::AffineHelper;

/// The task `‖A x − b‖²` named `name`.
pub fn task(name: &str, a: DMatrix<f64>, b: DVector<f64>) -> TaskRef {
    let n = a.ncols();
    let kernel = GenericTask::new(a, b).unwrap();
    TaskRef::new(Task::new(name, Box::new(kernel), AffineHelper::identity(n)).unwrap())
}

/// The constraint `kernel` on an `x` of `n` entries, named `name`.
pub fn constraint(name: &str, kernel: Box<dyn ConstraintKernel>, n: usize) -> ConstraintRef {
    ConstraintRef::new(Constraint::new(name, kernel, AffineHelper::identity(n)).unwrap())
}
