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

mod cholesky;
mod dense;
mod gram;

use nalgebra::{DMatrix, DVector};

use super::backend::{ActiveSide, QpBackend, QpError, QpProblem, QpSolution, QpStatus};
use crate::matrix::dot;
use cholesky::ProfileCholesky;
use dense::gram_matrix;
use gram::GramLdl;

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

/// One member of the working set.
#[derive(Clone, Copy, Debug)]
struct Entry {
    /// Constraint index: `0..n` are the variable bounds, `n..n+m` the general rows.
    con: usize,
    /// `+1` for the upper side (and equalities), `-1` for the lower side.
    sign: f64,
    /// Equality: always kept, multiplier of free sign.
    eq: bool,
    /// Column of `normals` holding `L⁻¹ c` for this constraint (unsigned).
    slot: usize,
    /// Right-hand side of the dual: `sign · (bound + tᵀ L⁻¹g)`.
    d: f64,
}

/// Detects a cycle of the dual iterations: a working set seen again at the same point of an
/// iteration. In exact arithmetic the dual objective grows with every change, so a working set
/// never returns; when round-off has taken the decisions (a Gram pivot that is round-off, a
/// new multiplier of the wrong sign), the method revisits a few working sets forever
/// (measured on the G1's posture level under pushes: cycles of one to three changes repeated
/// until the iteration cap, 17 ms per failed solve). The working set then cannot decide the
/// problem, and saying so at once spares the caller hundreds of futile iterations.
///
/// Working sets are compared by an order-free fingerprint; a collision of two different sets
/// would at worst end a solve that was making progress, which is why a set must return
/// [`CycleWatch::REPEATS`] times.
struct CycleWatch {
    recent: [u64; CycleWatch::WINDOW],
    next: usize,
}

impl CycleWatch {
    /// How many working sets back a repeat is looked for.
    const WINDOW: usize = 32;
    /// How many earlier sightings of the same working set mean a cycle.
    const REPEATS: usize = 8;

    fn new() -> Self {
        Self {
            recent: [0; Self::WINDOW],
            next: 0,
        }
    }

    /// Record the working set `ws`; whether it has now been seen `REPEATS` times before.
    fn cycled(&mut self, ws: &[Entry]) -> bool {
        let print = ws.iter().fold(ws.len() as u64, |acc, e| {
            let side = u64::from(e.sign > 0.0);
            acc.wrapping_add(mix64(((e.con as u64) << 1) | side))
        });
        let seen = self.recent.iter().filter(|&&r| r == print).count();
        self.recent[self.next] = print;
        self.next = (self.next + 1) % Self::WINDOW;
        seen >= Self::REPEATS
    }
}

/// A bijective 64-bit mixer (the splitmix64 finaliser), so that sums of mixed members differ
/// for different working sets.
fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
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
    /// Constraints implied by the working set (see [`AddOutcome::Implied`]).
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

/// Outcome of an attempt to add a violated constraint.
enum AddOutcome {
    Added,
    /// Dependent on the working set and consistent with it: its violation is round-off in
    /// `x`. It is held out of the violation search until the working set loses a member.
    Implied,
    Infeasible,
}

