//! Tasks: `T = {A, b, W, c}`, the cost `‖A x − b‖²_W + cᵀx` on the QP variable `x`.
//!
//! A concrete task (Cartesian, Postural, CoM, …) is a [`TaskKernel`]: each update it writes its
//! error and Jacobian `A_y` on a variable `y` of its own, and the wrapper applies the gains of
//! its level's [`Law`] to make `b_y`. [`Task`] wraps a kernel with what every task
//! has — a name, a weight, a gain `lambda`, an active-joint mask, the affine variable
//! `y = M x + p` it acts on — and writes `A = A_y M`, `b = b_y − A_y p`.
//!
//! Tasks are shared through [`TaskRef`] handles, so that a user keeps setting references and
//! weights on a task after putting it into stacks (OpenSoT's shared pointers). Soft priorities
//! and sub-tasks are in [`composite`], hard priorities and stacks in [`crate::stack`].

pub mod acceleration;
pub mod composite;
pub mod generic;
pub mod velocity;

use std::sync::{Arc, Mutex, MutexGuard};

use nalgebra::{DMatrix, DVector};

use crate::checks::{check_finite, check_parameter};
use crate::constraints::ConstraintRef;
use crate::downcast::AsAny;
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::variables::AffineHelper;
use acceleration::Gains;
use composite::{Aggregated, SubTask};

/// How a task's `b_y` follows from its error `e` and gain `λ` (the task's `lambda`): the law
/// of its level. The [`Task`] wrapper builds `b_y` from it.
pub enum Law<'a> {
    /// Velocity level: `b = λ e + ṡ_ref` (`feed_forward` is `ṡ_ref`; `None` for zero).
    Velocity {
        /// The feed-forward `ṡ_ref`, `rows` entries.
        feed_forward: Option<&'a [f64]>,
    },
    /// Acceleration level: `b = s̈_ref − J̇ v + Kd (ṡ_ref − ṡ) + λ Kp e`.
    Acceleration {
        /// `Kp` and `Kd`.
        gains: &'a Gains,
        /// `ṡ_ref − ṡ`, `rows` entries.
        velocity_error: &'a [f64],
        /// `s̈_ref − J̇ v`, `rows` entries.
        feed_forward: &'a [f64],
    },
    /// `b = e`: the error is the right-hand side itself (no gain).
    Exact,
}

/// What a concrete task computes on its own variable `y`: the error `e` of its task quantity
/// `s` and the Jacobian `A_y` of `s` (mink's `compute_error` / `compute_jacobian`), and the
/// law of its level that makes `b_y` of them.
///
/// For a task on a quantity `s(q)` the error is `e = s_ref − s`, so along a motion `v` it
/// changes as `ė = −A_y v` (exactly where `e = 0` for orientations). Gradient tasks
/// ([`velocity::MinimumEffort`], [`velocity::Manipulability`]) write the step `∓∇f` on the
/// joints as their error; the angular-momentum tasks, whose quantity is a rate of no function
/// of `q`, have `e = 0`.
pub trait TaskKernel: Send + AsAny {
    /// A short name of the task type (`"Cartesian"`, `"Postural"`, …).
    fn kind(&self) -> &'static str;
    /// Number of rows of `A_y`.
    fn rows(&self) -> usize;
    /// Size of the variable `y` the task is written on.
    fn variable_size(&self) -> usize;
    /// Read the state and write the error `e` (`rows` entries). Called first each update.
    fn compute_error(
        &mut self,
        model: &Model,
        data: &mut Data,
        error: &mut DVector<f64>,
    ) -> Result<(), WbcError>;
    /// Write `A_y` (`rows x size(y)`) at the state of the last [`TaskKernel::compute_error`].
    /// On entry it holds the kernel's `A_y` of the last update (zero before the first) with
    /// the columns an active-joint mask excludes zeroed: a kernel whose zero entries never
    /// change may write its other entries only.
    fn compute_jacobian(
        &mut self,
        model: &Model,
        data: &mut Data,
        jacobian: &mut DMatrix<f64>,
    ) -> Result<(), WbcError>;
    /// The law of `b_y`, at the state of the last [`TaskKernel::compute_jacobian`].
    fn law(&mut self, model: &Model, data: &mut Data) -> Result<Law<'_>, WbcError>;
    /// Write the linear term `c_y` (`size(y)`, zero on entry); none by default.
    fn compute_linear(&mut self, _c: &mut DVector<f64>) {}
}

