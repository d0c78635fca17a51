//! The PD gains of the acceleration-level tasks.

use nalgebra::DMatrix;

use crate::checks::{check_finite, check_parameter, check_vector};
use crate::error::WbcError;
use crate::matrix::is_diagonal;

/// Default stiffness `Kp` of the acceleration tasks (`s⁻²`): a natural frequency of 10 rad/s.
pub const DEFAULT_KP: f64 = 100.0;

/// Stiffness `Kp` and damping `Kd` of a task of `dim` rows: its feedback is
/// `Kd (ṡ_ref − ṡ) + λ Kp (s_ref − s)` (`λ` the task's `lambda`, 1 by default, scales the
/// stiffness as in OpenSoT).
///
/// Both are symmetric positive semidefinite `dim x dim` matrices, set as a scalar (`k I`), a
/// diagonal or a full matrix. Until `Kd` is set explicitly it follows `Kp` as
/// `Kd = 2 √Kp` (the matrix square root; `2 √kp` per entry of a diagonal `Kp`), which makes
/// every error mode critically damped for `λ = 1`: `ë + Kd ė + Kp e = 0` with no overshoot.
/// [`Gains::set_critical_damping`] makes `Kd` follow `Kp` again.
#[derive(Clone, Debug, PartialEq)]
pub struct Gains {
    kp: DMatrix<f64>,
    kd: DMatrix<f64>,
    kd_follows_kp: bool,
    /// Both `Kp` and `Kd` are diagonal (the usual case): the feedback is one product per row.
    diagonal: bool,
}

impl Gains {
    /// `Kp = kp I`, `Kd = 2 √kp I` on `dim` rows. Errors unless `kp` is finite and `≥ 0`.
    pub fn new(dim: usize, kp: f64) -> Result<Self, WbcError> {
        let mut gains = Self {
            kp: DMatrix::zeros(dim, dim),
            kd: DMatrix::zeros(dim, dim),
            kd_follows_kp: true,
            diagonal: true,
        };
        gains.set_kp(kp)?;
        Ok(gains)
    }

    /// Number of rows.
    pub fn dim(&self) -> usize {
        self.kp.nrows()
    }

    /// The stiffness `Kp`.
    pub fn kp(&self) -> &DMatrix<f64> {
        &self.kp
    }

    /// The damping `Kd`.
    pub fn kd(&self) -> &DMatrix<f64> {
        &self.kd
    }

    /// Whether `Kd` follows `Kp` as `2 √Kp`.
    pub fn is_critically_damped(&self) -> bool {
        self.kd_follows_kp
    }

    /// `Kp = kp I` (finite, `≥ 0`).
    pub fn set_kp(&mut self, kp: f64) -> Result<(), WbcError> {
        let m = self.scalar("Kp", kp)?;
        self.set_kp_matrix(&m)
    }

    /// `Kp = diag(kp)` (`dim` finite entries `≥ 0`).
    pub fn set_kp_diagonal(&mut self, kp: &[f64]) -> Result<(), WbcError> {
        let m = self.diagonal("Kp", kp)?;
        self.set_kp_matrix(&m)
    }

    /// `Kp` as a full matrix (`dim x dim`, finite, symmetric positive semidefinite).
    pub fn set_kp_matrix(&mut self, kp: &DMatrix<f64>) -> Result<(), WbcError> {
        let sqrt = self.check_psd("Kp", kp)?;
        self.kp.copy_from(kp);
        if self.kd_follows_kp {
            self.kd.copy_from(&(sqrt * 2.0));
        }
        self.note_whether_diagonal();
        Ok(())
    }

    /// `Kd = kd I` (finite, `≥ 0`); `Kd` no longer follows `Kp`.
    pub fn set_kd(&mut self, kd: f64) -> Result<(), WbcError> {
        let m = self.scalar("Kd", kd)?;
        self.set_kd_matrix(&m)
    }

    /// `Kd = diag(kd)` (`dim` finite entries `≥ 0`); `Kd` no longer follows `Kp`.
    pub fn set_kd_diagonal(&mut self, kd: &[f64]) -> Result<(), WbcError> {
        let m = self.diagonal("Kd", kd)?;
        self.set_kd_matrix(&m)
    }

    /// `Kd` as a full matrix (`dim x dim`, finite, symmetric positive semidefinite); `Kd` no
    /// longer follows `Kp`.
    pub fn set_kd_matrix(&mut self, kd: &DMatrix<f64>) -> Result<(), WbcError> {
        self.check_psd("Kd", kd)?;
        self.kd.copy_from(kd);
        self.kd_follows_kp = false;
        self.note_whether_diagonal();
        Ok(())
    }

    /// `Kd = 2 √Kp` now and whenever `Kp` changes.
    pub fn set_critical_damping(&mut self) {
        self.kd_follows_kp = true;
        let kp = self.kp.clone();
        // Kp was checked when it was set: its square root exists.
        if let Ok(sqrt) = self.check_psd("Kp", &kp) {
            self.kd = sqrt * 2.0;
        }
        self.note_whether_diagonal();
    }

