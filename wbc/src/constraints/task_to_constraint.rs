//! A task used as a constraint (OpenSoT's `TaskToConstraint`): the rows `A x = b` of a task,
//! imposed as equalities `b ≤ A x ≤ b` instead of costed.
//!
//! This is how a whole-body controller states "the feet do not move" as hard as the dynamics
//! (TSID's priority-0 contacts) inside one QP, instead of as a higher priority level (a second
//! QP): a [`crate::tasks::acceleration::Contact`] task turned into a constraint gives the
//! contact rows `J qddot = −J̇ v (+ gains)` as equalities of the level it is added to.
//!
//! What is carried over: the task's current `A` and `b` on `x` (the variable's affine map,
//! the active-joint mask and the gain `lambda` are already in them). What is not: the weight
//! `W` and the linear term `c` (meaningless for an equality), and the task's own local
//! constraints (add them to the stack if they are wanted).
//!
//! The constraint updates the task (every node below it, parts first) in its own update, so
//! the task need not be in any stack; if it is also in one it is simply computed twice.

use super::{Constraint, ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::tasks::TaskRef;
use crate::variables::AffineHelper;

/// The kernel of a task turned into equality rows `A x = b` (see the module docs).
pub struct TaskToConstraint {
    task: TaskRef,
    rows: usize,
    n: usize,
    /// Post-order of the task's nodes (parts first), captured at construction.
    order: Vec<TaskRef>,
}

impl TaskToConstraint {
    /// The equality rows of `task` (its rows and `x` are fixed when the task is built).
    pub fn new(task: &TaskRef) -> Self {
        let mut order = Vec::new();
        task.post_order(&mut order);
        Self {
            task: task.clone(),
            rows: task.rows(),
            n: task.x_size(),
            order,
        }
    }

    /// A constraint named after `task` on `x` itself (the task's rows are already on `x`).
    pub fn constraint(task: &TaskRef) -> Result<Constraint, WbcError> {
        let kernel = Self::new(task);
        let n = kernel.n;
        Constraint::new(
            format!("{}_constraint", task.name()),
            Box::new(kernel),
            AffineHelper::identity(n),
        )
    }

    /// The task whose rows this constraint imposes.
    pub fn task(&self) -> &TaskRef {
        &self.task
    }
}

impl ConstraintKernel for TaskToConstraint {
    fn kind(&self) -> &'static str {
        "TaskToConstraint"
    }

    fn rows(&self) -> usize {
        self.rows
    }

    fn variable_size(&self) -> usize {
        self.n
    }

    fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        // The task's nodes only, not its local constraints: a task may carry this very
        // constraint (`T << TaskToConstraint(T)`), which is being updated now.
        for node in &self.order {
            node.update_node(model, data)?;
        }
        self.task.with_output(|o| {
            // Same shapes: plain slice copies.
            rows.c.as_mut_slice().copy_from_slice(o.a.as_slice());
            rows.l.as_mut_slice().copy_from_slice(o.b.as_slice());
            rows.u.as_mut_slice().copy_from_slice(o.b.as_slice());
        });
        Ok(())
    }
}
