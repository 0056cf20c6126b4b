//! O(n) tridiagonal solves (Thomas algorithm) with caller-owned storage.
//!
//! The 1D solver's Newton matrices `I - theta h J` are tridiagonal M-matrices (the
//! exponentially fitted flux makes the frozen-coefficient Jacobian's off-diagonals
//! non-negative with zero column sums), so elimination without pivoting is stable. A general
//! sparse LU (faer) would spend its time in symbolic analysis and indirection on a matrix this
//! small; see docs/performance.md for the measured comparison.

/// A tridiagonal matrix `sub[i] x[i-1] + diag[i] x[i] + sup[i] x[i+1]` and its LU factors.
///
/// `sub[0]` and `sup[n-1]` are unused. [`Tridiag::factor`] overwrites the factor storage
/// only; the matrix can be refactored after editing the coefficients.
#[derive(Debug, Clone, Default)]
pub struct Tridiag {
    /// Sub-diagonal (`sub[i]` multiplies `x[i-1]`).
    pub sub: Vec<f64>,
    /// Diagonal.
    pub diag: Vec<f64>,
    /// Super-diagonal (`sup[i]` multiplies `x[i+1]`).
    pub sup: Vec<f64>,
    /// Modified super-diagonal of the factorisation.
    cp: Vec<f64>,
    /// Reciprocal pivots of the factorisation.
    inv_piv: Vec<f64>,
}

/// A zero or non-finite pivot met in [`Tridiag::factor`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("tridiagonal factorisation met pivot {value} at row {index}")]
pub struct SingularPivot {
    /// Row of the pivot.
    pub index: usize,
    /// Its value.
    pub value: f64,
}

impl Tridiag {
    /// Storage for an `n x n` matrix (all zeros).
    pub fn new(n: usize) -> Tridiag {
        Tridiag {
            sub: vec![0.0; n],
            diag: vec![0.0; n],
            sup: vec![0.0; n],
            cp: vec![0.0; n],
            inv_piv: vec![0.0; n],
        }
    }

    /// Order of the matrix.
    pub fn len(&self) -> usize {
        self.diag.len()
    }

    /// Whether the matrix is empty.
    pub fn is_empty(&self) -> bool {
        self.diag.is_empty()
    }

    /// LU factorisation without pivoting (no allocation).
    pub fn factor(&mut self) -> Result<(), SingularPivot> {
        let n = self.diag.len();
        let mut prev_cp = 0.0;
        for i in 0..n {
            let piv = self.diag[i] - if i > 0 { self.sub[i] * prev_cp } else { 0.0 };
            if !(piv.is_finite() && piv != 0.0) {
                return Err(SingularPivot {
                    index: i,
                    value: piv,
                });
            }
            let inv = 1.0 / piv;
            self.inv_piv[i] = inv;
            prev_cp = if i + 1 < n { self.sup[i] * inv } else { 0.0 };
            self.cp[i] = prev_cp;
        }
        Ok(())
    }

    /// Solves `A x = b` in place (`b` becomes `x`) with the factors of [`Tridiag::factor`].
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.diag.len();
        if n == 0 {
            return;
        }
        b[0] *= self.inv_piv[0];
        for i in 1..n {
            b[i] = (b[i] - self.sub[i] * b[i - 1]) * self.inv_piv[i];
        }
        for i in (0..n - 1).rev() {
            b[i] -= self.cp[i] * b[i + 1];
        }
    }

    /// `y = A x` (for tests and residual checks).
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        let n = self.diag.len();
        for i in 0..n {
            let mut v = self.diag[i] * x[i];
            if i > 0 {
                v += self.sub[i] * x[i - 1];
            }
            if i + 1 < n {
                v += self.sup[i] * x[i + 1];
            }
            y[i] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_diagonally_dominant_system() {
        let n = 7;
        let mut t = Tridiag::new(n);
        for i in 0..n {
            t.diag[i] = 4.0 + i as f64;
            t.sub[i] = -1.0 - 0.1 * i as f64;
            t.sup[i] = -0.5;
        }
        let x: Vec<f64> = (0..n).map(|i| (i as f64).sin() + 2.0).collect();
        let mut b = vec![0.0; n];
        t.mul(&x, &mut b);
        t.factor().unwrap();
        t.solve_in_place(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-14, "{i}");
        }
    }

    #[test]
    fn zero_pivot_is_reported() {
        let mut t = Tridiag::new(2);
        t.diag = vec![0.0, 1.0];
        assert_eq!(t.factor().unwrap_err().index, 0);
    }
}
