//! The stack algebra of OpenSoT's operator table, and [`AutoStack`].
//!
//! | operator | here | meaning |
//! |---|---|---|
//! | `T1 + T2` | [`sum`], `&a + &b` | soft priority: rows stacked, weights block-diagonal, `c` summed |
//! | `a * T`, `E * T` | [`TaskRef::scale_weight`], [`TaskRef::set_weight`] | weight (`a > 0`, `E` SPD) |
//! | `T % [rows]` | [`sub_task`], `&t % &[..]` | sub-task of the given rows (order-free) |
//! | `S1 / S2` | [`AutoStack::hard`], `&a / &b` | hard priority: a new level |
//! | `T << C` | [`TaskRef::add_constraint`] | constraint local to a task |
//! | `S << C` | [`AutoStack::add_constraint`] | constraint global to a stack |
//! | `C1 << C2` | [`ConstraintRef::aggregate`] | both constraints |
//!
//! Semantics (as OpenSoT): `a * T` scales `T`'s own weight and returns `T` (on a sum it scales
//! every part, so `a (T1 + T2) = a T1 + a T2`); a sub-task has its own weight, initialised from
//! its parent's rows; a matrix weight set on a sum replaces the block-diagonal of its parts.

use std::ops::Div;

use crate::constraints::ConstraintRef;
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::tasks::TaskRef;

pub use crate::tasks::composite::{
    local_constraints, sub_task, sum, Aggregated, SubTask, TaskResult,
};

/// A stack of priority levels with global constraints (OpenSoT's `AutoStack`).
#[derive(Clone)]
pub struct AutoStack {
    levels: Vec<TaskRef>,
    constraints: Vec<ConstraintRef>,
}

impl AutoStack {
    /// A stack of one level.
    pub fn new(level: TaskRef) -> Self {
        Self {
            levels: vec![level],
            constraints: Vec::new(),
        }
    }

    /// `S1 / S2`: the levels of `self`, then those of `lower`; global constraints of both.
    pub fn hard(mut self, lower: AutoStack) -> Result<AutoStack, WbcError> {
        self.check_x_size(lower.x_size(), "lower stack")?;
        self.levels.extend(lower.levels);
        for c in lower.constraints {
            self.add_constraint_unchecked(c);
        }
        Ok(self)
    }

    /// `S << C`: a constraint on every level.
    pub fn add_constraint(&mut self, c: &ConstraintRef) -> Result<(), WbcError> {
        self.check_x_size(c.x_size(), &format!("constraint '{}'", c.name()))?;
        self.add_constraint_unchecked(c.clone());
        Ok(())
    }

    fn add_constraint_unchecked(&mut self, c: ConstraintRef) {
        if !self.constraints.iter().any(|k| k.ptr_eq(&c)) {
            self.constraints.push(c);
        }
    }

    fn check_x_size(&self, n: usize, what: &str) -> Result<(), WbcError> {
        if n != self.x_size() {
            return Err(WbcError::Dimension {
                what: format!("x of {what}"),
                got: n.to_string(),
                expected: format!("{} (x of the stack)", self.x_size()),
            });
        }
        Ok(())
    }

    /// The levels, highest priority first.
    pub fn levels(&self) -> &[TaskRef] {
        &self.levels
    }

    /// The global constraints (as given, aggregates not expanded).
    pub fn global_constraints(&self) -> &[ConstraintRef] {
        &self.constraints
    }

    /// Size of `x`.
    pub fn x_size(&self) -> usize {
        self.levels[0].x_size()
    }

    /// The constraint leaves acting on level `i`: the global ones, and the local constraints of
    /// level `i` and of every level above it (a lower level may not undo what they guarded).
    pub fn level_constraints(&self, i: usize) -> Vec<ConstraintRef> {
        let mut leaves = Vec::new();
        for c in &self.constraints {
            c.collect_leaves(&mut leaves);
        }
        for c in local_constraints(&self.levels[..=i.min(self.levels.len() - 1)]) {
            if !leaves.iter().any(|k| k.ptr_eq(&c)) {
                leaves.push(c);
            }
        }
        leaves
    }

    /// Update every task and constraint once (shared ones too), then assemble composites.
    pub fn update(&self, model: &Model, data: &mut Data) -> Result<(), WbcError> {
        let mut order = Vec::with_capacity(2 * self.levels.len());
        for level in &self.levels {
            level.post_order(&mut order);
        }
        for node in &order {
            node.update_node(model, data)?;
        }
        // The constraints of every level, as `level_constraints` of the last level gives them
        // (global ones, then the local ones in the same post-order), without walking the
        // tasks a second time.
        let mut leaves = Vec::with_capacity(self.constraints.len() + 2);
        for c in &self.constraints {
            c.collect_leaves(&mut leaves);
        }
        for node in &order {
            node.collect_own_constraint_leaves(&mut leaves);
        }
        for c in &leaves {
            c.with_leaf(|k| k.update(model, data))??;
        }
        Ok(())
    }

    /// The task named `name` anywhere in the stack; the error lists the names there are.
    pub fn get_task(&self, name: &str) -> Result<TaskRef, WbcError> {
        let mut order = Vec::new();
        for level in &self.levels {
            level.post_order(&mut order);
        }
        if let Some(t) = order.iter().find(|t| t.name() == name) {
            return Ok(t.clone());
        }
        let known: Vec<String> = order.iter().map(TaskRef::name).collect();
        Err(WbcError::UnknownName {
            kind: "task",
            name: name.into(),
            known: known.join(", "),
        })
    }
}

impl From<TaskRef> for AutoStack {
    fn from(t: TaskRef) -> Self {
        AutoStack::new(t)
    }
}

impl Div for &TaskRef {
    type Output = Result<AutoStack, WbcError>;
    fn div(self, rhs: &TaskRef) -> Self::Output {
        AutoStack::new(self.clone()).hard(AutoStack::new(rhs.clone()))
    }
}

impl Div<&TaskRef> for Result<AutoStack, WbcError> {
    type Output = Result<AutoStack, WbcError>;
    fn div(self, rhs: &TaskRef) -> Self::Output {
        self?.hard(AutoStack::new(rhs.clone()))
    }
}