/// A leaf task: a kernel plus weight, gain, mask and variable.
pub struct Task {
    name: String,
    kernel: Box<dyn TaskKernel>,
    variable: AffineHelper,
    lambda: f64,
    mask: Option<Vec<bool>>,
    e_y: DVector<f64>,
    a_y: DMatrix<f64>,
    b_y: DVector<f64>,
    c_y: DVector<f64>,
    out: TaskOutput,
    /// Whether the task contributes (OpenSoT's `setActive`; see [`Task::set_active`]).
    active: bool,
}

/// `A`, `b`, `W`, `c` of a task (leaf or composite) on the QP variable `x`.
#[derive(Clone, Debug)]
pub struct TaskOutput {
    /// `A`, `rows x n`.
    pub a: DMatrix<f64>,
    /// `b`, `rows`.
    pub b: DVector<f64>,
    /// `W`, `rows x rows`, symmetric positive definite.
    pub w: DMatrix<f64>,
    /// `c`, `n`.
    pub c: DVector<f64>,
}

impl TaskOutput {
    /// Zero rows and identity weight.
    pub fn new(rows: usize, n: usize) -> Self {
        Self {
            a: DMatrix::zeros(rows, n),
            b: DVector::zeros(rows),
            w: DMatrix::identity(rows, rows),
            c: DVector::zeros(n),
        }
    }

    /// The cost `‖A x − b‖²_W + cᵀx` at `x`.
    pub fn cost(&self, x: &DVector<f64>) -> f64 {
        let r = &self.a * x - &self.b;
        (r.transpose() * &self.w * &r)[(0, 0)] + self.c.dot(x)
    }
}

impl Task {
    /// A task named `name` running `kernel` on the variable `variable`, weight `I`, `lambda = 1`.
    pub fn new(
        name: impl Into<String>,
        kernel: Box<dyn TaskKernel>,
        variable: AffineHelper,
    ) -> Result<Self, WbcError> {
        let name = name.into();
        if variable.output_size() != kernel.variable_size() {
            return Err(WbcError::Dimension {
                what: format!("variable of task '{name}'"),
                got: variable.output_size().to_string(),
                expected: format!("{} ({} task)", kernel.variable_size(), kernel.kind()),
            });
        }
        let (rows, ny, n) = (kernel.rows(), kernel.variable_size(), variable.input_size());
        Ok(Self {
            name,
            kernel,
            variable,
            lambda: 1.0,
            mask: None,
            e_y: DVector::zeros(rows),
            a_y: DMatrix::zeros(rows, ny),
            b_y: DVector::zeros(rows),
            c_y: DVector::zeros(ny),
            out: TaskOutput::new(rows, n),
            active: true,
        })
    }

    /// Switch the task on or off (OpenSoT's `setActive`). An inactive task contributes
    /// nothing: its `A`, `b` and `c` are zero from now on (its rows stay, so the QP keeps its
    /// shape and its warm start across a switch); its weight, gains and references are kept.
    /// Switched back on, it computes its rows again at the next update. No allocation.
    pub fn set_active(&mut self, active: bool) {
        self.active = active;
        if !active {
            self.out.a.fill(0.0);
            self.out.b.fill(0.0);
            self.out.c.fill(0.0);
        }
    }

    /// Whether the task contributes ([`Task::set_active`]).
    pub fn is_active(&self) -> bool {
        self.active
    }

