//! Optimisation variables: affine maps of the QP variable `x` ([`AffineHelper`]) and named
//! slices of `x` ([`OptvarHelper`]), as in OpenSoT.
//!
//! A task or constraint is written on a variable `y = M x + p` of its own (a joint velocity, a
//! joint acceleration, one contact force, `J qddot + Jdot v`, …). The same task then works
//! whatever else `x` holds: only `M` and `p` change.

use nalgebra::{DMatrix, DVector};

use crate::checks::check_finite;
use crate::error::WbcError;

/// An affine map `y = M x + p` of the QP variable `x`.
///
/// When `M` is a plain selection `[0 I 0]` (a named slice of `x`), the helper remembers the
/// slice so that tasks on it are assembled by copying columns instead of a matrix product.
#[derive(Clone, Debug, PartialEq)]
pub struct AffineHelper {
    m: DMatrix<f64>,
    p: DVector<f64>,
    slice: Option<usize>,
}

impl AffineHelper {
    /// `y = M x + p`. Errors when `M` has not as many rows as `p`, or holds NaN/inf.
    pub fn new(m: DMatrix<f64>, p: DVector<f64>) -> Result<Self, WbcError> {
        if m.nrows() != p.len() {
            return Err(WbcError::Dimension {
                what: "AffineHelper offset p".into(),
                got: p.len().to_string(),
                expected: format!("{} (rows of M)", m.nrows()),
            });
        }
        check_finite("AffineHelper matrix M", m.as_slice())?;
        check_finite("AffineHelper offset p", p.as_slice())?;
        let slice = detect_slice(&m, &p);
        Ok(Self { m, p, slice })
    }

    /// `y = x` on an `n`-vector `x`.
    pub fn identity(n: usize) -> Self {
        Self::slice(0, n, n)
    }

    /// `y = x[offset .. offset + len]` on an `n`-vector `x`.
    pub fn slice(offset: usize, len: usize, n: usize) -> Self {
        let mut m = DMatrix::zeros(len, n);
        m.view_mut((0, offset), (len, len)).fill_with_identity();
        Self {
            m,
            p: DVector::zeros(len),
            slice: Some(offset),
        }
    }

    /// `y = 0` with `rows` entries on an `n`-vector `x`.
    pub fn zero(rows: usize, n: usize) -> Self {
        Self {
            m: DMatrix::zeros(rows, n),
            p: DVector::zeros(rows),
            slice: None,
        }
    }

