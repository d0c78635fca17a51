//! iHQP: one QP per priority level (Kanoun, Lamiraux, Wieber 2011), as OpenSoT's `iHQP`.
//!
//! Level `i` solves
//!
//! ```text
//! min_x  ‖A_i x − b_i‖²_{W_i} + c_iᵀx + ε‖x‖²
//! s.t.   the global constraints and the local constraints of levels 0..=i,
//!        A_j x = A_j x*_{i−1}  for every level j < i   (their optimum is kept)
//! ```
//!
//! where `x*_{i−1}` is the previous level's solution (it satisfies every `A_j x = A_j x*_j`
//! above it, so keeping it is the same as keeping each level's own optimum). Each level has a
//! back-end of its own, so each warm-starts from its own previous control step.
//!
//! The kept rows `A_j` of all levels above are usually linearly dependent (a level may have
//! more rows than `x` has entries, and levels share directions). They are handed to the
//! back-end as an orthonormal basis of their row space instead (Gram–Schmidt with pivoting on
//! the largest relative remainder and re-orthogonalisation; rows whose remainders are below
//! `1e-9` of their norms add nothing): the same set of `x`, at most `n` independent,
//! well-conditioned equality rows.

use nalgebra::{DMatrix, DVector};

use crate::checks::check_parameter;
use crate::constraints::{ConstraintNode, ConstraintRef};
use crate::error::WbcError;
use crate::matrix::{any_nonzero, is_diagonal};
use crate::solvers::backend::{BackendKind, QpBackend, QpError, QpProblem, QpStatus};
use crate::solvers::elimination::EqualityElimination;
use crate::solvers::relaxation::Relaxation;
use crate::solvers::row_basis::RowBasis;
use crate::stack::AutoStack;
use crate::tasks::TaskOutput;
use crate::variables::copy_rows_into;

/// Makes a back-end for a QP of `n` variables and `m` general rows.
pub type BackendFactory = dyn Fn(usize, usize) -> Box<dyn QpBackend> + Send + Sync;

/// Default regularisation `ε` of `ε‖x‖²`: small enough not to move a well-posed optimum
/// beyond 1e-8, large enough to make every level's Hessian positive definite.
pub const DEFAULT_EPS_REGULARISATION: f64 = 1e-9;

struct Level {
    backend: Box<dyn QpBackend>,
    problem: QpProblem,
    constraints: Vec<ConstraintRef>,
    cost: CostScratch,
    status: Option<QpStatus>,
    /// The relaxation QP of the level's relaxable rows (`None`: it has none).
    relaxation: Option<Relaxation>,
    /// How far the last solve widened the relaxable rows (0: not at all).
    relaxed: f64,
    /// The level's QP with its equalities eliminated, the first retry when `backend` fails.
    elimination: EqualityElimination,
    /// The back-end that solves the level when `backend` fails (`None`: none).
    fallback: Option<Box<dyn QpBackend>>,
    /// The last retry the last solve needed (see [`IHqp::retries`]).
    retry: Option<Retry>,
    /// The rows of `problem` that keep the optimum of the levels above.
    kept: std::ops::Range<usize>,
}

/// How a level whose back-end failed was retried ([`IHqp::retries`]; the order of
/// `solve_level_with_fallback`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Retry {
    /// The same QP with its equalities eliminated ([`EqualityElimination`]).
    Eliminated,
    /// The same, with the optimum of the levels above kept to [`OPTIMALITY_BAND`].
    Banded,
    /// The banded QP on the fallback back-end ([`IHqp::set_fallback`]).
    Fallback,
}

impl Retry {
    /// The name used by the bindings and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Retry::Eliminated => "eliminated",
            Retry::Banded => "banded",
            Retry::Fallback => "fallback",
        }
    }
}

/// What [`IHqp::solve`] does when a level below the first cannot be solved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OnFailure {
    /// Return the solution of the levels above the failed one (it meets every global
    /// constraint and the local constraints of those levels); [`IHqp::degraded_level`] names
    /// the level. A failure of level 0 is still an error: no solution is known then.
    #[default]
    Degrade,
    /// Return [`WbcError::SolverFailed`] for a failure at any level.
    Raise,
}

