//! `EqualityElimination`: a QP's equalities solved exactly by a null-space parametrisation,
//! its inequalities by an inner back-end on the reduced problem.
//!
//! # Method
//! The equality rows (`l = u`) and fixed variables (`lb = ub`), `E x = e`, get an orthonormal
//! basis `Q` of their row space ([`RowBasis`], pivoted Gram–Schmidt) and its completion `N`.
//! Every point meeting them is `x = x₀ + N z`, with `x₀ = Q w` the least-norm solution
//! (`(E Q) w = e` by Householder QR); the inner back-end solves
//!
//! ```text
//! min_z  ½ zᵀ (Nᵀ H N) z + (Nᵀ (H x₀ + g))ᵀ z
//! s.t.   l − A x₀ ≤ (A N) z ≤ u − A x₀       (the rows that are not equalities)
//!        lb − x₀ ≤   N z   ≤ ub − x₀         (the bounds that are not fixed, as rows)
//! ```
//!
//! # Why
//! In an iHQP level the kept optimum of the levels above and the floating-base dynamics are
//! equalities that, next to the inequalities the levels above left active, make the dual
//! active-set's working set nearly singular: under a saturating push the G1's posture level
//! has 68 constraints active in 59 variables. During a 120 N push from the front, the
//! active-set back-end failed that level on 221 of 950 steps; on the reduced problem (35
//! variables, no equalities) it solved 146 of them exactly (Clarabel's objective to 1e-8
//! where compared); the band took 5 more and Clarabel 70 (the push tables of
//! `docs/benchmarks.md` give the sweep). The reduction costs a QR of the equalities and two dense
//! products per solve, and bounds become rows, so iHQP uses it only to retry a failed level.
//!
//! Multipliers are those of the original problem: the inner back-end's for the rows and
//! bounds it saw, the equalities' from `Eᵀ y_E = −(H x + g + Aᵀ y + z)` on their row space.
//! Before reporting `Optimal`, every original constraint is checked at `x` to the primal
//! tolerance `1e-9 · max(1, |bound|)` (the equalities dropped as dependent included); a
//! violation is reported as [`QpStatus::NumericalFailure`].

use nalgebra::{DMatrix, DVector};

use super::backend::{
    create_backend, ActiveSide, BackendKind, QpBackend, QpError, QpProblem, QpSolution, QpStatus,
};
use super::row_basis::RowBasis;

/// A constraint counts as violated when it is off by more than this times `max(1, |bound|)`.
const PRIMAL_TOL: f64 = 1e-9;

/// Whether `lo ≤ v ≤ hi` holds to [`PRIMAL_TOL`] of each side's scale.
fn within(v: f64, lo: f64, hi: f64) -> bool {
    lo - v <= PRIMAL_TOL * lo.abs().max(1.0) && v - hi <= PRIMAL_TOL * hi.abs().max(1.0)
}

/// Where a row of the reduced problem comes from.
#[derive(Clone, Copy, Debug)]
enum Origin {
    /// General row `i` of the original problem.
    Row(usize),
    /// The bounds of variable `j`.
    Bound(usize),
}

/// The equality-eliminating back-end (see the module docs).
pub struct EqualityElimination {
    n: usize,
    m: usize,
    kind: BackendKind,
    /// The inner back-end and the reduced sizes it was made for.
    inner: Option<(usize, usize, Box<dyn QpBackend>)>,
    basis: RowBasis,
    reduced: QpProblem,
    origin: Vec<Origin>,
    sol: QpSolution,
}

impl EqualityElimination {
    /// A back-end for problems of `n` variables and `m` rows whose reduced problems go to a
    /// back-end of `kind`.
    pub fn new(n: usize, m: usize, kind: BackendKind) -> Self {
        Self {
            n,
            m,
            kind,
            inner: None,
            basis: RowBasis::new(n, n + m),
            reduced: QpProblem::new(0, 0),
            origin: Vec::with_capacity(n + m),
            sol: QpSolution::new(n, m),
        }
    }

    /// The equality rows and fixed variables of `p`, as `(row of E, its value)` sources:
    /// `Origin::Row(i)` for `l_i = u_i`, `Origin::Bound(j)` for `lb_j = ub_j`.
    fn equalities(p: &QpProblem) -> Vec<Origin> {
        let rows = (0..p.m()).filter(|&i| p.l[i] == p.u[i]).map(Origin::Row);
        let fixed = (0..p.n())
            .filter(|&j| p.lb[j] == p.ub[j])
            .map(Origin::Bound);
        rows.chain(fixed).collect()
    }

    /// Entry `j` of the equality `o`'s row, and its value.
    fn equality_row(p: &QpProblem, o: Origin, j: usize) -> f64 {
        match o {
            Origin::Row(i) => p.a[(i, j)],
            Origin::Bound(k) => f64::from(u8::from(k == j)),
        }
    }

    fn equality_value(p: &QpProblem, o: Origin) -> f64 {
        match o {
            Origin::Row(i) => p.l[i],
            Origin::Bound(k) => p.lb[k],
        }
    }