    /// Re-read the model and recompute `A`, `b`, `c` (an inactive task stays zero and reads
    /// nothing).
    pub fn update(&mut self, model: &Model, data: &mut Data) -> Result<(), WbcError> {
        if !self.active {
            return Ok(());
        }
        let kernel = self.kernel.as_mut();
        kernel.compute_error(model, data, &mut self.e_y)?;
        kernel.compute_jacobian(model, data, &mut self.a_y)?;
        let (lambda, e, b) = (self.lambda, self.e_y.as_slice(), self.b_y.as_mut_slice());
        match kernel.law(model, data)? {
            Law::Velocity { feed_forward } => match feed_forward {
                Some(ff) => {
                    for ((bi, ei), fi) in b.iter_mut().zip(e).zip(ff) {
                        *bi = lambda * ei + fi;
                    }
                }
                None => {
                    for (bi, ei) in b.iter_mut().zip(e) {
                        *bi = lambda * ei;
                    }
                }
            },
            Law::Acceleration {
                gains,
                velocity_error,
                feed_forward,
            } => {
                b.copy_from_slice(feed_forward);
                gains.add_feedback(lambda, e, velocity_error, b);
            }
            Law::Exact => b.copy_from_slice(e),
        }
        self.c_y.fill(0.0);
        kernel.compute_linear(&mut self.c_y);
        if let Some(mask) = &self.mask {
            for (j, _) in mask.iter().enumerate().filter(|(_, active)| !**active) {
                self.a_y.column_mut(j).fill(0.0);
                self.c_y[j] = 0.0;
            }
        }
        // `out.a` and `out.c` receive nothing but these pull-backs: outside a slice variable's
        // columns they keep the zeros they were built with.
        let (variable, out) = (&self.variable, &mut self.out);
        variable.pull_back_matrix_onto_zeros(&self.a_y, &mut out.a);
        variable.pull_back_offset(&self.a_y, &self.b_y, &mut out.b);
        variable.pull_back_linear_onto_zeros(&self.c_y, &mut out.c);
        Ok(())
    }

    /// The error `e` of the task quantity at the last update (see [`TaskKernel`]).
    pub fn error(&self) -> &DVector<f64> {
        &self.e_y
    }

    /// The kernel, to reach type-specific setters.
    pub fn kernel_mut(&mut self) -> &mut dyn TaskKernel {
        self.kernel.as_mut()
    }

    /// The kernel downcast to its concrete type, or `None`.
    pub fn kernel_as<K: TaskKernel>(&mut self) -> Option<&mut K> {
        self.kernel.as_mut().as_any_mut().downcast_mut::<K>()
    }

    /// The gain `lambda`.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Set the gain `lambda` (finite, `≥ 0`).
    pub fn set_lambda(&mut self, lambda: f64) -> Result<(), WbcError> {
        check_parameter(&format!("lambda of task '{}'", self.name), lambda, true)?;
        self.lambda = lambda;
        Ok(())
    }

    /// Restrict the task to the joints marked `true` (columns of `A_y` of the others are zero).
    pub fn set_active_joints_mask(&mut self, mask: &[bool]) -> Result<(), WbcError> {
        if mask.len() != self.kernel.variable_size() {
            return Err(WbcError::Dimension {
                what: format!("active joints mask of task '{}'", self.name),
                got: mask.len().to_string(),
                expected: self.kernel.variable_size().to_string(),
            });
        }
        self.mask = Some(mask.to_vec());
        Ok(())
    }

    /// The active-joint mask (all `true` when none was set).
    pub fn active_joints_mask(&self) -> Vec<bool> {
        self.mask
            .clone()
            .unwrap_or_else(|| vec![true; self.kernel.variable_size()])
    }

    /// The variable `y = M x + p` the task acts on.
    pub fn variable(&self) -> &AffineHelper {
        &self.variable
    }
}

/// A node of the task algebra: a leaf task or a composite of the operator table.
pub enum TaskNode {
    /// A concrete task.
    Leaf(Box<Task>),
    /// `T1 + T2 + …` (soft priority).
    Sum(Aggregated),
    /// `T % [rows]`.
    Sub(SubTask),
}

struct Shared {
    node: TaskNode,
    constraints: Vec<ConstraintRef>,
}

/// A shared handle on a task node. Cloning the handle shares the task.
#[derive(Clone)]
pub struct TaskRef(Arc<Mutex<Shared>>);

/// A locked task node.
pub struct TaskGuard<'a>(MutexGuard<'a, Shared>);

