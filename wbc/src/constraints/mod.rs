//! Constraints: `C = {C, l, u}`, the rows `l ≤ C x ≤ u` (an equality where `l = u`).
//!
//! A concrete constraint is a [`ConstraintKernel`] writing its rows on a variable `y` of its
//! own; [`Constraint`] pulls them back to `x` through the affine variable `y = M x + p`.
//! Bounds are the special case `C_y = I` on a variable that is a plain slice of `x`: solvers
//! hand them to the QP back-end as variable bounds, not as general rows.
//! [`ConstraintRef`] handles share constraints; `C_a << C_b` aggregates them.

pub mod acceleration;
pub mod collision_avoidance;
pub mod force;
pub mod generic;
pub mod joint_bounds;
pub mod task_to_constraint;
pub mod velocity;

use std::sync::{Arc, Mutex, MutexGuard};

use nalgebra::{DMatrix, DVector};

use crate::downcast::AsAny;
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::problem::SecondOrderCone;
use crate::variables::AffineHelper;

/// The rows a constraint kernel writes each update, in the space of its variable `y`.
pub struct ConstraintRows<'a> {
    /// `C_y`, `rows x size(y)` (left untouched by bound kernels).
    pub c: &'a mut DMatrix<f64>,
    /// Lower bounds, `rows` (`-inf` for none).
    pub l: &'a mut DVector<f64>,
    /// Upper bounds, `rows` (`+inf` for none).
    pub u: &'a mut DVector<f64>,
}

/// What a concrete constraint computes: its rows on its own variable `y`.
pub trait ConstraintKernel: Send + AsAny {
    /// A short name of the constraint type (`"JointLimits"`, …).
    fn kind(&self) -> &'static str;
    /// Number of rows.
    fn rows(&self) -> usize;
    /// Size of the variable `y`.
    fn variable_size(&self) -> usize;
    /// Whether the constraint is a bound `l ≤ y ≤ u` (`C_y = I`, so `rows = size(y)`).
    fn is_bound(&self) -> bool {
        false
    }
    /// Write `C_y`, `l`, `u` at the current state.
    fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError>;
    /// Sizes `k + 1` of the second-order cones `‖z₁..ₖ‖ ≤ μ z₀` the constraint adds besides its
    /// rows (none by default; only the `clarabel` back-end accepts cones). Read once, when
    /// the [`Constraint`] is built.
    fn cone_dims(&self) -> Vec<usize> {
        Vec::new()
    }
    /// Write the cones on `y` (`z = F y + f`, `F` of `k + 1` rows and `size(y)` columns, as
    /// sized by [`ConstraintKernel::cone_dims`]) at the current state.
    fn compute_cones(
        &mut self,
        _model: &Model,
        _data: &mut Data,
        _cones: &mut [SecondOrderCone],
    ) -> Result<(), WbcError> {
        Ok(())
    }
}

/// `l ≤ C x ≤ u` on the QP variable `x`, or bounds `lb ≤ x[offset..] ≤ ub`.
#[derive(Clone, Debug)]
pub struct ConstraintOutput {
    /// `C`, `rows x n` (zero-row for a bound).
    pub c: DMatrix<f64>,
    /// Lower bounds.
    pub l: DVector<f64>,
    /// Upper bounds.
    pub u: DVector<f64>,
    /// `Some(offset)` when this is a bound on `x[offset .. offset + rows]`.
    pub bound_offset: Option<usize>,
    /// Second-order cones on `x` (exact friction cones; `clarabel` only).
    pub cones: Vec<SecondOrderCone>,
}

/// A leaf constraint: a kernel on an affine variable.
pub struct Constraint {
    name: String,
    kernel: Box<dyn ConstraintKernel>,
    variable: AffineHelper,
    c_y: DMatrix<f64>,
    l_y: DVector<f64>,
    u_y: DVector<f64>,
    cones_y: Vec<SecondOrderCone>,
    out: ConstraintOutput,
    /// `y = x` and general rows: the kernel writes `C`, `l`, `u` on `x` itself (`c_y`, `l_y`,
    /// `u_y` are then unused).
    direct: bool,
    relaxable: bool,
    /// Whether the rows constrain anything ([`Constraint::set_active`]).
    active: bool,
}