/// The inequality hierarchical QP solver of a stack.
pub struct IHqp {
    stack: AutoStack,
    eps: f64,
    levels: Vec<Level>,
    x: DVector<f64>,
    solved_levels: usize,
    on_failure: OnFailure,
    /// The level the last solve degraded past.
    degraded: Option<usize>,
    /// Orthonormal basis of the rows of the levels solved so far.
    kept: RowBasis,
}

/// `[lo, hi]` widened to contain `value` (an equality `lo = hi`, or a NaN, is left as it is).
fn contain(lo: f64, hi: f64, value: f64) -> (f64, f64) {
    if lo == hi || value.is_nan() {
        (lo, hi)
    } else {
        (lo.min(value), hi.max(value))
    }
}

/// Rows of general constraints (bounds excluded) among `leaves`.
fn general_rows(leaves: &[ConstraintRef]) -> usize {
    leaves
        .iter()
        .map(|c| match &*c.lock() {
            ConstraintNode::Leaf(k) => {
                let o = k.output();
                if o.bound_offset.is_some() {
                    0
                } else {
                    o.c.nrows()
                }
            }
            ConstraintNode::Aggregated(_) => 0,
        })
        .sum()
}

/// Indices, among the general rows a level hands to its QP (in [`IHqp::fill_level`]'s
/// order), of the rows of relaxable constraints.
fn relaxable_rows(leaves: &[ConstraintRef]) -> Vec<usize> {
    let mut rows = Vec::new();
    let mut row = 0;
    for c in leaves {
        if let ConstraintNode::Leaf(k) = &*c.lock() {
            let o = k.output();
            if o.bound_offset.is_none() {
                let r = o.c.nrows();
                if k.is_relaxable() {
                    rows.extend(row..row + r);
                }
                row += r;
            }
        }
    }
    rows
}

/// Solve `level`'s QP, copying an optimal solution into `x`; crossed bounds (e.g. two bound
/// constraints that exclude each other) mean the level is infeasible, not malformed input.
fn solve_level(level: &mut Level, x: &mut DVector<f64>) -> Result<QpStatus, WbcError> {
    solve_with(&mut *level.backend, &level.problem, x)
}

/// The half width, relative to `max(1, |value|)`, of the band a failed level keeps the
/// optimum of the levels above in ([`solve_level_with_fallback`]).
pub const OPTIMALITY_BAND: f64 = 1e-6;

/// [`solve_level`], and if its back-end does not find the optimum, retries in this order
/// (the first optimum counts):
///
/// 1. the same QP with its equalities eliminated ([`EqualityElimination`], the active-set
///    back-end on the null space of the equalities: exact, no tolerance added; skipped for a
///    level with second-order cones, which `active_set` does not take);
/// 2. the same (for a level with cones: on its own back-end), with the kept rows of the
///    levels above widened from equalities to a band of [`OPTIMALITY_BAND`];
/// 3. the banded QP on the fallback back-end (if any).
///
/// Why: under a saturating push, the levels above leave a level a feasible set of almost no
/// width (the G1's posture level: the kept rows, the floating-base dynamics and the friction
/// pyramids of unloaded sole points, 68 constraints active at the optimum in 59 variables,
/// multipliers of 1.5e8, forces whose only curvature is `ε`). The dual active-set method's
/// working set then loses its accuracy (its Gram matrix squares the conditioning, 1e13 there)
/// and cycles or stops; without the equalities the working set is smaller and better
/// conditioned: of 221 steps of a 120 N push on which `active_set` failed the G1's posture
/// level, the elimination solved 146, the band 5 more, Clarabel 70; an interior-point method
/// needs the band to find an interior.
fn solve_level_with_fallback(
    level: &mut Level,
    x: &mut DVector<f64>,
) -> Result<QpStatus, WbcError> {
    let status = solve_level(level, x)?;
    if status == QpStatus::Optimal {
        return Ok(status);
    }
    // The elimination hands the inequalities to `active_set`, which has no cones: a level
    // with cones (Clarabel's exact friction cones) is retried on its own back-end.
    let eliminate = level.problem.cones.is_empty();
    let mut status = status;
    if eliminate {
        level.retry = Some(Retry::Eliminated);
        status = solve_with(&mut level.elimination, &level.problem, x)?;
    }
    if status == QpStatus::Optimal || level.kept.is_empty() && level.fallback.is_none() {
        return Ok(status);
    }
    let p = &mut level.problem;
    for r in level.kept.clone() {
        let band = OPTIMALITY_BAND * p.l[r].abs().max(1.0);
        p.l[r] -= band;
        p.u[r] += band;
    }
    if !level.kept.is_empty() {
        // (nothing widened: the same QP again would fail the same way)
        level.retry = Some(Retry::Banded);
        status = if eliminate {
            solve_with(&mut level.elimination, &level.problem, x)?
        } else {
            solve_with(&mut *level.backend, &level.problem, x)?
        };
    }
    match level.fallback.as_mut() {
        Some(fallback) if status != QpStatus::Optimal => {
            level.retry = Some(Retry::Fallback);
            solve_with(&mut **fallback, &level.problem, x)
        }
        _ => Ok(status),
    }
}