impl TaskGuard<'_> {
    /// The node.
    pub fn node(&self) -> &TaskNode {
        &self.0.node
    }

    /// The node, mutably.
    pub fn node_mut(&mut self) -> &mut TaskNode {
        &mut self.0.node
    }
}

impl TaskRef {
    /// Share a leaf task.
    pub fn new(task: Task) -> Self {
        Self::from_node(TaskNode::Leaf(Box::new(task)))
    }

    pub(crate) fn from_node(node: TaskNode) -> Self {
        Self(Arc::new(Mutex::new(Shared {
            node,
            constraints: Vec::new(),
        })))
    }

    /// Lock the node (a poisoned lock is recovered: tasks hold no invariants across panics).
    pub fn lock(&self) -> TaskGuard<'_> {
        TaskGuard(self.0.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// Whether two handles share the same task.
    pub fn ptr_eq(&self, other: &TaskRef) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }

    /// Run `f` on the leaf task; error if this is a composite.
    pub fn with_leaf<R>(&self, f: impl FnOnce(&mut Task) -> R) -> Result<R, WbcError> {
        {
            let mut guard = self.lock();
            if let TaskNode::Leaf(task) = guard.node_mut() {
                return Ok(f(task));
            }
        }
        Err(WbcError::WrongKind {
            what: "this operation".into(),
            needs: "a single task".into(),
            got: format!("the composite task '{}'", self.name()),
        })
    }

