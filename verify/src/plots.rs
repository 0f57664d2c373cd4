//! SVG figures with plotters: time responses (Figs 8/11), weight curves
//! (Figs 9/12), road inputs (Figs 7/10) and the Table 1 sweep (Figs 3–5).

use std::path::Path;

use plotters::prelude::*;

use crate::error::{Result, VerifyError};
use crate::report::{Column, sig4};
use crate::sim::Run;
use crate::sweep::SweepResult;

/// One named curve.
pub type Curve = (String, Vec<(f64, f64)>);

/// One panel of a figure: a title, axis labels and its curves.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Panel caption.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The curves.
    pub curves: Vec<Curve>,
}

/// Draw `panels` stacked vertically into an SVG at `path`.
pub fn draw(path: &Path, panels: &[Panel]) -> Result<()> {
    draw_points(path, panels, false)
}

/// [`draw`], each curve's points marked (`markers`: points alone, no line between them — a
/// scatter of plants drawn at random) or joined by lines.
pub fn draw_points(path: &Path, panels: &[Panel], markers: bool) -> Result<()> {
    let err = |e: String| VerifyError::Plot {
        path: spec::text::escape_path(path),
        reason: e,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| VerifyError::Io {
            path: spec::text::escape_path(dir),
            source,
        })?;
    }
    let height = 280 * panels.len().max(1) as u32;
    let root = SVGBackend::new(path, (900, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (panel, area) in panels.iter().zip(&areas) {
        draw_panel(area, panel, markers).map_err(err)?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel,
    markers: bool,
) -> std::result::Result<(), String> {
    let off_scale = off_scale(&panel.curves);
    let points = || {
        panel
            .curves
            .iter()
            .enumerate()
            .filter(|(i, _)| off_scale != Some(*i))
            .flat_map(|(_, c)| c.1.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in points() {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if x0.is_nan() || x1.is_nan() || x0 >= x1 {
        (x0, x1) = (x0.min(0.0) - 0.5, x1.max(0.0) + 0.5);
    }
    let pad = if y1 > y0 {
        0.05 * (y1 - y0)
    } else {
        0.5 * y0.abs().max(1e-9)
    };
    // room above the curves for the legend (upper right, one row per curve)
    let legend = LEGEND_ROW * panel.curves.len() as f64 * (y1 - y0 + 2.0 * pad);
    let (y0, y1) = (y0 - pad, y1 + pad + legend);
    let (x0, x1, y0, y1) = if x0.is_finite() && y0.is_finite() {
        (x0, x1, y0, y1)
    } else {
        (0.0, 1.0, 0.0, 1.0)
    };
    let ((x0, x1), (y0, y1)) = (plottable(x0, x1), plottable(y0, y1));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .draw()
        .map_err(|e| e.to_string())?;
    // A finite point far outside a repaired range would map past i32's pixels (plotters
    // adds them unchecked): held one axis width beyond the panel (inside a sane range
    // every point is already, so nothing moves).
    let hold = |v: f64, lo: f64, hi: f64| {
        if v.is_finite() {
            v.clamp(lo - (hi - lo), hi + (hi - lo))
        } else {
            v
        }
    };
    for (i, (name, data)) in panel.curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let name = if off_scale == Some(i) {
            format!("{name} (off scale: peaks at {:.3e})", peak(data))
        } else {
            name.clone()
        };
        let points = data
            .iter()
            .map(|&(x, y)| (hold(x, x0, x1), hold(y, y0, y1)));
        if markers {
            let finite: Vec<(f64, f64)> = points
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            chart
                .draw_series(
                    finite
                        .into_iter()
                        .map(|p| Circle::new(p, 3, color.filled())),
                )
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
        } else {
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

/// How many times the next largest curve's peak one curve must exceed to be drawn off scale.
const OFF_SCALE: f64 = 20.0;

/// Largest finite `|y|` of a curve (0 when it has none).
fn peak(data: &[(f64, f64)]) -> f64 {
    data.iter()
        .map(|p| p.1.abs())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
}

/// The curve whose peak exceeds every other's by more than [`OFF_SCALE`] times (a baseline
/// that diverges, such as the passive run of an unstable plant), if there is one among at
/// least two curves: the axis is scaled to the others, so that they do not flatten to lines,
/// and the outlier, held one axis height beyond the panel, is labelled off scale.
fn off_scale(curves: &[Curve]) -> Option<usize> {
    if curves.len() < 2 {
        return None;
    }
    let peaks: Vec<f64> = curves.iter().map(|c| peak(&c.1)).collect();
    let (top, &largest) = peaks.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
    let next = peaks
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != top)
        .map(|(_, v)| *v)
        .fold(0.0, f64::max);
    (next > 0.0 && largest > OFF_SCALE * next).then_some(top)
}

/// The share of a panel's height one legend row takes (the legend sits above the curves, in
/// room added to the top of the y range).
const LEGEND_ROW: f64 = 0.08;

/// Largest magnitude of an axis end: the tick computation of plotters works on the range's
/// width and its powers of ten, which overflow near `f64::MAX`.
const AXIS_LIMIT: f64 = 1e300;

/// Narrowest axis relative to its magnitude: plotters refines its tick spacing by tenths
/// until the ticks are dense enough, which never happens (the spacing underflows to zero,
/// then NaN, and the loop runs forever) when the width is lost in the ends' rounding.
const AXIS_RELATIVE_WIDTH: f64 = 1e-9;

/// An axis range `lo..hi` plotters can label in finitely many steps: the same range when it
/// is finite, within `±AXIS_LIMIT` and at least `AXIS_RELATIVE_WIDTH` of its magnitude wide
/// (every range of a sane run: the figures do not change); otherwise clamped to
/// `±AXIS_LIMIT` and widened about its middle. Points outside are drawn off the panel.
pub fn plottable(lo: f64, hi: f64) -> (f64, f64) {
    let magnitude = lo.abs().max(hi.abs());
    if lo.is_finite()
        && hi.is_finite()
        && magnitude <= AXIS_LIMIT
        && hi - lo >= AXIS_RELATIVE_WIDTH * magnitude
        && hi > lo
    {
        return (lo, hi);
    }
    let clamp = |v: f64| {
        if v.is_nan() {
            0.0
        } else {
            v.clamp(-AXIS_LIMIT, AXIS_LIMIT)
        }
    };
    let (lo, hi) = (clamp(lo.min(hi)), clamp(hi.max(lo)));
    let magnitude = lo.abs().max(hi.abs());
    let least = (AXIS_RELATIVE_WIDTH * magnitude).max(f64::MIN_POSITIVE);
    if hi - lo >= least {
        return (lo, hi);
    }
    let middle = 0.5 * lo + 0.5 * hi;
    (middle - least, middle + least)
}

/// Every `stride`-th point so that a curve has at most about 2000 points.
fn thin<T: Copy>(v: &[T]) -> impl Iterator<Item = T> + '_ {
    let stride = (v.len() / 2000).max(1);
    v.iter().step_by(stride).copied()
}

/// Road input `zr(t)` of a scenario (Figs 7/10); for a car (`wheels`: the names of its
/// disturbances, empty otherwise) the road under every wheel, one curve each.
pub fn road(path: &Path, run: &Run, wheels: &[String]) -> Result<()> {
    let curves = if wheels.is_empty() {
        let data: Vec<(f64, f64)> =
            thin(&run.samples.iter().map(|s| (s.t, s.zr)).collect::<Vec<_>>()).collect();
        vec![("zr".into(), data)]
    } else {
        wheels
            .iter()
            .enumerate()
            .map(|(r, name)| {
                let data: Vec<(f64, f64)> = run
                    .samples
                    .iter()
                    .map(|s| (s.t, s.roads.get(r).copied().unwrap_or(f64::NAN)))
                    .collect();
                (name.clone(), thin(&data).collect())
            })
            .collect()
    };
    draw(
        path,
        &[Panel {
            title: format!("Road \u{201c}{}\u{201d}", run.scenario),
            x_label: "t (s)".into(),
            y_label: "zr (m)".into(),
            curves,
        }],
    )
}

/// The disturbance signal `w(t)` of a scenario that is not a road, labelled with
/// the spec's disturbance label and unit.
pub fn disturbance(path: &Path, run: &Run, label: &str) -> Result<()> {
    let data: Vec<(f64, f64)> =
        thin(&run.samples.iter().map(|s| (s.t, s.w)).collect::<Vec<_>>()).collect();
    draw(
        path,
        &[Panel {
            title: format!("Disturbance \u{201c}{}\u{201d}", run.scenario),
            x_label: "t (s)".into(),
            y_label: label.to_string(),
            curves: vec![(label.to_string(), data)],
        }],
    )
}

/// Time responses of every controller on one scenario, one panel per column (Figs 8/11).
pub fn responses(path: &Path, runs: &[&Run], columns: &[Column], outputs: &[String]) -> Result<()> {
    let panels: Vec<Panel> = columns
        .iter()
        .filter_map(|c| {
            let l = outputs.iter().position(|o| *o == c.output)?;
            let curves = runs
                .iter()
                .map(|r| {
                    let pts: Vec<(f64, f64)> = r.samples.iter().map(|s| (s.t, s.y[l])).collect();
                    (r.name(), thin(&pts).collect())
                })
                .collect();
            Some(Panel {
                title: format!(
                    "{} — scenario \u{201c}{}\u{201d}",
                    c.label,
                    runs.first().map_or("", |r| r.scenario.as_str())
                ),
                x_label: "t (s)".into(),
                y_label: c.label.clone(),
                curves,
            })
        })
        .collect();
    draw(path, &panels)
}

/// The weights a controller used over a run, one panel per weight that varies (Figs 9/12).
pub fn weights(path: &Path, run: &Run) -> Result<()> {
    let panels: Vec<Panel> = run
        .weight_names
        .iter()
        .enumerate()
        .filter_map(|(i, name)| {
            let pts: Vec<(f64, f64)> = run
                .decisions
                .iter()
                .enumerate()
                .filter_map(|(k, d)| Some((k as f64 * run.period, *d.weights.get(i)?)))
                .collect();
            let varies = pts.iter().any(|p| p.1 != pts[0].1);
            varies.then(|| Panel {
                title: format!(
                    "{name} ({}, road \u{201c}{}\u{201d})",
                    run.name(),
                    run.scenario
                ),
                x_label: "t (s)".into(),
                y_label: name.clone(),
                curves: vec![(name.clone(), thin(&pts).collect())],
            })
        })
        .collect();
    if panels.is_empty() {
        return Ok(());
    }
    draw(path, &panels)
}

/// Figs 3–5: for one column, the RMS against every swept weight, each weight's
/// range scaled to [0, 1] on the horizontal axis (as the paper does).
pub fn sweep(path: &Path, result: &SweepResult, column: &Column) -> Result<()> {
    let curves = result
        .series
        .iter()
        .map(|s| {
            let (lo, hi) = (
                s.points.first().map_or(0.0, |p| p.value),
                s.points.last().map_or(1.0, |p| p.value),
            );
            let span = if hi > lo { hi - lo } else { 1.0 };
            let pts = s
                .points
                .iter()
                .map(|p| {
                    (
                        (p.value - lo) / span,
                        p.metrics.output(&column.output).map_or(f64::NAN, |o| o.rms),
                    )
                })
                .collect();
            (format!("{} ({} … {})", s.weight, sig4(lo), sig4(hi)), pts)
        })
        .collect();
    draw(
        path,
        &[Panel {
            title: format!(
                "RMS {} against each weight — road \u{201c}{}\u{201d}",
                column.label, result.scenario
            ),
            x_label: "weight, scaled over its sweep range".into(),
            y_label: format!("RMS {}", column.label),
            curves,
        }],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;
    use std::time::Duration;

    /// The y-axis tick labels of an SVG panel, as numbers.
    fn y_ticks(svg: &str) -> Vec<f64> {
        svg.split("<text")
            .filter(|t| t.contains("text-anchor=\"end\""))
            .filter_map(|t| t.split('>').nth(1)?.split('<').next()?.trim().parse().ok())
            .collect()
    }

    #[test]
    fn titles_are_plain_text_and_the_legend_has_room_above_the_curves() {
        let dir = std::env::temp_dir().join(format!("plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.svg");
        let curve = |k: f64| -> Vec<(f64, f64)> {
            (0..100)
                .map(|i| (i as f64 * 0.01, k * (i as f64 * 0.1).sin()))
                .collect()
        };
        let panel = Panel {
            title: "Road \u{201c}bump\u{201d}".into(),
            x_label: "t (s)".into(),
            y_label: "y".into(),
            curves: (1..=4)
                .map(|k| (format!("c{k}"), curve(k as f64)))
                .collect(),
        };
        draw(&path, &[panel]).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(!svg.contains('`') && svg.contains("bump"), "{svg}");
        // the axis reaches well above the highest curve (4.0): room for four legend rows
        let top = y_ticks(&svg).into_iter().fold(f64::MIN, f64::max);
        assert!(top >= 5.5, "highest tick {top}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A diverging baseline (peaks 1e6) among controllers of peak ~1: the axis follows the
    /// controllers and the baseline is labelled off scale; curves of like size keep the one
    /// axis over them all.
    #[test]
    fn a_diverging_curve_does_not_flatten_the_others() {
        let dir = std::env::temp_dir().join(format!("plots-off-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.svg");
        let grow = |k: f64| -> Vec<(f64, f64)> {
            (0..100)
                .map(|i| (i as f64 * 0.01, k * (i as f64 * 0.14).exp()))
                .collect()
        };
        let wave = |k: f64| -> Vec<(f64, f64)> {
            (0..100)
                .map(|i| (i as f64 * 0.01, k * (i as f64 * 0.1).sin()))
                .collect()
        };
        let curves = vec![
            ("passive".to_string(), grow(1.0)),
            ("mpc".to_string(), wave(1.0)),
            ("lqr".to_string(), wave(0.5)),
        ];
        assert_eq!(off_scale(&curves), Some(0));
        let panel = Panel {
            title: "t".into(),
            x_label: "t (s)".into(),
            y_label: "y".into(),
            curves,
        };
        draw(&path, &[panel]).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        let top = y_ticks(&svg).into_iter().fold(f64::MIN, f64::max);
        assert!(
            top < 10.0,
            "the axis reaches {top}: scaled to the diverging curve"
        );
        assert!(svg.contains("passive (off scale"), "{svg}");
        // like sizes: no curve is off scale
        assert_eq!(
            off_scale(&[("a".into(), wave(1.0)), ("b".into(), wave(15.0))]),
            None
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn plottable_keeps_sane_ranges_and_repairs_the_rest() {
        for (lo, hi) in [(0.0, 1.0), (-0.07, 0.07), (1e-300, 2e-300), (-1e299, 1e300)] {
            assert_eq!(plottable(lo, hi), (lo, hi));
        }
        for (lo, hi) in [
            (-1e308, 1e308),
            (f64::NEG_INFINITY, f64::INFINITY),
            (1e10, 1e10 + 1e-5),
            (5.0, 5.0),
            (f64::NAN, 1.0),
            (3.0, 2.0),
        ] {
            let (a, b) = plottable(lo, hi);
            let m = a.abs().max(b.abs());
            assert!(
                a.is_finite() && b.is_finite() && b > a,
                "{lo}..{hi}: {a}..{b}"
            );
            assert!(
                m <= 1.001 * AXIS_LIMIT && b - a >= AXIS_RELATIVE_WIDTH * m,
                "{lo}..{hi}"
            );
        }
    }

    /// Figures of hostile curves finish (plotters loops forever on a range whose width is
    /// lost in its ends' rounding, or that overflows).
    #[test]
    fn hostile_curves_are_drawn_in_finite_time() {
        let dir = std::env::temp_dir().join(format!("verify-plots-{}", std::process::id()));
        let curves: Vec<Vec<(f64, f64)>> = vec![
            vec![(0.0, 1e308), (1.0, -1e308)],
            vec![(0.0, f64::MAX), (0.5, f64::MAX), (1.0, f64::MAX)],
            vec![(0.0, 1e10), (1.0, 1e10 + 1e-5)],
            vec![(0.0, 8.6e306), (0.001, 1.744e308), (0.002, f64::INFINITY)],
            vec![(0.0, f64::NAN), (1.0, f64::INFINITY)],
            vec![(1e300, 1.0), (1e300 + 1e290, 2.0)],
            vec![(0.0, 1e-310), (1.0, 2e-310)],
            vec![],
        ];
        for (k, data) in curves.into_iter().enumerate() {
            let path = dir.join(format!("hostile_{k}.svg"));
            let (tx, rx) = mpsc::channel();
            let panel = Panel {
                title: format!("case {k}"),
                x_label: "t".into(),
                y_label: "y".into(),
                curves: vec![("y".into(), data.clone())],
            };
            std::thread::spawn(move || {
                let _ = tx.send(draw(&path, &[panel]).map_err(|e| e.to_string()));
            });
            match rx.recv_timeout(Duration::from_secs(20)) {
                Ok(r) => assert!(r.is_ok(), "case {k} ({data:?}): {r:?}"),
                Err(_) => panic!("case {k} ({data:?}): plotting does not finish"),
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