/// Solve `problem` with `backend`, copying an optimal solution into `x`.
fn solve_with(
    backend: &mut dyn QpBackend,
    problem: &QpProblem,
    x: &mut DVector<f64>,
) -> Result<QpStatus, WbcError> {
    match backend.solve(problem) {
        Ok(sol) => {
            if sol.status == QpStatus::Optimal {
                x.copy_from(&sol.x);
            }
            Ok(sol.status)
        }
        Err(QpError::InvertedBounds { .. }) => Ok(QpStatus::Infeasible),
        Err(e) => Err(e.into()),
    }
}

/// Scratch of [`weighted_cost`], sized once per level.
struct CostScratch {
    /// `W A` (general `W`).
    wa: DMatrix<f64>,
    /// `W b` (general `W`).
    wb: DVector<f64>,
    /// Diagonal `W`: `2 w_r` and `2 w_r b_r` per row.
    w2: Vec<f64>,
    w2b: Vec<f64>,
    /// Diagonal `W`: the nonzeros of row `r` of `A` found so far, as column indices and
    /// values at `r n .. r n + count[r]` (increasing columns).
    idx: Vec<usize>,
    val: Vec<f64>,
    count: Vec<usize>,
    /// Diagonal `W`: per row, where in its list the last run of consecutive columns starts.
    run: Vec<usize>,
    /// Diagonal `W`: the rows with a nonzero in the column being scanned.
    nonzero: Vec<usize>,
}

impl CostScratch {
    fn new(rows: usize, n: usize) -> Self {
        Self {
            wa: DMatrix::zeros(rows, n),
            wb: DVector::zeros(rows),
            w2: vec![0.0; rows],
            w2b: vec![0.0; rows],
            idx: vec![0; rows * n],
            val: vec![0.0; rows * n],
            count: vec![0; rows],
            run: vec![0; rows],
            nonzero: Vec::with_capacity(rows),
        }
    }
}

/// `H = 2AᵀWA + 2εI` and `g = c − 2AᵀWb` of a level's cost, exactly symmetric, without
/// allocating (`s` is scratch).
fn weighted_cost(
    o: &TaskOutput,
    eps: f64,
    s: &mut CostScratch,
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
) {
    if is_diagonal(&o.w) {
        diagonal_weighted_cost(o, eps, s, h, g);
    } else {
        general_weighted_cost(o, eps, s, h, g);
    }
}