    /// The task's name (composites are named after their parts).
    pub fn name(&self) -> String {
        match self.lock().node() {
            TaskNode::Leaf(t) => t.name.clone(),
            TaskNode::Sum(s) => s.name(),
            TaskNode::Sub(s) => s.name(),
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.with_output(|o| o.b.len())
    }

    /// Size of the QP variable `x`.
    pub fn x_size(&self) -> usize {
        self.with_output(|o| o.c.len())
    }

    /// Run `f` on the current `A, b, W, c`.
    pub fn with_output<R>(&self, f: impl FnOnce(&TaskOutput) -> R) -> R {
        let guard = self.lock();
        match guard.node() {
            TaskNode::Leaf(t) => f(&t.out),
            TaskNode::Sum(s) => f(s.output()),
            TaskNode::Sub(s) => f(s.output()),
        }
    }

    /// A copy of the current `A, b, W, c`.
    pub fn output(&self) -> TaskOutput {
        self.with_output(TaskOutput::clone)
    }

    /// The weight `W`.
    pub fn weight(&self) -> DMatrix<f64> {
        self.with_output(|o| o.w.clone())
    }

    /// Set the weight to `w` (symmetric positive definite, `rows x rows`).
    pub fn set_weight(&self, w: &DMatrix<f64>) -> Result<(), WbcError> {
        let name = self.name();
        check_weight(&name, w, self.rows())?;
        let mut guard = self.lock();
        match guard.node_mut() {
            TaskNode::Leaf(t) => {
                t.out.w.copy_from(w);
                Ok(())
            }
            TaskNode::Sum(s) => s.set_weight(w),
            TaskNode::Sub(s) => s.set_weight(w),
        }
    }

    /// Set the weight to `w·I`.
    pub fn set_scalar_weight(&self, w: f64) -> Result<(), WbcError> {
        let rows = self.rows();
        self.set_weight(&DMatrix::from_diagonal_element(rows, rows, w))
    }

    /// Multiply the weight by `a > 0` (OpenSoT's `a * T`; on a sum it scales every part).
    pub fn scale_weight(&self, a: f64) -> Result<(), WbcError> {
        if !(a.is_finite() && a > 0.0) {
            return Err(WbcError::InvalidWeight {
                task: self.name(),
                reason: format!("a scalar weight must be finite and > 0, got {a}"),
            });
        }
        let mut guard = self.lock();
        match guard.node_mut() {
            TaskNode::Leaf(t) => {
                t.out.w *= a;
                Ok(())
            }
            TaskNode::Sum(s) => s.scale_weight(a),
            TaskNode::Sub(s) => {
                s.scale_weight(a);
                Ok(())
            }
        }
    }

    /// [`Task::set_active`] on every leaf below `self` (a sum: all its parts; a subtask: the
    /// task it selects rows of, all of whose rows then go). No allocation.
    pub fn set_active(&self, active: bool) {
        let mut guard = self.lock();
        match guard.node_mut() {
            TaskNode::Leaf(t) => t.set_active(active),
            TaskNode::Sum(s) => s.children().iter().for_each(|c| c.set_active(active)),
            TaskNode::Sub(s) => s.parent().set_active(active),
        }
    }

    /// Whether the task contributes: a leaf's flag ([`Task::set_active`]); a composite is
    /// active while any of its parts is.
    pub fn is_active(&self) -> bool {
        match self.lock().node() {
            TaskNode::Leaf(t) => t.is_active(),
            TaskNode::Sum(s) => s.children().iter().any(TaskRef::is_active),
            TaskNode::Sub(s) => s.parent().is_active(),
        }
    }

    /// Add a local constraint (OpenSoT's `T << C`).
    pub fn add_constraint(&self, c: &ConstraintRef) {
        let mut guard = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if !guard.constraints.iter().any(|k| k.ptr_eq(c)) {
            guard.constraints.push(c.clone());
        }
    }

    /// The local constraints of this node (not of its parts).
    pub fn own_constraints(&self) -> Vec<ConstraintRef> {
        self.0
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .constraints
            .clone()
    }

    /// Append the leaves of this node's local constraints (not of its parts) to `out`, each
    /// once.
    pub(crate) fn collect_own_constraint_leaves(&self, out: &mut Vec<ConstraintRef>) {
        let guard = self.0.lock().unwrap_or_else(|e| e.into_inner());
        for c in &guard.constraints {
            c.collect_leaves(out);
        }
    }

    /// The direct parts of a composite (empty for a leaf).
    pub fn children(&self) -> Vec<TaskRef> {
        match self.lock().node() {
            TaskNode::Leaf(_) => Vec::new(),
            TaskNode::Sum(s) => s.children().to_vec(),
            TaskNode::Sub(s) => vec![s.parent().clone()],
        }
    }

    /// Update a leaf from the model, or re-assemble a composite from its (updated) parts.
    pub fn update_node(&self, model: &Model, data: &mut Data) -> Result<(), WbcError> {
        let mut guard = self.lock();
        match guard.node_mut() {
            TaskNode::Leaf(t) => t.update(model, data),
            TaskNode::Sum(s) => s.assemble(),
            TaskNode::Sub(s) => s.assemble(),
        }
    }

    /// Update this task and everything below it, each part once.
    pub fn update(&self, model: &Model, data: &mut Data) -> Result<(), WbcError> {
        let mut order = Vec::new();
        self.post_order(&mut order);
        for node in &order {
            node.update_node(model, data)?;
        }
        for c in composite::local_constraints(std::slice::from_ref(self)) {
            c.update(model, data)?;
        }
        Ok(())
    }

    /// Append the nodes below and including `self` in post-order (parts first), each once.
    pub fn post_order(&self, out: &mut Vec<TaskRef>) {
        if out.iter().any(|t| t.ptr_eq(self)) {
            return;
        }
        for child in self.children() {
            child.post_order(out);
        }
        out.push(self.clone());
    }
}

impl std::fmt::Debug for TaskRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Task({:?}, rows={})", self.name(), self.rows())
    }
}

/// Check that `w` is a valid `rows x rows` weight: finite, symmetric, positive definite.
pub fn check_weight(task: &str, w: &DMatrix<f64>, rows: usize) -> Result<(), WbcError> {
    let invalid = |reason: String| WbcError::InvalidWeight {
        task: task.into(),
        reason,
    };
    if w.shape() != (rows, rows) {
        return Err(invalid(format!(
            "shape {}x{}, expected {rows}x{rows}",
            w.nrows(),
            w.ncols()
        )));
    }
    check_finite(&format!("weight of '{task}'"), w.as_slice())?;
    let asym = (w - w.transpose()).amax();
    if asym > 1e-12 * w.amax().max(1.0) {
        return Err(invalid(format!("not symmetric (max |W - Wᵀ| = {asym:e})")));
    }
    if w.clone().cholesky().is_none() {
        return Err(invalid("not positive definite".into()));
    }
    Ok(())
}
