//! An orthonormal basis of the space spanned by rows added over time: Gram–Schmidt with
//! pivoting and re-orthogonalisation. iHQP keeps the optimum of the levels above through it
//! ([`crate::solvers::ihqp`]); the equality elimination ([`crate::solvers::elimination`])
//! parametrises the null space of a problem's equalities with its completion.

use nalgebra::DMatrix;

use crate::matrix::{axpy_slice, dot};

/// A row adds a direction when its remainder exceeds this fraction of its norm.
pub const DEPENDENCY_TOL: f64 = 1e-9;

/// Orthonormal directions `q_0..q_rank` (columns of [`RowBasis::basis`]) spanning the rows
/// absorbed so far, to within [`DEPENDENCY_TOL`] of each row's norm.
#[derive(Clone, Debug)]
pub struct RowBasis {
    basis: DMatrix<f64>,
    rank: usize,
    /// Scratch: the rows being absorbed (row-major) and their norms.
    pending: Vec<f64>,
    norms: Vec<f64>,
}

impl RowBasis {
    /// An empty basis of `R^n`, with scratch for `rows` rows per [`RowBasis::absorb`]
    /// (grown on demand).
    pub fn new(n: usize, rows: usize) -> Self {
        Self {
            basis: DMatrix::zeros(n, n),
            rank: 0,
            pending: vec![0.0; rows * n],
            norms: vec![0.0; rows],
        }
    }

    /// Forget every direction.
    pub fn clear(&mut self) {
        self.rank = 0;
    }

    /// How many directions the basis holds.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// The directions as columns: `0..rank` span the absorbed rows; after
    /// [`RowBasis::complete`], `rank..n` span their orthogonal complement.
    pub fn basis(&self) -> &DMatrix<f64> {
        &self.basis
    }

    /// Add the `rows` rows `row(r, j)` (entry `j` of row `r`).
    ///
    /// The rows are first cleared of the directions the basis already holds (twice: the
    /// second pass removes what round-off left), then the row with the largest remainder
    /// relative to its own norm becomes the next direction, and every other row loses its
    /// component along it. Taken in their stored order instead, a row nearly in the span of
    /// the rows before it (a remainder of 1e-7 of its norm: the G1's CoM and contact rows)
    /// would define a direction from its small remainder, accurate only to round-off over
    /// 1e-7; an iHQP level below then failed its final check by 1.3e-9 on a dynamics row
    /// where a well-conditioned basis solves.
    pub fn absorb(&mut self, rows: usize, row: impl Fn(usize, usize) -> f64) {
        let n = self.basis.nrows();
        if self.norms.len() < rows {
            self.norms.resize(rows, 0.0);
            self.pending.resize(rows * n, 0.0);
        }
        for r in 0..rows {
            let v = &mut self.pending[r * n..(r + 1) * n];
            for (j, vj) in v.iter_mut().enumerate() {
                *vj = row(r, j);
            }
            self.norms[r] = dot(v, v).sqrt();
            for _ in 0..2 {
                remove_components(&self.basis, self.rank, v);
            }
        }
        let pending = &mut self.pending[..rows * n];
        let norms = &mut self.norms[..rows];
        while self.rank < n {
            let Some(r) = best_remainder(pending, norms, n) else {
                return;
            };
            norms[r] = 0.0;
            let (head, tail) = pending.split_at_mut(r * n);
            let (v, tail) = tail.split_at_mut(n);
            // Re-orthogonalised once more: the deflations by this call's earlier directions
            // leave round-off along them.
            remove_components(&self.basis, self.rank, v);
            let rest = dot(v, v).sqrt();
            let mut q = self.basis.column_mut(self.rank);
            for (qj, vj) in q.iter_mut().zip(v.iter()) {
                *qj = vj / rest;
            }
            self.rank += 1;
            let q = self.basis.column(self.rank - 1);
            for other in head.chunks_exact_mut(n).chain(tail.chunks_exact_mut(n)) {
                let c = dot(q.as_slice(), other);
                axpy_slice(-c, q.as_slice(), other);
            }
        }
    }

    /// Extend the basis to all of `R^n` with the coordinate directions, most orthogonal
    /// first, so that columns `rank..n` (the rank before the call) become an orthonormal basis
    /// of the complement. Returns that rank.
    pub fn complete(&mut self) -> usize {
        let rank = self.rank;
        let n = self.basis.nrows();
        self.absorb(n, |r, j| if r == j { 1.0 } else { 0.0 });
        rank
    }
}

/// `v -= Σ_k (q_kᵀ v) q_k` over the first `rank` columns of `basis`.
fn remove_components(basis: &DMatrix<f64>, rank: usize, v: &mut [f64]) {
    for k in 0..rank {
        let q = basis.column(k);
        let c = dot(q.as_slice(), v);
        axpy_slice(-c, q.as_slice(), v);
    }
}

/// The pending row with the largest remainder relative to its norm (`norms[r] = 0`: done
/// or zero), if that ratio exceeds [`DEPENDENCY_TOL`].
fn best_remainder(pending: &[f64], norms: &[f64], n: usize) -> Option<usize> {
    let mut best = None;
    let mut best_ratio = DEPENDENCY_TOL;
    for (r, (v, &norm)) in pending.chunks_exact(n).zip(norms).enumerate() {
        if norm > 0.0 {
            let rest = dot(v, v).sqrt();
            if rest > best_ratio * norm {
                best_ratio = rest / norm;
                best = Some(r);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn completion_is_orthonormal_and_orthogonal_to_the_rows() {
        let rows = DMatrix::from_row_slice(
            3,
            4,
            &[1.0, 2.0, 0.0, 1.0, 2.0, 4.0, 0.0, 2.0, 0.0, 1.0, 1.0, 0.0],
        );
        let mut b = RowBasis::new(4, 3);
        b.absorb(3, |r, j| rows[(r, j)]);
        assert_eq!(b.rank(), 2, "the second row doubles the first");
        assert_eq!(b.complete(), 2);
        let q = b.basis();
        let gram = q.transpose() * q;
        assert!((gram - DMatrix::<f64>::identity(4, 4)).amax() < 1e-14);
        let leak = &rows * q.columns(2, 2);
        assert!(leak.amax() < 1e-14, "complement not orthogonal: {leak}");
    }
}
