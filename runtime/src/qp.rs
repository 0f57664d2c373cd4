//! Dense dual active-set QP solver (Goldfarb–Idnani / DAQP style, LDLᵀ, no square roots).
//!
//! Solves `min ½ zᵀHz + fᵀz  s.t.  A z ≤ b` for a symmetric positive definite `H`
//! (only its lower triangle is read) by working on the dual
//! `min ½ λᵀMλ + dᵀλ, λ ≥ 0` with `M = Â H⁻¹ Âᵀ`, `d = b̂ + Â H⁻¹ f`, where `Â`, `b̂` are
//! `A`, `b` with every row divided by its largest absolute entry. The primal slack of row `i` is
//! `b̂ᵢ − âᵢᵀz = (Mλ + d)ᵢ` and the primal solution `z = −H⁻¹(f + Âᵀλ)`.
//!
//! With `H = L D Lᵀ` and `vᵢ = L⁻¹ âᵢ`, `Mᵢⱼ = vᵢᵀ D⁻¹ vⱼ` is formed on demand, and `vᵢ` only
//! for the working rows; `dᵢ` only for the working rows too (kept beside `vᵢ`), and the other
//! rows enter through their slacks at the current multipliers,
//! `(Mλ + d)ᵢ = b̂ᵢ + âᵢᵀ y` with `y = −z = L⁻ᵀ D⁻¹ (L⁻¹f + Σ λₖ v_wₖ)`: one `NC × NV` product
//! per check of the rows, and none to set up. The working
//! set `W` (at most `NV` constraints, linearly independent) carries its own `LDLᵀ` factor of
//! `M_WW`: a row is appended when a constraint is added and the trailing rows are refactored
//! when one is dropped. A constraint that would make `M_WW` singular is handled by a step
//! along the null-space direction of `M_WW`; when no working constraint blocks that step the
//! dual is unbounded and the primal infeasible (Arnström, Bemporad, Axehill, "A dual
//! active-set solver for embedded quadratic programming using recursive LDLᵀ updates",
//! IEEE TAC 2022).
//!
//! The dual iterations end when no row off the working set is violated. The working rows'
//! slacks, zero in exact arithmetic, are read in that same check of the rows (each enters
//! its scan for the smallest slack as `−|μᵢ|`, so one comparison finds a violated row or a
//! working row that is off); when one is off by more than `PRIMAL_TOL` (multipliers so
//! large, on badly scaled rows, that the rounding of `z = −H⁻¹(f + Âᵀλ)` exceeds it) the
//! working-set solve is refined — at most two steps, each correcting `λ` and `z` by the
//! solution of `M_WW δ = −μ_W` — and every row checked again; a row still violated makes
//! the answer `IterationLimit`, never `Optimal`. On a well-scaled QP nothing is refined and
//! no bit changes. Nor is an answer that is not finite (finite data near the float range
//! whose products overflow) ever `Optimal`: it is `NonFinite`.
//!
//! The working set of one solve warm-starts the next; it is validated on entry (dependent
//! constraints are skipped, constraints whose multipliers come out negative are dropped by
//! zero-length dual steps). No allocation, no recursion, every loop bounded by `NV`, `NC` or
//! the iteration limit, and no panic path: run-time indices (working-set entries, the
//! working-set size) are read through `get` or clamped to the array length, so no bounds
//! check is left in the code.
//!
//! [`solve_normalized`] takes the rows already normalized (`Â` and the reciprocal row norms),
//! for a caller whose `A` is a constant; [`solve`] normalizes them itself. [`solve_factored`]
//! takes `H` as its factor ([`Factor`]) and trusts the constant rows: a generated controller
//! factors `H` once per step (or, for a constant `H`, at generation time) and shares the factor
//! between its solves, and its `Â` and row scales were checked finite and non-negative when
//! the module was generated, so only `f` and `b` are checked at run time. It reads the rows
//! through [`Rows`]: a dense array, or [`PairedRows`], which stores the move entries that a
//! constraint's upper and lower row share (up to sign) once. [`solve_factored_again`] is the
//! same for a constant `H` and constant rows: the working set's factor is kept from one solve
//! to the next instead of rebuilt.
//!
//! [`solve_box`] solves the same QP when every row bounds a single variable (a box) by
//! projected coordinate descent: slower to converge than the active-set method, but free of
//! the dual's absolute tolerances, so it cannot fail on finite data however large — the
//! last resort of a controller whose input-bounds fallback failed numerically.

// Index loops mirror the math.
#![allow(clippy::needless_range_loop)]

use super::real::Real;
use super::support::all_finite;

/// Outcome of a QP solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// Optimal to the tolerances: multipliers non-negative and every row, the working rows
    /// included, within `PRIMAL_TOL` at the returned `z` (normalized rows).
    Optimal,
    /// The constraints cannot all hold (the dual is unbounded).
    Infeasible,
    /// The iteration limit was reached before optimality — or the dual iterations ended at a
    /// working set whose own rows, after two steps of iterative refinement of its solve,
    /// still miss `PRIMAL_TOL` at the returned `z` (rounding of huge multipliers on badly
    /// scaled rows): not optimal to the tolerances, which callers treat alike.
    IterationLimit,
    /// A pivot of `H = L D Lᵀ` is not positive: `H` is not positive definite.
    NotConvex,
    /// `H`, `f`, `A` or `b` contains NaN or an infinity (or a row scale of
    /// [`solve_normalized`] is negative) — or the data are finite but the answer is not: the
    /// iterations ended with no row violated at a `z` holding NaN or an infinity (data near
    /// the float type's range, whose products overflow). A solved status always carries a
    /// finite `z`.
    NonFinite,
}

/// Solution of one QP solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpResult<T: Real, const NV: usize> {
    /// The minimizer (the last iterate unless `status` is `Optimal`; zero on `NotConvex`
    /// and `NonFinite`). Finite whenever `status` is `Optimal`.
    pub z: [T; NV],
    /// How the solve ended.
    pub status: QpStatus,
    /// Outer dual active-set iterations: each adds or drops a working constraint (a
    /// dependent addition may drop several) or finishes.
    pub iterations: u32,
}

/// `H = L D Lᵀ` of a symmetric positive definite `H` (no square roots): the unit lower
/// triangle `L` (zeros above the diagonal) and the reciprocal pivots `1 / Dᵢᵢ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Factor<T: Real, const NV: usize> {
    /// Unit lower triangle `L`.
    pub l: [[T; NV]; NV],
    /// `D⁻¹`, entry by entry.
    pub d_inv: [T; NV],
}

impl<T: Real, const NV: usize> Factor<T, NV> {
    /// Zeros: storage for [`Factor::refactor`] (not a factor until that returns `true`).
    pub const UNFACTORED: Self = Self {
        l: [[T::ZERO; NV]; NV],
        d_inv: [T::ZERO; NV],
    };

    /// Factor `H` (only its lower triangle is read); `None` if an entry read is NaN or
    /// infinite, or a pivot is not positive (`H` not positive definite).
    pub fn of(h: &[[T; NV]; NV]) -> Option<Self> {
        let mut factor = Self::UNFACTORED;
        if factor.refactor(h) {
            Some(factor)
        } else {
            None
        }
    }

