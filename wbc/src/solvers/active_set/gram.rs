//! The LDLᵀ factorisation of the working set's Gram matrix `G = M_W M_Wᵀ`, kept up to date
//! when one constraint enters (a bordered update, O(q·n)) or leaves (a rank-one update of the
//! trailing block, O(q²)) — the recursive updates of Arnström, Bemporad and Axehill (2022).

use nalgebra::DMatrix;

use crate::matrix::{axpy_slice, dot};

/// `G = L D Lᵀ` with unit lower `L` (strict lower triangle of `ld`) and `D` on its diagonal.
#[derive(Clone, Debug)]
pub struct GramLdl {
    ld: DMatrix<f64>,
    q: usize,
    /// Scratch for the rank-one update.
    w: Vec<f64>,
}

impl GramLdl {
    /// An empty factorisation with room for `cap` rows.
    pub fn new(cap: usize) -> Self {
        Self {
            ld: DMatrix::zeros(cap, cap),
            q: 0,
            w: vec![0.0; cap],
        }
    }

    /// Forget every row.
    pub fn clear(&mut self) {
        self.q = 0;
    }

    /// Eliminate a candidate row against the current rows, without changing the
    /// factorisation: `c[..q]` holds its Gram entries with the current rows on entry and
    /// `r = D⁻¹ L⁻¹ c` (its row of `L`) on return; `nn` is its squared norm. Returns the pivot
    /// `nn − rᵀ D r`, the squared distance of the row from the span of the current rows (NaN
    /// when the data are not finite). The caller decides whether the row is independent and,
    /// if so, appends it with [`GramLdl::push`]; otherwise `solve_unit_upper(r)` gives its
    /// coefficients on the current rows.
    pub fn eliminate(&self, c: &mut [f64], nn: f64) -> f64 {
        let q = self.q;
        // Forward solve with the unit lower factor, then scale by D⁻¹, accumulating the pivot.
        let mut pivot = nn;
        for j in 0..q {
            let yj = c[j];
            let col = self.ld.column(j);
            let col = col.as_slice();
            axpy_slice(-yj, &col[j + 1..q], &mut c[j + 1..q]);
            let rj = yj / col[j];
            pivot -= yj * rj;
            c[j] = rj;
        }
        pivot
    }

    /// Append the row eliminated by [`GramLdl::eliminate`] (`r` its result, `pivot > 0`).
    pub fn push(&mut self, r: &[f64], pivot: f64) {
        let q = self.q;
        debug_assert!(pivot > 0.0 && r.len() >= q);
        for (j, &rj) in r.iter().enumerate().take(q) {
            self.ld[(q, j)] = rj;
        }
        self.ld[(q, q)] = pivot;
        self.q += 1;
    }

    /// Solve `G x = b` in place (first `q` entries of `b`).
    pub fn solve(&self, b: &mut [f64]) {
        let q = self.q;
        self.solve_unit_lower(b);
        for (j, bj) in b.iter_mut().enumerate().take(q) {
            *bj /= self.ld[(j, j)];
        }
        self.solve_unit_upper(b);
    }

    /// `b ← L⁻¹ b` with the unit lower factor.
    fn solve_unit_lower(&self, b: &mut [f64]) {
        let q = self.q;
        for j in 0..q {
            let bj = b[j];
            if bj != 0.0 {
                let col = self.ld.column(j);
                axpy_slice(-bj, &col.as_slice()[j + 1..q], &mut b[j + 1..q]);
            }
        }
    }

    /// `b ← L⁻ᵀ b` with the unit lower factor.
    pub fn solve_unit_upper(&self, b: &mut [f64]) {
        let q = self.q;
        for j in (0..q).rev() {
            let col = self.ld.column(j);
            b[j] -= dot(&col.as_slice()[j + 1..q], &b[j + 1..q]);
        }
    }

    /// Delete row and column `k`: the trailing block absorbs `d_k l_k l_kᵀ` by a rank-one
    /// update (always positive, hence stable), then the later rows move up by one.
    pub fn remove(&mut self, k: usize) {
        let q = self.q;
        debug_assert!(k < q);
        let t = q - k - 1;
        let mut alpha = self.ld[(k, k)];
        for i in 0..t {
            self.w[i] = self.ld[(k + 1 + i, k)];
        }
        for jj in 0..t {
            let j = k + 1 + jj;
            let p = self.w[jj];
            let dj = self.ld[(j, j)];
            let dnew = dj + alpha * p * p;
            let beta = p * alpha / dnew;
            alpha *= dj / dnew;
            self.ld[(j, j)] = dnew;
            for ii in jj + 1..t {
                let i = k + 1 + ii;
                self.w[ii] -= p * self.ld[(i, j)];
                self.ld[(i, j)] += beta * self.w[ii];
            }
        }
        // Shift: rows below k move up; columns right of k move left.
        for j in 0..k {
            for i in k..q - 1 {
                self.ld[(i, j)] = self.ld[(i + 1, j)];
            }
        }
        for j in k..q - 1 {
            for i in j..q - 1 {
                self.ld[(i, j)] = self.ld[(i + 1, j + 1)];
            }
        }
        self.q -= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gram(rows: &[Vec<f64>]) -> DMatrix<f64> {
        let q = rows.len();
        DMatrix::from_fn(q, q, |i, j| crate::matrix::dot(&rows[i], &rows[j]))
    }

    fn check(f: &GramLdl, rows: &[Vec<f64>]) {
        let g = gram(rows);
        let q = rows.len();
        for col in 0..q {
            let mut b = vec![0.0; q];
            b[col] = 1.0;
            f.solve(&mut b);
            let e = &g * nalgebra::DVector::from_vec(b);
            for i in 0..q {
                let want = if i == col { 1.0 } else { 0.0 };
                assert!((e[i] - want).abs() < 1e-10, "{e}");
            }
        }
    }

    #[test]
    fn append_remove_and_solve_match_the_gram_matrix() {
        let mut rows: Vec<Vec<f64>> = (0..5)
            .map(|i| {
                (0..6)
                    .map(|j| (((i * 5 + j * 3) % 7) as f64) - 3.0 + (i == j) as u8 as f64)
                    .collect()
            })
            .collect();
        let mut f = GramLdl::new(6);
        for k in 0..rows.len() {
            let mut c: Vec<f64> = (0..k)
                .map(|i| crate::matrix::dot(&rows[i], &rows[k]))
                .collect();
            c.push(0.0);
            let nn = crate::matrix::dot(&rows[k], &rows[k]);
            let pivot = f.eliminate(&mut c, nn);
            assert!(pivot > 1e-12 * nn);
            f.push(&c, pivot);
        }
        check(&f, &rows);
        f.remove(1);
        rows.remove(1);
        check(&f, &rows);
        f.remove(3);
        rows.remove(3);
        check(&f, &rows);
        f.remove(0);
        rows.remove(0);
        check(&f, &rows);
        // A duplicate has a zero pivot, and its coefficients pick out the row it copies.
        let mut c: Vec<f64> = rows
            .iter()
            .map(|r| crate::matrix::dot(r, &rows[0]))
            .collect();
        let nn = crate::matrix::dot(&rows[0], &rows[0]);
        assert!(f.eliminate(&mut c, nn).abs() < 1e-12 * nn);
        f.solve_unit_upper(&mut c);
        assert!((c[0] - 1.0).abs() < 1e-10 && c[1..].iter().all(|v| v.abs() < 1e-10));
    }
}