    /// The matrix `M`.
    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.m
    }

    /// The offset `p`.
    pub fn offset(&self) -> &DVector<f64> {
        &self.p
    }

    /// Size of `x`.
    pub fn input_size(&self) -> usize {
        self.m.ncols()
    }

    /// Size of `y`.
    pub fn output_size(&self) -> usize {
        self.p.len()
    }

    /// Where `y` starts in `x` when `y` is a plain slice of `x`.
    pub fn slice_offset(&self) -> Option<usize> {
        self.slice
    }

    /// `y = M x + p` at a given `x`.
    pub fn value(&self, x: &DVector<f64>) -> Result<DVector<f64>, WbcError> {
        self.check_input(x.len(), "x")?;
        Ok(match self.slice {
            // A selection reads its entries (`M x` would add zeros to them).
            Some(offset) => x.rows(offset, self.output_size()).into_owned(),
            None => &self.m * x + &self.p,
        })
    }

    /// `A_x = A_y M` and `b_x = b_y - A_y p`: a linear expression `A_y y - b_y` written on `x`.
    ///
    /// `a_x` must be `rows(a_y) x input_size()`; no allocation.
    pub fn pull_back(
        &self,
        a_y: &DMatrix<f64>,
        b_y: &DVector<f64>,
        a_x: &mut DMatrix<f64>,
        b_x: &mut DVector<f64>,
    ) {
        self.pull_back_matrix(a_y, a_x);
        self.pull_back_offset(a_y, b_y, b_x);
    }

    /// `b_x = b_y - A_y p`.
    pub(crate) fn pull_back_offset(
        &self,
        a_y: &DMatrix<f64>,
        b_y: &DVector<f64>,
        b_x: &mut DVector<f64>,
    ) {
        b_x.copy_from(b_y);
        if self.slice.is_none() {
            b_x.gemv(-1.0, a_y, &self.p, 1.0);
        }
    }

    /// `A_x = A_y M` (`a_x` is `rows(a_y) x input_size()`); no allocation.
    ///
    /// A slice of `x` copies columns; other maps multiply with plain loops (these matrices
    /// are small: a general matrix product would spend more time packing than computing).
    pub fn pull_back_matrix(&self, a_y: &DMatrix<f64>, a_x: &mut DMatrix<f64>) {
        if let Some(offset) = self.slice {
            let rows = a_x.nrows();
            let (start, len) = (offset * rows, a_y.ncols() * rows);
            let out = a_x.as_mut_slice();
            out[..start].fill(0.0);
            out[start + len..].fill(0.0);
        }
        self.pull_back_matrix_onto_zeros(a_y, a_x);
    }

    /// [`AffineHelper::pull_back_matrix`] into an `a_x` whose columns outside a slice's are
    /// zero already: a buffer that only ever receives this variable's pull-backs (a task's or
    /// a constraint's output), whose other columns stay as they were built, zero. A slice
    /// then writes its own columns only.
    pub(crate) fn pull_back_matrix_onto_zeros(&self, a_y: &DMatrix<f64>, a_x: &mut DMatrix<f64>) {
        match self.slice {
            Some(offset) => {
                // Column-major: the columns of the slice are one contiguous block of `a_x`.
                let rows = a_x.nrows();
                let (start, len) = (offset * rows, a_y.ncols() * rows);
                a_x.as_mut_slice()[start..start + len].copy_from_slice(a_y.as_slice());
            }
            None => {
                a_x.fill(0.0);
                for (k, m_k) in self.m.row_iter().enumerate() {
                    let a_k = a_y.column(k);
                    for (j, &m_kj) in m_k.iter().enumerate() {
                        if m_kj != 0.0 {
                            a_x.column_mut(j).axpy(m_kj, &a_k, 1.0);
                        }
                    }
                }
            }
        }
    }

    /// `c_x = Mᵀ c_y`: a linear term `c_yᵀ y` written on `x` (up to the constant `c_yᵀ p`);
    /// no allocation.
    pub fn pull_back_linear(&self, c_y: &DVector<f64>, c_x: &mut DVector<f64>) {
        if self.slice.is_some() {
            c_x.fill(0.0);
        }
        self.pull_back_linear_onto_zeros(c_y, c_x);
    }

    /// [`AffineHelper::pull_back_linear`] into a `c_x` that is zero outside a slice's entries
    /// already (as [`AffineHelper::pull_back_matrix_onto_zeros`]).
    pub(crate) fn pull_back_linear_onto_zeros(&self, c_y: &DVector<f64>, c_x: &mut DVector<f64>) {
        match self.slice {
            Some(offset) => c_x.rows_mut(offset, c_y.len()).copy_from(c_y),
            None => c_x.gemv_tr(1.0, &self.m, c_y, 0.0),
        }
    }

    /// Whether `y = x`.
    pub(crate) fn is_identity(&self) -> bool {
        self.slice == Some(0) && self.output_size() == self.input_size()
    }

    /// Stack `self` over `other` (the same `x`).
    pub fn vstack(&self, other: &AffineHelper) -> Result<AffineHelper, WbcError> {
        self.check_input(other.input_size(), "the stacked helper's x")?;
        let (r1, r2, n) = (self.output_size(), other.output_size(), self.input_size());
        let mut m = DMatrix::zeros(r1 + r2, n);
        m.rows_mut(0, r1).copy_from(&self.m);
        m.rows_mut(r1, r2).copy_from(&other.m);
        let mut p = DVector::zeros(r1 + r2);
        p.rows_mut(0, r1).copy_from(&self.p);
        p.rows_mut(r1, r2).copy_from(&other.p);
        AffineHelper::new(m, p)
    }

    /// `self + other` (same sizes).
    pub fn try_add(&self, other: &AffineHelper) -> Result<AffineHelper, WbcError> {
        self.check_same_shape(other)?;
        AffineHelper::new(&self.m + &other.m, &self.p + &other.p)
    }

    /// `self - other` (same sizes).
    pub fn try_sub(&self, other: &AffineHelper) -> Result<AffineHelper, WbcError> {
        self.check_same_shape(other)?;
        AffineHelper::new(&self.m - &other.m, &self.p - &other.p)
    }

    /// `K y = (K M) x + K p`.
    pub fn premultiply(&self, k: &DMatrix<f64>) -> Result<AffineHelper, WbcError> {
        if k.ncols() != self.output_size() {
            return Err(WbcError::Dimension {
                what: "matrix multiplying an AffineHelper".into(),
                got: format!("{}x{}", k.nrows(), k.ncols()),
                expected: format!("? x {}", self.output_size()),
            });
        }
        AffineHelper::new(k * &self.m, k * &self.p)
    }

    /// `y + v` for a constant vector `v`.
    pub fn add_constant(&self, v: &DVector<f64>) -> Result<AffineHelper, WbcError> {
        if v.len() != self.output_size() {
            return Err(WbcError::Dimension {
                what: "constant added to an AffineHelper".into(),
                got: v.len().to_string(),
                expected: self.output_size().to_string(),
            });
        }
        AffineHelper::new(self.m.clone(), &self.p + v)
    }

    /// Error unless `x` has `input_size()` entries.
    pub fn check_input(&self, len: usize, what: &str) -> Result<(), WbcError> {
        if len != self.input_size() {
            return Err(WbcError::Dimension {
                what: what.into(),
                got: len.to_string(),
                expected: format!("{} (size of x)", self.input_size()),
            });
        }
        Ok(())
    }

    fn check_same_shape(&self, other: &AffineHelper) -> Result<(), WbcError> {
        if self.m.shape() != other.m.shape() {
            return Err(WbcError::Dimension {
                what: "AffineHelper operand".into(),
                got: format!("{}x{}", other.m.nrows(), other.m.ncols()),
                expected: format!("{}x{}", self.m.nrows(), self.m.ncols()),
            });
        }
        Ok(())
    }
}