    /// [`Factor::of`] in place: `self` becomes the factor of `H` and `true` is returned, or
    /// `false` (and `self` is left unusable) when [`Factor::of`] gives `None`. Row by row:
    /// `t_j = L_ij D_j = H_ij − Σ_{p<j} t_p L_jp`, one product per term, then the pivot
    /// `D_i = H_ii − Σ_{p<i} t_p L_ip` — four rows at a time where four remain: rows
    /// `i..i + 4` need the same rows `j < i` of `L`, so their sums are formed side by side
    /// (four independent chains the processor overlaps), each in the order `p = 0, 1, …` (the
    /// same bits as one row at a time); then the block's own columns and pivots in order, and
    /// the last `NV mod 4` rows one at a time. Only the lower triangle of `self.l` is
    /// written: its upper triangle stays as it was (zero in [`Factor::UNFACTORED`] and in
    /// every factor).
    pub fn refactor(&mut self, h: &[[T; NV]; NV]) -> bool {
        let mut finite = true;
        for i in 0..NV {
            for j in 0..=i {
                finite &= h[i][j].is_finite();
            }
        }
        if !finite {
            return false;
        }
        // `t[r]`: the unscaled entries `L_ij D_j` of row `i + r` of a block
        let mut t = [[T::ZERO; NV]; 4];
        for block in 0..NV / 4 {
            let i = 4 * block;
            for j in 0..i {
                let mut s = [h[i][j], h[i + 1][j], h[i + 2][j], h[i + 3][j]];
                let lj = &self.l[j];
                for p in 0..j {
                    let ljp = lj[p];
                    s[0] -= t[0][p] * ljp;
                    s[1] -= t[1][p] * ljp;
                    s[2] -= t[2][p] * ljp;
                    s[3] -= t[3][p] * ljp;
                }
                for r in 0..4 {
                    t[r][j] = s[r];
                    self.l[i + r][j] = s[r] * self.d_inv[j];
                }
            }
            for r in 0..4 {
                if !self.finish_row(h, i + r, i, &mut t[r]) {
                    return false;
                }
            }
        }
        for row in 4 * (NV / 4)..NV {
            if !self.finish_row(h, row, 0, &mut t[0]) {
                return false;
            }
        }
        true
    }

    /// Row `row` of the factor from column `from` on (its earlier unscaled entries already in
    /// `t`), and its pivot; `false` if the pivot is not positive.
    fn finish_row(&mut self, h: &[[T; NV]; NV], row: usize, from: usize, t: &mut [T; NV]) -> bool {
        let l = &mut self.l;
        for j in from..row {
            let mut s = h[row][j];
            for p in 0..j {
                s -= t[p] * l[j][p];
            }
            t[j] = s;
            l[row][j] = s * self.d_inv[j];
        }
        let mut s = h[row][row];
        for p in 0..row {
            s -= t[p] * l[row][p];
        }
        if s.is_nan() || s <= T::ZERO {
            return false;
        }
        l[row][row] = T::ONE;
        self.d_inv[row] = T::ONE / s;
        true
    }

    /// `y = L⁻¹ x` (forward substitution).
    fn forward(&self, x: &[T; NV]) -> [T; NV] {
        let mut y = *x;
        forward_in_place(&self.l, &mut y);
        y
    }

    /// `Mᵢⱼ = vᵢᵀ D⁻¹ vⱼ`.
    fn m(&self, vi: &[T; NV], vj: &[T; NV]) -> T {
        let mut s = T::ZERO;
        for k in 0..NV {
            s += vi[k] * vj[k] * self.d_inv[k];
        }
        s
    }
}

/// Solver state: the working set and its multipliers. Allocate once (it can live in
/// a `static`), reuse for every solve; the working set of one solve warm-starts the next.
#[derive(Clone, Debug)]
pub struct Workspace<T: Real, const NV: usize, const NC: usize> {
    /// `v_wₖ = L⁻¹ â_wₖ` of the working constraints, by position.
    wv: [[T; NV]; NV],
    /// `d_wₖ = b̂_wₖ + â_wₖᵀ H⁻¹ f` of the working constraints, by position.
    wd: [T; NV],
    /// `b̂ᵢ = bᵢ / max |aᵢⱼ|` (0 for a zero row: its slack is 0, which no check picks).
    b_hat: [T; NC],
    /// The slacks `μ = b̂ + Â y` of the last check of the rows (`+∞` where the screen of
    /// [`Rows::slacks`] proved a row slack; scratch: every entry is
    /// written before it is read).
    mu: [T; NC],
    /// `L⁻¹ f`.
    vf: [T; NV],
    /// `H⁻¹ f`.
    w: [T; NV],
    /// `y = −z` at the multipliers of the last check of the rows
    /// ([`Workspace::most_violated`]): the answer when that check finds no row violated.
    y: [T; NV],
    /// Working-set constraint indices, in factor order.
    set: [usize; NV],
    /// Number of working constraints.
    n_set: usize,
    /// Unit lower triangle of `M_WW = Lm Dm Lmᵀ`.
    ml: [[T; NV]; NV],
    /// Diagonal of `M_WW = Lm Dm Lmᵀ`.
    md: [T; NV],
    /// Multipliers of the working constraints (normalized rows), by position.
    lam: [T; NV],
    /// Membership of the working set, by constraint.
    active: [bool; NC],
    /// Multipliers of the original rows `A z ≤ b` of the working set after the last solve,
    /// by position.
    set_multipliers: [T; NV],
    /// Whether `wv`, `ml`, `md` are those of the working set under the factor and rows of
    /// the last solve (false after `clear`).
    kept: bool,
}

impl<T: Real, const NV: usize, const NC: usize> Default for Workspace<T, NV, NC> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real, const NV: usize, const NC: usize> Workspace<T, NV, NC> {
    /// An empty workspace (cold start).
    pub const fn new() -> Self {
        Self {
            wv: [[T::ZERO; NV]; NV],
            wd: [T::ZERO; NV],
            b_hat: [T::ZERO; NC],
            mu: [T::ZERO; NC],
            vf: [T::ZERO; NV],
            w: [T::ZERO; NV],
            y: [T::ZERO; NV],
            set: [0; NV],
            n_set: 0,
            ml: [[T::ZERO; NV]; NV],
            md: [T::ZERO; NV],
            lam: [T::ZERO; NV],
            active: [false; NC],
            set_multipliers: [T::ZERO; NV],
            kept: false,
        }
    }

    /// Forget the working set: the next solve starts cold.
    pub fn clear(&mut self) {
        self.n_set = 0;
        self.active = [false; NC];
        self.set_multipliers = [T::ZERO; NV];
        self.kept = false;
    }

    /// The working set after the last solve (the active constraints at an optimum).
    pub fn active(&self) -> &[bool; NC] {
        &self.active
    }

    /// The multipliers of `A z ≤ b` after the last solve (zero off the working set).
    pub fn multipliers(&self) -> [T; NC] {
        let mut out = [T::ZERO; NC];
        for k in 0..self.len() {
            if let Some(m) = out.get_mut(self.set[k]) {
                *m = self.set_multipliers[k];
            }
        }
        out
    }

    /// The number of working constraints, never more than `NV`.
    fn len(&self) -> usize {
        self.n_set.min(NV)
    }

    /// Form `b̂`, `L⁻¹ f` and `H⁻¹ f`; `false` if a zero row (`inv_normᵢ = 0`) has `bᵢ < 0`.
    /// The zero rows are `zero_rows` when the caller's rows list them ([`Rows::zero_rows`]),
    /// else every row with `inv_normᵢ = 0`.
    fn setup_rows(
        &mut self,
        hf: &Factor<T, NV>,
        inv_norm: &[T; NC],
        zero_rows: Option<&[usize]>,
        f: &[T; NV],
        b: &[T; NC],
    ) -> bool {
        self.vf = hf.forward(f);
        let mut w = self.vf;
        for k in 0..NV {
            w[k] *= hf.d_inv[k];
        }
        backward_in_place(&hf.l, &mut w);
        self.w = w;
        for i in 0..NC {
            self.b_hat[i] = b[i] * inv_norm[i];
        }
        // a zero row (`inv_normᵢ = 0`, so `b̂ᵢ = 0`, its slack 0 whatever z is): `0 ≤ bᵢ`
        // holds or fails here, once
        if let Some(zero_rows) = zero_rows {
            let mut feasible = true;
            for k in 0..zero_rows.len() {
                if let Some(bi) = zero_rows.get(k).and_then(|&i| b.get(i)) {
                    feasible &= *bi >= -T::PRIMAL_TOL;
                }
            }
            return feasible;
        }
        let mut failing = 0u32;
        for i in 0..NC {
            failing += u32::from((inv_norm[i] <= T::ZERO) & (b[i] < -T::PRIMAL_TOL));
        }
        failing == 0
    }

    /// `dᵢ = b̂ᵢ + âᵢᵀ H⁻¹ f` of row `i` (summed in column order from `b̂ᵢ`).
    fn d_of(&self, i: usize, row: &[T; NV]) -> T {
        let mut s = match self.b_hat.get(i) {
            Some(b) => *b,
            None => T::ZERO,
        };
        for k in 0..NV {
            s += row[k] * self.w[k];
        }
        s
    }

