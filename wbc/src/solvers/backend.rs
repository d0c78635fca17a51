//! The one interface every QP back-end implements.
//!
//! The problem is the one OpenSoT's back-ends solve:
//!
//! ```text
//! minimise   ½ xᵀ H x + gᵀ x
//! subject to l  ≤ A x ≤ u        (rows with l = u are equalities; ±inf allowed)
//!            lb ≤  x  ≤ ub
//!            ‖y₁..ₖ‖ ≤ μ·y₀, y = F x + f   (second-order cones; `clarabel` only)
//! ```
//!
//! Multipliers follow one sign convention for every back-end: the Lagrangian is
//! `½xᵀHx + gᵀx + yᵀ(Ax) + zᵀx` (plus the bound terms), so stationarity reads
//! `H x + g + Aᵀ y + z = 0`; `y_i > 0` means row `i` is at its upper bound, `y_i < 0` at its
//! lower bound, and likewise for `z` and the variable bounds.

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

pub use crate::problem::SecondOrderCone;

/// A dense QP of fixed sizes (`n` variables, `m` general rows), updated in place each step.
#[derive(Clone, Debug)]
pub struct QpProblem {
    /// Hessian, `n x n`, symmetric positive semidefinite.
    pub h: DMatrix<f64>,
    /// Linear term, length `n`.
    pub g: DVector<f64>,
    /// General constraint matrix, `m x n`.
    pub a: DMatrix<f64>,
    /// Lower bounds of the rows, length `m` (`-inf` for none).
    pub l: DVector<f64>,
    /// Upper bounds of the rows, length `m` (`+inf` for none).
    pub u: DVector<f64>,
    /// Lower bounds of the variables, length `n` (`-inf` for none).
    pub lb: DVector<f64>,
    /// Upper bounds of the variables, length `n` (`+inf` for none).
    pub ub: DVector<f64>,
    /// Second-order cone rows (only the `clarabel` back-end accepts them).
    pub cones: Vec<SecondOrderCone>,
}

impl QpProblem {
    /// A problem with zero cost, zero rows and no bounds, of the given sizes.
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            h: DMatrix::zeros(n, n),
            g: DVector::zeros(n),
            a: DMatrix::zeros(m, n),
            l: DVector::from_element(m, f64::NEG_INFINITY),
            u: DVector::from_element(m, f64::INFINITY),
            lb: DVector::from_element(n, f64::NEG_INFINITY),
            ub: DVector::from_element(n, f64::INFINITY),
            cones: Vec::new(),
        }
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.g.len()
    }

    /// Number of general rows.
    pub fn m(&self) -> usize {
        self.l.len()
    }

    /// Check sizes against a back-end set up for `n` variables and `m` rows, and the values:
    /// `H`, `g`, `A` and the cone data finite; `l, u, lb, ub` not NaN (±inf allowed, but a
    /// lower bound of `+inf` or an upper bound of `-inf` is rejected); `l ≤ u`, `lb ≤ ub`.
    pub fn validate(&self, n: usize, m: usize) -> Result<(), QpError> {
        check_shape("H", self.h.shape(), (n, n))?;
        check_shape("g", (self.g.len(), 1), (n, 1))?;
        check_shape("A", self.a.shape(), (m, n))?;
        check_shape("l", (self.l.len(), 1), (m, 1))?;
        check_shape("u", (self.u.len(), 1), (m, 1))?;
        check_shape("lb", (self.lb.len(), 1), (n, 1))?;
        check_shape("ub", (self.ub.len(), 1), (n, 1))?;
        check_finite("H", self.h.as_slice())?;
        check_finite("g", self.g.as_slice())?;
        check_finite("A", self.a.as_slice())?;
        check_limits("l/u", "l", "u", self.l.as_slice(), self.u.as_slice())?;
        check_limits("lb/ub", "lb", "ub", self.lb.as_slice(), self.ub.as_slice())?;
        for c in &self.cones {
            if c.f.ncols() != n || c.f.nrows() == 0 {
                return Err(QpError::Dimension {
                    name: "cone F",
                    got: format!("{}x{}", c.f.nrows(), c.f.ncols()),
                    expected: format!("(k+1)x{n} with k+1 >= 1"),
                });
            }
            check_shape("cone f", (c.f0.len(), 1), (c.f.nrows(), 1))?;
            check_finite("cone F", c.f.as_slice())?;
            check_finite("cone f", c.f0.as_slice())?;
            if !(c.mu.is_finite() && c.mu > 0.0) {
                return Err(QpError::NotFinite {
                    name: "cone mu (must be finite and > 0)",
                    index: 0,
                    value: c.mu,
                });
            }
        }
        Ok(())
    }
}