    /// The least-norm `x₀` of `E x = e` in the row space `Q` (columns `0..r` of the basis),
    /// and the QR of `E Q` for the multipliers.
    fn particular(&self, p: &QpProblem, eqs: &[Origin], r: usize) -> (DVector<f64>, EqFactor) {
        let q = self.basis.basis().columns(0, r);
        let mut eq_q = DMatrix::zeros(eqs.len(), r);
        let mut e = DVector::zeros(eqs.len());
        for (k, &o) in eqs.iter().enumerate() {
            for c in 0..r {
                eq_q[(k, c)] = (0..self.n)
                    .map(|j| Self::equality_row(p, o, j) * q[(j, c)])
                    .sum();
            }
            e[k] = Self::equality_value(p, o);
        }
        let factor = EqFactor::new(eq_q);
        let w = factor.least_squares(&e);
        (q * w, factor)
    }

    /// Fill `self.reduced` and `self.origin` for the null space `N` (columns `r..n`).
    fn build_reduced(&mut self, p: &QpProblem, x0: &DVector<f64>, r: usize) {
        let nr = self.n - r;
        let nsp = self.basis.basis().columns(r, nr).into_owned();
        self.origin.clear();
        for i in 0..p.m() {
            let finite = p.l[i].is_finite() || p.u[i].is_finite();
            if p.l[i] != p.u[i] && finite {
                self.origin.push(Origin::Row(i));
            }
        }
        for j in 0..p.n() {
            let finite = p.lb[j].is_finite() || p.ub[j].is_finite();
            if p.lb[j] != p.ub[j] && finite {
                self.origin.push(Origin::Bound(j));
            }
        }
        let mr = self.origin.len();
        if self.reduced.n() != nr || self.reduced.m() != mr {
            self.reduced = QpProblem::new(nr, mr);
        }
        let hn = &p.h * &nsp;
        let mut h = nsp.transpose() * &hn;
        // Exactly symmetric (only the symmetric part defines the problem).
        let ht = h.transpose();
        h += ht;
        h *= 0.5;
        self.reduced.h = h;
        self.reduced.g = nsp.transpose() * (&p.h * x0 + &p.g);
        let ax0 = &p.a * x0;
        for (k, &o) in self.origin.iter().enumerate() {
            let (row, lo, hi, shift) = match o {
                Origin::Row(i) => (p.a.row(i) * &nsp, p.l[i], p.u[i], ax0[i]),
                Origin::Bound(j) => (nsp.row(j).into_owned(), p.lb[j], p.ub[j], x0[j]),
            };
            self.reduced.a.row_mut(k).copy_from(&row);
            self.reduced.l[k] = lo - shift;
            self.reduced.u[k] = hi - shift;
        }
        self.reduced.lb.fill(f64::NEG_INFINITY);
        self.reduced.ub.fill(f64::INFINITY);
    }

    /// The inner back-end for reduced problems of `nr` variables and `mr` rows (kept while
    /// the sizes do not change, so that it warm-starts).
    fn inner(&mut self, nr: usize, mr: usize) -> &mut dyn QpBackend {
        let fits = matches!(&self.inner, Some((a, b, _)) if (*a, *b) == (nr, mr));
        if !fits {
            self.inner = Some((nr, mr, create_backend(self.kind, nr, mr)));
        }
        let (_, _, backend) = self.inner.as_mut().expect("set above");
        &mut **backend
    }

    /// Multipliers and active sets of the original problem from the inner solution.
    fn map_back(&mut self, p: &QpProblem, inner: &QpSolution, eqs: &[Origin], factor: &EqFactor) {
        let sol = &mut self.sol;
        sol.y.fill(0.0);
        sol.z.fill(0.0);
        sol.active_rows.clear();
        sol.active_bounds.clear();
        for (k, &o) in self.origin.iter().enumerate() {
            match o {
                Origin::Row(i) => sol.y[i] = inner.y[k],
                Origin::Bound(j) => sol.z[j] = inner.y[k],
            }
        }
        for &(k, side) in &inner.active_rows {
            match self.origin[k] {
                Origin::Row(i) => sol.active_rows.push((i, side)),
                Origin::Bound(j) => sol.active_bounds.push((j, side)),
            }
        }
        // Eᵀ y_E = −(H x + g + Aᵀ y + z): on the row space, (E Q)ᵀ y_E = Qᵀ(rhs).
        let rhs = -(&p.h * &sol.x + &p.g + p.a.transpose() * &sol.y + &sol.z);
        let r = factor.rank();
        let qt_rhs = self.basis.basis().columns(0, r).transpose() * rhs;
        let y_eq = factor.transposed_least_norm(&qt_rhs);
        for (k, &o) in eqs.iter().enumerate() {
            match o {
                Origin::Row(i) => {
                    sol.y[i] = y_eq[k];
                    sol.active_rows.push((i, ActiveSide::Equality));
                }
                Origin::Bound(j) => {
                    sol.z[j] = y_eq[k];
                    sol.active_bounds.push((j, ActiveSide::Equality));
                }
            }
        }
    }

