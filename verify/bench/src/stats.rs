//! Latency statistics and the Markdown tables the benchmarks print.

use std::fmt;
use std::hint::black_box;
use std::time::Instant;

/// Order statistics of a set of latencies (ns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Number of samples.
    pub n: usize,
    /// Median.
    pub median: f64,
    /// 25th percentile.
    pub p25: f64,
    /// 75th percentile.
    pub p75: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest sample.
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

impl Summary {
    /// Summarize `samples`; `None` when empty or when a sample is not finite.
    pub fn of(samples: &[f64]) -> Option<Summary> {
        if samples.is_empty() || samples.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut sorted = samples.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        Some(Summary {
            n,
            median: quantile(&sorted, 0.5),
            p25: quantile(&sorted, 0.25),
            p75: quantile(&sorted, 0.75),
            p99: quantile(&sorted, 0.99),
            max: sorted[n - 1],
            mean: sorted.iter().sum::<f64>() / n as f64,
        })
    }
}

/// The `q`-quantile of sorted, non-empty data, linearly interpolated between
/// order statistics (`q = 0` the minimum, `q = 1` the maximum).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let last = sorted.len().saturating_sub(1);
    let pos = q.clamp(0.0, 1.0) * last as f64;
    let lo = pos.floor() as usize;
    let hi = (lo + 1).min(last);
    let frac = pos - lo as f64;
    sorted[lo] + frac * (sorted[hi] - sorted[lo])
}

/// Median cost (ns) of one `Instant::now()` / `elapsed()` pair, the floor of
/// every per-step latency the benchmarks report.
pub fn timer_overhead() -> f64 {
    let mut samples = Vec::with_capacity(10_000);
    for _ in 0..10_000 {
        let start = Instant::now();
        black_box(());
        samples.push(start.elapsed().as_nanos() as f64);
    }
    Summary::of(&samples).map_or(0.0, |s| s.median)
}

/// A duration in ns, printed with a unit that keeps three significant digits.
pub fn format_ns(ns: f64) -> String {
    if ns < 1e3 {
        format!("{ns:.0} ns")
    } else if ns < 1e6 {
        format!("{:.3} µs", ns / 1e3)
    } else {
        format!("{:.3} ms", ns / 1e6)
    }
}

/// A Markdown table.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column titles.
    pub header: Vec<String>,
    /// Rows, one cell per column.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with these column titles.
    pub fn new(header: &[&str]) -> Self {
        Table {
            header: header.iter().map(|h| h.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Append a row.
    pub fn push(&mut self, row: Vec<String>) {
        self.rows.push(row);
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let line =
            |f: &mut fmt::Formatter<'_>, cells: &[String]| writeln!(f, "| {} |", cells.join(" | "));
        line(f, &self.header)?;
        let rule: Vec<String> = self.header.iter().map(|_| "---".to_string()).collect();
        line(f, &rule)?;
        for row in &self.rows {
            line(f, row)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Order statistics of a shuffled 0…100 ramp are the ramp's own values.
    #[test]
    fn summary_of_a_shuffled_ramp() {
        let mut v: Vec<f64> = (0..=100).map(f64::from).collect();
        // a fixed permutation: multiplication by 37 modulo 101
        let shuffled: Vec<f64> = (0..=100).map(|i| v[(i * 37) % 101]).collect();
        let s = Summary::of(&shuffled).unwrap();
        assert_eq!(s.n, 101);
        assert_eq!(s.median, 50.0);
        assert_eq!(s.p25, 25.0);
        assert_eq!(s.p75, 75.0);
        assert_eq!(s.p99, 99.0);
        assert_eq!(s.max, 100.0);
        assert!((s.mean - 50.0).abs() < 1e-12);
        v.clear();
        assert!(Summary::of(&v).is_none());
        assert!(Summary::of(&[1.0, f64::NAN]).is_none());
    }

    /// Interpolation between order statistics: the median of an even count is
    /// the mean of the two middle values.
    #[test]
    fn quantile_interpolates() {
        let sorted = [1.0, 2.0, 4.0, 8.0];
        assert_eq!(quantile(&sorted, 0.5), 3.0);
        assert_eq!(quantile(&sorted, 0.0), 1.0);
        assert_eq!(quantile(&sorted, 1.0), 8.0);
        assert_eq!(quantile(&sorted, 1.0 / 3.0), 2.0);
    }

    #[test]
    fn table_renders_markdown() {
        let mut t = Table::new(&["a", "b"]);
        t.push(vec!["1".into(), "2".into()]);
        assert_eq!(t.to_string(), "| a | b |\n| --- | --- |\n| 1 | 2 |\n");
    }

    #[test]
    fn formats_with_units() {
        assert_eq!(format_ns(812.4), "812 ns");
        assert_eq!(format_ns(1234.0), "1.234 µs");
        assert_eq!(format_ns(45_600_000.0), "45.600 ms");
    }
}
