//! Random controller inputs inside the constraint region, for the worst-case
//! iteration count.
//!
//! A state is drawn uniformly from a box and kept when every output
//! constraint holds at it, `|g·(C_l x + D_l u(k−1))| ≤ M`. Along a state that a
//! constraint bounds alone (a row `g·C_l` with one non-zero entry and no
//! feedthrough: the suspension and tire deflections) the box is that bound;
//! along the others (the velocities, which no constraint bounds) it is
//! [`ENVELOPE_MARGIN`] times the largest magnitude seen in the recorded
//! closed-loop runs. `u(k−1)` is uniform in `±input_max`, the preview uniform
//! in ±(largest recorded preview).

use rand::Rng;
use spec::Spec;

use super::record::{Recorded, Trajectory};

/// Box half-width along unconstrained states, relative to the recorded envelope.
pub const ENVELOPE_MARGIN: f64 = 1.5;

/// One output bound `|g·(c·x + d·u)| ≤ max`.
#[derive(Debug, Clone, PartialEq)]
struct Bound {
    c: Vec<f64>,
    d: f64,
    max: f64,
}

/// The sampling box and the constraints a sample must satisfy.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Half-width of the box along each state.
    pub half_width: Vec<f64>,
    /// Bound on `|u(k−1)|`.
    pub u_max: f64,
    /// Bound on each `|w(k+j)|` of the preview.
    pub preview_max: f64,
    /// Preview length.
    pub np: usize,
    bounds: Vec<Bound>,
}

impl Region {
    /// The region of `spec`, the box sized from `runs` (recorded on its roads).
    pub fn new(spec: &Spec, runs: &[&Trajectory]) -> Region {
        let n = spec.plant.states.len();
        let bounds: Vec<Bound> = spec
            .mpc
            .constraints
            .outputs
            .iter()
            .map(|oc| Bound {
                c: spec.plant.c[oc.output]
                    .iter()
                    .map(|v| oc.gain * v)
                    .collect(),
                // the benchmarks' controllers have one input
                d: oc.gain * spec.plant.d[oc.output].first().copied().unwrap_or(0.0),
                max: oc.max,
            })
            .collect();
        let mut envelope = vec![0.0_f64; n];
        let mut preview_max = 0.0_f64;
        for step in runs.iter().flat_map(|r| &r.steps) {
            for (e, x) in envelope.iter_mut().zip(&step.x) {
                *e = e.max(x.abs());
            }
            preview_max = step.preview.iter().fold(preview_max, |m, w| m.max(w.abs()));
        }
        let half_width = (0..n)
            .map(|i| {
                let alone = bounds.iter().filter(|b| {
                    b.d == 0.0 && b.c[i] != 0.0 && (0..n).all(|j| j == i || b.c[j] == 0.0)
                });
                alone
                    .map(|b| b.max / b.c[i].abs())
                    .reduce(f64::min)
                    .unwrap_or(ENVELOPE_MARGIN * envelope[i])
            })
            .collect();
        Region {
            half_width,
            u_max: spec
                .mpc
                .constraints
                .input_max
                .first()
                .copied()
                .unwrap_or(0.0),
            preview_max,
            np: spec.mpc.np,
            bounds,
        }
    }

    /// Whether every output constraint holds at `(x, u(k−1))`.
    pub fn contains(&self, x: &[f64], u_prev: f64) -> bool {
        self.bounds.iter().all(|b| {
            let y: f64 = b.c.iter().zip(x).map(|(c, x)| c * x).sum::<f64>() + b.d * u_prev;
            y.abs() <= b.max
        })
    }

    /// A uniform sample of the box that lies in the region (rejection; `None`
    /// after 10 000 rejections).
    pub fn sample(&self, rng: &mut impl Rng) -> Option<Recorded> {
        let mut symmetric = |half: f64| {
            if half > 0.0 {
                rng.random_range(-half..=half)
            } else {
                0.0
            }
        };
        for _ in 0..10_000 {
            let x: Vec<f64> = self.half_width.iter().map(|h| symmetric(*h)).collect();
            let u_prev = symmetric(self.u_max);
            if self.contains(&x, u_prev) {
                let preview = (0..self.np).map(|_| symmetric(self.preview_max)).collect();
                return Some(Recorded {
                    x,
                    u_prev: vec![u_prev],
                    preview,
                });
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use verify::controllers::ControllerKind;
    use verify::fixture::paper_vehicle;

    fn run(x: Vec<f64>) -> Trajectory {
        Trajectory {
            spec: "fixture".into(),
            scenario: "s".into(),
            controller: ControllerKind::Passive,
            steps: vec![Recorded {
                x,
                u_prev: vec![0.0],
                preview: vec![0.5; 10],
            }],
            decisions: Vec::new(),
        }
    }

    /// Quarter car: the deflections are boxed by their own bounds (0.06 m and
    /// 4300 N / kt), the velocities by 1.5 × the recorded envelope.
    #[test]
    fn box_of_the_quarter_car() {
        let spec = paper_vehicle();
        let t = run(vec![0.2, -0.4, 0.01, 0.001]);
        let r = Region::new(&spec, &[&t]);
        let expect = [0.3, 0.6, 0.06, 4300.0 / 185_000.0];
        for (h, e) in r.half_width.iter().zip(expect) {
            assert!((h - e).abs() < 1e-12, "{:?}", r.half_width);
        }
        assert_eq!(r.preview_max, 0.5);
        assert!(r.contains(&[9.0, 9.0, 0.059, 0.02], 0.0));
        assert!(!r.contains(&[0.0, 0.0, 0.061, 0.0], 0.0));
        assert!(!r.contains(&[0.0, 0.0, 0.0, -0.024], 0.0));
    }

    /// Every sample is inside the box and the region, and the samples fill the box
    /// (some land near each face).
    #[test]
    fn samples_fill_the_region() {
        let spec = paper_vehicle();
        let t = run(vec![0.2, -0.4, 0.01, 0.001]);
        let r = Region::new(&spec, &[&t]);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut extreme = vec![0.0_f64; 4];
        for _ in 0..2000 {
            let s = r.sample(&mut rng).unwrap();
            assert!(r.contains(&s.x, s.u_prev[0]));
            assert!(s.u_prev[0].abs() <= 3000.0);
            assert!(s.preview.iter().all(|w| w.abs() <= 0.5));
            for ((e, x), h) in extreme.iter_mut().zip(&s.x).zip(&r.half_width) {
                assert!(x.abs() <= *h);
                *e = e.max(x.abs() / h);
            }
        }
        assert!(extreme.iter().all(|e| *e > 0.99), "{extreme:?}");
    }
}