/// `dst[row .. row + rows(src), ..] = src` (same number of columns), column by column as
/// contiguous copies (a strided row view copies element by element).
pub(crate) fn copy_rows_into(dst: &mut DMatrix<f64>, row: usize, src: &DMatrix<f64>) {
    let (r, big) = (src.nrows(), dst.nrows());
    if r == 0 {
        return;
    }
    let (out, inp) = (dst.as_mut_slice(), src.as_slice());
    for (j, col) in inp.chunks_exact(r).enumerate() {
        out[j * big + row..j * big + row + r].copy_from_slice(col);
    }
}

/// `Some(offset)` when `M = [0 I 0]` with the identity starting at column `offset` and `p = 0`.
fn detect_slice(m: &DMatrix<f64>, p: &DVector<f64>) -> Option<usize> {
    let (rows, cols) = m.shape();
    if rows > cols || p.iter().any(|&v| v != 0.0) {
        return None;
    }
    let offset = (0..cols).find(|&j| m[(0, j)] != 0.0).unwrap_or(0);
    if offset + rows > cols {
        return None;
    }
    let is_slice = (0..rows).all(|i| {
        (0..cols).all(|j| {
            let expected = if j == offset + i { 1.0 } else { 0.0 };
            m[(i, j)] == expected
        })
    });
    is_slice.then_some(offset)
}