/// [`weighted_cost`] for a diagonal `W` (the usual case: scalar weights of a sum of tasks).
///
/// `H = Σ_r 2 w_r a_rᵀ a_r` over the nonzeros of the rows `a_r` of `A` only: the rows of a
/// level are sparse (a posture row has one nonzero, a CoM row none on the contact forces, a
/// force task none on `qddot`), so this costs `Σ_r nnz(a_r)²` instead of `rows · n²`.
///
/// `A` is scanned once in its storage order, column by column, skipping zeros four at a
/// time. A nonzero `a_rj` is appended to row `r`'s list and adds its products with the row's
/// nonzeros so far to column `j` of `H`'s upper triangle, which is then complete; the last
/// run of consecutive columns of the list (most of a dense row) is one contiguous update.
/// Each entry of `H` sums its rows in increasing order. A column of `A` without nonzeros
/// (e.g. a contact force no cost row acts on) leaves `H`'s row and column zero but `2ε` on
/// the diagonal, so it is not mirrored.
fn diagonal_weighted_cost(
    o: &TaskOutput,
    eps: f64,
    s: &mut CostScratch,
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
) {
    const CHUNK: usize = 4;
    let (rows, n) = o.a.shape();
    let (w2, w2b) = (&mut s.w2[..], &mut s.w2b[..]);
    for r in 0..rows {
        w2[r] = 2.0 * o.w[(r, r)];
        w2b[r] = w2[r] * o.b[r];
    }
    let (idx, val, count, run) = (
        &mut s.idx[..],
        &mut s.val[..],
        &mut s.count[..],
        &mut s.run[..],
    );
    let nonzero = &mut s.nonzero;
    count.fill(0);
    let (a, hs) = (o.a.as_slice(), h.as_mut_slice());
    for j in 0..n {
        let (done, rest) = hs.split_at_mut(j * n);
        let hj = &mut rest[..n];
        hj.fill(0.0);
        // The rows with a nonzero in column j.
        nonzero.clear();
        let aj = &a[j * rows..(j + 1) * rows];
        let chunks = aj.chunks_exact(CHUNK);
        let tail = rows - chunks.remainder().len();
        for (c, chunk) in chunks.enumerate() {
            if any_nonzero(chunk) {
                let rows = (c * CHUNK..).zip(chunk);
                nonzero.extend(rows.filter(|&(_, &v)| v != 0.0).map(|(r, _)| r));
            }
        }
        let rows_tail = (tail..).zip(&aj[tail..]);
        nonzero.extend(rows_tail.filter(|&(_, &v)| v != 0.0).map(|(r, _)| r));
        let mut gj = o.c[j];
        for &r in nonzero.iter() {
            let v = aj[r];
            let (base, seen) = (r * n, count[r]);
            idx[base + seen] = j;
            val[base + seen] = v;
            count[r] = seen + 1;
            if seen == 0 || idx[base + seen - 1] + 1 != j {
                run[r] = seen;
            }
            let (ids, vals) = (&idx[base..=base + seen], &val[base..=base + seen]);
            let f = w2[r] * v;
            let start = run[r];
            for (&i, &x) in ids[..start].iter().zip(&vals[..start]) {
                hj[i] += f * x;
            }
            for (hij, &x) in hj[ids[start]..=j].iter_mut().zip(&vals[start..]) {
                *hij += f * x;
            }
            gj -= w2b[r] * v;
        }
        hj[j] += 2.0 * eps;
        g[j] = gj;
        if !nonzero.is_empty() {
            // Column j of the upper triangle is final: it is row j of the lower one.
            for (col, &v) in done.chunks_exact_mut(n).zip(&hj[..j]) {
                col[j] = v;
            }
        }
    }
}

/// [`weighted_cost`] for any `W`: plain loops over `Aᵀ (W A)`.
fn general_weighted_cost(
    o: &TaskOutput,
    eps: f64,
    s: &mut CostScratch,
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
) {
    let (a, w) = (&o.a, &o.w);
    s.wa.gemm(1.0, w, a, 0.0);
    s.wb.gemv(1.0, w, &o.b, 0.0);
    for j in 0..a.ncols() {
        let wa_j = s.wa.column(j);
        for i in 0..=j {
            let v = 2.0 * a.column(i).dot(&wa_j);
            h[(i, j)] = v;
            h[(j, i)] = v;
        }
        h[(j, j)] += 2.0 * eps;
        g[j] = o.c[j] - 2.0 * a.column(j).dot(&s.wb);
    }
}

