//! The T–S fuzzy layer's evaluation (§6, Tables 2–5): triangular memberships of the two
//! scheduling signals, the rules they fire, and the weighted mean of the zero-order
//! consequents. The emitted `schedule` computes the two signals from its input and calls
//! these with its tables (`ROW_PEAKS`, `COL_PEAKS`, `TABLES`, `TABLE_GAINS`,
//! `TABLE_WEIGHTS`). Always inlined: each module's call then folds its constant tables, as
//! the emitted code did before this crate held it.

// Index loops mirror the math (and the emitted code before this crate).
#![allow(clippy::needless_range_loop)]

use super::real::Real;

/// `|x|` by comparison (the sign of a zero is kept: the membership is the same).
#[inline(always)]
fn abs<T: Real>(x: T) -> T {
    if x < T::ZERO { -x } else { x }
}

/// Triangular memberships `max(0, 1 − |e − p_a| / width)` of `e` clamped to `[lo, hi]`
/// (§6): neighbours overlap at 0.5, they sum to 1.
#[inline(always)]
pub fn memberships<T: Real, const N: usize>(
    e: T,
    peaks: &[T; N],
    lo: T,
    hi: T,
    width: T,
) -> [T; N] {
    let e = if e < lo {
        lo
    } else if e > hi {
        hi
    } else {
        e
    };
    let mut mu = [T::ZERO; N];
    // one division, folded at compile time for the module's constant width
    let per_width = T::ONE / width;
    for a in 0..N {
        let dist = abs(e - peaks[a]) * per_width;
        mu[a] = if dist < T::ONE {
            T::ONE - dist
        } else {
            T::ZERO
        };
    }
    mu
}

/// The index range `lo..hi` holding every nonzero membership of `mu` (empty when all are
/// zero): with triangular sets that overlap only their neighbours, at most two (three when
/// `e` sits within rounding of a peak). The rules outside it fire with weight 0 exactly.
#[inline(always)]
pub fn support<T: Real, const N: usize>(mu: &[T; N]) -> (usize, usize) {
    let mut lo = N;
    let mut hi = 0;
    for a in 0..N {
        if mu[a] > T::ZERO {
            lo = lo.min(a);
            hi = a + 1;
        }
    }
    (lo.min(hi), hi)
}

/// For each table `t`: `weights[targets[t]] = gains[t] · Σ μ_r μ_c P_t[r][c] / Σ μ_r μ_c` over
/// the active rules (both memberships nonzero, ≤ 2 × 2 of them; the others add exactly zero).
/// The firing strengths, hence `Σ μ_r μ_c`, are the same for every table: its reciprocal is
/// taken once. A weight whose mean is not finite, every weight when no rule fires, and a
/// target outside `weights` keep their value.
#[inline(always)]
pub fn weighted_means<T: Real, const R: usize, const C: usize, const NT: usize, const NW: usize>(
    mu_r: &[T; R],
    mu_c: &[T; C],
    tables: &[[[T; C]; R]; NT],
    gains: &[T; NT],
    targets: &[usize; NT],
    weights: &mut [T; NW],
) {
    let (r0, r1) = support(mu_r);
    let (c0, c1) = support(mu_c);
    let mut den = T::ZERO;
    for r in r0..r1 {
        for c in c0..c1 {
            if let (Some(m_r), Some(m_c)) = (mu_r.get(r), mu_c.get(c)) {
                den += *m_r * *m_c;
            }
        }
    }
    if den.is_nan() || den <= T::ZERO {
        return;
    }
    let per_den = T::ONE / den;
    for t in 0..NT {
        let mut num = T::ZERO;
        for r in r0..r1 {
            for c in c0..c1 {
                let rule = tables[t].get(r).and_then(|row| row.get(c));
                if let (Some(p), Some(m_r), Some(m_c)) = (rule, mu_r.get(r), mu_c.get(c)) {
                    num += *m_r * *m_c * *p;
                }
            }
        }
        let value = gains[t] * num * per_den;
        match weights.get_mut(targets[t]) {
            Some(w) if value.is_finite() => *w = value,
            _ => {}
        }
    }
}
