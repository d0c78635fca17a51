//! `clarabel`: the Clarabel interior-point solver behind the [`QpBackend`] interface.
//!
//! Robust and exact with second-order cones, but far slower per control step than
//! `active_set`; it is the reference in the tests.
//!
//! Mapping to Clarabel's `A x + s = b, s ∈ K`: equality rows (and fixed variables) form one
//! zero cone; each finite side of a row or bound is one nonnegative-cone row (`c x ≤ u`, or
//! `−c x ≤ −l`); each [`SecondOrderCone`](super::backend::SecondOrderCone) `‖y₁..ₖ‖ ≤ μ y₀`,
//! `y = F x + f`, becomes the cone `(μ y₀, y₁..ₖ) ∈ SOC`. Clarabel's duals satisfy
//! `P x + q + Aᵀ z = 0`, so a row's multiplier in the crate's convention is `+z` on its upper
//! side and `−z` on its lower side (cone multipliers are not reported).
//!
//! Statuses: `Solved` → `Optimal`; `PrimalInfeasible` (also the reduced-accuracy variant) →
//! `Infeasible`; `MaxIterations`/`MaxTime` → `IterationLimit`; everything else (including
//! `AlmostSolved` and `DualInfeasible`, i.e. unbounded) → `NumericalFailure`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use super::backend::{ActiveSide, QpBackend, QpError, QpProblem, QpSolution, QpStatus};

/// Where a Clarabel row came from: constraint `k` (`0..n` bounds, `n..` rows) and its side.
#[derive(Clone, Copy, Debug)]
struct RowOrigin {
    con: usize,
    sign: f64,
    eq: bool,
}

/// The Clarabel back-end.
pub struct ClarabelBackend {
    n: usize,
    m: usize,
    settings: DefaultSettings<f64>,
    sol: QpSolution,
}

impl ClarabelBackend {
    /// A back-end for `n` variables and `m` rows with Clarabel's default tolerances (quiet).
    pub fn new(n: usize, m: usize) -> Self {
        let settings = DefaultSettings::<f64> {
            verbose: false,
            ..DefaultSettings::default()
        };
        Self {
            n,
            m,
            settings,
            sol: QpSolution::new(n, m),
        }
    }

    /// A back-end with tight tolerances (`tol` on the gap and feasibility, e.g. 1e-10 or 1e-12;
    /// interior-point accuracy in `x` is about the square root of the gap tolerance on
    /// degenerate problems, hence this constructor for references).
    pub fn tight(n: usize, m: usize, tol: f64) -> Self {
        let mut b = Self::new(n, m);
        b.settings.tol_gap_abs = tol;
        b.settings.tol_gap_rel = tol;
        b.settings.tol_feas = tol;
        b.settings.tol_ktratio = (100.0 * tol).min(1e-6);
        b.settings.max_iter = 400;
        b
    }

    /// A back-end with explicit Clarabel settings.
    pub fn with_settings(n: usize, m: usize, settings: DefaultSettings<f64>) -> Self {
        Self {
            n,
            m,
            settings,
            sol: QpSolution::new(n, m),
        }
    }

    /// The Clarabel settings in use (mutable, e.g. to change tolerances).
    pub fn settings_mut(&mut self) -> &mut DefaultSettings<f64> {
        &mut self.settings
    }