impl IHqp {
    /// A solver for `stack`, one back-end per level made by `factory`.
    ///
    /// The solver captures the stack's structure (levels, constraints, row counts): build a
    /// new solver after adding tasks or constraints to the stack.
    pub fn new(stack: AutoStack, eps: f64, factory: &BackendFactory) -> Result<Self, WbcError> {
        check_parameter("eps_regularisation", eps, true)?;
        let n = stack.x_size();
        let mut levels = Vec::with_capacity(stack.levels().len());
        let mut rows_above = 0;
        let mut max_rows = 0;
        for (i, task) in stack.levels().iter().enumerate() {
            let constraints = stack.level_constraints(i);
            let m = general_rows(&constraints) + rows_above.min(n);
            let rows = task.rows();
            let relaxable = relaxable_rows(&constraints);
            let relaxation =
                (!relaxable.is_empty()).then(|| Relaxation::new(n, m, relaxable, factory));
            levels.push(Level {
                backend: factory(n, m),
                problem: QpProblem::new(n, m),
                constraints,
                cost: CostScratch::new(rows, n),
                status: None,
                relaxation,
                relaxed: 0.0,
                elimination: EqualityElimination::new(n, m, BackendKind::ActiveSet),
                fallback: None,
                retry: None,
                kept: 0..0,
            });
            rows_above += rows;
            max_rows = max_rows.max(rows);
        }
        Ok(Self {
            stack,
            eps,
            levels,
            x: DVector::zeros(n),
            solved_levels: 0,
            on_failure: OnFailure::default(),
            degraded: None,
            kept: RowBasis::new(n, max_rows),
        })
    }

    /// What a failure of a level below the first does (default [`OnFailure::Degrade`]).
    pub fn set_on_failure(&mut self, policy: OnFailure) {
        self.on_failure = policy;
    }

    /// Give every level a second back-end, made by `factory`, that solves the level's QP
    /// whenever the first one does not return its optimum (e.g. Clarabel behind
    /// `active_set`: robust where the active-set method loses accuracy, 20-40x slower, and
    /// called only then). [`IHqp::fallbacks`] reports where it was used.
    pub fn set_fallback(&mut self, factory: &BackendFactory) {
        for level in &mut self.levels {
            level.fallback = Some(factory(level.problem.n(), level.problem.m()));
        }
    }

    /// Per level, whether the last solve's back-end failed it so that it was retried (see
    /// [`IHqp::retries`] for which retry gave the level's status).
    pub fn fallbacks(&self) -> Vec<bool> {
        self.levels.iter().map(|l| l.retry.is_some()).collect()
    }

    /// Per level, the last retry of the last solve, whose outcome is the level's status
    /// (`None`: none ran — the back-end solved the level, or nothing was left to try).
    pub fn retries(&self) -> Vec<Option<Retry>> {
        self.levels.iter().map(|l| l.retry).collect()
    }

    /// The failure policy in use.
    pub fn on_failure(&self) -> OnFailure {
        self.on_failure
    }

    /// The stack being solved.
    pub fn stack(&self) -> &AutoStack {
        &self.stack
    }

    /// Solve every level at the stack's current (updated) state.
    ///
    /// Levels are numbered from 0, the highest priority. On success returns `x`. If level
    /// `i` fails (infeasible constraints, iteration limit, numerical failure):
    /// * `i > 0` with [`OnFailure::Degrade`] (the default): returns the solution of levels
    ///   `0..i`, which meets every global constraint; [`IHqp::degraded_level`] is `Some(i)`
    ///   and [`IHqp::statuses`] gives the level's status (the levels below are not solved);
    /// * `i = 0`, or [`OnFailure::Raise`]: [`WbcError::SolverFailed`] names the level and
    ///   status; [`IHqp::last_solution`] then holds the solution of the levels above `i`
    ///   (for `i = 0`, the last successful solve's, or zeros before the first).
    ///
    /// A level found infeasible that has relaxable rows
    /// ([`Constraint::set_relaxable`](crate::constraints::Constraint::set_relaxable)) is
    /// solved again with those rows widened by the least amount that makes it feasible
    /// ([`crate::solvers::relaxation`]); it fails only if the other rows exclude each other.
    /// [`IHqp::relaxations`] reports the widening.
    pub fn solve(&mut self) -> Result<&DVector<f64>, WbcError> {
        self.solved_levels = 0;
        self.degraded = None;
        self.kept.clear();
        for l in &mut self.levels {
            l.status = None;
            l.relaxed = 0.0;
            l.retry = None;
        }
        for i in 0..self.levels.len() {
            self.fill_level(i);
            let level = &mut self.levels[i];
            let mut status = solve_level_with_fallback(level, &mut self.x)?;
            if status == QpStatus::Infeasible {
                if let Some(widened) = level
                    .relaxation
                    .as_mut()
                    .and_then(|r| r.relax(&mut level.problem))
                {
                    level.relaxed = widened;
                    status = solve_level_with_fallback(level, &mut self.x)?;
                }
            }
            level.status = Some(status);
            if status != QpStatus::Optimal {
                if i > 0 && self.on_failure == OnFailure::Degrade {
                    self.degraded = Some(i);
                    return Ok(&self.x);
                }
                return Err(WbcError::SolverFailed {
                    level: i,
                    status: format!("{status:?}"),
                });
            }
            self.solved_levels = i + 1;
            // Only the levels below need the kept row space.
            if i + 1 < self.levels.len() {
                self.absorb_rows(i);
            }
        }
        Ok(&self.x)
    }

