//! eHQP: equality-only hierarchies solved by (damped) pseudo-inverses in the null spaces of
//! the levels above (Siciliano–Slotine), as OpenSoT's `eHQP`.
//!
//! With `W = L Lᵀ`, level `i` minimises `‖Lᵀ(A_i x − b_i)‖²` over `x = x_{i−1} + N_{i−1} z`:
//!
//! ```text
//! Ā = Lᵀ A_i N_{i−1},   x_i = x_{i−1} + N_{i−1} Ā⁺ (Lᵀ b_i − Lᵀ A_i x_{i−1}),
//! N_i = N_{i−1} (I − Ā⁺ Ā)
//! ```
//!
//! `Ā⁺ = Āᵀ(ĀĀᵀ + μ²I)⁻¹` (computed through the SVD; `μ = 0` gives the Moore–Penrose inverse
//! with singular values below `1e-12·σ_max` treated as zero). Equality constraints form a first
//! level of their own; inequality constraints and linear terms are refused (use iHQP).

use nalgebra::{DMatrix, DVector};

use crate::constraints::ConstraintNode;
use crate::error::WbcError;
use crate::stack::AutoStack;

/// Rows `A`, `b` of one level.
type Rows = (DMatrix<f64>, DVector<f64>);

/// The equality-only hierarchical solver of a stack.
pub struct EHqp {
    stack: AutoStack,
    damping: f64,
    x: DVector<f64>,
}

impl EHqp {
    /// A solver for `stack` with pseudo-inverse damping `damping ≥ 0`.
    pub fn new(stack: AutoStack, damping: f64) -> Result<Self, WbcError> {
        if !(damping.is_finite() && damping >= 0.0) {
            return Err(WbcError::InvalidArgument(format!(
                "eHQP damping must be finite and >= 0, got {damping}"
            )));
        }
        let n = stack.x_size();
        Ok(Self {
            stack,
            damping,
            x: DVector::zeros(n),
        })
    }

    /// Solve at the stack's current (updated) state.
    pub fn solve(&mut self) -> Result<&DVector<f64>, WbcError> {
        let n = self.stack.x_size();
        let mut x = DVector::zeros(n);
        let mut null = DMatrix::identity(n, n);
        if let Some((a, b)) = self.equality_constraints()? {
            self.solve_level(&a, &b, &mut x, &mut null);
        }
        for task in self.stack.levels() {
            let (a, b) = task.with_output(|o| -> Result<_, WbcError> {
                if o.c.iter().any(|&v| v != 0.0) {
                    return Err(WbcError::InvalidArgument(
                        "eHQP does not handle linear terms c; use iHQP".into(),
                    ));
                }
                let l =
                    o.w.clone()
                        .cholesky()
                        .ok_or_else(|| WbcError::InvalidWeight {
                            task: String::new(),
                            reason: "not positive definite".into(),
                        })?;
                let lt = l.l().transpose();
                Ok((&lt * &o.a, &lt * &o.b))
            })?;
            self.solve_level(&a, &b, &mut x, &mut null);
        }
        self.x = x;
        Ok(&self.x)
    }

    /// One level: `x += N Ā⁺ (b − A x)`, `N ← N (I − Ā⁺Ā)` with `Ā = A N`.
    fn solve_level(
        &self,
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        x: &mut DVector<f64>,
        null: &mut DMatrix<f64>,
    ) {
        let a_bar = a * &*null;
        let pinv = self.pseudo_inverse(&a_bar);
        let dx = &*null * (&pinv * (b - a * &*x));
        *x += dx;
        let n = null.nrows();
        *null = &*null * (DMatrix::identity(n, n) - &pinv * &a_bar);
    }

    /// `Āᵀ(ĀĀᵀ + μ²I)⁻¹` through the SVD `Ā = U Σ Vᵀ`: `V diag(σ/(σ² + μ²)) Uᵀ`.
    fn pseudo_inverse(&self, a: &DMatrix<f64>) -> DMatrix<f64> {
        let svd = a.clone().svd(true, true);
        let (u, vt) = (svd.u.as_ref(), svd.v_t.as_ref());
        let (Some(u), Some(vt)) = (u, vt) else {
            return DMatrix::zeros(a.ncols(), a.nrows());
        };
        let smax = svd.singular_values.max();
        let mu2 = self.damping * self.damping;
        let inv = svd.singular_values.map(|s| {
            if s <= 1e-12 * smax.max(f64::MIN_POSITIVE) {
                0.0
            } else {
                s / (s * s + mu2)
            }
        });
        vt.transpose() * DMatrix::from_diagonal(&inv) * u.transpose()
    }

    /// The equality constraints of the stack as one level, refusing inequalities.
    fn equality_constraints(&self) -> Result<Option<Rows>, WbcError> {
        let n = self.stack.x_size();
        let mut rows: Vec<(DVector<f64>, f64)> = Vec::new();
        for c in self.stack.level_constraints(self.stack.levels().len() - 1) {
            let name = c.name();
            let guard = c.lock();
            let ConstraintNode::Leaf(k) = &*guard else {
                continue;
            };
            let o = k.output();
            for r in 0..o.l.len() {
                if o.l[r] != o.u[r] {
                    return Err(WbcError::InvalidArgument(format!(
                        "eHQP handles equality constraints only; row {r} of '{name}' is an inequality (use iHQP)"
                    )));
                }
                let mut row = DVector::zeros(n);
                match o.bound_offset {
                    Some(offset) => row[offset + r] = 1.0,
                    None => row.copy_from(&o.c.row(r).transpose()),
                }
                rows.push((row, o.u[r]));
            }
        }
        if rows.is_empty() {
            return Ok(None);
        }
        let a = DMatrix::from_fn(rows.len(), n, |i, j| rows[i].0[j]);
        let b = DVector::from_fn(rows.len(), |i, _| rows[i].1);
        Ok(Some((a, b)))
    }
}
