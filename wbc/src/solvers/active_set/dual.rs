//! The dual iterations: dual steps with blocking members, the most violated constraint, its
//! addition along the dependency direction, the primal point of the duals, and cycle detection.

use super::working_set::Entry;
use super::ActiveSet;
use crate::solvers::backend::{QpProblem, QpStatus};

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

/// Outcome of an attempt to add a violated constraint.
enum AddOutcome {
    Added,
    /// Dependent on the working set and consistent with it: its violation is round-off in
    /// `x`. It is held out of the violation search until the working set loses a member.
    Implied,
    Infeasible,
}

impl ActiveSet {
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
    pub(super) fn iterate(&mut self, p: &QpProblem, iters: &mut usize) -> QpStatus {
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
}
