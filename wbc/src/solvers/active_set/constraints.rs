//! One constraint's data: its limits, its value at `x`, its (transformed) normal and its dual
//! right-hand side.

use super::ActiveSet;
use crate::matrix::dot;
use crate::solvers::backend::QpProblem;

impl ActiveSet {
    /// `(lower, upper)` of constraint `k`.
    pub(super) fn limits(&self, p: &QpProblem, k: usize) -> (f64, f64) {
        if k < self.n {
            (p.lb[k], p.ub[k])
        } else {
            (p.l[k - self.n], p.u[k - self.n])
        }
    }

    /// `c_k x` for the current `x` (and `ax`).
    pub(super) fn value(&self, k: usize) -> f64 {
        if k < self.n {
            self.x[k]
        } else {
            self.ax[k - self.n]
        }
    }

    /// Write `c_k` (a unit vector for a bound, row `k - n` of `A` otherwise) into column
    /// `slot` of `normals`; return the index of its first nonzero.
    pub(super) fn load_normal(&mut self, p: &QpProblem, k: usize, slot: usize) -> usize {
        let n = self.n;
        let mut col = self.normals.column_mut(slot);
        if k < n {
            col.fill(0.0);
            col[k] = 1.0;
            k
        } else {
            for (j, cj) in col.iter_mut().enumerate() {
                *cj = p.a[(k - n, j)];
            }
            0
        }
    }

    /// Write `L⁻¹ c_k` into column `slot` of `normals`; return its squared norm.
    pub(super) fn compute_normal(&mut self, p: &QpProblem, k: usize, slot: usize) -> f64 {
        let first = self.load_normal(p, k, slot);
        let mut col = self.normals.column_mut(slot);
        self.chol.forward_solve(col.as_mut_slice(), first);
        let s = col.as_slice();
        dot(s, s)
    }

    /// Dual right-hand side of constraint `k` on side `sign`, with normal in `slot`.
    pub(super) fn dual_rhs(&self, p: &QpProblem, k: usize, sign: f64, slot: usize) -> f64 {
        let (lo, hi) = self.limits(p, k);
        let b = if sign > 0.0 { hi } else { lo };
        sign * (b + dot(self.normals.column(slot).as_slice(), self.v.as_slice()))
    }
}