    /// Factor row `pos` of `M_WW` from the rows before it; returns its pivot.
    fn factor_row(&mut self, hf: &Factor<T, NV>, pos: usize) -> T {
        if pos >= NV {
            return T::ZERO;
        }
        for c in 0..pos {
            let mut s = hf.m(&self.wv[pos], &self.wv[c]);
            for p in 0..c {
                s -= self.ml[pos][p] * self.ml[c][p] * self.md[p];
            }
            self.ml[pos][c] = s / self.md[c];
        }
        let mut s = hf.m(&self.wv[pos], &self.wv[pos]);
        for p in 0..pos {
            s -= self.ml[pos][p] * self.ml[pos][p] * self.md[p];
        }
        self.md[pos] = s;
        s
    }

    /// Append constraint `r` (its row `row`, `vr = L⁻¹ row`) with multiplier `lam` if that
    /// keeps `M_WW` nonsingular.
    fn try_append(
        &mut self,
        hf: &Factor<T, NV>,
        r: usize,
        row: &[T; NV],
        vr: &[T; NV],
        lam: T,
    ) -> bool {
        if self.n_set >= NV {
            return false;
        }
        let pos = self.n_set;
        self.set[pos] = r;
        self.wv[pos] = *vr;
        self.wd[pos] = self.d_of(r, row);
        let pivot = self.factor_row(hf, pos);
        if pivot > T::PIVOT_TOL * hf.m(vr, vr) {
            self.lam[pos] = lam;
            if let Some(a) = self.active.get_mut(r) {
                *a = true;
            }
            self.n_set = pos + 1;
            true
        } else {
            false
        }
    }

    /// Drop the working constraint at position `pos`, refactor the trailing rows.
    fn remove(&mut self, hf: &Factor<T, NV>, pos: usize) {
        let n = self.len();
        if pos >= n {
            return;
        }
        if let Some(a) = self.active.get_mut(self.set[pos]) {
            *a = false;
        }
        for k in pos..n - 1 {
            self.set[k] = self.set[k + 1];
            self.lam[k] = self.lam[k + 1];
            self.wv[k] = self.wv[k + 1];
            self.wd[k] = self.wd[k + 1];
        }
        self.n_set = n - 1;
        for k in pos..n - 1 {
            self.factor_row(hf, k);
        }
    }

    /// Solve `M_WW x = rhs` with the working-set factor (first `n_set` entries).
    fn solve_m(&self, rhs: &[T; NV]) -> [T; NV] {
        let n = self.len();
        let mut x = *rhs;
        for i in 0..n {
            for p in 0..i {
                x[i] -= self.ml[i][p] * x[p];
            }
        }
        for i in 0..n {
            x[i] /= self.md[i];
        }
        // by rows, as in `backward_in_place`
        for p in (1..n).rev() {
            if let (Some(&xp), Some(row)) = (x.get(p), self.ml.get(p)) {
                for i in 0..p {
                    x[i] -= row[i] * xp;
                }
            }
        }
        x
    }

    /// `D⁻¹ (vf + Σ λₖ v_wₖ)` (the dual-to-primal map before the back substitution).
    fn weighted_v(&self, hf: &Factor<T, NV>, with_f: bool) -> [T; NV] {
        let mut u = if with_f { self.vf } else { [T::ZERO; NV] };
        let n = self.len();
        for k in 0..n {
            for c in 0..NV {
                u[c] += self.lam[k] * self.wv[k][c];
            }
        }
        for c in 0..NV {
            u[c] *= hf.d_inv[c];
        }
        u
    }

    /// The most violated constraint off the working set, if any violates `PRIMAL_TOL`: the
    /// slacks `μ = b̂ + Â y` at `y = −z = L⁻ᵀ D⁻¹ (L⁻¹f + Σ λₖ v_wₖ)` (with no working
    /// constraint `y = H⁻¹ f` and `μ = d`); else whether a working row's slack, zero in exact
    /// arithmetic, is off by more than `PRIMAL_TOL` (then the answer is refined,
    /// [`Workspace::refine`]).
    ///
    /// Each working row's slack is replaced by `−|μᵢ|` (NaN stays NaN): within the tolerance
    /// it is no violation, so the scan passes over it, and a zero row's slack is 0, never
    /// below `−PRIMAL_TOL`; the scan is one branch-free pass for the smallest slack
    /// ([`smallest`]) and, only when it violates, a second for its first row — the row a
    /// strict `<` scan would keep. One comparison decides both questions: when nothing is
    /// below `−PRIMAL_TOL`, no row off the working set is violated and no working row is
    /// off. When the first row at the smallest slack is a working row (one off by more than
    /// every violation), [`Workspace::past_working_rows`] scans again without the working
    /// rows.
    fn most_violated<R: Rows<T, NV, NC>>(&mut self, hf: &Factor<T, NV>, rows: &R) -> Check {
        let n = self.len();
        let y = if n > 0 {
            let mut y = self.weighted_v(hf, true);
            backward_in_place(&hf.l, &mut y);
            y
        } else {
            self.w
        };
        rows.slacks(&self.b_hat, &y, &mut self.mu);
        self.y = y;
        let mu = &mut self.mu;
        for k in 0..n {
            if let Some(m) = mu.get_mut(self.set[k]) {
                *m = -m.abs();
            }
        }
        let worst = smallest(mu);
        if worst >= -T::PRIMAL_TOL {
            return Check::Holds { working_off: false };
        }
        // the first row at the smallest slack: the one a strict `<` scan would keep
        match mu.iter().position(|&m| m == worst) {
            Some(r) if self.active.get(r) == Some(&false) => Check::Violated(r),
            _ => self.past_working_rows(),
        }
    }

    /// [`Workspace::most_violated`] when the smallest slack is a working row's, off by more
    /// than `PRIMAL_TOL`: the working rows set to `+∞`, the most violated row off the working
    /// set if any (the first at the smallest slack below `−PRIMAL_TOL`, NaN passed over),
    /// else no row violated and a working row off: a scan with the strict `<` of
    /// [`Workspace::most_violated`]'s two, written out so that [`smallest`] keeps its one
    /// call site (well-scaled problems never come here).
    fn past_working_rows(&mut self) -> Check {
        for k in 0..self.len() {
            if let Some(m) = self.mu.get_mut(self.set[k]) {
                *m = T::INFINITY;
            }
        }
        let mut worst = -T::PRIMAL_TOL;
        let mut row = None;
        for i in 0..NC {
            if self.mu[i] < worst {
                worst = self.mu[i];
                row = Some(i);
            }
        }
        match row {
            Some(r) => Check::Violated(r),
            None => Check::Holds { working_off: true },
        }
    }

    /// Iterative refinement of the working-set solve at the answer of the last check of the
    /// rows, when that check found a working row's slack (zero in exact arithmetic) off by
    /// more than `PRIMAL_TOL`: with multipliers of 1e8 and more, `y = H⁻¹(f + Âᵀλ)` is a
    /// difference of numbers that large and carries their rounding, ~1e-8, whatever `λ` is.
    /// Each step solves `M_WW δ = −μ_W` for the working rows' slacks `μ_W = b̂_W + Â_W y`
    /// and moves `λ += δ` and `y += H⁻¹ Â_Wᵀ δ` — the correction formed from `δ` alone,
    /// small numbers with no cancellation, which zeroes `μ_W` to first order and keeps the
    /// stationarity `y = H⁻¹(f + Âᵀλ)`. At most two steps; then every row's slack is checked
    /// at the new `y` (one `NC × NV` product). Returns whether every row holds to
    /// `PRIMAL_TOL`: `true` at once, with nothing changed, when the check's working rows
    /// were within it (`working_off` false).
    #[inline(always)]
    fn refine<R: Rows<T, NV, NC>>(
        &mut self,
        hf: &Factor<T, NV>,
        rows: &R,
        working_off: bool,
    ) -> bool {
        !working_off || self.refine_and_check(hf, rows)
    }

