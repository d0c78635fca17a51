//! The least relaxation of a level's *relaxable* rows that makes the level feasible.
//!
//! A relaxable constraint ([`Constraint::set_relaxable`](crate::constraints::Constraint::set_relaxable))
//! is a hard constraint whenever the rest of the level allows it. When a level is infeasible,
//! [`IHqp`](super::ihqp::IHqp) solves, once, the QP
//!
//! ```text
//! min_{x, s}  ‖s‖² + δ‖x‖²
//! s.t.        every non-relaxable row and bound of the level (kept rows of the levels above
//!             included), unchanged;
//!             l_k − s_k ≤ a_kᵀ x ≤ u_k + s_k,  s_k ≥ 0,  for every relaxable row k,
//! ```
//!
//! then widens each relaxable row just enough to contain `a_kᵀ x*` and solves the level again
//! with its own cost. The relaxed rows are violated by the least amount (in the least-squares
//! sense) the hard rows leave possible, and by nothing when the level is feasible: the
//! relaxation runs only after a level reports `Infeasible`. Typical use: collision avoidance
//! at acceleration level, whose damper can demand more separation than the joint-limit
//! braking lets the arm give.

use nalgebra::DVector;

use crate::solvers::backend::{QpBackend, QpProblem, QpStatus, SecondOrderCone};
use crate::solvers::ihqp::BackendFactory;

/// The `x` regularisation `δ` of the relaxation QP: only there to make it strictly convex
/// (the slacks carry the cost).
const X_REGULARISATION: f64 = 1e-9;

/// The relaxation QP of one level: `n + r` variables for `r` relaxable rows, `m + r` rows
/// (each relaxable row is split into its lower side, in place, and its upper side, appended).
pub(crate) struct Relaxation {
    backend: Box<dyn QpBackend>,
    problem: QpProblem,
    rows: Vec<usize>,
}

impl Relaxation {
    /// The relaxation of the rows `rows` (indices into a level QP of `n` variables and `m`
    /// rows), its back-end made by `factory`.
    pub(crate) fn new(n: usize, m: usize, rows: Vec<usize>, factory: &BackendFactory) -> Self {
        let r = rows.len();
        Self {
            backend: factory(n + r, m + r),
            problem: QpProblem::new(n + r, m + r),
            rows,
        }
    }

    /// Widen the relaxable rows of `level` to contain the relaxation's solution; the largest
    /// widening, or `None` when the relaxation QP itself cannot be solved (the non-relaxable
    /// rows exclude each other).
    pub(crate) fn relax(&mut self, level: &mut QpProblem) -> Option<f64> {
        self.fill(level);
        let sol = match self.backend.solve(&self.problem) {
            Ok(sol) if sol.status == QpStatus::Optimal => sol,
            _ => return None,
        };
        let n = level.n();
        let x = sol.x.rows(0, n);
        let mut widest: f64 = 0.0;
        for &row in &self.rows {
            let value = level.a.row(row).transpose().dot(&x);
            widest = widest.max(level.l[row] - value).max(value - level.u[row]);
            level.l[row] = level.l[row].min(value);
            level.u[row] = level.u[row].max(value);
        }
        Some(widest)
    }

    /// Write the relaxation QP of `level`.
    fn fill(&mut self, level: &QpProblem) {
        let (n, m, r) = (level.n(), level.m(), self.rows.len());
        let p = &mut self.problem;
        p.h.fill(0.0);
        for j in 0..n + r {
            p.h[(j, j)] = if j < n { 2.0 * X_REGULARISATION } else { 2.0 };
        }
        p.g.fill(0.0);
        p.a.fill(0.0);
        p.a.view_mut((0, 0), (m, n)).copy_from(&level.a);
        p.l.rows_mut(0, m).copy_from(&level.l);
        p.u.rows_mut(0, m).copy_from(&level.u);
        for (k, &row) in self.rows.iter().enumerate() {
            // lower side in place: a x + s ≥ l; upper side appended: a x − s ≤ u
            p.a[(row, n + k)] = 1.0;
            p.u[row] = f64::INFINITY;
            for j in 0..n {
                p.a[(m + k, j)] = level.a[(row, j)];
            }
            p.a[(m + k, n + k)] = -1.0;
            p.l[m + k] = f64::NEG_INFINITY;
            p.u[m + k] = level.u[row];
        }
        p.lb.rows_mut(0, n).copy_from(&level.lb);
        p.ub.rows_mut(0, n).copy_from(&level.ub);
        p.lb.rows_mut(n, r).fill(0.0);
        p.ub.rows_mut(n, r).fill(f64::INFINITY);
        p.cones.truncate(level.cones.len());
        for (i, cone) in level.cones.iter().enumerate() {
            let mut f = nalgebra::DMatrix::zeros(cone.f.nrows(), n + r);
            f.view_mut((0, 0), (cone.f.nrows(), n)).copy_from(&cone.f);
            let widened = SecondOrderCone {
                f,
                f0: DVector::from_column_slice(cone.f0.as_slice()),
                mu: cone.mu,
            };
            match p.cones.get_mut(i) {
                Some(slot) => *slot = widened,
                None => p.cones.push(widened),
            }
        }
    }
}
