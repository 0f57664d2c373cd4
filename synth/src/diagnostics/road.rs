//! Road velocity `w = żr` of the spec scenarios (§7), for the passive check.
//!
//! This is a diagnostic approximation: verify owns the reference simulator.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use spec::Road;
use std::f64::consts::PI;

/// At most this many white-noise samples are drawn.
const MAX_NOISE_SAMPLES: usize = 4_000_000;

/// A road as a velocity source.
#[derive(Debug, Clone, PartialEq)]
pub enum RoadVelocity {
    /// `żr = (H/2)(2πv/L) sin(2πv(t − t0)/L)` for `0 ≤ t − t0 ≤ L/v`.
    Bump {
        /// Amplitude `(H/2)(2πv/L)`, m/s.
        amplitude: f64,
        /// Angular frequency `2πv/L`, rad/s.
        omega: f64,
        /// Start t0, s.
        start: f64,
        /// Duration `L/v`, s.
        length: f64,
    },
    /// `żr = −a zr + b ξ(t)`, ξ held over `step`, `a = 2π n00 v`, `b = 2π n0 √(Gq v)`.
    Random {
        /// `2π n00 v`.
        a: f64,
        /// `2π n0 √(Gq v)`.
        b: f64,
        /// Noise sample time, s.
        step: f64,
        /// ξ samples, variance `power / step`.
        noise: Vec<f64>,
    },
    /// Slope of the linearly interpolated profile (zero outside it).
    Csv {
        /// `(time, zr)` samples, sorted by time.
        samples: Vec<(f64, f64)>,
    },
}

impl RoadVelocity {
    /// Prepares the road for a run of `duration` seconds.
    pub fn new(road: &Road, duration: f64) -> Self {
        match road {
            Road::Bump {
                height,
                length,
                speed,
                start,
            } => {
                let omega = 2.0 * PI * speed / length;
                RoadVelocity::Bump {
                    amplitude: height / 2.0 * omega,
                    omega,
                    start: *start,
                    length: length / speed,
                }
            }
            Road::Random {
                gq,
                n0,
                n00,
                speed,
                noise_step,
                noise_power,
                seed,
            } => {
                let count = (duration / noise_step).ceil();
                let count = if count.is_finite() && count >= 0.0 {
                    (count as usize + 1).min(MAX_NOISE_SAMPLES)
                } else {
                    0
                };
                let mut rng = ChaCha8Rng::seed_from_u64(*seed);
                let noise = match Normal::new(0.0, (noise_power / noise_step).sqrt()) {
                    Ok(d) => (0..count).map(|_| d.sample(&mut rng)).collect(),
                    Err(_) => Vec::new(),
                };
                RoadVelocity::Random {
                    a: 2.0 * PI * n00 * speed,
                    b: 2.0 * PI * n0 * (gq * speed).sqrt(),
                    step: *noise_step,
                    noise,
                }
            }
            Road::Csv { samples, .. } => RoadVelocity::Csv {
                samples: samples.clone(),
            },
            Road::Signal(signal) => RoadVelocity::Csv {
                samples: signal.integral_knots(duration),
            },
        }
    }

    /// `żr` at time `t`, with the road height `zr` (random road) and the
    /// noise sample held from `hold` (the start of the integration step).
    pub fn velocity(&self, t: f64, hold: f64, zr: f64) -> f64 {
        match self {
            RoadVelocity::Bump {
                amplitude,
                omega,
                start,
                length,
            } => {
                let s = t - start;
                if (0.0..=*length).contains(&s) {
                    amplitude * (omega * s).sin()
                } else {
                    0.0
                }
            }
            RoadVelocity::Random { a, b, step, noise } => {
                let k = (hold / step + 1e-9).floor();
                let xi = if k >= 0.0 {
                    noise.get(k as usize).copied().unwrap_or(0.0)
                } else {
                    0.0
                };
                -a * zr + b * xi
            }
            RoadVelocity::Csv { samples } => {
                let i = samples.partition_point(|s| s.0 <= t);
                if i == 0 || i == samples.len() {
                    return 0.0;
                }
                let ((t0, z0), (t1, z1)) = (samples[i - 1], samples[i]);
                if t1 > t0 { (z1 - z0) / (t1 - t0) } else { 0.0 }
            }
        }
    }
}
