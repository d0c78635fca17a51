//! The task composites of OpenSoT's operator table: `T1 + T2` ([`sum`], [`Aggregated`]) and
//! `T % [rows]` ([`sub_task`], [`SubTask`]). Hard priorities and stacks are in
//! [`crate::stack`].

use std::ops::{Add, Rem};

use nalgebra::DMatrix;

use crate::constraints::ConstraintRef;
use crate::error::WbcError;
use crate::tasks::{TaskNode, TaskOutput, TaskRef};
use crate::variables::copy_rows_into;

/// `T1 + T2 + …`: the rows of every part, stacked.
pub struct Aggregated {
    children: Vec<TaskRef>,
    weight_override: Option<DMatrix<f64>>,
    out: TaskOutput,
}

impl Aggregated {
    /// The parts, in order.
    pub fn children(&self) -> &[TaskRef] {
        &self.children
    }

    /// `A, b, W, c` of the sum (valid after [`Aggregated::assemble`]).
    pub fn output(&self) -> &TaskOutput {
        &self.out
    }

    /// `a+b+…` from the parts' names.
    pub fn name(&self) -> String {
        let names: Vec<String> = self.children.iter().map(TaskRef::name).collect();
        names.join("+")
    }

    /// Stack the parts' current rows.
    pub fn assemble(&mut self) -> Result<(), WbcError> {
        let mut row = 0;
        let total = self.out.w.nrows();
        let c = self.out.c.as_mut_slice();
        c.fill(0.0);
        // Without an override, `W` is zero off the parts' diagonal blocks from the start (the
        // identity of `TaskOutput::new`) and only those blocks are written: no zero fill.
        for child in &self.children {
            child.with_output(|o| {
                let r = o.b.len();
                copy_rows_into(&mut self.out.a, row, &o.a);
                self.out.b.as_mut_slice()[row..row + r].copy_from_slice(o.b.as_slice());
                if self.weight_override.is_none() {
                    // The diagonal block, column by column (contiguous in both).
                    let w = self.out.w.as_mut_slice();
                    for (j, col) in o.w.as_slice().chunks_exact(r.max(1)).enumerate() {
                        let start = (row + j) * total + row;
                        w[start..start + r].copy_from_slice(col);
                    }
                }
                for (ci, oi) in c.iter_mut().zip(o.c.iter()) {
                    *ci += oi;
                }
                row += r;
            });
        }
        if let Some(w) = &self.weight_override {
            self.out.w.copy_from(w);
        }
        Ok(())
    }

    /// Replace the block-diagonal weight by `w` (already checked).
    pub fn set_weight(&mut self, w: &DMatrix<f64>) -> Result<(), WbcError> {
        self.weight_override = Some(w.clone());
        self.out.w.copy_from(w);
        Ok(())
    }

    /// Scale every part's weight (and the override, if any) by `a`.
    pub fn scale_weight(&mut self, a: f64) -> Result<(), WbcError> {
        for child in &self.children {
            child.scale_weight(a)?;
        }
        if let Some(w) = &mut self.weight_override {
            *w *= a;
        }
        self.assemble()
    }
}

/// `T % [rows]`: some rows of a task, with a weight of its own.
pub struct SubTask {
    parent: TaskRef,
    rows: Vec<usize>,
    out: TaskOutput,
}

impl SubTask {
    /// The task the rows come from.
    pub fn parent(&self) -> &TaskRef {
        &self.parent
    }

    /// The selected rows, sorted.
    pub fn rows(&self) -> &[usize] {
        &self.rows
    }

    /// `A, b, W, c` of the sub-task.
    pub fn output(&self) -> &TaskOutput {
        &self.out
    }

    /// `parent%[rows]`.
    pub fn name(&self) -> String {
        let rows: Vec<String> = self.rows.iter().map(usize::to_string).collect();
        format!("{}%[{}]", self.parent.name(), rows.join(","))
    }

    /// Copy the selected rows of the parent's current `A`, `b` and its `c`.
    pub fn assemble(&mut self) -> Result<(), WbcError> {
        self.parent.with_output(|o| {
            for (i, &r) in self.rows.iter().enumerate() {
                self.out.a.row_mut(i).copy_from(&o.a.row(r));
                self.out.b[i] = o.b[r];
            }
            self.out.c.copy_from(&o.c);
        });
        Ok(())
    }