    /// Upper triangle of `(H + Hᵀ)/2` in compressed-column form.
    fn hessian(&self, p: &QpProblem) -> CscMatrix<f64> {
        let n = self.n;
        let (mut colptr, mut rowval, mut nzval) =
            (Vec::with_capacity(n + 1), Vec::new(), Vec::new());
        colptr.push(0);
        for j in 0..n {
            for i in 0..=j {
                let v = 0.5 * (p.h[(i, j)] + p.h[(j, i)]);
                if v != 0.0 {
                    rowval.push(i);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
        CscMatrix::new(n, n, colptr, rowval, nzval)
    }

    /// Rows of `A x + s = b` (dense row-major buffer), their right-hand sides, cones and origins.
    fn constraints(
        &self,
        p: &QpProblem,
    ) -> (Vec<f64>, Vec<f64>, Vec<SupportedConeT<f64>>, Vec<RowOrigin>) {
        let n = self.n;
        let mut rows: Vec<f64> = Vec::new();
        let mut rhs = Vec::new();
        let mut origin = Vec::new();
        let push = |rows: &mut Vec<f64>, k: usize, sign: f64| {
            if k < n {
                let mut r = vec![0.0; n];
                r[k] = sign;
                rows.extend(r);
            } else {
                rows.extend(p.a.row(k - n).iter().map(|v| sign * v));
            }
        };
        let limits = |k: usize| {
            if k < n {
                (p.lb[k], p.ub[k])
            } else {
                (p.l[k - n], p.u[k - n])
            }
        };
        for k in 0..n + self.m {
            let (lo, hi) = limits(k);
            if lo == hi {
                push(&mut rows, k, 1.0);
                rhs.push(hi);
                origin.push(RowOrigin {
                    con: k,
                    sign: 1.0,
                    eq: true,
                });
            }
        }
        let n_eq = rhs.len();
        for k in 0..n + self.m {
            let (lo, hi) = limits(k);
            if lo == hi {
                continue;
            }
            if hi.is_finite() {
                push(&mut rows, k, 1.0);
                rhs.push(hi);
                origin.push(RowOrigin {
                    con: k,
                    sign: 1.0,
                    eq: false,
                });
            }
            if lo.is_finite() {
                push(&mut rows, k, -1.0);
                rhs.push(-lo);
                origin.push(RowOrigin {
                    con: k,
                    sign: -1.0,
                    eq: false,
                });
            }
        }
        let mut cones = Vec::new();
        if n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(n_eq));
        }
        if rhs.len() > n_eq {
            cones.push(SupportedConeT::NonnegativeConeT(rhs.len() - n_eq));
        }
        for c in &p.cones {
            // s = D (F x + f) ∈ SOC with D = diag(μ, 1, …): rows −D F, rhs D f.
            for r in 0..c.f.nrows() {
                let scale = if r == 0 { c.mu } else { 1.0 };
                rows.extend(c.f.row(r).iter().map(|v| -scale * v));
                rhs.push(scale * c.f0[r]);
            }
            cones.push(SupportedConeT::SecondOrderConeT(c.f.nrows()));
        }
        (rows, rhs, cones, origin)
    }
}

/// Dense row-major `rows x n` buffer to compressed columns (explicit zeros dropped).
fn dense_rows_to_csc(buf: &[f64], nrows: usize, n: usize) -> CscMatrix<f64> {
    let (mut colptr, mut rowval, mut nzval) = (Vec::with_capacity(n + 1), Vec::new(), Vec::new());
    colptr.push(0);
    for j in 0..n {
        for i in 0..nrows {
            let v = buf[i * n + j];
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(nrows, n, colptr, rowval, nzval)
}

fn map_status(s: SolverStatus) -> QpStatus {
    match s {
        SolverStatus::Solved => QpStatus::Optimal,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            QpStatus::Infeasible
        }
        SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::IterationLimit,
        _ => QpStatus::NumericalFailure,
    }
}

impl QpBackend for ClarabelBackend {
    fn name(&self) -> &'static str {
        "clarabel"
    }

    fn solve(&mut self, problem: &QpProblem) -> Result<&QpSolution, QpError> {
        problem.validate(self.n, self.m)?;
        let n = self.n;
        let pmat = self.hessian(problem);
        let (rows, rhs, cones, origin) = self.constraints(problem);
        let amat = dense_rows_to_csc(&rows, rhs.len(), n);
        let mut solver = DefaultSolver::new(
            &pmat,
            problem.g.as_slice(),
            &amat,
            &rhs,
            &cones,
            self.settings.clone(),
        )
        .map_err(|e| QpError::Setting(format!("clarabel rejected the problem: {e}")))?;
        solver.solve();
        let s = &solver.solution;
        let sol = &mut self.sol;
        sol.status = map_status(s.status);
        sol.iterations = s.iterations as usize;
        sol.x.as_mut_slice().copy_from_slice(&s.x);
        sol.y.fill(0.0);
        sol.z.fill(0.0);
        sol.active_rows.clear();
        sol.active_bounds.clear();
        for (i, o) in origin.iter().enumerate() {
            let val = o.sign * s.z[i];
            let target = if o.con < n {
                &mut sol.z[o.con]
            } else {
                &mut sol.y[o.con - n]
            };
            *target += val;
            let side = if o.eq {
                Some(ActiveSide::Equality)
            } else if s.z[i] > s.s[i] {
                Some(if o.sign > 0.0 {
                    ActiveSide::Upper
                } else {
                    ActiveSide::Lower
                })
            } else {
                None
            };
            if let Some(side) = side {
                if o.con < n {
                    sol.active_bounds.push((o.con, side));
                } else {
                    sol.active_rows.push((o.con - n, side));
                }
            }
        }
        Ok(&self.sol)
    }

    fn reset(&mut self) {}
}