    /// The body of [`Workspace::refine`] when the working rows are off: out of line and
    /// cold, and reading the rows one at a time ([`Workspace::row_slack`]) rather than
    /// through [`Rows::slacks`] and [`smallest`], so that the check of the rows in every
    /// iteration ([`Workspace::most_violated`]) stays their one call site and the optimizer
    /// keeps them inlined there (a second call site here left both out-of-line calls in every
    /// iteration, verify/TARGET.md).
    #[cold]
    #[inline(never)]
    fn refine_and_check<R: Rows<T, NV, NC>>(&mut self, hf: &Factor<T, NV>, rows: &R) -> bool {
        let n = self.len();
        for pass in 0..2 {
            let mut rhs = [T::ZERO; NV];
            let mut worst = T::ZERO;
            for k in 0..n {
                let s = self.row_slack(rows, self.set[k]);
                rhs[k] = -s;
                let size = abs(s);
                if size > worst {
                    worst = size;
                }
            }
            if worst <= T::PRIMAL_TOL {
                if pass == 0 {
                    return true;
                }
                break;
            }
            self.correct(hf, &rhs);
        }
        // every row's slack at the refined `y`, computed in full (no screen); a NaN slack is
        // never below the tolerance, as in `smallest`
        let mut feasible = true;
        for i in 0..NC {
            let s = self.row_slack(rows, i);
            feasible &= s >= -T::PRIMAL_TOL || s.is_nan();
        }
        feasible
    }

    /// One step of [`Workspace::refine`]: `δ = M_WW⁻¹ rhs` (`rhs = −μ_W`), `λ += δ`,
    /// `y += H⁻¹ Â_Wᵀ δ` (out of line: its two calls share one copy).
    #[inline(never)]
    fn correct(&mut self, hf: &Factor<T, NV>, rhs: &[T; NV]) {
        let n = self.len();
        let delta = self.solve_m(rhs);
        let mut u = [T::ZERO; NV];
        for k in 0..n {
            self.lam[k] += delta[k];
            for c in 0..NV {
                u[c] += delta[k] * self.wv[k][c];
            }
        }
        for c in 0..NV {
            u[c] *= hf.d_inv[c];
        }
        backward_in_place(&hf.l, &mut u);
        for c in 0..NV {
            self.y[c] += u[c];
        }
    }

    /// The slack `b̂ᵢ + âᵢ·y` of row `i` at the answer `y` (0 past the last row), summed in
    /// column order from `b̂ᵢ`. Out of line: [`Workspace::refine_and_check`] calls it for
    /// every row, a short loop of calls where the product inlined would be unrolled into
    /// `NC × NV` multiply-adds (kilobytes of soft-float calls in `f64`) of code that well
    /// scaled problems never run.
    #[inline(never)]
    fn row_slack<R: Rows<T, NV, NC>>(&self, rows: &R, i: usize) -> T {
        let row = rows.row(i);
        let mut s = match self.b_hat.get(i) {
            Some(b) => *b,
            None => T::ZERO,
        };
        for c in 0..NV {
            s += row[c] * self.y[c];
        }
        s
    }

    /// `z = −L⁻ᵀ D⁻¹ (L⁻¹f + Σ λₖ vₖ)`; also records the multipliers per constraint.
    fn primal(&mut self, hf: &Factor<T, NV>, inv_norm: &[T; NC]) -> [T; NV] {
        let mut y = self.weighted_v(hf, true);
        backward_in_place(&hf.l, &mut y);
        self.primal_of(&y, inv_norm)
    }

    /// [`Workspace::primal`] when the last check of the rows was made at the present
    /// multipliers (it found none violated): `z = −y` of that check, the same bits, without
    /// forming `y` again.
    fn primal_at_check(&mut self, inv_norm: &[T; NC]) -> [T; NV] {
        let y = self.y;
        self.primal_of(&y, inv_norm)
    }

    /// `z = −y`; records the multipliers per constraint.
    #[inline(always)]
    fn primal_of(&mut self, y: &[T; NV], inv_norm: &[T; NC]) -> [T; NV] {
        let mut z = [T::ZERO; NV];
        for c in 0..NV {
            z[c] = -y[c];
        }
        self.set_multipliers = [T::ZERO; NV];
        for k in 0..self.len() {
            if let Some(inv) = inv_norm.get(self.set[k]) {
                self.set_multipliers[k] = self.lam[k] * *inv;
            }
        }
        z
    }

    /// Rebuild the factor of the previous working set (warm start), skipping dependent rows.
    /// With `same_factor` (the factor and rows of the last solve) a working set whose every
    /// pivot still passes the test of `try_append` is kept as it is — the rebuild would
    /// recompute the same `vᵢ`, `M_WW` factor and pivots, bit for bit — and only its
    /// multipliers and `dᵢ` are reset.
    fn warm_start<R: Rows<T, NV, NC>>(
        &mut self,
        hf: &Factor<T, NV>,
        rows: &R,
        inv_norm: &[T; NC],
        same_factor: bool,
    ) {
        if same_factor && self.kept && self.n_set <= NV {
            let n = self.len();
            let mut pivots_pass = true;
            for k in 0..n {
                pivots_pass &= self.md[k] > T::PIVOT_TOL * hf.m(&self.wv[k], &self.wv[k]);
            }
            if pivots_pass {
                for k in 0..n {
                    let i = self.set[k];
                    self.lam[k] = T::ZERO;
                    self.wd[k] = self.d_of(i, &rows.row(i));
                }
                return;
            }
        }
        let previous = self.set;
        let n_previous = if self.n_set <= NV { self.n_set } else { 0 };
        // the flags are set exactly at the working set's rows (`try_append`, `remove`, `clear`)
        if self.n_set <= NV {
            // by iterator, not `previous[k]`: a bounds check the optimizer at `opt-level = "s"`
            // did not remove (n_previous ≤ NV) linked a panic call site
            for &i in previous.iter().take(n_previous) {
                if let Some(a) = self.active.get_mut(i) {
                    *a = false;
                }
            }
        } else {
            self.active = [false; NC];
        }
        self.n_set = 0;
        for &i in previous.iter().take(n_previous) {
            if i < NC && inv_norm[i] > T::ZERO && !self.active[i] {
                let row = rows.row(i);
                let vi = hf.forward(&row);
                self.try_append(hf, i, &row, &vi, T::ZERO);
            }
        }
    }
}

/// The normalized rows `Â` of `A z ≤ b` as the solver reads them: one row at a time (a
/// constraint entering the working set) and all of them times a vector (the slacks).
pub trait Rows<T: Real, const NV: usize, const NC: usize> {
    /// Row `i` of `Â` (zeros for `i ≥ NC`).
    fn row(&self, i: usize) -> [T; NV];
    /// `out ← base + Â y` (every entry of `out` written), except that an entry may be set to
    /// `+∞` instead where `baseᵢ + âᵢ·y` (as computed) is provably positive: such a row can
    /// never be the most violated.
    fn slacks(&self, base: &[T; NC], y: &[T; NV], out: &mut [T; NC]);
    /// The zero rows of `Â`, when the rows know them (constant rows, listed when they were
    /// written): the solver then checks a zero row's feasibility, `0 ≤ bᵢ`, at these rows
    /// only. `None` (the default): every row whose `inv_norm` is 0.
    fn zero_rows(&self) -> Option<&[usize]> {
        None
    }
}

/// A dense `Â`, row by row.
impl<T: Real, const NV: usize, const NC: usize> Rows<T, NV, NC> for [[T; NV]; NC] {
    fn row(&self, i: usize) -> [T; NV] {
        match self.get(i) {
            Some(row) => *row,
            None => [T::ZERO; NV],
        }
    }

    fn slacks(&self, base: &[T; NC], y: &[T; NV], out: &mut [T; NC]) {
        *out = *base;
        add_rows_times(self, y, out);
    }
}

