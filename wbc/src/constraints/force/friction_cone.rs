//! Coulomb friction cone of a contact force: `‖f − (n·f) n‖ ≤ μ n·f`.

use std::f64::consts::PI;

use nalgebra::{Unit, Vector3};

use super::{force_kind, tangents, unit_normal};
use crate::checks::check_parameter;
use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::problem::SecondOrderCone;

/// How the cone is imposed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConeApproximation {
    /// The pyramid of `faces` (≥ 3) planes inscribed in the cone: rows for any back-end.
    Pyramid {
        /// Number of faces.
        faces: usize,
    },
    /// The exact second-order cone (only the `clarabel` back-end accepts it).
    Exact,
}

/// The friction cone of the force part `f` (first three entries) of a contact variable `y`
/// (a force or a wrench, world axes) about the unit contact normal `n` (world axes).
///
/// - [`ConeApproximation::Pyramid`] with `k` faces: the `k` rows
///   `(dⱼ − μ cos(π/k) n)·f ≤ 0`, `dⱼ = cos(2πj/k) t₁ + sin(2πj/k) t₂`, which describe the
///   regular `k`-gon inscribed in the circle `‖f_t‖ = μ f_n`: every force they admit is inside
///   the exact cone (and `f_n ≥ 0` follows).
/// - [`ConeApproximation::Exact`]: no rows and the cone `‖(t₁·f, t₂·f)‖ ≤ μ n·f`.
pub struct FrictionCone {
    dim: usize,
    mu: f64,
    normal: Unit<Vector3<f64>>,
    approximation: ConeApproximation,
}

impl FrictionCone {
    /// The cone on a variable of `dim` entries (3 or 6) with friction coefficient `mu` (> 0)
    /// about `normal` (non-zero, normalised here).
    pub fn new(
        dim: usize,
        mu: f64,
        normal: &Vector3<f64>,
        approximation: ConeApproximation,
    ) -> Result<Self, WbcError> {
        force_kind("FrictionCone", dim)?;
        check_parameter("FrictionCone friction coefficient mu", mu, false)?;
        if let ConeApproximation::Pyramid { faces } = approximation {
            if faces < 3 {
                return Err(WbcError::InvalidParameter {
                    what: "FrictionCone number of pyramid faces".into(),
                    value: faces as f64,
                    requirement: "at least 3",
                });
            }
        }
        Ok(Self {
            dim,
            mu,
            normal: unit_normal("FrictionCone normal", normal)?,
            approximation,
        })
    }

    /// Set the friction coefficient (> 0).
    pub fn set_mu(&mut self, mu: f64) -> Result<(), WbcError> {
        check_parameter("FrictionCone friction coefficient mu", mu, false)?;
        self.mu = mu;
        Ok(())
    }

    /// Set the contact normal (world axes, non-zero; normalised here).
    pub fn set_normal(&mut self, normal: &Vector3<f64>) -> Result<(), WbcError> {
        self.normal = unit_normal("FrictionCone normal", normal)?;
        Ok(())
    }

    /// The friction coefficient.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// The unit normal.
    pub fn normal(&self) -> &Unit<Vector3<f64>> {
        &self.normal
    }

    /// Pyramid or exact cone.
    pub fn approximation(&self) -> ConeApproximation {
        self.approximation
    }
}

impl ConstraintKernel for FrictionCone {
    fn kind(&self) -> &'static str {
        "FrictionCone"
    }

    fn rows(&self) -> usize {
        match self.approximation {
            ConeApproximation::Pyramid { faces } => faces,
            ConeApproximation::Exact => 0,
        }
    }

    fn variable_size(&self) -> usize {
        self.dim
    }

    fn compute(
        &mut self,
        _model: &Model,
        _data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        let ConeApproximation::Pyramid { faces } = self.approximation else {
            return Ok(());
        };
        let (t1, t2) = tangents(&self.normal);
        let inner = self.mu * (PI / faces as f64).cos();
        rows.c.fill(0.0);
        for j in 0..faces {
            let angle = 2.0 * PI * j as f64 / faces as f64;
            let d = t1 * angle.cos() + t2 * angle.sin() - self.normal.as_ref() * inner;
            for k in 0..3 {
                rows.c[(j, k)] = d[k];
            }
            rows.l[j] = f64::NEG_INFINITY;
            rows.u[j] = 0.0;
        }
        Ok(())
    }

    fn cone_dims(&self) -> Vec<usize> {
        match self.approximation {
            ConeApproximation::Pyramid { .. } => Vec::new(),
            ConeApproximation::Exact => vec![3],
        }
    }

    fn compute_cones(
        &mut self,
        _model: &Model,
        _data: &mut Data,
        cones: &mut [SecondOrderCone],
    ) -> Result<(), WbcError> {
        let (t1, t2) = tangents(&self.normal);
        for cone in cones.iter_mut() {
            cone.f.fill(0.0);
            for (r, axis) in [self.normal.into_inner(), t1, t2].iter().enumerate() {
                for k in 0..3 {
                    cone.f[(r, k)] = axis[k];
                }
            }
            cone.f0.fill(0.0);
            cone.mu = self.mu;
        }
        Ok(())
    }
}