/// Refinement passes of a dependent row's coefficients on the working set.
const DEPENDENCY_REFINE_PASSES: usize = 3;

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

    /// Factor `H` (symmetric part), or `H + ρI` when `H` is semidefinite; reuse when unchanged.
    fn factor(&mut self, h: &DMatrix<f64>) -> bool {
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

    /// `work = ½(H + Hᵀ) x` (one product `Hᵀx` when `H` is exactly symmetric, as checked
    /// when it was factored).
    fn sym_h_times_x(&mut self, h: &DMatrix<f64>) {
        if self.h_symmetric {
            self.work.gemv_tr(1.0, h, &self.x, 0.0);
        } else {
            self.work.gemv(0.5, h, &self.x, 0.0);
            self.work.gemv_tr(0.5, h, &self.x, 1.0);
        }
    }

    /// `(lower, upper)` of constraint `k`.
    fn limits(&self, p: &QpProblem, k: usize) -> (f64, f64) {
        if k < self.n {
            (p.lb[k], p.ub[k])
        } else {
            (p.l[k - self.n], p.u[k - self.n])
        }
    }

    /// `c_k x` for the current `x` (and `ax`).
    fn value(&self, k: usize) -> f64 {
        if k < self.n {
            self.x[k]
        } else {
            self.ax[k - self.n]
        }
    }

    /// Write `c_k` (a unit vector for a bound, row `k - n` of `A` otherwise) into column
    /// `slot` of `normals`; return the index of its first nonzero.
    fn load_normal(&mut self, p: &QpProblem, k: usize, slot: usize) -> usize {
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
    fn compute_normal(&mut self, p: &QpProblem, k: usize, slot: usize) -> f64 {
        let first = self.load_normal(p, k, slot);
        let mut col = self.normals.column_mut(slot);
        self.chol.forward_solve(col.as_mut_slice(), first);
        let s = col.as_slice();
        dot(s, s)
    }

    /// Dual right-hand side of constraint `k` on side `sign`, with normal in `slot`.
    fn dual_rhs(&self, p: &QpProblem, k: usize, sign: f64, slot: usize) -> f64 {
        let (lo, hi) = self.limits(p, k);
        let b = if sign > 0.0 { hi } else { lo };
        sign * (b + dot(self.normals.column(slot).as_slice(), self.v.as_slice()))
    }

    /// Try to append constraint `k` to the working set with multiplier `lam0`.
    /// Returns `false` when it is dependent; `beta[..q]` then holds its coefficients on the
    /// working set and `dep_residual` how well they represent it.
    fn try_add(&mut self, p: &QpProblem, k: usize, sign: f64, eq: bool, lam0: f64) -> bool {
        let q = self.ws.len();
        // n + 1 slots, and a working set never exceeds n members (`independent_pivot`).
        let slot = self
            .free_slots
            .pop()
            .expect("a working set of at most n members leaves a normal slot free");
        let nn = self.compute_normal(p, k, slot);
        let t = self.normals.column(slot);
        for (i, e) in self.ws.iter().enumerate() {
            let ti = self.normals.column(e.slot);
            self.cbuf[i] = sign * e.sign * dot(ti.as_slice(), t.as_slice());
        }
        let pivot = self.gram.eliminate(&mut self.cbuf[..q], nn);
        self.beta_ready = false;
        if let Some(pivot) = self.independent_pivot(p, k, sign, nn, pivot) {
            self.gram.push(&self.cbuf[..q], pivot);
            self.push_entry(p, k, sign, eq, slot, lam0);
            return true;
        }
        self.free_slots.push(slot);
        if !self.beta_ready {
            self.dependency_coefficients(p, k, sign);
        }
        false
    }

    /// The pivot with which the candidate `k` (side `sign`), eliminated into `cbuf[..q]`
    /// with `pivot` (`nn = ‖L⁻¹c‖²`), joins the working set, or `None` if it is dependent.
    ///
    /// The pivot relative to `nn` is `sin²` of the angle between `L⁻¹c` and the working set's
    /// transformed normals. That angle also closes when `H` is ill conditioned (an iHQP level
    /// with `ε‖x‖²` regularisation has `cond(H)` near `1e10`: rows orthonormal in `x` can have
    /// `pivot/nn ≈ 1e-12`), and the pivot, computed as `nn − rᵀDr`, then carries a round-off
    /// of order `ε·nn` comparable to itself. So a small ratio alone does not make a row
    /// dependent: below `dependency_tol` the row is judged in the original space, where `H`
    /// plays no part, and an independent row joins with its pivot recomputed as `‖L⁻¹ρ‖²`
    /// from its remainder `ρ` (no cancellation; the factor is then exact for the Gram matrix
    /// with this row's diagonal entry moved by less than its own round-off).
    fn independent_pivot(
        &mut self,
        p: &QpProblem,
        k: usize,
        sign: f64,
        nn: f64,
        pivot: f64,
    ) -> Option<f64> {
        if self.ws.len() == self.n {
            // n independent rows span the space: whatever the pivot says is round-off.
            return None;
        }
        if pivot > self.settings.dependency_tol * nn {
            return Some(pivot);
        }
        self.dependency_coefficients(p, k, sign);
        let spanned = self.spanned();
        // Written so that a NaN also counts as dependent.
        let positive = self.dep_pivot.partial_cmp(&0.0) == Some(std::cmp::Ordering::Greater);
        (!spanned && positive).then_some(self.dep_pivot)
    }

    /// Whether the last dependent candidate (coefficients in `beta`) is in the span of the
    /// working set's rows: its remainder is at most `primal_tol` of its scale, so that what
    /// the remainder adds to its value, `|ρᵀx| ≤ ‖ρ‖∞ ‖x‖₁`, stays within the primal tolerance.
    ///
    /// A larger remainder is a direction of its own, however small its `H⁻¹`-metric pivot: a
    /// row nearly parallel to the working set (remainder 4e-7 of its scale, a collision row
    /// against the kept rows of an iHQP level at a singular arm configuration) taken as
    /// spanned was then held as implied while violated by 1.6e-5.
    fn spanned(&self) -> bool {
        self.dep_residual <= self.settings.primal_tol * self.dep_scale
    }

    /// `out += alpha · c_k` in the original space (`c_k` a unit vector for a bound, row
    /// `k − n` of `A` otherwise); returns `‖c_k‖∞`.
    fn add_row(n: usize, p: &QpProblem, k: usize, alpha: f64, out: &mut DVector<f64>) -> f64 {
        if k < n {
            out[k] += alpha;
            1.0
        } else {
            // Row k − n of the column-major A: stride m, read straight from the slice (a
            // row view's iterator costs several times more per entry).
            let (m, r) = (p.a.nrows(), k - n);
            let (a, out) = (p.a.as_slice(), &mut out.as_mut_slice()[..n]);
            let mut amax = 0.0_f64;
            for (j, o) in out.iter_mut().enumerate() {
                let v = a[j * m + r];
                *o += alpha * v;
                // A plain comparison: `f64::max` (NaN-aware) costs a branch chain per entry.
                if v.abs() > amax {
                    amax = v.abs();
                }
            }
            amax
        }
    }

    /// Coefficients `β` of the candidate `k` (side `sign`, eliminated into `cbuf[..q]`) on
    /// the working set: `β = G⁻¹ (sᵢ tᵢᵀ sign·t)`, refined with remainders computed in the
    /// original space. `G = C_W H⁻¹ C_Wᵀ` has the condition of `H` times that of the rows
    /// squared, so the plain solve can get the signs of `β` (which decide the dual step and
    /// infeasibility) wrong; refinement restores them while `ε·cond(G) < 1`.
    fn dependency_coefficients(&mut self, p: &QpProblem, k: usize, sign: f64) {
        let (n, q) = (self.n, self.ws.len());
        self.beta[..q].copy_from_slice(&self.cbuf[..q]);
        self.gram.solve_unit_upper(&mut self.beta[..q]);
        for pass in 0..=DEPENDENCY_REFINE_PASSES {
            // Remainder sign·c_k − Σ βᵢ sᵢ cᵢ and its scale.
            self.dres.fill(0.0);
            let mut scale = Self::add_row(n, p, k, sign, &mut self.dres);
            for i in 0..q {
                let e = self.ws[i];
                let b = self.beta[i];
                scale += b.abs() * Self::add_row(n, p, e.con, -b * e.sign, &mut self.dres);
            }
            self.dep_residual = self.dres.amax();
            self.dep_scale = scale;
            self.dres_t.copy_from_slice(self.dres.as_slice());
            self.chol.forward_solve(&mut self.dres_t, 0);
            self.dep_pivot = dot(&self.dres_t, &self.dres_t);
            if pass == DEPENDENCY_REFINE_PASSES || self.dep_residual <= 4.0 * f64::EPSILON * scale {
                break;
            }
            // Correction: δβ = G⁻¹ (sᵢ tᵢᵀ L⁻¹ remainder).
            for i in 0..q {
                let e = self.ws[i];
                self.lam_star[i] =
                    e.sign * dot(self.normals.column(e.slot).as_slice(), &self.dres_t);
            }
            self.gram.solve(&mut self.lam_star[..q]);
            for i in 0..q {
                self.beta[i] += self.lam_star[i];
            }
        }
        self.beta_ready = true;
    }

    /// Whether the dependent candidate `k` (side `sign`, coefficients in `beta`) is implied by
    /// the working set to within the primal tolerance.
    ///
    /// With `sign·c_k = Σ βᵢ sᵢ cᵢ` and the members at their bounds `bᵢ`, the working set fixes
    /// `sign·c_k x = Σ βᵢ sᵢ bᵢ`: the candidate's violation at any point of the working set
    /// is the gap `Σ βᵢ sᵢ bᵢ − sign·b_k`, computed here from the bounds alone. A violation
    /// seen at `x` while the gap is within tolerance is round-off in `x` (the working set
    /// holds only to the accuracy of the Gram solve); a gap beyond it is a real conflict.
    fn implied_by_working_set(&self, p: &QpProblem, k: usize, sign: f64) -> bool {
        // Only a row that the working set's rows represent (dependent in the original space,
        // not merely in the metric of H⁻¹) has its value fixed by them.
        if !self.spanned() {
            return false;
        }
        let (lo, hi) = self.limits(p, k);
        let bk = if sign > 0.0 { hi } else { lo };
        let mut implied = 0.0;
        let mut terms = bk.abs();
        for (e, &b) in self.ws.iter().zip(&self.beta) {
            let (lo, hi) = self.limits(p, e.con);
            let bi = if e.sign > 0.0 { hi } else { lo };
            let term = b * e.sign * bi;
            implied += term;
            terms += term.abs();
        }
        // The gap is the candidate's violation at the working set's vertex: it must be within
        // the tolerance the final check applies to it (large `β` do not widen that), plus the
        // round-off of the sum and what the imperfect representation (remainder r) can add,
        // |rᵀx| ≤ ‖r‖∞ ‖x‖₁.
        let round_off = 16.0 * f64::EPSILON * terms;
        let slack = self.dep_residual * self.x.lp_norm(1);
        implied - sign * bk <= self.settings.primal_tol * bk.abs().max(1.0) + round_off + slack
    }

    /// Hold the implied constraint `k` out of the violation search.
    fn hold(&mut self, k: usize) {
        if !self.held[k] {
            self.held[k] = true;
            self.held_list.push(k);
        }
    }

    /// Release every held constraint (the working set they were implied by has changed).
    fn release_held(&mut self) {
        for &k in &self.held_list {
            self.held[k] = false;
        }
        self.held_list.clear();
    }

    /// Record a constraint whose row was just appended to the Gram factorisation.
    fn push_entry(&mut self, p: &QpProblem, k: usize, sign: f64, eq: bool, slot: usize, lam0: f64) {
        let d = self.dual_rhs(p, k, sign, slot);
        self.ws.push(Entry {
            con: k,
            sign,
            eq,
            slot,
            d,
        });
        self.lam.push(lam0);
        self.in_ws[k] = true;
    }

    /// Remove working-set member `pos`.
    fn remove(&mut self, pos: usize) {
        let e = self.ws.remove(pos);
        self.lam.remove(pos);
        self.gram.remove(pos);
        self.free_slots.push(e.slot);
        self.in_ws[e.con] = false;
        // What the smaller working set implies is less: re-examine the held constraints.
        self.release_held();
    }

    /// `x = L⁻ᵀ(u − v)` with `u = −Σ λᵢ sᵢ tᵢ`.
    fn primal_from_dual(&mut self) {
        self.work.fill(0.0);
        for (e, &l) in self.ws.iter().zip(&self.lam) {
            let c = -l * e.sign;
            if c != 0.0 {
                self.work.axpy(c, &self.normals.column(e.slot), 1.0);
            }
        }
        self.x.copy_from(&self.work);
        self.x -= &self.v;
        self.chol.backward_solve_transposed(&mut self.x);
    }

    /// The most violated constraint outside the working set: `(k, sign, is_equality)`.
    fn most_violated(&mut self, p: &QpProblem) -> Option<(usize, f64, bool)> {
        if self.m > 0 {
            self.ax.gemv(1.0, &p.a, &self.x, 0.0);
        }
        let tol = self.settings.primal_tol;
        let mut best: Option<(usize, f64, bool)> = None;
        let mut worst = 0.0;
        for k in 0..self.n + self.m {
            if self.in_ws[k] || self.held[k] {
                continue;
            }
            let (lo, hi) = self.limits(p, k);
            let val = self.value(k);
            let eq = lo == hi;
            let over = val - hi;
            if over > tol * hi.abs().max(1.0) && over > worst {
                worst = over;
                best = Some((k, 1.0, eq));
            }
            let under = lo - val;
            if under > tol * lo.abs().max(1.0) && under > worst {
                worst = under;
                best = Some((k, -1.0, eq));
            }
        }
        best
    }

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
    fn refine(&mut self, p: &QpProblem) -> bool {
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

    /// Add the violated constraint `k` (side `sign`), stepping along the dependency direction
    /// first when it is linearly dependent on the working set.
    fn add_violated(
        &mut self,
        p: &QpProblem,
        k: usize,
        sign: f64,
        eq: bool,
        iters: &mut usize,
    ) -> AddOutcome {
        let mut lam_k = 0.0;
        loop {
            if self.try_add(p, k, sign, eq, lam_k) {
                return AddOutcome::Added;
            }
            *iters += 1;
            if *iters > self.max_iter {
                return AddOutcome::Infeasible;
            }
            // A consistent dependent constraint must neither be swapped in for a member (a
            // degenerate step that can cycle) nor, when no member can leave, make the problem
            // infeasible.
            if self.implied_by_working_set(p, k, sign) {
                self.hold(k);
                return AddOutcome::Implied;
            }
            // Direction: Δλ_W = −β, Δλ_k = 1 (keeps u fixed, decreases the dual objective).
            let q = self.ws.len();
            let mut step = f64::INFINITY;
            let mut block = None;
            for i in 0..q {
                let dir = -self.beta[i];
                if !self.ws[i].eq && dir < 0.0 {
                    let t = self.lam[i] / -dir;
                    if t < step {
                        step = t;
                        block = Some(i);
                    }
                }
            }
            // No member can leave: Farkas' certificate (the gap above, beyond tolerance).
            let Some(b) = block else {
                return AddOutcome::Infeasible;
            };
            for i in 0..q {
                self.lam[i] -= step * self.beta[i];
            }
            lam_k += step;
            self.lam[b] = 0.0;
            self.remove(b);
        }
    }

    /// Dual active-set iterations from the current working set and multipliers.
    fn iterate(&mut self, p: &QpProblem, iters: &mut usize) -> QpStatus {
        let mut cycle = CycleWatch::new();
        loop {
            if *iters >= self.max_iter {
                return QpStatus::IterationLimit;
            }
            let q = self.ws.len();
            for i in 0..q {
                self.lam_star[i] = -self.ws[i].d;
            }
            self.gram.solve(&mut self.lam_star[..q]);
            if let Some((b, alpha)) = self.blocking() {
                for i in 0..q {
                    self.lam[i] += alpha * (self.lam_star[i] - self.lam[i]);
                }
                self.lam[b] = 0.0;
                self.remove(b);
                *iters += 1;
                continue;
            }
            self.lam[..q].copy_from_slice(&self.lam_star[..q]);
            self.primal_from_dual();
            let mut violated = self.most_violated(p);
            if violated.is_none() && self.refine(p) {
                // Polished: re-check with the polished x.
                violated = self.most_violated(p);
            }
            match violated {
                None => return QpStatus::Optimal,
                Some((k, sign, eq)) => {
                    *iters += 1;
                    match self.add_violated(p, k, sign, eq, iters) {
                        AddOutcome::Added | AddOutcome::Implied => {
                            if cycle.cycled(&self.ws) {
                                return QpStatus::NumericalFailure;
                            }
                        }
                        AddOutcome::Infeasible => {
                            return if *iters > self.max_iter {
                                QpStatus::IterationLimit
                            } else {
                                QpStatus::Infeasible
                            };
                        }
                    }
                }
            }
        }
    }

    /// The blocking member of a dual step towards `lam_star`, if any: `(position, step)`.
    fn blocking(&self) -> Option<(usize, f64)> {
        let mut best = None;
        let mut alpha = f64::INFINITY;
        for (i, e) in self.ws.iter().enumerate() {
            let ls = self.lam_star[i];
            if !e.eq && ls < -self.settings.dual_tol {
                let a = self.lam[i] / (self.lam[i] - ls);
                if a < alpha {
                    alpha = a;
                    best = Some(i);
                }
            }
        }
        best.map(|b| (b, alpha.clamp(0.0, 1.0)))
    }

    /// Empty the working set, then seed it with the equalities and the warm-start guess.
    fn seed_working_set(&mut self, p: &QpProblem) {
        let n = self.n;
        self.ws.clear();
        self.lam.clear();
        self.gram.clear();
        self.in_ws.fill(false);
        self.release_held();
        // Candidates: the equalities, then the previous active inequalities (disjoint sets,
        // no duplicates); at most n + 1, one normal slot each — more cannot be independent.
        self.cand.clear();
        for k in 0..n + self.m {
            let (lo, hi) = self.limits(p, k);
            if lo == hi && self.cand.len() <= n {
                self.cand.push((k, 1.0, true));
            }
        }
        for w in 0..self.warm.len() {
            let (k, sign) = self.warm[w];
            let (lo, hi) = self.limits(p, k);
            let side_ok = if sign > 0.0 {
                hi.is_finite()
            } else {
                lo.is_finite()
            };
            if side_ok && lo != hi && self.cand.len() <= n {
                self.cand.push((k, sign, false));
            }
        }
        let c = self.cand.len();
        for i in 0..c {
            let k = self.cand[i].0;
            self.load_normal(p, k, i);
        }
        // L⁻¹ c_k of all candidates, four right-hand sides per pass over L.
        self.chol.forward_solve_columns(&mut self.normals, c);
        // All Gram entries of the candidates at once: one gemm (matrixmultiply's SIMD kernels)
        // instead of c²/2 separate dot products. Xᵀ is a strided view of the same columns.
        gram_matrix(&self.normals, c, &mut self.gbuf);
        self.free_slots.clear();
        self.free_slots.extend((c..=n).rev());
        for i in 0..c {
            let (k, sign, eq) = self.cand[i];
            let q = self.ws.len();
            for (a, e) in self.ws.iter().enumerate() {
                self.cbuf[a] = sign * e.sign * self.gbuf[(e.slot, i)];
            }
            let nn = self.gbuf[(i, i)];
            let pivot = self.gram.eliminate(&mut self.cbuf[..q], nn);
            if let Some(pivot) = self.independent_pivot(p, k, sign, nn, pivot) {
                self.gram.push(&self.cbuf[..q], pivot);
                self.push_entry(p, k, sign, eq, i, 0.0);
            } else {
                self.free_slots.push(i);
            }
        }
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

    /// Stationarity residual of the original problem relative to its scale, with the
    /// multipliers written into the solution.
    fn stationarity(&mut self, p: &QpProblem) -> f64 {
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

    /// Proximal-point iterations for semidefinite `H` (same factorisation of `H + ρI`),
    /// accelerated with Nesterov/FISTA momentum on the centre; the momentum restarts whenever
    /// the working set changes or the residual grows, so a changing active set stays safe.
    fn proximal_loop(&mut self, p: &QpProblem, iters: &mut usize) -> QpStatus {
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

    /// Largest violation of any constraint (working set included), relative to its bound.
    /// `ax_current`: `ax` already holds `A x` (`iterate` returns `Optimal` right after
    /// computing it for the final `x`; the proximal loop moves `x` after that).
    fn primal_violation(&mut self, p: &QpProblem, ax_current: bool) -> f64 {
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