    /// The solution of the levels solved by the last call to [`IHqp::solve`].
    pub fn last_solution(&self) -> &DVector<f64> {
        &self.x
    }

    /// The level whose failure the last solve degraded past ([`OnFailure::Degrade`]), if any.
    pub fn degraded_level(&self) -> Option<usize> {
        self.degraded
    }

    /// The QP that level `i` was last handed (`None` past the last level): what a failing
    /// level's back-end saw, to reproduce it with any back-end.
    pub fn level_problem(&self, i: usize) -> Option<&QpProblem> {
        self.levels.get(i).map(|l| &l.problem)
    }

    /// How many levels the last solve completed.
    pub fn solved_levels(&self) -> usize {
        self.solved_levels
    }

    /// Each level's status in the last solve (`None`: not reached).
    pub fn statuses(&self) -> Vec<Option<QpStatus>> {
        self.levels.iter().map(|l| l.status).collect()
    }

    /// Per level, how far the last solve widened its relaxable rows (the largest excess of a
    /// relaxed row over its own bounds at the widened bounds; 0 when no row was relaxed).
    pub fn relaxations(&self) -> Vec<f64> {
        self.levels.iter().map(|l| l.relaxed).collect()
    }

    /// Write level `i`'s QP from the stack's current rows and the solution above it.
    ///
    /// The constraints level `i − 1` was solved with (the first ones of level `i`'s list: the
    /// global ones, then the local ones level by level) are widened, where needed, to contain
    /// the solution above exactly: it meets them only to its back-end's tolerance, and kept
    /// rows at a singular configuration can turn a violation of 4e-14 (a bound of `q̈₃` at
    /// 2e-14) into 3e-8 elsewhere (the bound of `q̈₂`), making the level infeasible by a
    /// hair. Equalities (`l = u`) stay as they are.
    fn fill_level(&mut self, i: usize) {
        let eps = self.eps;
        let x_above = &self.x;
        let stack = &self.stack;
        let inherited = if i == 0 {
            0
        } else {
            self.levels[i - 1].constraints.len()
        };
        let level = &mut self.levels[i];
        let p = &mut level.problem;
        // Cost: ‖A x − b‖²_W + cᵀx + ε‖x‖² = ½ xᵀ(2AᵀWA + 2εI)x + (c − 2AᵀWb)ᵀx + const.
        stack.levels()[i].with_output(|o| {
            weighted_cost(o, eps, &mut level.cost, &mut p.h, &mut p.g);
        });
        p.lb.fill(f64::NEG_INFINITY);
        p.ub.fill(f64::INFINITY);
        let mut row = 0;
        let mut cones = 0;
        for (index, c) in level.constraints.iter().enumerate() {
            let widen = index < inherited;
            if let ConstraintNode::Leaf(k) = &*c.lock() {
                let o = k.output();
                // Second-order cones (exact friction cones), copied in place once allocated.
                for cone in &o.cones {
                    match p.cones.get_mut(cones) {
                        Some(slot) if slot.f.shape() == cone.f.shape() => {
                            slot.f.copy_from(&cone.f);
                            slot.f0.copy_from(&cone.f0);
                            slot.mu = cone.mu;
                        }
                        Some(slot) => *slot = cone.clone(),
                        None => p.cones.push(cone.clone()),
                    }
                    cones += 1;
                }
                match o.bound_offset {
                    Some(offset) => {
                        for (j, (&lo, &hi)) in o.l.iter().zip(o.u.iter()).enumerate() {
                            let (lo, hi) = if widen {
                                contain(lo, hi, x_above[offset + j])
                            } else {
                                (lo, hi)
                            };
                            p.lb[offset + j] = p.lb[offset + j].max(lo);
                            p.ub[offset + j] = p.ub[offset + j].min(hi);
                        }
                    }
                    None => {
                        let r = o.c.nrows();
                        copy_rows_into(&mut p.a, row, &o.c);
                        p.l.rows_mut(row, r).copy_from(&o.l);
                        p.u.rows_mut(row, r).copy_from(&o.u);
                        if widen {
                            for j in 0..r {
                                // element by element: a transposed row would be an allocated copy
                                let value: f64 =
                                    o.c.row(j)
                                        .iter()
                                        .zip(x_above.iter())
                                        .map(|(a, x)| a * x)
                                        .sum();
                                let (lo, hi) = contain(o.l[j], o.u[j], value);
                                p.l[row + j] = lo;
                                p.u[row + j] = hi;
                            }
                        }
                        row += r;
                    }
                }
            }
        }
        p.cones.truncate(cones);
        // The optimum of every level above, as orthonormal rows q_k: q_kᵀ x = q_kᵀ x*_{i-1}.
        level.kept = row..row + self.kept.rank();
        for k in 0..self.kept.rank() {
            let q = self.kept.basis().column(k);
            p.a.row_mut(row).tr_copy_from(&q);
            let value = q.dot(x_above);
            p.l[row] = value;
            p.u[row] = value;
            row += 1;
        }
        // Rows kept for directions the levels above did not use: inert.
        for r in row..p.m() {
            p.a.row_mut(r).fill(0.0);
            p.l[r] = f64::NEG_INFINITY;
            p.u[r] = f64::INFINITY;
        }
    }

