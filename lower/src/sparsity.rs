//! The structural zeros of the constant tables, found once at generation time: for each row,
//! the column range holding its nonzero entries, so that the run-time loops skip what is
//! known to be zero (the slack rows of the cost bases, the input-bound rows of the bound
//! maps, the causal, triangular preview of the constraint rows). A skipped term is an exact
//! zero, so the sums keep their value and their order.

use crate::ir::Matrix;

/// `lo..hi`, the columns of the first and one past the last nonzero entry of `row`
/// (`0..0` for a zero row).
pub fn span(row: &[f64]) -> [usize; 2] {
    match (
        row.iter().position(|&x| x != 0.0),
        row.iter().rposition(|&x| x != 0.0),
    ) {
        (Some(lo), Some(last)) => [lo, last + 1],
        _ => [0, 0],
    }
}

/// [`span`] of every row of `m`; `lower` keeps only the lower triangle (columns `0..=i` of
/// row `i`).
pub fn row_spans(m: &Matrix, lower: bool) -> Vec<[usize; 2]> {
    (0..m.rows)
        .map(|i| {
            let row = m.row(i);
            span(if lower {
                &row[..=i.min(m.cols - 1)]
            } else {
                row
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: usize, cols: usize, data: Vec<f64>) -> Matrix {
        Matrix {
            name: "M".into(),
            doc: String::new(),
            rows,
            cols,
            data,
        }
    }

    #[test]
    fn spans_cover_exactly_the_nonzeros() {
        assert_eq!(span(&[0.0, 0.0, 0.0]), [0, 0]);
        assert_eq!(span(&[0.0, 2.0, 0.0, -1.0, 0.0]), [1, 4]);
        assert_eq!(span(&[-0.0, 1e-300]), [1, 2]);
        let a = m(3, 3, vec![1.0, 5.0, 0.0, 0.0, 2.0, 7.0, 3.0, 0.0, 4.0]);
        assert_eq!(row_spans(&a, false), vec![[0, 2], [1, 3], [0, 3]]);
        assert_eq!(row_spans(&a, true), vec![[0, 1], [1, 2], [0, 3]]);
        // Every entry outside its row's span is zero, every span ends on a nonzero.
        for (i, [lo, hi]) in row_spans(&a, false).into_iter().enumerate() {
            let row = a.row(i);
            assert!(row[..lo].iter().chain(&row[hi..]).all(|&x| x == 0.0));
            assert!(row[lo] != 0.0 && row[hi - 1] != 0.0);
        }
    }
}
