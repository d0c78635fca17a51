//! Fixtures of the QP back-end tests: a seeded generator, problem generators, the qp_family
//! sequence ported from shared/bench/qp_family.py, and a KKT checker.

use nalgebra::{DMatrix, DVector};
use wbc::solvers::backend::{QpBackend, QpProblem, QpSolution, QpStatus};
use wbc::solvers::clarabel_backend::ClarabelBackend;

/// Clarabel as the reference: gap and feasibility 1e-14, else 1e-12, 1e-10, 1e-8 when the
/// tighter run stalls (Clarabel's `AlmostSolved` on some semidefinite problems).
pub fn clarabel_reference(p: &QpProblem) -> QpSolution {
    let mut last = None;
    for tol in [1e-14, 1e-12, 1e-10, 1e-8] {
        let mut c = ClarabelBackend::tight(p.n(), p.m(), tol);
        let s = c.solve(p).unwrap().clone();
        if s.status == QpStatus::Optimal || s.status == QpStatus::Infeasible {
            return s;
        }
        last = Some(s);
    }
    last.unwrap()
}

/// SplitMix64 with Box–Muller normals: small, seeded, reproducible.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    /// The generator in state `state` (no seed scrambling).
    pub fn from_state(state: u64) -> Self {
        Rng(state)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn mat(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.normal())
    }
    pub fn vec(&mut self, n: usize) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.normal())
    }
}

/// The qp_family problem generator (same construction as shared/bench/qp_family.py; the
/// random numbers come from [`Rng`], not numpy). Rows: `meq` equalities then `n` inequalities.
pub struct Family {
    pub n: usize,
    pub meq: usize,
    j: DMatrix<f64>,
    dj: DMatrix<f64>,
    xt: DVector<f64>,
    dx: DVector<f64>,
    aeq: DMatrix<f64>,
    da: DMatrix<f64>,
    x0: DVector<f64>,
    dx0: DVector<f64>,
    g: DMatrix<f64>,
    dg: DMatrix<f64>,
    slack: DVector<f64>,
}

impl Family {
    pub fn new(n: usize, seed: u64) -> Self {
        let mut r = Rng::new(seed + 1000 * n as u64);
        let (k, meq) = (n + n / 2, n / 2);
        Family {
            n,
            meq,
            j: r.mat(k, n),
            dj: r.mat(k, n),
            xt: 2.0 * r.vec(n),
            dx: r.vec(n),
            aeq: r.mat(meq, n),
            da: r.mat(meq, n),
            x0: DVector::from_fn(n, |_, _| r.range(-0.5, 0.5)),
            dx0: DVector::from_fn(n, |_, _| r.range(-1.0, 1.0)),
            g: r.mat(n, n),
            dg: r.mat(n, n),
            slack: DVector::from_fn(n, |_, _| r.range(0.1, 1.0)),
        }
    }

    /// Number of general rows (`meq + n`).
    pub fn m(&self) -> usize {
        self.meq + self.n
    }

    /// Write the problem at step `t` of `tt` into `p` (sizes `n`, `meq + n`).
    pub fn at(&self, t: usize, tt: usize, p: &mut QpProblem) {
        let ang = 2.0 * std::f64::consts::PI * t as f64 / tt as f64;
        let (s, c) = (ang.sin(), ang.cos());
        let n = self.n;
        let j = &self.j + 0.05 * s * &self.dj;
        p.h = j.transpose() * &j + 1e-3 * DMatrix::identity(n, n);
        p.g = -(&p.h * (&self.xt + 0.3 * c * &self.dx));
        let aeq = &self.aeq + 0.05 * s * &self.da;
        let x0 = &self.x0 + 0.05 * s * &self.dx0;
        let g = &self.g + 0.05 * s * &self.dg;
        let beq = &aeq * &x0;
        let h = &g * &x0 + &self.slack;
        for i in 0..self.meq {
            p.a.row_mut(i).copy_from(&aeq.row(i));
            p.l[i] = beq[i];
            p.u[i] = beq[i];
        }
        for i in 0..n {
            p.a.row_mut(self.meq + i).copy_from(&g.row(i));
            p.l[self.meq + i] = f64::NEG_INFINITY;
            p.u[self.meq + i] = h[i];
        }
        p.lb.fill(-1.0);
        p.ub.fill(1.0);
    }
}

/// KKT residuals of a solution, each relative to the problem's scale.
#[derive(Debug, Clone, Copy)]
pub struct Kkt {
    pub stationarity: f64,
    pub primal: f64,
    pub complementarity: f64,
    pub dual_sign: f64,
}

impl Kkt {
    pub fn max(&self) -> f64 {
        self.stationarity
            .max(self.primal)
            .max(self.complementarity)
            .max(self.dual_sign)
    }
}

/// Sign conditions and complementarity of one constraint `lo ≤ val ≤ hi` with multiplier `y`
/// (`y > 0` at the upper side): returns (primal violation, dual sign violation, complementarity).
fn one(val: f64, lo: f64, hi: f64, y: f64) -> (f64, f64, f64) {
    let prim = (val - hi).max(lo - val).max(0.0);
    let mut sign = 0.0_f64;
    let mut comp = 0.0_f64;
    if lo != hi {
        if y > 0.0 {
            if hi.is_finite() {
                comp = y * (hi - val).abs();
            } else {
                sign = y;
            }
        } else if y < 0.0 {
            if lo.is_finite() {
                comp = -y * (val - lo).abs();
            } else {
                sign = -y;
            }
        }
    }
    (prim, sign, comp)
}

