//! How much to trust a number measured on random roads: the mean over the
//! realizations (seeds) and its 95 % confidence interval, `x̄ ± t₀.₉₇₅,ₙ₋₁ · s/√n`
//! (Student t, `s` the sample standard deviation).

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// A mean and the half-width of its 95 % confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// Sample mean.
    pub mean: f64,
    /// Half-width of the 95 % interval (NaN for fewer than 2 values).
    pub half_width: f64,
    /// Number of values.
    pub n: usize,
}

/// The two-sided 95 % Student t quantile `t₀.₉₇₅` with `dof` degrees of freedom
/// (NaN for `dof = 0`).
pub fn t975(dof: usize) -> f64 {
    match StudentsT::new(0.0, 1.0, dof as f64) {
        Ok(t) if dof > 0 => t.inverse_cdf(0.975),
        _ => f64::NAN,
    }
}

/// Mean and 95 % confidence interval of `values` (NaN mean when empty).
pub fn mean_ci95(values: &[f64]) -> Interval {
    let n = values.len();
    if n == 0 {
        return Interval {
            mean: f64::NAN,
            half_width: f64::NAN,
            n,
        };
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return Interval {
            mean,
            half_width: f64::NAN,
            n,
        };
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    Interval {
        mean,
        half_width: t975(n - 1) * (var / n as f64).sqrt(),
        n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed forms: ν = 1 is the Cauchy law, t = tan(π(p − ½)); ν = 2 has
    /// t = (2p − 1)/√(2p(1 − p)); ν → ∞ tends to the normal 1.959964.
    #[test]
    fn quantiles_match_closed_forms() {
        let p: f64 = 0.975;
        let cauchy = (std::f64::consts::PI * (p - 0.5)).tan();
        assert!((t975(1) - cauchy).abs() < 1e-6 * cauchy, "{}", t975(1));
        let two = (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt();
        assert!((t975(2) - two).abs() < 1e-7 * two, "{}", t975(2));
        // tabulated: ν = 9 → 2.262157, ν = 30 → 2.042272
        assert!((t975(9) - 2.262_157).abs() < 1e-5);
        assert!((t975(30) - 2.042_272).abs() < 1e-5);
        assert!((t975(100_000) - 1.959_964).abs() < 1e-4);
        assert!(t975(0).is_nan());
    }

    /// Two values a, b: mean (a+b)/2, s = |a − b|/√2, half-width t₁·|a − b|/2.
    #[test]
    fn interval_of_two_values() {
        let iv = mean_ci95(&[1.0, 3.0]);
        assert_eq!(iv.mean, 2.0);
        let expected = (std::f64::consts::PI * 0.475).tan() * 2.0 / 2.0;
        assert!((iv.half_width - expected).abs() < 1e-6 * expected);
        assert_eq!(iv.n, 2);
    }

    /// Ten values 1…10: mean 5.5, s² = 55/6, half-width t₉·√(55/60).
    #[test]
    fn interval_of_ten_values() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        let iv = mean_ci95(&v);
        assert!((iv.mean - 5.5).abs() < 1e-12);
        let expected = 2.262_157 * (55.0f64 / 60.0).sqrt();
        assert!((iv.half_width - expected).abs() < 1e-5, "{}", iv.half_width);
    }

    #[test]
    fn degenerate_inputs() {
        assert!(mean_ci95(&[]).mean.is_nan());
        let one = mean_ci95(&[4.0]);
        assert_eq!(one.mean, 4.0);
        assert!(one.half_width.is_nan());
        assert_eq!(mean_ci95(&[2.0, 2.0, 2.0]).half_width, 0.0);
    }
}
