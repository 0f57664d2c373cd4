//! The trade-off a search explored: each design's ratio to passive of the minimized
//! metric against each held metric (worst scenario), Pareto front marked.

use std::path::Path;

use plotters::prelude::*;

use super::{Outcome, pareto};
use crate::error::{Result, VerifyError};

/// Write the SVG at `path`: one panel per held metric.
pub fn tradeoff_svg(outcome: &Outcome, path: &Path) -> Result<()> {
    let err = |e: String| VerifyError::Plot {
        path: spec::text::escape_path(path),
        reason: e,
    };
    let held = outcome.metrics.len().saturating_sub(1).max(1);
    let root = SVGBackend::new(path, (520 * held as u32, 460)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let front = pareto(&outcome.history);
    // worst group's ratio of metric m (the constraint that matters), and the mean objective
    let worst = |e: &super::Evaluation, m: usize| {
        e.ratios
            .iter()
            .map(|r| r[m])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    for (panel, area) in root.split_evenly((1, held)).iter().enumerate() {
        let m = panel + 1;
        let points: Vec<(f64, f64, bool)> = outcome
            .history
            .iter()
            .enumerate()
            .map(|(i, e)| {
                (
                    worst(e, m.min(outcome.metrics.len() - 1)),
                    e.objective,
                    front.contains(&i),
                )
            })
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        let span = |f: fn(&(f64, f64, bool)) -> f64| {
            let lo = points.iter().map(f).fold(1.0f64, f64::min);
            let hi = points.iter().map(f).fold(1.0f64, f64::max);
            let pad = 0.05 * (hi - lo).max(1e-3);
            (lo - pad)..(hi + pad)
        };
        let x_name = outcome.metrics.get(m).cloned().unwrap_or_default();
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{} vs {x_name} (RMS / passive)", outcome.metrics[0]),
                ("sans-serif", 16),
            )
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(span(|p| p.0), span(|p| p.1))
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(format!("{x_name}, worst scenario"))
            .y_desc(format!("{}, mean over scenarios", outcome.metrics[0]))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let explored = points
            .iter()
            .filter(|p| !p.2)
            .map(|p| Circle::new((p.0, p.1), 2, BLUE.mix(0.4).filled()));
        chart
            .draw_series(explored)
            .map_err(|e| err(e.to_string()))?
            .label("explored")
            .legend(|(x, y)| Circle::new((x, y), 3, BLUE.filled()));
        let best = points
            .iter()
            .filter(|p| p.2)
            .map(|p| Circle::new((p.0, p.1), 4, RED.filled()));
        chart
            .draw_series(best)
            .map_err(|e| err(e.to_string()))?
            .label("Pareto front")
            .legend(|(x, y)| Circle::new((x, y), 4, RED.filled()));
        let passive = std::iter::once(Cross::new((1.0, 1.0), 6, BLACK.stroke_width(2)));
        chart
            .draw_series(passive)
            .map_err(|e| err(e.to_string()))?
            .label("passive")
            .legend(|(x, y)| Cross::new((x, y), 5, BLACK));
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))
}