/// `Â` whose first `2·ND` rows are `ND` pairs sharing their first `NH` entries up to sign:
/// row `2k` is `[heads[k], tails[2k]]`, row `2k + 1` is `[−heads[k], tails[2k + 1]]`, and the
/// rows after them are `[0, tails[i]]` (`NH + NT = NV` entries). The upper and lower bound of
/// one constraint are such a pair (their moves negated, their slack entries their own), so
/// each constraint's move row is stored and multiplied once: `Â y` costs `ND·NH + NC·NT`
/// multiply-adds and `NC` additions instead of `NC·NV` multiply-adds.
#[derive(Clone, Copy, Debug)]
pub struct PairedRows<'a, T, const NH: usize, const NT: usize, const ND: usize, const NC: usize> {
    /// The head of each pair (the move entries of its first row).
    pub heads: &'a [[T; NH]; ND],
    /// Each row's own last `NT` entries (the slack entries).
    pub tails: &'a [[T; NT]; NC],
    /// The zero rows (no nonzero head or tail entry), in any order: exactly the rows whose
    /// `inv_norm` is 0 ([`Rows::zero_rows`]).
    pub zero_rows: &'a [usize],
    /// For the blocks of four pairs (block `b`: pairs `4b..4b + 4`, rows `8b..8b + 8`), an
    /// upper bound `[hₙ, tₙ]` of the 1-norms of the block's heads and of its rows' tails
    /// (written with the rows): the slacks screen the block with it. Blocks past the end of the
    /// slice (all of them when it is empty) are not screened.
    pub block_norms: &'a [[T; 2]],
}

/// The largest magnitude among `v` (0 for none; NaN entries are passed over — a NaN entry
/// makes every slack that uses it NaN, which no check picks, screened or not).
fn largest_magnitude<T: Real, const N: usize>(v: &[T; N]) -> T {
    let mut m = T::ZERO;
    for i in 0..N {
        let a = if v[i] < T::ZERO { -v[i] } else { v[i] };
        if a > m {
            m = a;
        }
    }
    m
}

impl<T: Real, const NH: usize, const NT: usize, const ND: usize, const NC: usize>
    PairedRows<'_, T, NH, NT, ND, NC>
{
    /// The slacks of pair `k`'s two rows from its move product `by_head`: `baseᵢ ± by_head`
    /// plus the row's tail.
    fn pair_slacks(
        &self,
        k: usize,
        by_head: T,
        base: &[T; NC],
        y_tail: &[T; NT],
        out: &mut [T; NC],
    ) {
        let i = 2 * k;
        if let (Some([upper, lower]), Some([tu, tl]), Some([bu, bl])) = (
            out.get_mut(i..i + 2),
            self.tails.get(i..i + 2),
            base.get(i..i + 2),
        ) {
            let mut su = *bu + by_head;
            let mut sl = *bl - by_head;
            for t in 0..NT {
                su += tu[t] * y_tail[t];
                sl += tl[t] * y_tail[t];
            }
            (*upper, *lower) = (su, sl);
        }
    }

    /// The pairs' slacks with the screen: each block of four pairs skipped (its eight
    /// entries `+∞`) when its bounds pass, else its four move products side by side; the
    /// pairs after the last full block one at a time.
    fn screened_pair_slacks(
        &self,
        base: &[T; NC],
        y_head: &[T; NH],
        y_tail: &[T; NT],
        out: &mut [T; NC],
    ) {
        let (head_max, tail_max) = (largest_magnitude(y_head), largest_magnitude(y_tail));
        let blocks = ND / 4;
        for block in 0..blocks {
            let k = 4 * block;
            let i = 2 * k;
            if let (Some(&[hn, tn]), Some(b), Some(o)) = (
                self.block_norms.get(block),
                base.get(i..i + 8),
                out.get_mut(i..i + 8),
            ) {
                let limit = T::SCREEN_MARGIN * (hn * head_max + tn * tail_max);
                let mut clear = true;
                for r in 0..b.len() {
                    clear &= b[r] > limit;
                }
                if clear {
                    for r in 0..o.len() {
                        o[r] = T::INFINITY;
                    }
                    continue;
                }
            }
            let mut by_head = [T::ZERO; 4];
            if let Some([h0, h1, h2, h3]) = self.heads.get(k..k + 4) {
                let (mut s0, mut s1, mut s2, mut s3) = (T::ZERO, T::ZERO, T::ZERO, T::ZERO);
                for c in 0..NH {
                    let v = y_head[c];
                    s0 += h0[c] * v;
                    s1 += h1[c] * v;
                    s2 += h2[c] * v;
                    s3 += h3[c] * v;
                }
                by_head = [s0, s1, s2, s3];
            }
            for p in 0..4 {
                self.pair_slacks(k + p, by_head[p], base, y_tail, out);
            }
        }
        for k in 4 * blocks..ND {
            let mut by_head = T::ZERO;
            for c in 0..NH {
                by_head += self.heads[k][c] * y_head[c];
            }
            self.pair_slacks(k, by_head, base, y_tail, out);
        }
    }
}

impl<T: Real, const NV: usize, const NH: usize, const NT: usize, const ND: usize, const NC: usize>
    Rows<T, NV, NC> for PairedRows<'_, T, NH, NT, ND, NC>
{
    fn row(&self, i: usize) -> [T; NV] {
        let mut row = [T::ZERO; NV];
        let Some(tail) = self.tails.get(i) else {
            return row;
        };
        if let Some(head) = self.heads.get(i / 2) {
            let sign = if i & 1 == 0 { T::ONE } else { -T::ONE };
            for k in 0..NH {
                if let Some(x) = row.get_mut(k) {
                    *x = sign * head[k];
                }
            }
        }
        for k in 0..NT {
            if let Some(x) = row.get_mut(NH + k) {
                *x = tail[k];
            }
        }
        row
    }

    /// The slacks, a block of four pairs at a time. A block is first screened: when each of
    /// its eight bounds `b̂ᵢ` exceeds `SCREEN_MARGIN·(hₙ‖y_head‖∞ + tₙ‖y_tail‖∞)` (Hölder:
    /// `|âᵢ·y| ≤ ‖headᵢ‖₁‖y_head‖∞ + ‖tailᵢ‖₁‖y_tail‖∞`), every slack of the block is
    /// positive — computed or not — so none can be the most violated, and the block's entries
    /// are set to `+∞` instead of computed. Every other slack is computed as without the
    /// screen, bit for bit: the four pairs' move products as independent sums in column order,
    /// then each row's tail. Without `block_norms`, every pair is computed in one pass
    /// ([`add_rows_times`]) — the same bits, without the per-block bookkeeping.
    fn slacks(&self, base: &[T; NC], y: &[T; NV], out: &mut [T; NC]) {
        let mut y_head = [T::ZERO; NH];
        for k in 0..NH {
            if let Some(v) = y.get(k) {
                y_head[k] = *v;
            }
        }
        let mut y_tail = [T::ZERO; NT];
        for k in 0..NT {
            if let Some(v) = y.get(NH + k) {
                y_tail[k] = *v;
            }
        }
        if self.block_norms.is_empty() {
            // no screen: every pair's move product, four at a time, then the pairs' rows
            let mut by_head = [T::ZERO; ND];
            add_rows_times(self.heads, &y_head, &mut by_head);
            for k in 0..ND {
                self.pair_slacks(k, by_head[k], base, &y_tail, out);
            }
        } else {
            self.screened_pair_slacks(base, &y_head, &y_tail, out);
        }
        for i in 2 * ND..NC {
            let mut s = base[i];
            for t in 0..NT {
                s += self.tails[i][t] * y_tail[t];
            }
            out[i] = s;
        }
    }

    fn zero_rows(&self) -> Option<&[usize]> {
        Some(self.zero_rows)
    }
}

/// The smallest entry of `v` (`+∞` for none; NaN entries are passed over): four running
/// minima, so that the compares overlap, combined at the end — the minimum is exact in any
/// order.
fn smallest<T: Real, const N: usize>(v: &[T; N]) -> T {
    let min = |a: T, b: T| if b < a { b } else { a };
    let mut m = [T::INFINITY; 4];
    let blocks = N / 4;
    for block in 0..blocks {
        let i = 4 * block;
        if let Some([a, b, c, d]) = v.get(i..i + 4) {
            m = [min(m[0], *a), min(m[1], *b), min(m[2], *c), min(m[3], *d)];
        }
    }
    for i in 4 * blocks..N {
        m[0] = min(m[0], v[i]);
    }
    min(min(m[0], m[1]), min(m[2], m[3]))
}

