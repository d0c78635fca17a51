//! `active_set`: a dense dual active-set QP back-end with warm start (the default, hot path).
//!
//! # Method
//! With `H = L Lᵀ` (Cholesky) and `u = Lᵀ x + L⁻¹ g`, the QP becomes the least-distance problem
//! `min ½‖u‖²` subject to the constraints mapped through `x = L⁻ᵀ(u − L⁻¹g)`; its dual is solved
//! by a primal-infeasible, dual-feasible active-set method in the style of DAQP (Arnström,
//! Bemporad, Axehill, IEEE TAC 2022): the working set's Gram matrix `M_W M_Wᵀ` is kept as an
//! LDLᵀ factorisation updated by one row at a time (module `gram`). Each iteration either takes a
//! dual step towards the working set's dual optimum (dropping a blocking constraint), or adds
//! the most violated constraint. A constraint that is linearly dependent on the working set is
//! never added directly: the method first moves the duals along the dependency direction until
//! a working constraint's multiplier reaches zero and drops that one; if none can, the dual is
//! unbounded and the problem is reported [`QpStatus::Infeasible`].
//!
//! * **Bounds are bounds**: a bound never becomes a dense row of `A`; its violation check is a
//!   comparison of `x_i`, and its transformed normal `L⁻¹eᵢ` (zero above row `i`) is only
//!   computed when the bound enters the working set.
//! * **Two-sided rows** `l ≤ a x ≤ u` are one constraint with at most one side active.
//!   **Equalities** (`l = u`, also `lb = ub`) start every solve in the working set and never
//!   leave it; dependent (duplicated) equalities are left out and checked like any other row.
//! * **Warm start**: the inequalities active at the previous solution seed the next working set
//!   (their multipliers start at zero, which is dual feasible, so a wrong guess only costs dual
//!   steps). The Cholesky factor is reused when `H` did not change (checked exactly, O(n²)).
//! * **Semidefinite `H`**: when the Cholesky factorisation finds a pivot below
//!   `chol_tol · (H_jj + 1e-4 · max diag)` (its own column's scale), the back-end factors `H + ρI` (`ρ = ρ_rel · max(1, max diag)`,
//!   `ρ_rel` starting at `prox_rho` = 1e-7) and runs proximal-point iterations
//!   `xₖ₊₁ = argmin f(x) + ρ/2‖x − cₖ‖²` on that one factorisation, each warm-started from the
//!   previous working set, with FISTA momentum on the centre `cₖ` (restarted when the working
//!   set changes or the residual grows), until the stationarity residual of the *original*
//!   problem is below `kkt_tol`. A small `ρ` converges fast but limits accuracy (`L⁻¹` grows
//!   like `ρ^-½`): if the final check fails, the solve is repeated with `ρ_rel` ×100 (kept for
//!   later solves until [`QpBackend::reset`]).
//! * **Never a wrong `Optimal`**: before returning `Optimal` the back-end checks primal
//!   feasibility of every constraint and the stationarity `Hx + g + Aᵀy + z = 0` of the
//!   original problem; if that fails it reports [`QpStatus::NumericalFailure`].
//! * **No allocation in `solve`**: every buffer is sized in [`ActiveSet::new`].

mod checks;
mod cholesky;
mod constraints;
mod dense;
mod dual;
mod gram;
mod proximal;
mod refine;
mod working_set;

use nalgebra::{DMatrix, DVector};

use super::backend::{ActiveSide, QpBackend, QpError, QpProblem, QpSolution, QpStatus};
use cholesky::ProfileCholesky;
use gram::GramLdl;
use working_set::Entry;

/// Tuning of the `active_set` back-end (the defaults suit problems scaled around 1).
#[derive(Clone, Debug, PartialEq)]
pub struct ActiveSetSettings {
    /// Cap on active-set changes per solve; `0` means `5 (n + m) + 50`.
    pub max_iter: usize,
    /// A constraint counts as violated when it is off by more than `primal_tol · max(1, |bound|)`.
    pub primal_tol: f64,
    /// A multiplier below `-dual_tol` is dual infeasible.
    pub dual_tol: f64,
    /// A constraint is dependent on the working set when its LDLᵀ pivot is below
    /// `dependency_tol` times its squared transformed norm `‖L⁻¹c‖²` *and* (that ratio also
    /// shrinks with the conditioning of `H`, which has nothing to do with dependency) its
    /// remainder in the original space, after removing its best combination of the working
    /// set's rows, is below `primal_tol` of its scale (it is then in the span to within what
    /// changes its value by the primal tolerance; see `ActiveSet::spanned`).
    pub dependency_tol: f64,
    /// Relative stationarity tolerance of the final check (and of the proximal iterations).
    pub kkt_tol: f64,
    /// A Cholesky pivot below `chol_tol · (H_jj + 1e-4 · max diag(H))` means `H` is treated
    /// as semidefinite.
    pub chol_tol: f64,
    /// Relative proximal weight used when `H` is semidefinite.
    pub prox_rho: f64,
    /// Cap on proximal-point iterations.
    pub max_prox_iter: usize,
}