impl Constraint {
    /// A constraint named `name` running `kernel` on `variable`.
    pub fn new(
        name: impl Into<String>,
        kernel: Box<dyn ConstraintKernel>,
        variable: AffineHelper,
    ) -> Result<Self, WbcError> {
        let name = name.into();
        if variable.output_size() != kernel.variable_size() {
            return Err(WbcError::Dimension {
                what: format!("variable of constraint '{name}'"),
                got: variable.output_size().to_string(),
                expected: format!("{} ({} constraint)", kernel.variable_size(), kernel.kind()),
            });
        }
        let (rows, ny, n) = (kernel.rows(), kernel.variable_size(), variable.input_size());
        // A bound on a plain slice of x stays a bound; on any other affine variable it
        // becomes general rows C = M.
        let bound_offset = if kernel.is_bound() {
            variable.slice_offset()
        } else {
            None
        };
        let c_rows = if bound_offset.is_some() { 0 } else { rows };
        let cone = |k: usize, cols: usize| SecondOrderCone {
            f: DMatrix::zeros(k, cols),
            f0: DVector::zeros(k),
            mu: 1.0,
        };
        let dims = kernel.cone_dims();
        let direct = !kernel.is_bound() && variable.is_identity();
        let mut c_y = if direct {
            DMatrix::zeros(0, 0)
        } else {
            DMatrix::zeros(rows, ny)
        };
        if kernel.is_bound() {
            c_y.fill_with_identity();
        }
        Ok(Self {
            name,
            kernel,
            variable,
            c_y,
            l_y: DVector::from_element(rows, f64::NEG_INFINITY),
            u_y: DVector::from_element(rows, f64::INFINITY),
            cones_y: dims.iter().map(|&k| cone(k, ny)).collect(),
            out: ConstraintOutput {
                c: DMatrix::zeros(c_rows, n),
                l: DVector::from_element(rows, f64::NEG_INFINITY),
                u: DVector::from_element(rows, f64::INFINITY),
                bound_offset,
                cones: dims.iter().map(|&k| cone(k, n)).collect(),
            },
            direct,
            relaxable: false,
            active: true,
        })
    }

    /// Switch the constraint on or off (OpenSoT's `setActive`). An inactive constraint is
    /// dropped from its level: its rows stay, zero with limits `±inf` (bounds `±inf`, cones
    /// `‖0‖ ≤ μ·1`), so the QP keeps its shape and warm start across a switch. Switched back on,
    /// it computes its rows again at the next update. No allocation.
    pub fn set_active(&mut self, active: bool) {
        self.active = active;
        if !active {
            let out = &mut self.out;
            out.c.fill(0.0);
            out.l.fill(f64::NEG_INFINITY);
            out.u.fill(f64::INFINITY);
            for cone in &mut out.cones {
                cone.f.fill(0.0);
                cone.f0.fill(0.0);
                if let Some(apex) = cone.f0.get_mut(0) {
                    *apex = 1.0;
                }
            }
        }
    }

    /// Whether the constraint is in force ([`Constraint::set_active`]).
    pub fn is_active(&self) -> bool {
        self.active
    }

    /// Make the rows relaxable (`true`) or strictly hard (`false`, the default).
    ///
    /// A relaxable constraint is enforced whenever its level can be solved with it; when the
    /// level is infeasible, [`IHqp`](crate::solvers::ihqp::IHqp) widens its rows by the least
    /// amount that makes the level feasible (see [`crate::solvers::relaxation`]) and reports
    /// the widening ([`IHqp::relaxations`](crate::solvers::ihqp::IHqp::relaxations)). Read
    /// when a solver is built. Bounds (a constraint handed to the QP as variable bounds)
    /// cannot be relaxed: that is an error.
    pub fn set_relaxable(&mut self, relaxable: bool) -> Result<(), WbcError> {
        self.check_relaxable(relaxable)?;
        self.relaxable = relaxable;
        Ok(())
    }