    /// Record whether both gains are diagonal (after either changed).
    fn note_whether_diagonal(&mut self) {
        self.diagonal = is_diagonal(&self.kp) && is_diagonal(&self.kd);
    }

    /// `out += λ Kp e + Kd ė` (`e`, `ė`, `out` of length `dim`); no allocation.
    pub fn add_feedback(&self, lambda: f64, e: &[f64], e_dot: &[f64], out: &mut [f64]) {
        let n = self.dim();
        if self.diagonal {
            // The row's only non-zero terms: the same sum as below without its zeros.
            for (i, o) in out.iter_mut().enumerate().take(n) {
                *o += lambda * self.kp[(i, i)] * e[i] + self.kd[(i, i)] * e_dot[i];
            }
            return;
        }
        for (i, o) in out.iter_mut().enumerate().take(n) {
            let mut acc = 0.0;
            for j in 0..n {
                acc += lambda * self.kp[(i, j)] * e[j] + self.kd[(i, j)] * e_dot[j];
            }
            *o += acc;
        }
    }

    fn scalar(&self, what: &str, k: f64) -> Result<DMatrix<f64>, WbcError> {
        check_parameter(what, k, true)?;
        Ok(DMatrix::from_diagonal_element(self.dim(), self.dim(), k))
    }

    fn diagonal(&self, what: &str, k: &[f64]) -> Result<DMatrix<f64>, WbcError> {
        check_vector(&format!("{what} diagonal"), k, self.dim())?;
        if let Some(i) = k.iter().position(|&x| x < 0.0) {
            return Err(WbcError::InvalidParameter {
                what: format!("{what} diagonal entry {i}"),
                value: k[i],
                requirement: ">= 0",
            });
        }
        Ok(DMatrix::from_diagonal(
            &nalgebra::DVector::from_column_slice(k),
        ))
    }

    /// Check shape, finiteness, symmetry and positive semidefiniteness; return `√k`.
    fn check_psd(&self, what: &str, k: &DMatrix<f64>) -> Result<DMatrix<f64>, WbcError> {
        let n = self.dim();
        if k.shape() != (n, n) {
            return Err(WbcError::Dimension {
                what: what.into(),
                got: format!("{}x{}", k.nrows(), k.ncols()),
                expected: format!("{n}x{n}"),
            });
        }
        check_finite(what, k.as_slice())?;
        let scale = k.amax().max(1.0);
        let asym = (k - k.transpose()).amax();
        if asym > 1e-12 * scale {
            return Err(WbcError::InvalidMatrix {
                what: what.into(),
                requirement: format!("symmetric (max |K - Kᵀ| = {asym:e})"),
            });
        }
        if is_diagonal(k) {
            if let Some(i) = (0..n).find(|&i| k[(i, i)] < 0.0) {
                return Err(WbcError::InvalidMatrix {
                    what: what.into(),
                    requirement: format!(
                        "positive semidefinite (diagonal entry {i} is {})",
                        k[(i, i)]
                    ),
                });
            }
            return Ok(DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    k[(i, i)].sqrt()
                } else {
                    0.0
                }
            }));
        }
        let eig = k.clone().symmetric_eigen();
        let min = eig.eigenvalues.min();
        if min < -1e-12 * scale {
            return Err(WbcError::InvalidMatrix {
                what: what.into(),
                requirement: format!("positive semidefinite (smallest eigenvalue {min:e})"),
            });
        }
        let roots = eig.eigenvalues.map(|l| l.max(0.0).sqrt());
        let v = &eig.eigenvectors;
        Ok(v * DMatrix::from_diagonal(&roots) * v.transpose())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    /// `λ Kp e + Kd ė` as a matrix expression.
    fn expected(g: &Gains, lambda: f64, e: &[f64], e_dot: &[f64]) -> DVector<f64> {
        let (e, e_dot) = (
            DVector::from_column_slice(e),
            DVector::from_column_slice(e_dot),
        );
        g.kp() * e * lambda + g.kd() * e_dot
    }

    #[test]
    fn feedback_follows_the_gains_diagonal_or_full() {
        let (e, e_dot) = ([0.3, -1.2, 2.0], [-0.7, 0.4, 1.1]);
        let mut g = Gains::new(3, 4.0).unwrap();
        let full = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, 0.0, 0.5, 3.0, 0.2, 0.0, 0.2, 1.0]);
        let steps: [&dyn Fn(&mut Gains); 5] = [
            &|_| {},
            &|g| g.set_kp_matrix(&full).unwrap(),
            &|g| g.set_kp_diagonal(&[1.0, 2.0, 9.0]).unwrap(),
            &|g| g.set_kd_matrix(&full).unwrap(),
            &|g| g.set_critical_damping(),
        ];
        for step in steps {
            step(&mut g);
            let mut out = [1.0, 2.0, 3.0];
            g.add_feedback(0.5, &e, &e_dot, &mut out);
            let want = expected(&g, 0.5, &e, &e_dot) + DVector::from_column_slice(&[1.0, 2.0, 3.0]);
            assert!((DVector::from_column_slice(&out) - want).amax() < 1e-14);
        }
    }
}