    /// Add the rows of level `i` to the orthonormal basis of the kept row space.
    fn absorb_rows(&mut self, i: usize) {
        let kept = &mut self.kept;
        self.stack.levels()[i].with_output(|o| kept.absorb(o.a.nrows(), |r, j| o.a[(r, j)]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random stream in `[-1, 1)` (no extra dependency).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// The diagonal-`W` path against the general one on random sparse rows: dense rows, rows
    /// of one nonzero, all-zero columns and rows, zero weights.
    #[test]
    fn diagonal_cost_matches_general_cost() {
        let mut rng = Lcg(7);
        for case in 0..200 {
            let rows = case % 9;
            let n = 1 + case % 13;
            let mut o = TaskOutput::new(rows, n);
            let dead_column = case % n;
            for r in 0..rows {
                let density = rng.next().abs();
                for j in 0..n {
                    if j != dead_column && rng.next().abs() < density {
                        o.a[(r, j)] = rng.next();
                    }
                }
                o.b[r] = rng.next();
                o.w[(r, r)] = if case % 5 == r { 0.0 } else { 1.0 + rng.next() };
            }
            for j in 0..n {
                o.c[j] = rng.next();
            }
            let eps = 1e-3 * rng.next().abs();
            let mut s = CostScratch::new(rows, n);
            let (mut h, mut g) = (DMatrix::from_element(n, n, 9.0), DVector::zeros(n));
            let (mut h_ref, mut g_ref) = (DMatrix::zeros(n, n), DVector::zeros(n));
            // Twice, so that the second solve runs on the scratch and H of the first.
            for _ in 0..2 {
                diagonal_weighted_cost(&o, eps, &mut s, &mut h, &mut g);
            }
            general_weighted_cost(&o, eps, &mut s, &mut h_ref, &mut g_ref);
            assert_eq!(h, h.transpose(), "case {case}: H not exactly symmetric");
            let scale = 1.0 + h_ref.amax();
            assert!((&h - &h_ref).amax() <= 1e-14 * scale, "case {case}: H");
            assert!(
                (&g - &g_ref).amax() <= 1e-14 * (1.0 + g_ref.amax()),
                "case {case}: g"
            );
            assert_eq!(h[(dead_column, dead_column)], 2.0 * eps, "case {case}");
        }
    }
}