impl Default for ActiveSetSettings {
    fn default() -> Self {
        Self {
            max_iter: 0,
            primal_tol: 1e-9,
            dual_tol: 1e-12,
            dependency_tol: 1e-11,
            kkt_tol: 1e-9,
            chol_tol: 1e-10,
            prox_rho: 1e-7,
            max_prox_iter: 1000,
        }
    }
}

impl ActiveSetSettings {
    fn check(&self) -> Result<(), QpError> {
        let pos = [
            ("primal_tol", self.primal_tol),
            ("dependency_tol", self.dependency_tol),
            ("kkt_tol", self.kkt_tol),
            ("chol_tol", self.chol_tol),
            ("prox_rho", self.prox_rho),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(QpError::Setting(format!(
                    "{name} must be finite and > 0, got {v}"
                )));
            }
        }
        if !(self.dual_tol.is_finite() && self.dual_tol >= 0.0) {
            return Err(QpError::Setting(format!(
                "dual_tol must be finite and >= 0, got {}",
                self.dual_tol
            )));
        }
        Ok(())
    }
}

/// The dense dual active-set back-end (see the module docs).
#[derive(Clone, Debug)]
pub struct ActiveSet {
    n: usize,
    m: usize,
    settings: ActiveSetSettings,
    max_iter: usize,
    sol: QpSolution,
    /// Cholesky factor of `H` (or `H + ρI`).
    chol: ProfileCholesky,
    /// The `H` that `chol` factors (to detect an unchanged Hessian).
    h_key: DMatrix<f64>,
    /// Whether `h_key` is exactly symmetric.
    h_symmetric: bool,
    factor_ok: bool,
    /// Proximal weight (0 when `H` itself was factored).
    rho: f64,
    /// Effective linear term (`g − ρ xₖ` in proximal mode).
    geff: DVector<f64>,
    /// `L⁻¹ geff`.
    v: DVector<f64>,
    x: DVector<f64>,
    /// Proximal centre.
    xk: DVector<f64>,
    /// Previous proximal iterate (for the momentum).
    xprev: DVector<f64>,
    ax: DVector<f64>,
    work: DVector<f64>,
    aty: DVector<f64>,
    ws: Vec<Entry>,
    lam: Vec<f64>,
    lam_star: Vec<f64>,
    normals: DMatrix<f64>,
    free_slots: Vec<usize>,
    in_ws: Vec<bool>,
    gram: GramLdl,
    cbuf: Vec<f64>,
    /// Coefficients `β` of the last dependent candidate on the working set:
    /// `sign·c_k ≈ Σ βᵢ sᵢ cᵢ` (valid when `beta_ready`).
    beta: Vec<f64>,
    beta_ready: bool,
    /// `‖sign·c_k − Σ βᵢ sᵢ cᵢ‖∞` of `beta` in the original space, and the scale
    /// `‖c_k‖∞ + Σ |βᵢ| ‖cᵢ‖∞` it is judged against.
    dep_residual: f64,
    dep_scale: f64,
    /// `‖L⁻¹(sign·c_k − Σ βᵢ sᵢ cᵢ)‖²`: the candidate's LDLᵀ pivot, free of cancellation.
    dep_pivot: f64,
    /// Scratch of the coefficient refinement: the original-space remainder, and `L⁻¹` of it.
    dres: DVector<f64>,
    dres_t: Vec<f64>,
    /// Constraints implied by the working set (see `AddOutcome::Implied` in `dual`).
    held: Vec<bool>,
    held_list: Vec<usize>,
    /// Candidates of the initial working set: `(constraint, sign, equality)`.
    cand: Vec<(usize, f64, bool)>,
    /// Gram entries of the candidates.
    gbuf: DMatrix<f64>,
    /// Inequalities active at the previous solution: `(constraint, sign)`.
    warm: Vec<(usize, f64)>,
    has_warm_x: bool,
    /// Proximal iterations of the last solve.
    prox_count: usize,
    /// Relative proximal weight in use (starts at `settings.prox_rho`, grows on failure).
    rho_rel: f64,
    /// `rho_rel` of the current factorisation (0 when `H` itself was factored).
    factor_rho_rel: f64,
}

impl ActiveSet {
    /// A back-end for problems with `n` variables and `m` general rows, default settings.
    pub fn new(n: usize, m: usize) -> Self {
        Self::with_settings(n, m, ActiveSetSettings::default()).expect("default settings are valid")
    }