/// `out[i] += rows[i]·v` for the first `n` rows (`n ≤ R`): four rows at a time, as independent
/// sums the processor overlaps, each still summed in column order (the same bits as one row
/// at a time). The body of [`add_rows_times`] and [`add_leading_rows_times`], written once
/// and expanded in each (see [`add_rows_times`] for why it is not one function calling the
/// other).
macro_rules! add_leading_rows_times_body {
    ($rows:ident, $v:ident, $out:ident, $n:expr) => {{
        let n: usize = $n;
        let blocks = n / 4;
        for block in 0..blocks {
            let i = 4 * block;
            if let (Some([r0, r1, r2, r3]), Some([o0, o1, o2, o3])) =
                ($rows.get(i..i + 4), $out.get_mut(i..i + 4))
            {
                let (mut s0, mut s1, mut s2, mut s3) = (*o0, *o1, *o2, *o3);
                for k in 0..N {
                    let vk = $v[k];
                    s0 += r0[k] * vk;
                    s1 += r1[k] * vk;
                    s2 += r2[k] * vk;
                    s3 += r3[k] * vk;
                }
                (*o0, *o1, *o2, *o3) = (s0, s1, s2, s3);
            }
        }
        for i in 4 * blocks..n {
            let mut s = $out[i];
            for k in 0..N {
                s += $rows[i][k] * $v[k];
            }
            $out[i] = s;
        }
    }};
}

/// `out[i] += rows[i]·v` for every row: four rows at a time, as independent sums the
/// processor overlaps, each still summed in column order (the same bits as one row at a
/// time). The solver's two `NC × NV` products, and the emitted free responses', go through it.
///
/// Always inlined. An emitted module calls it on its step path with its constant
/// free-response table (`bounds`), and the modules of one crate that share a float type and
/// sizes share one instantiation of it, which has several callers and so stayed out of line
/// — a call, `out` cleared in memory, read, written and read back — where each module's own
/// copy (when the solver was emitted into every module) had one caller and was inlined, its
/// sums starting in registers and its table entries folded into the code (verify/TARGET.md,
/// "The run-time crate against the emitted solver"). It expands the loop itself: calling
/// [`add_leading_rows_times`] would leave the shared instantiation out of line, and an
/// always-inlined function called by both makes [`add_leading_rows_times`] a one-call
/// wrapper that is inlined, loop and all, into the emitted gradients as well (measured: the
/// f64 T–S gradient bases then cost 520 instructions more per step).
#[inline(always)]
pub fn add_rows_times<T: Real, const N: usize, const R: usize>(
    rows: &[[T; N]; R],
    v: &[T; N],
    out: &mut [T; R],
) {
    add_leading_rows_times_body!(rows, v, out, R);
}

/// [`add_rows_times`] over the first `n` rows only (a product whose later rows are known to
/// be zero: a gradient basis's slack rows); the other entries of `out` are left as they are.
/// Left to the optimizer's inlining (the emitted gradients call it).
pub fn add_leading_rows_times<T: Real, const N: usize, const R: usize>(
    rows: &[[T; N]; R],
    v: &[T; N],
    out: &mut [T; R],
    n: usize,
) {
    add_leading_rows_times_body!(rows, v, out, n.min(R));
}

/// `out[i] += Σ_c columns[c][i]·v[c]` for the first `M` entries of `out` (the others are
/// left as they are; `M ≤ R`, else nothing is added): a matrix stored by column, for a
/// product with few rows and many columns (a preview-to-gradient map: `N_MOVES` rows, `NP`
/// columns). Each entry is still summed in column order, from its value in `out` (the same
/// bits as a row times `v`), but the `M` sums are kept side by side and each column is read
/// once, in memory order.
pub fn add_columns_times<T: Real, const N: usize, const M: usize, const R: usize>(
    columns: &[[T; M]; N],
    v: &[T; N],
    out: &mut [T; R],
) {
    if let Some(head) = out.first_chunk_mut::<M>() {
        let mut s = *head;
        for c in 0..N {
            let vc = v[c];
            for i in 0..M {
                s[i] += columns[c][i] * vc;
            }
        }
        *head = s;
    }
}

/// `x ← L⁻¹ x` for the unit lower triangle `L` stored in `hl`.
fn forward_in_place<T: Real, const NV: usize>(hl: &[[T; NV]; NV], x: &mut [T; NV]) {
    for i in 0..NV {
        for p in 0..i {
            x[i] -= hl[i][p] * x[p];
        }
    }
}

/// `x ← L⁻ᵀ x` for the unit lower triangle `L` stored in `hl`, by the rows of `L`: once
/// `x_p` is final, row `p` (read in memory order) updates every `x_i`, `i < p`, each
/// independently of the others, so the chain of dependent operations is one update per row
/// (a running sum per entry would be one per entry of the triangle). Each `x_i` is reduced
/// in the order `p = NV − 1, …, i + 1`.
fn backward_in_place<T: Real, const NV: usize>(hl: &[[T; NV]; NV], x: &mut [T; NV]) {
    for p in (1..NV).rev() {
        let xp = x[p];
        let row = &hl[p];
        for i in 0..p {
            x[i] -= row[i] * xp;
        }
    }
}

/// All entries finite?
fn finite<T: Real, const NV: usize, const NC: usize>(
    h: &[[T; NV]; NV],
    f: &[T; NV],
    a: &[[T; NV]; NC],
    b: &[T; NC],
) -> bool {
    let mut ok = true;
    for i in 0..NV {
        ok &= f[i].is_finite();
        for j in 0..NV {
            ok &= h[i][j].is_finite();
        }
    }
    for i in 0..NC {
        ok &= b[i].is_finite();
        for j in 0..NV {
            ok &= a[i][j].is_finite();
        }
    }
    ok
}

/// Solve `min ½ zᵀHz + fᵀz  s.t.  A z ≤ b`, warm-started from `ws`'s working set.
///
/// Each iteration either adds the most violated constraint, drops a constraint whose
/// multiplier would turn negative, or steps along a null-space direction; at most `max_iter`
/// of them run. `ws` holds the working set afterwards ([`Workspace::active`]).
pub fn solve<T: Real, const NV: usize, const NC: usize>(
    h: &[[T; NV]; NV],
    f: &[T; NV],
    a: &[[T; NV]; NC],
    b: &[T; NC],
    max_iter: u32,
    ws: &mut Workspace<T, NV, NC>,
) -> QpResult<T, NV> {
    if !finite(h, f, a, b) {
        return fail(ws, QpStatus::NonFinite);
    }
    let mut a_hat = [[T::ZERO; NV]; NC];
    let mut inv_norm = [T::ZERO; NC];
    for i in 0..NC {
        let mut nrm: T = T::ZERO;
        for k in 0..NV {
            nrm = nrm.max(a[i][k].abs());
        }
        let inv = if nrm > T::ZERO { T::ONE / nrm } else { T::ZERO };
        inv_norm[i] = inv;
        for k in 0..NV {
            a_hat[i][k] = a[i][k] * inv;
        }
    }
    solve_loaded(h, f, &a_hat, &inv_norm, b, max_iter, ws)
}

/// [`solve`] for `A = diag(1/inv_norm) Â` given as `Â` (every row divided by its largest
/// absolute entry) and `inv_norm` (the reciprocals of those entries, 0 for a zero row of
/// `Â`): the same QP, without normalizing the rows at every solve. A negative or non-finite
/// `inv_norm` entry, or a zero one at a nonzero row, is reported as `NonFinite`.
pub fn solve_normalized<T: Real, const NV: usize, const NC: usize>(
    h: &[[T; NV]; NV],
    f: &[T; NV],
    a_hat: &[[T; NV]; NC],
    inv_norm: &[T; NC],
    b: &[T; NC],
    max_iter: u32,
    ws: &mut Workspace<T, NV, NC>,
) -> QpResult<T, NV> {
    let mut ok = finite(h, f, a_hat, b);
    for i in 0..NC {
        let zero_row = a_hat[i].iter().all(|&x| x == T::ZERO);
        ok &= inv_norm[i].is_finite()
            && (inv_norm[i] > T::ZERO || (inv_norm[i] == T::ZERO && zero_row));
    }
    if !ok {
        return fail(ws, QpStatus::NonFinite);
    }
    solve_loaded(h, f, a_hat, inv_norm, b, max_iter, ws)
}

