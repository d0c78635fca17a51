//! The factorisation of `H` (or `H + ρI` when `H` is semidefinite) and the proximal-point
//! iterations on it.

use nalgebra::DMatrix;

use super::ActiveSet;
use crate::solvers::backend::{QpProblem, QpStatus};

impl ActiveSet {
    /// Factor `H` (symmetric part), or `H + ρI` when `H` is semidefinite; reuse when unchanged.
    pub(super) fn factor(&mut self, h: &DMatrix<f64>) -> bool {
        let same_rho = self.factor_rho_rel == 0.0 || self.factor_rho_rel == self.rho_rel;
        if self.factor_ok && same_rho && self.h_key.as_slice() == h.as_slice() {
            return true;
        }
        self.factor_ok = false;
        self.rho = 0.0;
        // A semidefinite H seen before goes straight to the regularised factorisation.
        let plain = self.factor_rho_rel == 0.0 || self.h_key.as_slice() != h.as_slice();
        if plain {
            self.h_symmetric = self.chol.load_symmetric(h);
            if self.chol.factor(0.0, self.settings.chol_tol) {
                self.h_key.as_mut_slice().copy_from_slice(h.as_slice());
                self.factor_rho_rel = 0.0;
                self.factor_ok = true;
                return true;
            }
        }
        self.h_symmetric = self.chol.load_symmetric(h);
        let max_diag = (0..self.n).map(|i| h[(i, i)].abs()).fold(1.0, f64::max);
        self.rho = self.rho_rel * max_diag;
        if !self.chol.factor(self.rho, 0.0) {
            return false;
        }
        self.h_key.as_mut_slice().copy_from_slice(h.as_slice());
        self.factor_rho_rel = self.rho_rel;
        self.factor_ok = true;
        true
    }

    /// Recompute `v = L⁻¹ geff` and every working-set member's dual right-hand side.
    fn refresh_linear_term(&mut self, p: &QpProblem) {
        self.v.copy_from(&self.geff);
        self.chol.forward_solve(self.v.as_mut_slice(), 0);
        for i in 0..self.ws.len() {
            let e = self.ws[i];
            self.ws[i].d = self.dual_rhs(p, e.con, e.sign, e.slot);
        }
    }

    /// Proximal-point iterations for semidefinite `H` (same factorisation of `H + ρI`),
    /// accelerated with Nesterov/FISTA momentum on the centre; the momentum restarts whenever
    /// the working set changes or the residual grows, so a changing active set stays safe.
    pub(super) fn proximal_loop(&mut self, p: &QpProblem, iters: &mut usize) -> QpStatus {
        let mut t = 1.0_f64;
        let mut last = f64::INFINITY;
        self.xprev.copy_from(&self.x);
        for _ in 0..self.settings.max_prox_iter {
            let st = self.stationarity(p);
            if st <= self.settings.kkt_tol {
                return QpStatus::Optimal;
            }
            if st > last {
                t = 1.0;
            }
            let t_next = 0.5 * (1.0 + (1.0 + 4.0 * t * t).sqrt());
            let beta = (t - 1.0) / t_next;
            t = t_next;
            last = st;
            // centre = x + β (x − x_prev)
            self.xk.copy_from(&self.x);
            self.xk *= 1.0 + beta;
            self.xk.axpy(-beta, &self.xprev, 1.0);
            self.xprev.copy_from(&self.x);
            self.geff.copy_from(&p.g);
            self.geff.axpy(-self.rho, &self.xk, 1.0);
            self.refresh_linear_term(p);
            let before = *iters;
            self.prox_count += 1;
            let status = self.iterate(p, iters);
            if status != QpStatus::Optimal {
                return status;
            }
            if *iters != before {
                t = 1.0;
            }
        }
        if self.stationarity(p) <= self.settings.kkt_tol {
            QpStatus::Optimal
        } else {
            QpStatus::IterationLimit
        }
    }
}
