//! The final checks of a solution against the original problem: stationarity (with the
//! multipliers in the crate's convention) and primal feasibility.

use nalgebra::DMatrix;

use super::ActiveSet;
use crate::solvers::backend::QpProblem;

impl ActiveSet {
    /// `work = ½(H + Hᵀ) x` (one product `Hᵀx` when `H` is exactly symmetric, as checked
    /// when it was factored).
    pub(super) fn sym_h_times_x(&mut self, h: &DMatrix<f64>) {
        if self.h_symmetric {
            self.work.gemv_tr(1.0, h, &self.x, 0.0);
        } else {
            self.work.gemv(0.5, h, &self.x, 0.0);
            self.work.gemv_tr(0.5, h, &self.x, 1.0);
        }
    }

    /// Stationarity residual of the original problem relative to its scale, with the
    /// multipliers written into the solution.
    pub(super) fn stationarity(&mut self, p: &QpProblem) -> f64 {
        self.fill_multipliers();
        // work = H x + g + Aᵀ y + z
        // Only the symmetric part of H defines the problem: work = ½(H + Hᵀ) x.
        self.sym_h_times_x(&p.h);
        let mut scale = self.work.amax().max(p.g.amax()).max(1.0);
        self.work += &p.g;
        if self.m > 0 {
            self.aty.gemv_tr(1.0, &p.a, &self.sol.y, 0.0);
            scale = scale.max(self.aty.amax());
            self.work += &self.aty;
        }
        self.work += &self.sol.z;
        scale = scale.max(self.sol.z.amax());
        self.work.amax() / scale
    }

    /// Multipliers in the crate's sign convention from the working set.
    fn fill_multipliers(&mut self) {
        self.sol.y.fill(0.0);
        self.sol.z.fill(0.0);
        for (e, &l) in self.ws.iter().zip(&self.lam) {
            let val = e.sign * l;
            if e.con < self.n {
                self.sol.z[e.con] = val;
            } else {
                self.sol.y[e.con - self.n] = val;
            }
        }
    }

    /// Largest violation of any constraint (working set included), relative to its bound.
    /// `ax_current`: `ax` already holds `A x` (`iterate` returns `Optimal` right after
    /// computing it for the final `x`; the proximal loop moves `x` after that).
    pub(super) fn primal_violation(&mut self, p: &QpProblem, ax_current: bool) -> f64 {
        if self.m > 0 && !ax_current {
            self.ax.gemv(1.0, &p.a, &self.x, 0.0);
        }
        let mut worst = 0.0_f64;
        for k in 0..self.n + self.m {
            let (lo, hi) = self.limits(p, k);
            let val = self.value(k);
            worst = worst
                .max((val - hi) / hi.abs().max(1.0))
                .max((lo - val) / lo.abs().max(1.0));
        }
        worst
    }
}