/// [`solve_normalized`] with `H` given as its factor `hf` ([`Factor::of`]) and the rows
/// `Â` as any [`Rows`] (a dense array of rows or [`PairedRows`]), trusted: `rows` and
/// `inv_norm` must be finite, `inv_norm ≥ 0`, and zero exactly at the zero rows of `Â` —
/// a generated controller's constant rows and `ROW_SCALE`, which
/// the generator checks when it writes them. Only `f` and `b`, which change from solve to
/// solve, are checked here (`NonFinite`). A caller with several solves of one `H` (a
/// fallback, a constant `H`) factors it once.
pub fn solve_factored<T: Real, const NV: usize, const NC: usize, R: Rows<T, NV, NC>>(
    hf: &Factor<T, NV>,
    f: &[T; NV],
    rows: &R,
    inv_norm: &[T; NC],
    b: &[T; NC],
    max_iter: u32,
    ws: &mut Workspace<T, NV, NC>,
) -> QpResult<T, NV> {
    if !data_finite(f, b) {
        return fail(ws, QpStatus::NonFinite);
    }
    solve_with_factor(hf, f, rows, inv_norm, b, max_iter, ws, false)
}

/// [`solve_factored`] for a caller whose `hf`, `rows` and `inv_norm` are those of this
/// workspace's previous solve (a constant `H` and constant rows: a fixed-weight controller):
/// the working set's vectors and factor are kept from that solve instead of rebuilt, which
/// gives the same answer bit for bit. Another factor or other rows than last time give wrong
/// answers; after [`Workspace::clear`] or a failed solve it rebuilds as [`solve_factored`].
pub fn solve_factored_again<T: Real, const NV: usize, const NC: usize, R: Rows<T, NV, NC>>(
    hf: &Factor<T, NV>,
    f: &[T; NV],
    rows: &R,
    inv_norm: &[T; NC],
    b: &[T; NC],
    max_iter: u32,
    ws: &mut Workspace<T, NV, NC>,
) -> QpResult<T, NV> {
    if !data_finite(f, b) {
        return fail(ws, QpStatus::NonFinite);
    }
    solve_with_factor(hf, f, rows, inv_norm, b, max_iter, ws, true)
}

/// [`solve_factored`] (`same_factor: false`) or [`solve_factored_again`] (`same_factor:
/// true`) without their check of `f` and `b`, for a caller that has proven them finite: a
/// generated controller whose input is within its `INPUT_LIMIT`, from which `f` and `b`
/// cannot overflow (or one that has called [`data_finite`] itself). Given a NaN or an
/// infinity anyway, the answer means nothing (its status may even be `Optimal`), but the solve
/// still returns after at most `max_iter` iterations, without a panic.
#[allow(clippy::too_many_arguments)]
pub fn solve_factored_trusted<T: Real, const NV: usize, const NC: usize, R: Rows<T, NV, NC>>(
    hf: &Factor<T, NV>,
    f: &[T; NV],
    rows: &R,
    inv_norm: &[T; NC],
    b: &[T; NC],
    max_iter: u32,
    ws: &mut Workspace<T, NV, NC>,
    same_factor: bool,
) -> QpResult<T, NV> {
    solve_with_factor(hf, f, rows, inv_norm, b, max_iter, ws, same_factor)
}

/// Whether every entry of `f` and `b` is finite (what [`solve_factored`] checks).
pub fn data_finite<T: Real, const NV: usize, const NC: usize>(f: &[T; NV], b: &[T; NC]) -> bool {
    let mut ok = true;
    for i in 0..NV {
        ok &= f[i].is_finite();
    }
    for i in 0..NC {
        ok &= b[i].is_finite();
    }
    ok
}

/// A failed solve: cold workspace, `z = 0`.
fn fail<T: Real, const NV: usize, const NC: usize>(
    ws: &mut Workspace<T, NV, NC>,
    status: QpStatus,
) -> QpResult<T, NV> {
    ws.clear();
    QpResult {
        z: [T::ZERO; NV],
        status,
        iterations: 0,
    }
}

/// The solve with the normalized rows `a_hat` and their scales `inv_norm`.
fn solve_loaded<T: Real, const NV: usize, const NC: usize>(
    h: &[[T; NV]; NV],
    f: &[T; NV],
    a_hat: &[[T; NV]; NC],
    inv_norm: &[T; NC],
    b: &[T; NC],
    max_iter: u32,
    ws: &mut Workspace<T, NV, NC>,
) -> QpResult<T, NV> {
    match Factor::of(h) {
        Some(hf) => solve_with_factor(&hf, f, a_hat, inv_norm, b, max_iter, ws, false),
        None => fail(ws, QpStatus::NotConvex),
    }
}

/// The solve with `H = L D Lᵀ` factored and the rows loaded (`same_factor`: those of the
/// workspace's last solve, [`solve_factored_again`]).
#[allow(clippy::too_many_arguments)]
fn solve_with_factor<T: Real, const NV: usize, const NC: usize, R: Rows<T, NV, NC>>(
    hf: &Factor<T, NV>,
    f: &[T; NV],
    rows: &R,
    inv_norm: &[T; NC],
    b: &[T; NC],
    max_iter: u32,
    ws: &mut Workspace<T, NV, NC>,
    same_factor: bool,
) -> QpResult<T, NV> {
    if !ws.setup_rows(hf, inv_norm, rows.zero_rows(), f, b) {
        return fail(ws, QpStatus::Infeasible);
    }
    ws.warm_start(hf, rows, inv_norm, same_factor);
    ws.kept = true;
    for iterations in 1..=max_iter {
        let (status, z) = match dual_iteration(ws, hf, rows) {
            Step::Continue => continue,
            // the check that found no row violated was made at the final multipliers: its
            // point is the answer
            // — refined first where its working rows' slacks demand it; when a row still
            // fails, it is not reported optimal
            // — and a solved status needs a finite answer: one that is not (finite data so
            // large that the products overflow) is `NonFinite`, with a cold workspace and
            // `z = 0`, as for data that is not finite
            Step::Optimal { working_off } => {
                let refined = ws.refine(hf, rows, working_off);
                let z = ws.primal_at_check(inv_norm);
                if !refined {
                    (QpStatus::IterationLimit, z)
                } else if all_finite(&z) {
                    (QpStatus::Optimal, z)
                } else {
                    let mut failed = fail(ws, QpStatus::NonFinite);
                    failed.iterations = iterations;
                    return failed;
                }
            }
            Step::Infeasible => (QpStatus::Infeasible, ws.primal(hf, inv_norm)),
        };
        return QpResult {
            z,
            status,
            iterations,
        };
    }
    QpResult {
        z: ws.primal(hf, inv_norm),
        status: QpStatus::IterationLimit,
        iterations: max_iter,
    }
}

/// What a check of the rows found ([`Workspace::most_violated`]).
enum Check {
    /// The most violated row off the working set.
    Violated(usize),
    /// No row off the working set violated; `working_off`: a working row's slack is off by
    /// more than `PRIMAL_TOL`.
    Holds {
        /// A working row's slack is off.
        working_off: bool,
    },
}

/// What one dual iteration concluded.
enum Step {
    /// The working set changed; iterate again.
    Continue,
    /// KKT conditions hold (to the tolerances, unless `working_off`: a working row's slack
    /// is off by more than `PRIMAL_TOL`, [`Workspace::most_violated`]).
    Optimal {
        /// A working row's slack is off: refine the answer.
        working_off: bool,
    },
    /// The dual is unbounded.
    Infeasible,
}