    /// Error if `relaxable` is asked of a bound.
    fn check_relaxable(&self, relaxable: bool) -> Result<(), WbcError> {
        if relaxable && self.out.bound_offset.is_some() {
            return Err(WbcError::WrongKind {
                what: "a relaxable constraint".into(),
                needs: "general rows".into(),
                got: format!(
                    "'{}' ({}), a bound on the variables, which cannot be relaxed",
                    self.name,
                    self.kind()
                ),
            });
        }
        Ok(())
    }

    /// Whether the rows are relaxable ([`Constraint::set_relaxable`]).
    pub fn is_relaxable(&self) -> bool {
        self.relaxable
    }

    /// The constraint's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Re-read the model and recompute the rows (an inactive constraint stays inert and
    /// reads nothing).
    pub fn update(&mut self, model: &Model, data: &mut Data) -> Result<(), WbcError> {
        if !self.active {
            return Ok(());
        }
        let rows = if self.direct {
            ConstraintRows {
                c: &mut self.out.c,
                l: &mut self.out.l,
                u: &mut self.out.u,
            }
        } else {
            ConstraintRows {
                c: &mut self.c_y,
                l: &mut self.l_y,
                u: &mut self.u_y,
            }
        };
        self.kernel.compute(model, data, rows)?;
        let p = self.variable.offset();
        if !self.cones_y.is_empty() {
            self.kernel.compute_cones(model, data, &mut self.cones_y)?;
            // z = F_y (M x + p) + f = (F_y M) x + (F_y p + f)
            for (out, cone) in self.out.cones.iter_mut().zip(&self.cones_y) {
                out.f.gemm(1.0, &cone.f, self.variable.matrix(), 0.0);
                out.f0.copy_from(&cone.f0);
                out.f0.gemv(1.0, &cone.f, p, 1.0);
                out.mu = cone.mu;
            }
        }
        if self.direct {
            return Ok(());
        }
        if self.out.bound_offset.is_some() {
            self.out.l.copy_from(&self.l_y);
            self.out.u.copy_from(&self.u_y);
            return Ok(());
        }
        // l ≤ C_y (M x + p) ≤ u  ⇔  l − C_y p ≤ (C_y M) x ≤ u − C_y p. `out.c` receives
        // nothing but this pull-back: outside a slice's columns it keeps its initial zeros.
        self.variable
            .pull_back_matrix_onto_zeros(&self.c_y, &mut self.out.c);
        self.out.l.copy_from(&self.l_y);
        self.out.u.copy_from(&self.u_y);
        if p.iter().any(|&v| v != 0.0) {
            self.out.l.gemv(-1.0, &self.c_y, p, 1.0);
            self.out.u.gemv(-1.0, &self.c_y, p, 1.0);
        }
        Ok(())
    }

    /// The kind of the kernel (`"TorqueLimits"`, …).
    pub fn kind(&self) -> &'static str {
        self.kernel.kind()
    }

    /// The variable `y = M x + p` the constraint acts on.
    pub fn variable(&self) -> &AffineHelper {
        &self.variable
    }

    /// The kernel downcast to its concrete type, or `None`.
    pub fn kernel_as<K: ConstraintKernel>(&mut self) -> Option<&mut K> {
        self.kernel.as_mut().as_any_mut().downcast_mut::<K>()
    }

    /// The current rows on `x`.
    pub fn output(&self) -> &ConstraintOutput {
        &self.out
    }
}

/// A node of the constraint algebra: a leaf, or an aggregate `C_a << C_b`.
pub enum ConstraintNode {
    /// A concrete constraint.
    Leaf(Box<Constraint>),
    /// Several constraints that act together.
    Aggregated(Vec<ConstraintRef>),
}

/// A shared handle on a constraint. Cloning the handle shares the constraint.
#[derive(Clone)]
pub struct ConstraintRef(Arc<Mutex<ConstraintNode>>);

impl ConstraintRef {
    /// Share a leaf constraint.
    pub fn new(constraint: Constraint) -> Self {
        Self(Arc::new(Mutex::new(ConstraintNode::Leaf(Box::new(
            constraint,
        )))))
    }