fn check_shape(
    name: &'static str,
    got: (usize, usize),
    expected: (usize, usize),
) -> Result<(), QpError> {
    if got == expected {
        return Ok(());
    }
    let fmt = |(r, c): (usize, usize)| {
        if c == 1 && name != "H" && name != "A" {
            format!("{r}")
        } else {
            format!("{r}x{c}")
        }
    };
    Err(QpError::Dimension {
        name,
        got: fmt(got),
        expected: fmt(expected),
    })
}

fn check_finite(name: &'static str, values: &[f64]) -> Result<(), QpError> {
    // Fast path without early exit, so that it vectorises: a sum is finite only if every term
    // is (an inf or NaN term makes it inf or NaN); eight partial sums avoid one long
    // dependency chain. A non-finite sum (a NaN, an inf, or an overflow of finite terms)
    // takes the slow scan below, which finds the index.
    const LANES: usize = 8;
    let mut acc = [0.0_f64; LANES];
    let chunks = values.chunks_exact(LANES);
    let tail: f64 = chunks.remainder().iter().sum();
    for c in chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v;
        }
    }
    if (acc.iter().sum::<f64>() + tail).is_finite() {
        return Ok(());
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(QpError::NotFinite {
            name,
            index,
            value: values[index],
        }),
    }
}

fn check_limits(
    pair: &'static str,
    lo_name: &'static str,
    hi_name: &'static str,
    lo: &[f64],
    hi: &[f64],
) -> Result<(), QpError> {
    for (index, (&l, &u)) in lo.iter().zip(hi).enumerate() {
        if l.is_nan() || l == f64::INFINITY {
            return Err(QpError::NotFinite {
                name: lo_name,
                index,
                value: l,
            });
        }
        if u.is_nan() || u == f64::NEG_INFINITY {
            return Err(QpError::NotFinite {
                name: hi_name,
                index,
                value: u,
            });
        }
        if l > u {
            return Err(QpError::InvertedBounds {
                name: pair,
                index,
                lower: l,
                upper: u,
            });
        }
    }
    Ok(())
}

/// How a solve ended. A non-`Optimal` status never comes with an `x` presented as a solution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// KKT conditions hold to the back-end's tolerance.
    Optimal,
    /// The constraints admit no point.
    Infeasible,
    /// The iteration cap was reached first.
    IterationLimit,
    /// The back-end failed numerically (e.g. a factorisation broke down).
    NumericalFailure,
}

/// Which side of a two-sided constraint is active.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActiveSide {
    /// At the lower bound.
    Lower,
    /// At the upper bound.
    Upper,
    /// An equality (`l = u`).
    Equality,
}

/// The result of one solve.
#[derive(Clone, Debug)]
pub struct QpSolution {
    /// The solution (meaningful only when `status == Optimal`).
    pub x: DVector<f64>,
    /// How the solve ended.
    pub status: QpStatus,
    /// Iterations taken (active-set changes, or interior-point iterations).
    pub iterations: usize,
    /// Multipliers of the general rows, length `m` (sign convention: module docs).
    pub y: DVector<f64>,
    /// Multipliers of the variable bounds, length `n`.
    pub z: DVector<f64>,
    /// Active general rows at the solution.
    pub active_rows: Vec<(usize, ActiveSide)>,
    /// Active variable bounds at the solution.
    pub active_bounds: Vec<(usize, ActiveSide)>,
}

impl QpSolution {
    /// An empty solution of the given sizes (status `NumericalFailure` until a solve).
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            x: DVector::zeros(n),
            status: QpStatus::NumericalFailure,
            iterations: 0,
            y: DVector::zeros(m),
            z: DVector::zeros(n),
            active_rows: Vec::with_capacity(m),
            active_bounds: Vec::with_capacity(n),
        }
    }
}

