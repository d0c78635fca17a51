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
//! `Ā⁺ = Āᵀ(ĀĀᵀ + μ²I)⁻¹` (computed by one-sided Jacobi; `μ = 0` gives the Moore–Penrose inverse
//! with singular values below `1e-10·‖A_i‖_F` treated as zero). Equality constraints form a first
//! level of their own; inequality constraints and linear terms are refused (use iHQP).

use nalgebra::{DMatrix, DVector};

use crate::checks::check_parameter;
use crate::constraints::ConstraintNode;
use crate::error::WbcError;
use crate::stack::AutoStack;

/// Sweeps of one-sided Jacobi before giving up on further orthogonalisation.
const MAX_SWEEPS: usize = 60;

/// Singular values below `RANK_TOL · ‖A_i‖_F` count as zero (rank decisions).
const RANK_TOL: f64 = 1e-10;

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
        check_parameter("eHQP damping", damping, true)?;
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
        // Singular values are judged against the level's own scale, not A N's: once the
        // levels above use every direction, A N is round-off and must count as zero.
        let scale = a.norm().max(f64::MIN_POSITIVE);
        let pinv = self.pseudo_inverse(&a_bar, RANK_TOL * scale);
        let dx = &*null * (&pinv * (b - a * &*x));
        *x += dx;
        let n = null.nrows();
        *null = &*null * (DMatrix::identity(n, n) - &pinv * &a_bar);
    }

    /// `Āᵀ(ĀĀᵀ + μ²I)⁻¹`, singular values `≤ zero` dropped (see [`pseudo_inverse`]).
    fn pseudo_inverse(&self, a: &DMatrix<f64>, zero: f64) -> DMatrix<f64> {
        pseudo_inverse(a, zero, self.damping)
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
            if !o.cones.is_empty() {
                return Err(WbcError::WrongKind {
                    what: "eHQP".into(),
                    needs: "equality constraints only".into(),
                    got: format!("second-order cones in '{name}' (use iHQP with clarabel)"),
                });
            }
            for r in 0..o.l.len() {
                if o.l[r] != o.u[r] {
                    return Err(WbcError::WrongKind {
                        what: "eHQP".into(),
                        needs: "equality constraints only".into(),
                        got: format!("an inequality in row {r} of '{name}' (use iHQP)"),
                    });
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

/// The damped pseudo-inverse `Mᵀ(MMᵀ + μ²I)⁻¹` of `m` by one-sided Jacobi (Hestenes).
///
/// Columns of `B = Mᵀ` are orthogonalised by plane rotations accumulated in `J`, so that
/// `B J = W` has orthogonal columns `W_k` of norms `σ_k` and `M = J Σ Uᵀ` with `U_k = W_k/σ_k`.
/// Then `M⁺_μ = Σ_k W_k J_kᵀ / (σ_k² + μ²)` over the `σ_k > zero`. Jacobi is used rather than
/// nalgebra's bidiagonal SVD because the latter returned wrong singular values on
/// rank-deficient wide matrices here (nalgebra 0.35: a rank-1 2x3 matrix, σ₁ off by 2%);
/// Jacobi is accurate to round-off on exactly these matrices.
fn pseudo_inverse(m: &DMatrix<f64>, zero: f64, damping: f64) -> DMatrix<f64> {
    let mut w = m.transpose();
    let k = w.ncols();
    let mut j = DMatrix::<f64>::identity(k, k);
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..k {
            for q in p + 1..k {
                let alpha = w.column(p).norm_squared();
                let beta = w.column(q).norm_squared();
                let gamma = w.column(p).dot(&w.column(q));
                if gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() || gamma == 0.0 {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                rotate_columns(&mut w, p, q, c, s);
                rotate_columns(&mut j, p, q, c, s);
            }
        }
        if !rotated {
            break;
        }
    }
    let mu2 = damping * damping;
    let mut pinv = DMatrix::zeros(m.ncols(), m.nrows());
    for col in 0..k {
        let sigma = w.column(col).norm();
        if sigma > zero {
            let scale = 1.0 / (sigma * sigma + mu2);
            pinv.ger(scale, &w.column(col), &j.column(col), 1.0);
        }
    }
    pinv
}

/// Columns `(p, q) ← (c·p − s·q, s·p + c·q)`.
fn rotate_columns(m: &mut DMatrix<f64>, p: usize, q: usize, c: f64, s: f64) {
    for r in 0..m.nrows() {
        let (a, b) = (m[(r, p)], m[(r, q)]);
        m[(r, p)] = c * a - s * b;
        m[(r, q)] = s * a + c * b;
    }
}