    /// Whether `x` meets every constraint of `p` to [`PRIMAL_TOL`].
    fn feasible(p: &QpProblem, x: &DVector<f64>) -> bool {
        let ax = &p.a * x;
        (0..p.m()).all(|i| within(ax[i], p.l[i], p.u[i]))
            && (0..p.n()).all(|j| within(x[j], p.lb[j], p.ub[j]))
    }

    fn solve_checked(&mut self, p: &QpProblem) -> Result<QpStatus, QpError> {
        let eqs = Self::equalities(p);
        self.basis.clear();
        self.basis
            .absorb(eqs.len(), |k, j| Self::equality_row(p, eqs[k], j));
        let r = self.basis.complete();
        let (x0, factor) = self.particular(p, &eqs, r);
        // Inconsistent equalities (dependent rows with different values) leave a residual.
        if !Self::feasible_equalities(p, &eqs, &x0) {
            return Ok(QpStatus::Infeasible);
        }
        if r == self.n {
            // The equalities fix x: optimal if it meets the rest.
            self.sol.x = x0;
            self.sol.iterations = 0;
            if !Self::feasible(p, &self.sol.x) {
                return Ok(QpStatus::Infeasible);
            }
            self.origin.clear();
            let none = QpSolution::new(0, 0);
            self.map_back(p, &none, &eqs, &factor);
            return Ok(QpStatus::Optimal);
        }
        self.build_reduced(p, &x0, r);
        let (nr, mr) = (self.reduced.n(), self.reduced.m());
        let reduced = std::mem::replace(&mut self.reduced, QpProblem::new(0, 0));
        let outcome = self.inner(nr, mr).solve(&reduced).cloned();
        self.reduced = reduced;
        let inner = outcome?;
        self.sol.iterations = inner.iterations;
        if inner.status != QpStatus::Optimal {
            return Ok(inner.status);
        }
        let nsp = self.basis.basis().columns(r, self.n - r);
        self.sol.x = &x0 + nsp * &inner.x;
        if !Self::feasible(p, &self.sol.x) {
            return Ok(QpStatus::NumericalFailure);
        }
        self.map_back(p, &inner, &eqs, &factor);
        Ok(QpStatus::Optimal)
    }

    fn feasible_equalities(p: &QpProblem, eqs: &[Origin], x: &DVector<f64>) -> bool {
        eqs.iter().all(|&o| {
            let e = Self::equality_value(p, o);
            let v = match o {
                Origin::Row(i) => p.a.row(i).tr_dot(x),
                Origin::Bound(j) => x[j],
            };
            within(v, e, e)
        })
    }
}

/// Householder QR of `E Q` (equalities × rank, full column rank by construction of `Q`).
struct EqFactor {
    qr: nalgebra::linalg::QR<f64, nalgebra::Dyn, nalgebra::Dyn>,
    rows: usize,
    rank: usize,
}

impl EqFactor {
    fn new(eq_q: DMatrix<f64>) -> Self {
        let (rows, rank) = eq_q.shape();
        Self {
            qr: eq_q.qr(),
            rows,
            rank,
        }
    }

    fn rank(&self) -> usize {
        self.rank
    }

    /// `argmin_w ‖(E Q) w − e‖` (`R w = Q_QRᵀ e`).
    fn least_squares(&self, e: &DVector<f64>) -> DVector<f64> {
        if self.rank == 0 {
            return DVector::zeros(0);
        }
        let mut w = self.qr.q().transpose() * e;
        let solved = self.qr.r().solve_upper_triangular_mut(&mut w);
        debug_assert!(solved, "E Q has full column rank");
        w
    }

    /// The least-norm `y` of `(E Q)ᵀ y = b` (`y = Q_QR R⁻ᵀ b`).
    fn transposed_least_norm(&self, b: &DVector<f64>) -> DVector<f64> {
        if self.rank == 0 {
            return DVector::zeros(self.rows);
        }
        let mut t = b.clone();
        let solved = self.qr.r().transpose().solve_lower_triangular_mut(&mut t);
        debug_assert!(solved, "E Q has full column rank");
        self.qr.q() * t
    }
}

impl QpBackend for EqualityElimination {
    fn name(&self) -> &'static str {
        "equality_elimination"
    }

    fn solve(&mut self, problem: &QpProblem) -> Result<&QpSolution, QpError> {
        problem.validate(self.n, self.m)?;
        if !problem.cones.is_empty() {
            return Err(QpError::Unsupported {
                backend: "equality_elimination",
                what: "second-order cones",
            });
        }
        self.sol.status = self.solve_checked(problem)?;
        Ok(&self.sol)
    }

    fn reset(&mut self) {
        if let Some((_, _, inner)) = self.inner.as_mut() {
            inner.reset();
        }
    }
}