/// Bad input to a back-end: always reported, never turned into a wrong answer.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum QpError {
    /// A matrix or vector has the wrong size.
    #[error("{name} has size {got}, expected {expected}")]
    Dimension {
        /// Which argument.
        name: &'static str,
        /// Its size.
        got: String,
        /// The size the back-end was set up for.
        expected: String,
    },
    /// NaN or inf where only finite numbers are allowed.
    #[error("{name}[{index}] is not finite ({value})")]
    NotFinite {
        /// Which argument.
        name: &'static str,
        /// Flat index of the first bad entry.
        index: usize,
        /// The bad value.
        value: f64,
    },
    /// A lower bound above its upper bound.
    #[error("{name}: lower bound {lower} > upper bound {upper} at index {index}")]
    InvertedBounds {
        /// Which pair (`"l/u"` or `"lb/ub"`).
        name: &'static str,
        /// Index of the first inverted pair.
        index: usize,
        /// The lower bound.
        lower: f64,
        /// The upper bound.
        upper: f64,
    },
    /// The back-end cannot handle this kind of constraint.
    #[error("the {backend} back-end does not support {what}")]
    Unsupported {
        /// Back-end name.
        backend: &'static str,
        /// What was asked for.
        what: &'static str,
    },
    /// An invalid setting.
    #[error("invalid setting: {0}")]
    Setting(String),
}

/// A QP back-end: set up once with the sizes, then solve updated problems of those sizes.
///
/// Implementations keep whatever they learnt from the previous solve (active set,
/// factorisations) to warm-start the next one. Back-ends are `Send + Sync` so that a solver
/// holding one can be moved to, and shared with, other threads (the Python bindings release
/// the GIL while they solve).
pub trait QpBackend: Send + Sync {
    /// Back-end name (`"active_set"`, `"clarabel"`).
    fn name(&self) -> &'static str;
    /// Solve `problem`; `Err` only for invalid input, any solver outcome is in the status.
    fn solve(&mut self, problem: &QpProblem) -> Result<&QpSolution, QpError>;
    /// Forget the warm start: the next solve starts cold.
    fn reset(&mut self);
}

/// The back-ends this crate provides.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BackendKind {
    /// The dense dual active-set solver (default, hot path).
    #[default]
    ActiveSet,
    /// The Clarabel interior-point solver (robust, second-order cones, the test reference).
    Clarabel,
}

impl BackendKind {
    /// Every kind, in the order of [`BackendKind::NAMES`].
    pub const ALL: [BackendKind; 2] = [BackendKind::ActiveSet, BackendKind::Clarabel];
    /// The names accepted by [`BackendKind::from_name`].
    pub const NAMES: [&'static str; 2] = ["active_set", "clarabel"];

    /// The back-end's name (as returned by [`QpBackend::name`]).
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::ActiveSet => "active_set",
            BackendKind::Clarabel => "clarabel",
        }
    }

    /// Parse a name; an unknown one is a [`QpError::Setting`] listing the known names.
    pub fn from_name(name: &str) -> Result<Self, QpError> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                QpError::Setting(format!(
                    "unknown QP back-end {name:?}; known back-ends: {}",
                    Self::NAMES.join(", ")
                ))
            })
    }
}

/// A back-end of the given kind, with default settings, for `n` variables and `m` rows.
pub fn create_backend(kind: BackendKind, n: usize, m: usize) -> Box<dyn QpBackend> {
    match kind {
        BackendKind::ActiveSet => Box::new(super::active_set::ActiveSet::new(n, m)),
        BackendKind::Clarabel => Box::new(super::clarabel_backend::ClarabelBackend::new(n, m)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The summing fast path: finite values whose sum overflows are still finite, and a
    /// non-finite entry is found wherever it is (in the lanes or the tail).
    #[test]
    fn check_finite_sees_overflow_and_every_position() {
        assert_eq!(check_finite("H", &[f64::MAX; 11]), Ok(()));
        assert_eq!(check_finite("H", &[]), Ok(()));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for index in 0..11 {
                let mut values = [1.0; 11];
                values[index] = bad;
                match check_finite("H", &values) {
                    Err(QpError::NotFinite { index: i, .. }) => assert_eq!(i, index),
                    other => panic!("{bad} at {index}: {other:?}"),
                }
            }
        }
    }
}