    /// `C_a << C_b`: both constraints together.
    pub fn aggregate(parts: &[ConstraintRef]) -> Result<Self, WbcError> {
        let n = parts.first().map(ConstraintRef::x_size);
        if let Some(bad) = parts.iter().find(|c| Some(c.x_size()) != n) {
            return Err(WbcError::Dimension {
                what: format!("x of constraint '{}'", bad.name()),
                got: bad.x_size().to_string(),
                expected: n.unwrap_or(0).to_string(),
            });
        }
        Ok(Self(Arc::new(Mutex::new(ConstraintNode::Aggregated(
            parts.to_vec(),
        )))))
    }

    /// Lock the node (a poisoned lock is recovered).
    pub fn lock(&self) -> MutexGuard<'_, ConstraintNode> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Whether two handles share the same constraint.
    pub fn ptr_eq(&self, other: &ConstraintRef) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }

    /// The name (aggregates are named after their parts).
    pub fn name(&self) -> String {
        match &*self.lock() {
            ConstraintNode::Leaf(c) => c.name.clone(),
            ConstraintNode::Aggregated(parts) => {
                let names: Vec<String> = parts.iter().map(ConstraintRef::name).collect();
                names.join("+")
            }
        }
    }

    /// Size of the QP variable `x`.
    pub fn x_size(&self) -> usize {
        match &*self.lock() {
            ConstraintNode::Leaf(c) => c.variable.input_size(),
            ConstraintNode::Aggregated(parts) => parts.first().map_or(0, ConstraintRef::x_size),
        }
    }

    /// Append the leaves below `self` to `out`, each once.
    pub fn collect_leaves(&self, out: &mut Vec<ConstraintRef>) {
        let parts = match &*self.lock() {
            ConstraintNode::Leaf(_) => None,
            ConstraintNode::Aggregated(parts) => Some(parts.clone()),
        };
        match parts {
            None => {
                if !out.iter().any(|c| c.ptr_eq(self)) {
                    out.push(self.clone());
                }
            }
            Some(parts) => parts.iter().for_each(|p| p.collect_leaves(out)),
        }
    }

    /// Run `f` on the leaf constraint; error if this is an aggregate.
    pub fn with_leaf<R>(&self, f: impl FnOnce(&mut Constraint) -> R) -> Result<R, WbcError> {
        match &mut *self.lock() {
            ConstraintNode::Leaf(c) => Ok(f(c)),
            ConstraintNode::Aggregated(_) => Err(WbcError::InvalidArgument(
                "this needs a single constraint, not an aggregate".into(),
            )),
        }
    }

    /// [`Constraint::set_relaxable`] on every leaf below `self` (all or none: a bound among
    /// them is an error and leaves every leaf unchanged).
    pub fn set_relaxable(&self, relaxable: bool) -> Result<(), WbcError> {
        let mut leaves = Vec::new();
        self.collect_leaves(&mut leaves);
        for leaf in &leaves {
            leaf.with_leaf(|c| c.check_relaxable(relaxable))??;
        }
        for leaf in &leaves {
            leaf.with_leaf(|c| c.set_relaxable(relaxable))??;
        }
        Ok(())
    }

    /// [`Constraint::set_active`] on every leaf below `self`. No allocation.
    pub fn set_active(&self, active: bool) {
        match &mut *self.lock() {
            ConstraintNode::Leaf(c) => c.set_active(active),
            ConstraintNode::Aggregated(parts) => parts.iter().for_each(|p| p.set_active(active)),
        }
    }

    /// Whether the constraint is in force: a leaf's flag; an aggregate while any part is.
    pub fn is_active(&self) -> bool {
        match &*self.lock() {
            ConstraintNode::Leaf(c) => c.is_active(),
            ConstraintNode::Aggregated(parts) => parts.iter().any(ConstraintRef::is_active),
        }
    }

    /// Update every leaf below `self` from the model.
    pub fn update(&self, model: &Model, data: &mut Data) -> Result<(), WbcError> {
        let mut leaves = Vec::new();
        self.collect_leaves(&mut leaves);
        for leaf in &leaves {
            leaf.with_leaf(|c| c.update(model, data))??;
        }
        Ok(())
    }
}

impl std::fmt::Debug for ConstraintRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Constraint({:?})", self.name())
    }
}
