//! Small dense linear algebra for the normal equations of the fits (p <= ~10 parameters):
//! Cholesky solves and a Jacobi eigen-decomposition for covariance matrices. At this size a
//! hand-written O(p^3) routine is faster and simpler than a general library call, and the
//! eigen-decomposition exposes directions the data cannot determine.

/// A dense square matrix stored by rows.
pub(crate) type Mat = Vec<Vec<f64>>;

/// Solves `A x = b` for a symmetric positive definite `A` by Cholesky factorisation.
/// Returns `None` when `A` is not numerically positive definite.
pub(crate) fn cholesky_solve(a: &Mat, b: &[f64]) -> Option<Vec<f64>> {
    let n = b.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if s.is_nan() || s <= 0.0 || s.is_infinite() {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut z = vec![0.0; n];
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * z[k];
        }
        z[i] = s / l[i][i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let mut s = z[i];
        for k in i + 1..n {
            s -= l[k][i] * x[k];
        }
        x[i] = s / l[i][i];
    }
    Some(x)
}

/// The diagonal of `A^-1` for a symmetric positive definite `A` (one Cholesky solve per unit
/// vector), or `None` when `A` is empty or not numerically positive definite.
pub fn spd_inverse_diagonal(a: &[Vec<f64>]) -> Option<Vec<f64>> {
    let n = a.len();
    if n == 0 {
        return None;
    }
    let a = a.to_vec();
    (0..n)
        .map(|c| {
            let mut e = vec![0.0; n];
            e[c] = 1.0;
            cholesky_solve(&a, &e).map(|x| x[c])
        })
        .collect()
}

/// Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations.
/// Returns the eigenvalues and the eigenvectors as columns (`v[i][k]`: component `i` of
/// eigenvector `k`).
pub(crate) fn symmetric_eigen(a: &Mat) -> (Vec<f64>, Mat) {
    let n = a.len();
    let mut m = a.clone();
    let mut v = vec![vec![0.0; n]; n];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| m[i][j] * m[i][j])
            .sum();
        let diag: f64 = (0..n).map(|i| m[i][i] * m[i][i]).sum();
        if off <= 1e-30 * diag.max(f64::MIN_POSITIVE) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if m[p][q] == 0.0 {
                    continue;
                }
                let theta = (m[q][q] - m[p][p]) / (2.0 * m[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (mkp, mkq) = (m[k][p], m[k][q]);
                    m[k][p] = c * mkp - s * mkq;
                    m[k][q] = s * mkp + c * mkq;
                }
                for k in 0..n {
                    let (mpk, mqk) = (m[p][k], m[q][k]);
                    m[p][k] = c * mpk - s * mqk;
                    m[q][k] = s * mpk + c * mqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| m[i][i]).collect(), v)
}

/// Inverse of a symmetric positive semi-definite matrix through its eigen-decomposition.
/// Directions with eigenvalue below `rcond * max eigenvalue` are not determined by the data:
/// the returned flags mark the variables with a component above 0.1 along such a direction,
/// and the inverse is the pseudo-inverse.
pub(crate) fn spd_inverse(a: &Mat, rcond: f64) -> (Mat, Vec<bool>) {
    let n = a.len();
    let (w, v) = symmetric_eigen(a);
    let wmax = w.iter().cloned().fold(0.0, f64::max);
    let mut inv = vec![vec![0.0; n]; n];
    let mut undetermined = vec![false; n];
    for k in 0..n {
        if w[k].is_nan() || w[k] <= rcond * wmax {
            for (i, u) in undetermined.iter_mut().enumerate() {
                if v[i][k].abs() > 0.1 {
                    *u = true;
                }
            }
            continue;
        }
        for i in 0..n {
            for j in 0..n {
                inv[i][j] += v[i][k] * v[j][k] / w[k];
            }
        }
    }
    (inv, undetermined)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_diagonal_of_an_spd_matrix() {
        // A = [[4, 2, 0], [2, 3, 1], [0, 1, 2]], det 12; A^-1 diagonal (5, 8, 8) / 12.
        let a = vec![
            vec![4.0, 2.0, 0.0],
            vec![2.0, 3.0, 1.0],
            vec![0.0, 1.0, 2.0],
        ];
        let d = spd_inverse_diagonal(&a).unwrap();
        for (x, want) in d.iter().zip([5.0 / 12.0, 8.0 / 12.0, 8.0 / 12.0]) {
            assert!((x - want).abs() < 1e-12, "{d:?}");
        }
        assert!(spd_inverse_diagonal(&[vec![1.0, 2.0], vec![2.0, 1.0]]).is_none());
        assert!(spd_inverse_diagonal(&[]).is_none());
    }

    #[test]
    fn cholesky_solves_spd_system() {
        let a = vec![
            vec![4.0, 1.0, 0.5],
            vec![1.0, 3.0, 0.2],
            vec![0.5, 0.2, 2.0],
        ];
        let x_true = [1.0, -2.0, 0.5];
        let b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| a[i][j] * x_true[j]).sum())
            .collect();
        let x = cholesky_solve(&a, &b).unwrap();
        for i in 0..3 {
            assert!((x[i] - x_true[i]).abs() < 1e-12);
        }
        assert!(cholesky_solve(&vec![vec![1.0, 2.0], vec![2.0, 1.0]], &[1.0, 1.0]).is_none());
    }

    #[test]
    fn inverse_times_matrix_is_identity_and_null_direction_is_flagged() {
        let a = vec![
            vec![4.0, 1.0, 0.5],
            vec![1.0, 3.0, 0.2],
            vec![0.5, 0.2, 2.0],
        ];
        let (inv, und) = spd_inverse(&a, 1e-12);
        assert!(und.iter().all(|u| !u));
        for i in 0..3 {
            for j in 0..3 {
                let s: f64 = (0..3).map(|k| a[i][k] * inv[k][j]).sum();
                assert!((s - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        // Variables 0 and 1 enter only through their sum: that direction is undetermined.
        let b = vec![
            vec![1.0, 1.0, 0.0],
            vec![1.0, 1.0, 0.0],
            vec![0.0, 0.0, 2.0],
        ];
        let (_, und) = spd_inverse(&b, 1e-12);
        assert_eq!(und, vec![true, true, false]);
    }
}
