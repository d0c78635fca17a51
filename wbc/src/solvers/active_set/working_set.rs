//! The working set: adding a constraint (with its dependency test on the members), removing
//! one, holding implied constraints out, and seeding the set at the start of a solve.

use nalgebra::DVector;

use super::dense::gram_matrix;
use super::ActiveSet;
use crate::matrix::dot;
use crate::solvers::backend::QpProblem;

/// One member of the working set.
#[derive(Clone, Copy, Debug)]
pub(super) struct Entry {
    /// Constraint index: `0..n` are the variable bounds, `n..n+m` the general rows.
    pub(super) con: usize,
    /// `+1` for the upper side (and equalities), `-1` for the lower side.
    pub(super) sign: f64,
    /// Equality: always kept, multiplier of free sign.
    pub(super) eq: bool,
    /// Column of `normals` holding `L⁻¹ c` for this constraint (unsigned).
    pub(super) slot: usize,
    /// Right-hand side of the dual: `sign · (bound + tᵀ L⁻¹g)`.
    pub(super) d: f64,
}

/// Refinement passes of a dependent row's coefficients on the working set.
const DEPENDENCY_REFINE_PASSES: usize = 3;

impl ActiveSet {
    /// Try to append constraint `k` to the working set with multiplier `lam0`.
    /// Returns `false` when it is dependent; `beta[..q]` then holds its coefficients on the
    /// working set and `dep_residual` how well they represent it.
    pub(super) fn try_add(
        &mut self,
        p: &QpProblem,
        k: usize,
        sign: f64,
        eq: bool,
        lam0: f64,
    ) -> bool {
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
    pub(super) fn add_row(
        n: usize,
        p: &QpProblem,
        k: usize,
        alpha: f64,
        out: &mut DVector<f64>,
    ) -> f64 {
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
    pub(super) fn implied_by_working_set(&self, p: &QpProblem, k: usize, sign: f64) -> bool {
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
    pub(super) fn hold(&mut self, k: usize) {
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
    pub(super) fn remove(&mut self, pos: usize) {
        let e = self.ws.remove(pos);
        self.lam.remove(pos);
        self.gram.remove(pos);
        self.free_slots.push(e.slot);
        self.in_ws[e.con] = false;
        // What the smaller working set implies is less: re-examine the held constraints.
        self.release_held();
    }

    /// Empty the working set, then seed it with the equalities and the warm-start guess.
    pub(super) fn seed_working_set(&mut self, p: &QpProblem) {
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
}