/// One iteration: solve the equality-constrained dual on `W`, then drop, add or finish.
fn dual_iteration<T: Real, const NV: usize, const NC: usize, R: Rows<T, NV, NC>>(
    ws: &mut Workspace<T, NV, NC>,
    hf: &Factor<T, NV>,
    rows: &R,
) -> Step {
    let n = ws.len();
    let mut rhs = [T::ZERO; NV];
    for k in 0..n {
        rhs[k] = -ws.wd[k];
    }
    let target = ws.solve_m(&rhs);
    // Dual feasibility: step towards the subproblem optimum, drop the first blocking one.
    let mut t = T::ONE;
    let mut block = None;
    for k in 0..n {
        if target[k] < T::ZERO {
            let tk = ws.lam[k] / (ws.lam[k] - target[k]);
            if tk < t {
                t = tk;
                block = Some(k);
            }
        }
    }
    if let Some(j) = block {
        for k in 0..n {
            ws.lam[k] += t * (target[k] - ws.lam[k]);
        }
        ws.remove(hf, j);
        return Step::Continue;
    }
    ws.lam = target;
    match ws.most_violated(hf, rows) {
        Check::Holds { working_off } => Step::Optimal { working_off },
        Check::Violated(r) => add_constraint(ws, hf, rows, r),
    }
}

/// Add violated constraint `r`; while it is linearly dependent on `W`, step along the
/// null-space direction `p = [−M_WW⁻¹ M_Wr; 1]` (which keeps the slacks of `W ∪ {r}` and
/// lowers the dual objective) until a working multiplier reaches zero and is dropped.
/// (An out-of-range `r`, which `most_violated` never returns, is reported as infeasible.)
fn add_constraint<T: Real, const NV: usize, const NC: usize, R: Rows<T, NV, NC>>(
    ws: &mut Workspace<T, NV, NC>,
    hf: &Factor<T, NV>,
    rows: &R,
    r: usize,
) -> Step {
    if r >= NC {
        return Step::Infeasible;
    }
    let row = rows.row(r);
    let vr = hf.forward(&row);
    let mut lam_r = T::ZERO;
    for _ in 0..=NV {
        if ws.try_append(hf, r, &row, &vr, lam_r) {
            return Step::Continue;
        }
        let n = ws.len();
        let mut m_wr = [T::ZERO; NV];
        for k in 0..n {
            m_wr[k] = -hf.m(&ws.wv[k], &vr);
        }
        let p = ws.solve_m(&m_wr);
        let mut t = T::INFINITY;
        let mut block = None;
        for k in 0..n {
            if p[k] < T::ZERO {
                let tk = -ws.lam[k] / p[k];
                if tk < t {
                    t = tk;
                    block = Some(k);
                }
            }
        }
        let Some(j) = block else {
            return Step::Infeasible;
        };
        for k in 0..n {
            ws.lam[k] += t * p[k];
        }
        lam_r += t;
        ws.remove(hf, j);
    }
    Step::Continue
}

/// The box `lo ≤ z ≤ hi` that the rows `Â z ≤ b̂` (normalized as for [`solve_normalized`])
/// describe, when each nonzero row has exactly one nonzero entry; `None` otherwise, or when
/// a row or its scale is not finite. Zero rows are ignored.
pub fn box_of_rows<T: Real, const NV: usize, const NC: usize>(
    a_hat: &[[T; NV]; NC],
    inv_norm: &[T; NC],
    b: &[T; NC],
) -> Option<([T; NV], [T; NV])> {
    let mut lo = [T::NEG_INFINITY; NV];
    let mut hi = [T::INFINITY; NV];
    for i in 0..NC {
        let mut nonzero = 0;
        let mut col = 0;
        for j in 0..NV {
            if a_hat[i][j] != T::ZERO {
                nonzero += 1;
                col = j;
            }
        }
        if nonzero == 0 || inv_norm[i] == T::ZERO {
            continue;
        }
        if nonzero > 1 || !(b[i].is_finite() && inv_norm[i].is_finite()) {
            return None;
        }
        let (Some(l), Some(h), Some(row)) = (lo.get_mut(col), hi.get_mut(col), a_hat[i].get(col))
        else {
            return None;
        };
        let bound = b[i] * inv_norm[i] / *row;
        if *row > T::ZERO {
            *h = h.min(bound);
        } else {
            *l = l.max(bound);
        }
    }
    Some((lo, hi))
}

/// Whether `z` (in the box `lo ≤ z ≤ hi`) satisfies the KKT conditions of
/// `min ½ zᵀHz + fᵀz` over the box to `tol`, relative to the size of the gradient's terms:
/// each component of `g = Hz + f` vanishes, or has the sign that pushes against the bound
/// `zᵢ` sits on. Only the lower triangle of `H` is read.
pub fn box_stationary<T: Real, const NV: usize>(
    h: &[[T; NV]; NV],
    f: &[T; NV],
    lo: &[T; NV],
    hi: &[T; NV],
    z: &[T; NV],
    tol: T,
) -> bool {
    let mut ok = true;
    for i in 0..NV {
        let mut g = f[i];
        let mut size = abs(f[i]);
        for j in 0..NV {
            let term = if j <= i { h[i][j] } else { h[j][i] } * z[j];
            g += term;
            size = size.max(abs(term));
        }
        let violation = if z[i] <= lo[i] {
            (-g).max(T::ZERO)
        } else if z[i] >= hi[i] {
            g.max(T::ZERO)
        } else {
            abs(g)
        };
        ok &= z[i] >= lo[i] && z[i] <= hi[i] && violation <= tol * size;
    }
    ok
}

/// `|x|` without `std`.
fn abs<T: Real>(x: T) -> T {
    if x < T::ZERO { -x } else { x }
}

/// Solve `min ½ zᵀHz + fᵀz  s.t.  lo ≤ z ≤ hi` by cyclic projected coordinate descent
/// (Gauss–Seidel) from `start` projected onto the box: each step minimizes the cost exactly
/// over one variable, clamped to its bounds, so the cost never rises and every iterate lies
/// in the box. At most `max_sweeps` sweeps over the variables; `Optimal` when one moves
/// nothing by more than [`Real::BOX_TOL`]` · (1 + max |zᵢ|)`, else `IterationLimit` with the last
/// iterate. Only the lower triangle of `H` is read. `NotConvex` for a diagonal entry that is
/// not positive, `Infeasible` for `lo > hi`, `NonFinite` for NaN/infinite `H`, `f`, `start`
/// or iterate.
pub fn solve_box<T: Real, const NV: usize>(
    h: &[[T; NV]; NV],
    f: &[T; NV],
    lo: &[T; NV],
    hi: &[T; NV],
    start: &[T; NV],
    max_sweeps: u32,
) -> QpResult<T, NV> {
    let result = |z: [T; NV], status: QpStatus, iterations: u32| QpResult {
        z,
        status,
        iterations,
    };
    let mut ok = true;
    for i in 0..NV {
        ok &= f[i].is_finite() && start[i].is_finite() && !lo[i].is_nan() && !hi[i].is_nan();
        for j in 0..=i {
            ok &= h[i][j].is_finite();
        }
    }
    if !ok {
        return result([T::ZERO; NV], QpStatus::NonFinite, 0);
    }
    let mut z = [T::ZERO; NV];
    for i in 0..NV {
        if lo[i] > hi[i] {
            return result(z, QpStatus::Infeasible, 0);
        }
        if h[i][i] <= T::ZERO {
            return result(z, QpStatus::NotConvex, 0);
        }
        z[i] = clamp(start[i], lo[i], hi[i]);
    }
    for sweep in 1..=max_sweeps {
        let mut moved: T = T::ZERO;
        let mut size: T = T::ZERO;
        for i in 0..NV {
            let mut g = f[i];
            for j in 0..NV {
                let hij = if j <= i { h[i][j] } else { h[j][i] };
                g += hij * z[j];
            }
            let next = clamp(z[i] - g / h[i][i], lo[i], hi[i]);
            if !next.is_finite() {
                return result([T::ZERO; NV], QpStatus::NonFinite, sweep);
            }
            moved = moved.max(abs(next - z[i]));
            size = size.max(abs(next));
            z[i] = next;
        }
        if moved <= T::BOX_TOL * (T::ONE + size) {
            return result(z, QpStatus::Optimal, sweep);
        }
    }
    result(z, QpStatus::IterationLimit, max_sweeps)
}

/// `x` clamped to `[lo, hi]` (`lo ≤ hi`, either may be infinite).
fn clamp<T: Real>(x: T, lo: T, hi: T) -> T {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}