/// KKT residuals of `(x, y, z)` for `p` in the crate's sign convention.
pub fn kkt(p: &QpProblem, s: &QpSolution) -> Kkt {
    let hs = 0.5 * (&p.h + p.h.transpose());
    let hx = &hs * &s.x;
    let aty = p.a.transpose() * &s.y;
    let r = &hx + &p.g + &aty + &s.z;
    let scale = 1.0_f64
        .max(hx.amax())
        .max(p.g.amax())
        .max(aty.amax())
        .max(s.z.amax());
    let ax = &p.a * &s.x;
    let (mut prim, mut sign, mut comp) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut acc = |val: f64, lo: f64, hi: f64, y: f64| {
        let (a, b, c) = one(val, lo, hi, y);
        let bscale = 1.0_f64
            .max(if lo.is_finite() { lo.abs() } else { 0.0 })
            .max(if hi.is_finite() { hi.abs() } else { 0.0 });
        prim = prim.max(a / bscale);
        sign = sign.max(b / scale);
        comp = comp.max(c / (scale * bscale));
    };
    for i in 0..p.m() {
        acc(ax[i], p.l[i], p.u[i], s.y[i]);
    }
    for i in 0..p.n() {
        acc(s.x[i], p.lb[i], p.ub[i], s.z[i]);
    }
    Kkt {
        stationarity: r.amax() / scale,
        primal: prim,
        complementarity: comp,
        dual_sign: sign,
    }
}

/// Objective value.
pub fn objective(p: &QpProblem, x: &DVector<f64>) -> f64 {
    0.5 * x.dot(&(&p.h * x)) + p.g.dot(x)
}

/// Clarabel's optimum made exact, for a strictly convex `p`: the equality-constrained QP on
/// the constraints active at `s` (equalities, and rows or bounds whose multiplier has the sign of
/// a side within `1e-6` of the point) solved by the null-space method, with least-squares
/// multipliers. An interior-point optimum is only accurate to about the square root of its
/// tolerance where the problem is degenerate; the polished point is exact up to the rounding
/// of that linear system. It is
/// returned only when it meets the KKT conditions to `1e-10`, so it certifies itself and does
/// not depend on the back-end under test.
pub fn polished(p: &QpProblem, s: &QpSolution) -> Option<QpSolution> {
    let (n, m) = (p.n(), p.m());
    let hs = 0.5 * (&p.h + p.h.transpose());
    let ax = &p.a * &s.x;
    let near = |val: f64, bound: f64| (val - bound).abs() <= 1e-6 * bound.abs().max(1.0);
    let side = |val: f64, lo: f64, hi: f64, y: f64| -> Option<f64> {
        if lo == hi {
            Some(lo)
        } else if y > 0.0 && hi.is_finite() && near(val, hi) {
            Some(hi)
        } else if y < 0.0 && lo.is_finite() && near(val, lo) {
            Some(lo)
        } else {
            None
        }
    };
    // Active constraints as rows c·x = b: general rows first, then unit rows of the bounds.
    let mut rows: Vec<(Option<usize>, usize, f64)> = Vec::new();
    for i in 0..m {
        if let Some(b) = side(ax[i], p.l[i], p.u[i], s.y[i]) {
            rows.push((Some(i), i, b));
        }
    }
    for j in 0..n {
        if let Some(b) = side(s.x[j], p.lb[j], p.ub[j], s.z[j]) {
            rows.push((None, j, b));
        }
    }
    let k = rows.len();
    let mut c = DMatrix::zeros(k, n);
    let mut b = DVector::zeros(k);
    for (r, &(row, j, v)) in rows.iter().enumerate() {
        match row {
            Some(i) => c.row_mut(r).copy_from(&p.a.row(i)),
            None => c[(r, j)] = 1.0,
        }
        b[r] = v;
    }
    let x = if k == 0 {
        hs.clone().cholesky()?.solve(&(-&p.g))
    } else {
        // x = x_p + N w with C x_p = b (minimum norm) and N a basis of C's null space, read
        // from the SVD of C padded with zero rows to n×n (so that V is complete).
        let mut padded = DMatrix::zeros(k.max(n), n);
        padded.rows_mut(0, k).copy_from(&c);
        let svd = padded.svd(true, true);
        let tol = 1e-10 * svd.singular_values.max().max(1.0);
        let mut b_padded = DVector::zeros(k.max(n));
        b_padded.rows_mut(0, k).copy_from(&b);
        let x_p = svd.solve(&b_padded, tol).ok()?;
        let v_t = svd.v_t.as_ref()?;
        let null: Vec<usize> = (0..n).filter(|&i| svd.singular_values[i] <= tol).collect();
        let basis = DMatrix::from_fn(n, null.len(), |r, col| v_t[(null[col], r)]);
        if basis.ncols() == 0 {
            x_p
        } else {
            let reduced = basis.transpose() * &hs * &basis;
            let rhs = -(basis.transpose() * (&hs * &x_p + &p.g));
            let w = reduced.cholesky()?.solve(&rhs);
            x_p + basis * w
        }
    };
    let mut out = s.clone();
    out.x = x;
    out.y.fill(0.0);
    out.z.fill(0.0);
    if k > 0 {
        // Multipliers: Cᵀ λ = -(H x + g) in least squares.
        let grad = -(&hs * &out.x + &p.g);
        let lambda = c.transpose().svd(true, true).solve(&grad, 1e-12).ok()?;
        for (r, &(row, j, _)) in rows.iter().enumerate() {
            match row {
                Some(i) => out.y[i] = lambda[r],
                None => out.z[j] = lambda[r],
            }
        }
    }
    (kkt(p, &out).max() <= 1e-10).then_some(out)
}
