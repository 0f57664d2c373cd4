//! Small dense-matrix helpers shared by the synthesis modules.

use crate::error::SynthError;
use crate::ir;
use nalgebra::{Complex, DMatrix, DVector, Schur, SymmetricEigen};

/// Builds an `rows × cols` matrix from row vectors, checking every size.
pub fn from_rows(what: &str, rows: &[Vec<f64>], cols: usize) -> Result<DMatrix<f64>, SynthError> {
    let mut m = DMatrix::zeros(rows.len(), cols);
    for (i, row) in rows.iter().enumerate() {
        if row.len() != cols {
            return Err(SynthError::Dimension {
                what: format!("{what} row {i}"),
                expected: format!("{cols} entries"),
                found: format!("{}", row.len()),
            });
        }
        for (j, &v) in row.iter().enumerate() {
            m[(i, j)] = v;
        }
    }
    ensure_finite(what, &m)?;
    Ok(m)
}

/// Builds a column vector of length `n`, checking the size.
pub fn column(what: &str, v: &[f64], n: usize) -> Result<DVector<f64>, SynthError> {
    if v.len() != n {
        return Err(SynthError::Dimension {
            what: what.to_string(),
            expected: format!("{n} entries"),
            found: format!("{}", v.len()),
        });
    }
    let c = DVector::from_column_slice(v);
    ensure_finite(what, &c)?;
    Ok(c)
}

/// Errors unless every entry is finite.
pub fn ensure_finite<R: nalgebra::Dim, C: nalgebra::Dim, S>(
    what: &str,
    m: &nalgebra::Matrix<f64, R, C, S>,
) -> Result<(), SynthError>
where
    S: nalgebra::RawStorage<f64, R, C>,
{
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(SynthError::NotFinite {
            what: what.to_string(),
        })
    }
}

/// Converts to the IR's row-major named matrix.
pub fn to_ir<R: nalgebra::Dim, C: nalgebra::Dim, S>(
    name: &str,
    doc: &str,
    m: &nalgebra::Matrix<f64, R, C, S>,
) -> ir::Matrix
where
    S: nalgebra::RawStorage<f64, R, C>,
{
    let (rows, cols) = m.shape();
    let mut data = Vec::with_capacity(rows * cols);
    for i in 0..rows {
        for j in 0..cols {
            data.push(m[(i, j)]);
        }
    }
    ir::Matrix {
        name: name.to_string(),
        doc: doc.to_string(),
        rows,
        cols,
        data,
    }
}

/// `H = L D Lᵀ` without square roots (`L` unit lower triangular) of a symmetric positive
/// definite `H`, of which only the lower triangle is read: `(L, D⁻¹)`, or `None` if an entry
/// is not finite or a pivot is not positive. The loops are those of the run-time solver's
/// `Factor::of` (`codegen/src/runtime/qp.rs`), in the same order, so the factor emitted for a
/// constant `H` is bit for bit the one the solver would compute at every step.
pub fn ldl(h: &DMatrix<f64>) -> Option<(DMatrix<f64>, DVector<f64>)> {
    let n = h.nrows();
    if h.ncols() != n || (0..n).any(|i| (0..=i).any(|j| !h[(i, j)].is_finite())) {
        return None;
    }
    let mut l = DMatrix::zeros(n, n);
    let mut d_inv = DVector::zeros(n);
    for i in 0..n {
        // row i: `t_j = L_ij D_j = H_ij − Σ_{p<j} t_p L_jp`
        let mut t = vec![0.0; n];
        for j in 0..i {
            let mut s = h[(i, j)];
            for p in 0..j {
                s -= t[p] * l[(j, p)];
            }
            t[j] = s;
            l[(i, j)] = s * d_inv[j];
        }
        let mut s = h[(i, i)];
        for p in 0..i {
            s -= t[p] * l[(i, p)];
        }
        if s.is_nan() || s <= 0.0 {
            return None;
        }
        l[(i, i)] = 1.0;
        d_inv[i] = 1.0 / s;
    }
    Some((l, d_inv))
}

/// Converts an IR matrix back to nalgebra.
pub fn from_ir(m: &ir::Matrix) -> DMatrix<f64> {
    DMatrix::from_row_slice(m.rows, m.cols, &m.data)
}

/// Eigenvalues of a general square matrix (real Schur form); `None` if the
/// matrix is not finite or the QR iteration does not converge.
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    if !m.iter().all(|v| v.is_finite()) || !m.is_square() {
        return None;
    }
    let schur = Schur::try_new(m.clone(), f64::EPSILON, 10_000)?;
    Some(schur.complex_eigenvalues().iter().copied().collect())
}

/// Spectral radius `max |λ|`; `None` when the eigenvalues cannot be computed.
pub fn spectral_radius(m: &DMatrix<f64>) -> Option<f64> {
    eigenvalues(m).map(|ev| ev.iter().map(|l| l.norm()).fold(0.0, f64::max))
}

/// Smallest and largest eigenvalue of a symmetric matrix (its symmetric
/// part is used); `None` if not finite or empty.
pub fn symmetric_extremes(m: &DMatrix<f64>) -> Option<(f64, f64)> {
    if m.nrows() == 0 || !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let sym = (m + m.transpose()) * 0.5;
    let ev = SymmetricEigen::try_new(sym, f64::EPSILON, 10_000)?.eigenvalues;
    let min = ev.iter().copied().fold(f64::INFINITY, f64::min);
    let max = ev.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some((min, max))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ldl_matches_the_cholesky_factor_and_refuses_indefinite_matrices() {
        let b = DMatrix::from_fn(5, 5, |i, j| ((3 * i + 7 * j) % 11) as f64 - 5.0);
        let h = &b * b.transpose() + DMatrix::identity(5, 5);
        let (l, d_inv) = ldl(&h).expect("positive definite");
        let c = h.clone().cholesky().expect("positive definite").l();
        for i in 0..5 {
            // C = L D^½: the same factor, computed with square roots.
            assert!((d_inv[i] - 1.0 / (c[(i, i)] * c[(i, i)])).abs() <= 1e-12 * d_inv[i]);
            for j in 0..=i {
                let want = c[(i, j)] / c[(j, j)];
                assert!(
                    (l[(i, j)] - want).abs() <= 1e-10 * (1.0 + want.abs()),
                    "{i},{j}"
                );
            }
        }
        let mut indefinite = h.clone();
        indefinite[(4, 4)] = -1.0;
        assert!(ldl(&indefinite).is_none());
        let mut nan = h;
        nan[(3, 1)] = f64::NAN;
        assert!(ldl(&nan).is_none());
    }
}