/// Named, ordered slices of the QP variable `x` (OpenSoT's `OptvarHelper`).
///
/// `OptvarHelper::new(&[("qddot", 35), ("left_foot", 3)])` gives `x = [qddot; left_foot]`
/// and `get_variable("left_foot")` the [`AffineHelper`] selecting its three entries.
#[derive(Clone, Debug, PartialEq)]
pub struct OptvarHelper {
    names: Vec<String>,
    offsets: Vec<usize>,
    sizes: Vec<usize>,
    size: usize,
}

impl OptvarHelper {
    /// Variables in the given order. Errors on an empty list, a duplicated name or a zero size.
    pub fn new<S: AsRef<str>>(variables: &[(S, usize)]) -> Result<Self, WbcError> {
        if variables.is_empty() {
            return Err(WbcError::InvalidArgument(
                "OptvarHelper needs at least one variable".into(),
            ));
        }
        let (mut names, mut offsets, mut sizes, mut size) = (vec![], vec![], vec![], 0);
        for (name, len) in variables {
            let name = name.as_ref();
            if names.iter().any(|n: &String| n == name) {
                return Err(WbcError::DuplicateName {
                    what: "OptvarHelper",
                    kind: "variable",
                    name: name.to_string(),
                });
            }
            if *len == 0 {
                return Err(WbcError::Dimension {
                    what: format!("OptvarHelper variable '{name}'"),
                    got: "0".into(),
                    expected: "at least 1".into(),
                });
            }
            names.push(name.to_string());
            offsets.push(size);
            sizes.push(*len);
            size += len;
        }
        Ok(Self {
            names,
            offsets,
            sizes,
            size,
        })
    }

    /// Total size of `x`.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Variable names, in the order they appear in `x`.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The variable `name` as an affine map of `x`; the error lists the known names.
    pub fn get_variable(&self, name: &str) -> Result<AffineHelper, WbcError> {
        let i = self.index(name)?;
        Ok(AffineHelper::slice(
            self.offsets[i],
            self.sizes[i],
            self.size,
        ))
    }

    /// `(offset, size)` of the variable `name` in `x`.
    pub fn range(&self, name: &str) -> Result<(usize, usize), WbcError> {
        let i = self.index(name)?;
        Ok((self.offsets[i], self.sizes[i]))
    }

    fn index(&self, name: &str) -> Result<usize, WbcError> {
        self.names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| WbcError::UnknownName {
                kind: "variable",
                name: name.into(),
                known: self.names.join(", "),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pull_backs_onto_kept_zeros_equal_the_full_ones() {
        let general = AffineHelper::new(
            DMatrix::from_fn(2, 5, |i, j| (i + 2 * j) as f64 - 3.0),
            DVector::from_column_slice(&[0.5, -1.0]),
        )
        .unwrap();
        for variable in [AffineHelper::slice(2, 2, 5), general] {
            // A buffer that only ever receives this variable's pull-backs, built zero.
            let (mut kept, mut kept_c) = (DMatrix::zeros(3, 5), DVector::zeros(5));
            for seed in [1.0, -2.5] {
                let a_y = DMatrix::from_fn(3, 2, |i, j| seed * (1.0 + i as f64) - j as f64);
                let c_y = DVector::from_column_slice(&[seed, 2.0 * seed]);
                variable.pull_back_matrix_onto_zeros(&a_y, &mut kept);
                variable.pull_back_linear_onto_zeros(&c_y, &mut kept_c);
                let (mut full, mut full_c) = (DMatrix::repeat(3, 5, 7.0), DVector::repeat(5, 7.0));
                variable.pull_back_matrix(&a_y, &mut full);
                variable.pull_back_linear(&c_y, &mut full_c);
                assert_eq!(kept, full);
                assert_eq!(kept_c, full_c);
                assert_eq!(full, &a_y * variable.matrix());
                assert_eq!(full_c, variable.matrix().transpose() * &c_y);
            }
        }
    }
}