    /// A back-end with the given settings (rejected if out of range).
    pub fn with_settings(n: usize, m: usize, settings: ActiveSetSettings) -> Result<Self, QpError> {
        settings.check()?;
        let prox_rho = settings.prox_rho;
        let max_iter = if settings.max_iter == 0 {
            5 * (n + m) + 50
        } else {
            settings.max_iter
        };
        Ok(Self {
            n,
            m,
            settings,
            max_iter,
            rho_rel: prox_rho,
            sol: QpSolution::new(n, m),
            chol: ProfileCholesky::new(n),
            h_key: DMatrix::zeros(n, n),
            h_symmetric: false,
            factor_ok: false,
            rho: 0.0,
            geff: DVector::zeros(n),
            v: DVector::zeros(n),
            x: DVector::zeros(n),
            xk: DVector::zeros(n),
            xprev: DVector::zeros(n),
            ax: DVector::zeros(m),
            work: DVector::zeros(n),
            aty: DVector::zeros(n),
            ws: Vec::with_capacity(n + 1),
            lam: Vec::with_capacity(n + 1),
            lam_star: vec![0.0; n + 1],
            normals: DMatrix::zeros(n, n + 1),
            free_slots: Vec::with_capacity(n + 1),
            in_ws: vec![false; n + m],
            gram: GramLdl::new(n + 1),
            cbuf: vec![0.0; n + 1],
            beta: vec![0.0; n + 1],
            beta_ready: false,
            dep_residual: 0.0,
            dep_scale: 0.0,
            dep_pivot: 0.0,
            dres: DVector::zeros(n),
            dres_t: vec![0.0; n],
            held: vec![false; n + m],
            held_list: Vec::with_capacity(n + m),
            warm: Vec::with_capacity(n + 1),
            cand: Vec::with_capacity(n + 1),
            gbuf: DMatrix::zeros(n + 1, n + 1),
            has_warm_x: false,
            prox_count: 0,
            factor_rho_rel: 0.0,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &ActiveSetSettings {
        &self.settings
    }

    /// Copy the outcome into the solution and remember the working set for the next solve.
    fn finish(&mut self, status: QpStatus, iters: usize) {
        self.sol.status = status;
        self.sol.iterations = iters;
        self.sol.x.copy_from(&self.x);
        self.sol.active_rows.clear();
        self.sol.active_bounds.clear();
        self.warm.clear();
        if status != QpStatus::Optimal {
            self.has_warm_x = false;
            return;
        }
        self.has_warm_x = true;
        for (e, &l) in self.ws.iter().zip(&self.lam) {
            let side = if e.eq {
                ActiveSide::Equality
            } else if e.sign > 0.0 {
                ActiveSide::Upper
            } else {
                ActiveSide::Lower
            };
            if e.con < self.n {
                self.sol.active_bounds.push((e.con, side));
            } else {
                self.sol.active_rows.push((e.con - self.n, side));
            }
            if !e.eq && l > 0.0 {
                self.warm.push((e.con, e.sign));
            }
        }
    }

    /// The solve proper, after validation.
    fn run(&mut self, p: &QpProblem) -> QpStatus {
        loop {
            let warm = !self.warm.is_empty();
            let (status, iters) = self.attempt(p);
            // A proximal solve that lost accuracy is retried with a 100x larger (better
            // conditioned, slower converging) ρ; the larger ρ is kept for the next solves.
            if status == QpStatus::NumericalFailure && self.rho > 0.0 && self.rho_rel < 1e-2 {
                self.rho_rel *= 100.0;
                continue;
            }
            // A failure from the previous solution's working set is retried cold once: after
            // a saturation that working set can lead the dual iterations astray where the
            // unconstrained start does not (measured on the G1's posture level under pushes).
            if status != QpStatus::Optimal && warm {
                self.warm.clear();
                continue;
            }
            self.finish(status, iters);
            return status;
        }
    }

    /// One solve with the current regularisation.
    fn attempt(&mut self, p: &QpProblem) -> (QpStatus, usize) {
        let mut iters = 0;
        self.prox_count = 0;
        if !self.factor(&p.h) {
            return (QpStatus::NumericalFailure, 0);
        }
        self.geff.copy_from(&p.g);
        if self.rho > 0.0 {
            if !self.has_warm_x {
                self.xk.fill(0.0);
            } else {
                self.xk.copy_from(&self.x);
            }
            self.geff.axpy(-self.rho, &self.xk, 1.0);
        }
        self.v.copy_from(&self.geff);
        self.chol.forward_solve(self.v.as_mut_slice(), 0);
        self.seed_working_set(p);
        let mut status = self.iterate(p, &mut iters);
        if status == QpStatus::Optimal && self.rho > 0.0 {
            status = self.proximal_loop(p, &mut iters);
        }
        if status == QpStatus::Optimal
            && (self.stationarity(p) > 10.0 * self.settings.kkt_tol
                || self.primal_violation(p, self.rho == 0.0) > self.settings.primal_tol)
        {
            status = QpStatus::NumericalFailure;
        }
        (status, iters + self.prox_count)
    }
}

impl QpBackend for ActiveSet {
    fn name(&self) -> &'static str {
        "active_set"
    }

    fn solve(&mut self, problem: &QpProblem) -> Result<&QpSolution, QpError> {
        problem.validate(self.n, self.m)?;
        if !problem.cones.is_empty() {
            return Err(QpError::Unsupported {
                backend: "active_set",
                what: "second-order cone rows (linearise them)",
            });
        }
        self.run(problem);
        Ok(&self.sol)
    }

    fn reset(&mut self) {
        self.warm.clear();
        self.has_warm_x = false;
        self.factor_ok = false;
        self.rho_rel = self.settings.prox_rho;
    }
}
