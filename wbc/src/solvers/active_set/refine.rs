//! Iterative refinement of `(x, λ)` on the working set in the original space.

use super::ActiveSet;
use crate::matrix::dot;
use crate::solvers::backend::QpProblem;

impl ActiveSet {
    /// Whether every held (implied) constraint holds at `x` to within the primal tolerance
    /// (`ax` current).
    ///
    /// A held constraint `sign·c_k = Σ βᵢ sᵢ cᵢ` is violated at `x` by `Σ βᵢ rᵢ` (the working
    /// set's residuals `rᵢ`) plus its gap: with large `β` (a degenerate vertex, more active
    /// constraints than variables, nearly parallel) residuals that are small for the working
    /// set are not small for it.
    fn held_satisfied(&self, p: &QpProblem) -> bool {
        let tol = self.settings.primal_tol;
        self.held_list.iter().all(|&k| {
            let (lo, hi) = self.limits(p, k);
            let val = self.value(k);
            val - hi <= tol * hi.abs().max(1.0) && lo - val <= tol * lo.abs().max(1.0)
        })
    }

    /// Iterative refinement of `(x, λ)` on the working set, until the active constraints hold
    /// to working precision in the original space and the held (implied) ones within the
    /// primal tolerance (see [`ActiveSet::held_satisfied`]).
    ///
    /// `x = L⁻ᵀ(u − v)` is computed in the transformed space, where `u` and `v = L⁻¹g` can be
    /// large and nearly cancel when `H` is ill conditioned (`‖L⁻¹‖` large): then `x` carries
    /// an error of about `ε·‖u‖·‖L⁻ᵀ‖` whatever the accuracy of `λ`, and correcting `λ` alone
    /// cannot remove it. Each pass therefore solves the working set's KKT system for a
    /// correction of both, from residuals computed in the original space (Newton's method on
    /// the equality-constrained QP, with the factorisations at hand):
    ///
    /// ```text
    /// r₁ = H̃x + g̃ + C_sᵀλ,   r₂ = C_s x − s∘b,   w = L⁻¹r₁,
    /// δλ = G⁻¹(r₂ − C_s L⁻ᵀ w),   δx = −L⁻ᵀ(w + L⁻¹C_sᵀ δλ),
    /// ```
    ///
    /// with `H̃ = H + ρI`, `g̃ = geff` (the problem being solved), `C_s` the signed rows.
    ///
    /// Returns whether `x` moved (when it did not, `ax` and every violation are unchanged).
    pub(super) fn refine(&mut self, p: &QpProblem) -> bool {
        let (n, q) = (self.n, self.ws.len());
        if q == 0 {
            return false;
        }
        for pass in 0..4 {
            let mut worst = 0.0_f64;
            for i in 0..q {
                let e = self.ws[i];
                let (lo, hi) = self.limits(p, e.con);
                let b = if e.sign > 0.0 { hi } else { lo };
                let r = e.sign * (self.value(e.con) - b);
                worst = worst.max(r.abs() / b.abs().max(1.0));
                self.lam_star[i] = r;
            }
            if worst <= 1e-3 * self.settings.primal_tol && self.held_satisfied(p) {
                return pass > 0;
            }
            // w = L⁻¹ r₁ (the symmetric part of H is the one factored).
            self.sym_h_times_x(&p.h);
            self.work.axpy(self.rho, &self.x, 1.0);
            self.work += &self.geff;
            for i in 0..q {
                let e = self.ws[i];
                Self::add_row(n, p, e.con, self.lam[i] * e.sign, &mut self.work);
            }
            self.chol.forward_solve(self.work.as_mut_slice(), 0);
            // δλ = G⁻¹(r₂ − (sᵢ tᵢᵀ w)ᵢ)
            for i in 0..q {
                let e = self.ws[i];
                let tw = dot(self.normals.column(e.slot).as_slice(), self.work.as_slice());
                self.lam_star[i] -= e.sign * tw;
            }
            self.gram.solve(&mut self.lam_star[..q]);
            // δx = −L⁻ᵀ(w + Σ δλᵢ sᵢ tᵢ)
            for i in 0..q {
                let e = self.ws[i];
                self.lam[i] += self.lam_star[i];
                self.work
                    .axpy(self.lam_star[i] * e.sign, &self.normals.column(e.slot), 1.0);
            }
            self.chol.backward_solve_transposed(&mut self.work);
            self.x -= &self.work;
            if self.m > 0 {
                self.ax.gemv(1.0, &p.a, &self.x, 0.0);
            }
        }
        true
    }
}