    /// Set the sub-task's own weight (already checked).
    pub fn set_weight(&mut self, w: &DMatrix<f64>) -> Result<(), WbcError> {
        self.out.w.copy_from(w);
        Ok(())
    }

    /// Scale the sub-task's own weight.
    pub fn scale_weight(&mut self, a: f64) {
        self.out.w *= a;
    }
}

/// `T1 + T2 + …` (soft priority). Errors when the parts act on different `x` or the list is empty.
pub fn sum(parts: &[TaskRef]) -> Result<TaskRef, WbcError> {
    let first = parts
        .first()
        .ok_or_else(|| WbcError::InvalidArgument("a sum needs at least one task".into()))?;
    let n = first.x_size();
    if let Some(bad) = parts.iter().find(|t| t.x_size() != n) {
        return Err(WbcError::Dimension {
            what: format!("x of task '{}' in a sum", bad.name()),
            got: bad.x_size().to_string(),
            expected: n.to_string(),
        });
    }
    let rows = parts.iter().map(TaskRef::rows).sum();
    // A sum of sums is flattened: + is associative.
    let mut children = Vec::new();
    for p in parts {
        let unconstrained = p.own_constraints().is_empty();
        match p.lock().node() {
            TaskNode::Sum(s) if s.weight_override.is_none() && unconstrained => {
                children.extend(s.children.iter().cloned())
            }
            _ => children.push(p.clone()),
        }
    }
    let mut agg = Aggregated {
        children,
        weight_override: None,
        out: TaskOutput::new(rows, n),
    };
    agg.assemble()?;
    let node = TaskRef::from_node(TaskNode::Sum(agg));
    for p in parts {
        for c in p.own_constraints() {
            node.add_constraint(&c);
        }
    }
    Ok(node)
}

/// `T % rows`: the given rows of `task` (sorted; duplicates and out-of-range rows are errors).
pub fn sub_task(task: &TaskRef, rows: &[usize]) -> Result<TaskRef, WbcError> {
    let n_rows = task.rows();
    let mut sorted = rows.to_vec();
    sorted.sort_unstable();
    if sorted.is_empty() {
        return Err(WbcError::Dimension {
            what: format!("row selection of a sub-task of '{}'", task.name()),
            got: "0".into(),
            expected: "at least 1 row".into(),
        });
    }
    if let Some(&bad) = sorted.iter().find(|&&r| r >= n_rows) {
        return Err(WbcError::IndexOutOfRange {
            what: "row",
            index: bad,
            of: format!("task '{}'", task.name()),
            count: n_rows,
        });
    }
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        return Err(WbcError::InvalidArgument(format!(
            "row {} is selected twice in a sub-task of '{}'",
            w[0],
            task.name()
        )));
    }
    let parent_w = task.weight();
    let k = sorted.len();
    let mut out = TaskOutput::new(k, task.x_size());
    out.w = DMatrix::from_fn(k, k, |i, j| parent_w[(sorted[i], sorted[j])]);
    let mut sub = SubTask {
        parent: task.clone(),
        rows: sorted,
        out,
    };
    sub.assemble()?;
    Ok(TaskRef::from_node(TaskNode::Sub(sub)))
}

/// The local constraints of the given tasks and everything below them, each once.
pub fn local_constraints(tasks: &[TaskRef]) -> Vec<ConstraintRef> {
    let mut nodes = Vec::new();
    for t in tasks {
        t.post_order(&mut nodes);
    }
    let mut leaves = Vec::new();
    for node in &nodes {
        for c in node.own_constraints() {
            c.collect_leaves(&mut leaves);
        }
    }
    leaves
}

/// The result of an operator of the algebra.
pub type TaskResult = Result<TaskRef, WbcError>;

impl Add for &TaskRef {
    type Output = TaskResult;
    fn add(self, rhs: &TaskRef) -> TaskResult {
        sum(&[self.clone(), rhs.clone()])
    }
}

impl Add<&TaskRef> for TaskResult {
    type Output = TaskResult;
    fn add(self, rhs: &TaskRef) -> TaskResult {
        sum(&[self?, rhs.clone()])
    }
}

impl Rem<&[usize]> for &TaskRef {
    type Output = TaskResult;
    fn rem(self, rows: &[usize]) -> TaskResult {
        sub_task(self, rows)
    }
}
