//! The floor of a generated MPC step: the arithmetic a step cannot avoid, as tight loops over
//! tables of the module's sizes — what a solver that was *told* the optimal active set would
//! still have to compute, with no checks, no active-set search and no warm start:
//!
//! 1. the bounds along the free response, in the form the module computes it (whichever
//!    has fewer multiply-adds at its sizes, `lower::free_response`): by the recursion
//!    (`NP·(NX² + NB·NX)`, the preview term with preview) or from tables (`NB·NP·NX`, the
//!    preview's convolution with preview);
//! 2. the cost: for T–S fuzzy MPC `H(q)` over the lower triangle of the move block and its
//!    `LDLᵀ` factor, and the gradient `Σ q_k (FX_k x + FU_k u + FW_k W)` over the move rows
//!    (a fixed-weight MPC: one gradient, its constant factor);
//! 3. the KKT solution on the known active set `W` (`n` rows): `L⁻¹f`, `H⁻¹f`, `vᵢ = L⁻¹âᵢ`
//!    and `dᵢ` of each working row, `M_WW` and its factor, the multipliers, `z` — for a
//!    fixed-weight controller without `vᵢ` and the factor of `M_WW`, constants of a constant
//!    `H` and a known working set (its generated step keeps them from one step to the next);
//! 4. its certificate: every row's slack at `z` (the paired product, `N_PAIRS·N_MOVES +
//!    N_CON·N_SLACK`) and their minimum — where the module screens its checks
//!    (`lower::slack_screen`), every block of four pairs screened and only the blocks the
//!    module's screen did not pass at that answer computed (their number known from the
//!    module's own solve, as the active set is: [`Known`]).
//!
//! The weights of a scheduled controller come from the module's own `schedule`, timed with
//! the floor (the caller does it). The table values are arbitrary finite numbers (a positive
//! definite `H`): the time of this arithmetic does not depend on them.

// Indexed loops over fixed-size arrays, as the generated code writes them (so that the floor
// compiles to the same kind of loops).
#![allow(clippy::needless_range_loop)]

use lower::free_response::{FreeResponse, Sizes};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What the floor is told about a step's answer (from the module's own solve of it).
#[derive(Clone, Copy, Debug, Default)]
pub struct Known {
    /// The working rows at the optimum.
    pub n_active: usize,
    /// The blocks of four pairs whose slacks the module's screen skips at the optimum
    /// ([`screened_blocks`]).
    pub screened_blocks: usize,
}

/// The largest magnitude among `v` (0 for none).
fn largest_magnitude(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
}

/// The blocks of four pairs the screen of a module's slacks (`qp::PairedRows`) skips at
/// `y = −z`: those whose eight normalized bounds `b̂` all exceed `margin·(hₙ‖z_moves‖∞ +
/// tₙ‖z_slacks‖∞)`, with `[hₙ, tₙ]` the module's `PAIR_BLOCK_NORMS`; one flag per block.
pub fn screened(
    norms: &[[f64; 2]],
    margin: f64,
    b_hat: &[f64],
    z: &[f64],
    n_moves: usize,
) -> Vec<bool> {
    let (head_max, tail_max) = (
        largest_magnitude(&z[..n_moves]),
        largest_magnitude(&z[n_moves..]),
    );
    norms
        .iter()
        .enumerate()
        .map(|(block, [hn, tn])| {
            let limit = margin * (hn * head_max + tn * tail_max);
            b_hat
                .get(8 * block..8 * block + 8)
                .is_some_and(|b| b.iter().all(|&b| b > limit))
        })
        .collect()
}

/// How many blocks [`screened`] skips.
pub fn screened_blocks(
    norms: &[[f64; 2]],
    margin: f64,
    b_hat: &[f64],
    z: &[f64],
    n_moves: usize,
) -> usize {
    screened(norms, margin, b_hat, z, n_moves)
        .into_iter()
        .filter(|&s| s)
        .count()
}

/// A module's sizes beyond the const parameters of [`Floor`].
#[derive(Clone, Copy, Debug)]
pub struct Shape {
    /// Output constraints (`N_BOUNDED`).
    pub n_bounded: usize,
    /// The cost bases a scheduled step adds (`N_WEIGHTS`, or from the nominal start the
    /// scheduled weights and the nominal cost), or 0 for a fixed-weight controller.
    pub scheduled_weights: usize,
    /// Preview gradient bases: `N_FW` of a scheduled module, 1 for a fixed one with preview.
    pub preview_bases: usize,
    /// Whether the bounds and the gradient have a road-preview term.
    pub preview: bool,
}

/// Tables of one module's sizes: `NV` variables (`NM` moves, `NS` slacks), `NC` rows (`ND`
/// pairs), `NX` states, horizon `NP`.
pub struct Floor<
    const NV: usize,
    const NC: usize,
    const NX: usize,
    const NP: usize,
    const NM: usize,
    const NS: usize,
    const ND: usize,
> {
    shape: Shape,
    pred_a: [[f64; NX]; NX],
    pred_f: [f64; NX],
    bound_c: Vec<[f64; NX]>,
    /// The free response from tables (else by the recursion), and its tables: the rows
    /// `C_c Ãʲ⁺¹` and the Markov parameters `C_c Ãᵐ F̃` of the same `pred_a`, `pred_f`,
    /// `bound_c` (so that both forms give the same bounds).
    by_table: bool,
    response_x: Vec<[f64; NX]>,
    response_w: Vec<[f64; NP]>,
    b_const: [f64; NC],
    row_scale: [f64; NC],
    h_const: [[f64; NV]; NV],
    h_bases: Vec<[[f64; NM]; NM]>,
    fx: Vec<[[f64; NX]; NM]>,
    fu: Vec<[f64; NM]>,
    /// The preview-to-gradient maps by column (their move rows).
    fw: Vec<[[f64; NM]; NP]>,
    f_const: [f64; NV],
    heads: [[f64; NM]; ND],
    /// The screen's norms of each block of four pairs (as `PAIR_BLOCK_NORMS`).
    block_norms: Vec<[f64; 2]>,
    tails: [[f64; NS]; NC],
    /// The constant factor of a fixed-weight controller.
    l: [[f64; NV]; NV],
    d_inv: [f64; NV],
    /// A fixed-weight controller's [`KktFactor`] for each working-set size `0..=NV` (empty
    /// for a scheduled one, whose `H` changes from step to step).
    kept_kkt: Vec<KktFactor<NV>>,
}

/// `a·x` as the module's recursion sums it (`shared::dot_in_two`): two running sums, of
/// the even and of the odd terms, from `−0`.
fn dot_in_two<const N: usize>(a: &[f64; N], x: &[f64; N]) -> f64 {
    let mut s = [-0.0; 2];
    for c in 0..N {
        s[c % 2] += a[c] * x[c];
    }
    s[0] + s[1]
}

fn fill<const N: usize>(rng: &mut ChaCha8Rng, scale: f64) -> [f64; N] {
    core::array::from_fn(|_| rng.random_range(-scale..scale))
}

impl<
    const NV: usize,
    const NC: usize,
    const NX: usize,
    const NP: usize,
    const NM: usize,
    const NS: usize,
    const ND: usize,
> Floor<NV, NC, NX, NP, NM, NS, ND>
{
    /// Tables of these sizes, filled from a fixed seed.
    pub fn new(shape: Shape) -> Box<Self> {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let r = &mut rng;
        let n_gradients = shape.scheduled_weights.max(1);
        let mut h_const = [[0.0; NV]; NV];
        for (i, row) in h_const.iter_mut().enumerate() {
            *row = fill(r, 0.1);
            row[i] = 2.0 * NV as f64;
        }
        let mut floor = Box::new(Self {
            shape,
            pred_a: core::array::from_fn(|_| fill(r, 0.5)),
            pred_f: fill(r, 0.1),
            bound_c: (0..shape.n_bounded).map(|_| fill(r, 1.0)).collect(),
            by_table: FreeResponse::of(Sizes {
                nx: NX as u64,
                np: NP as u64,
                n_bounded: shape.n_bounded as u64,
                preview: shape.preview,
                nd: 1,
                feedthrough: false,
            }) == FreeResponse::Table,
            response_x: Vec::new(),
            response_w: Vec::new(),
            b_const: core::array::from_fn(|_| r.random_range(1.0..2.0)),
            row_scale: core::array::from_fn(|_| r.random_range(0.5..1.0)),
            h_const,
            h_bases: (0..shape.scheduled_weights)
                .map(|_| core::array::from_fn(|_| fill(r, 0.01)))
                .collect(),
            fx: (0..n_gradients)
                .map(|_| core::array::from_fn(|_| fill(r, 1.0)))
                .collect(),
            fu: (0..n_gradients).map(|_| fill(r, 1.0)).collect(),
            fw: (0..shape.preview_bases)
                .map(|_| core::array::from_fn(|_| fill(r, 1.0)))
                .collect(),
            f_const: fill(r, 1.0),
            heads: core::array::from_fn(|_| fill(r, 1.0)),
            tails: core::array::from_fn(|_| fill(r, 1.0)),
            l: [[0.0; NV]; NV],
            d_inv: [0.0; NV],
            kept_kkt: Vec::new(),
            block_norms: Vec::new(),
        });
        if lower::slack_screen::screens(NM as u64, NS as u64) {
            floor.block_norms = lower::slack_screen::block_norms(&floor.heads, &floor.tails);
        }
        let (l, d_inv) = factor(&floor.h_const);
        floor.l = l;
        floor.d_inv = d_inv;
        floor.response_tables();
        if shape.scheduled_weights == 0 {
            floor.kept_kkt = (0..=NV)
                .map(|n| kkt_factor(&floor, &floor.l, &floor.d_inv, n))
                .collect();
        }
        floor
    }

    /// The same floor with the free response computed by the recursion (`false`) or from
    /// tables (`true`) whatever the sizes favour.
    pub fn with_free_response_by_table(mut self: Box<Self>, by_table: bool) -> Box<Self> {
        self.by_table = by_table;
        self
    }

    /// `response_x`, `response_w` from `pred_a`, `pred_f`, `bound_c`.
    fn response_tables(&mut self) {
        let times_a = |v: &[f64; NX]| -> [f64; NX] {
            core::array::from_fn(|r| (0..NX).map(|c| self.pred_a[r][c] * v[c]).sum())
        };
        let dot = |a: &[f64; NX], b: &[f64; NX]| (0..NX).map(|k| a[k] * b[k]).sum::<f64>();
        let mut x_rows = Vec::new();
        let mut w_rows = Vec::new();
        for c in &self.bound_c {
            // the rows C Ãʲ⁺¹ as the transposed recursion gᵀ ← gᵀ Ã, one column at a time
            let mut powers: Vec<[f64; NX]> = (0..NX)
                .map(|k| core::array::from_fn(|r| if r == k { 1.0 } else { 0.0 }))
                .collect();
            let mut markov = [0.0; NP];
            let mut f_power = self.pred_f;
            for j in 0..NP {
                for p in powers.iter_mut() {
                    *p = times_a(p);
                }
                x_rows.push(core::array::from_fn(|k| dot(c, &powers[k])));
                markov[j] = dot(c, &f_power);
                f_power = times_a(&f_power);
            }
            w_rows.push(markov);
        }
        self.response_x = x_rows;
        self.response_w = if self.shape.preview {
            w_rows
        } else {
            Vec::new()
        };
    }

    /// One step's unavoidable arithmetic with `n_active` working rows, of which the screen
    /// of the slacks proves `screened_blocks` blocks of four pairs slack (both known from the
    /// module's answer, [`screened_blocks`]); returns `z`, the smallest slack and the blocks
    /// the floor's own screen passed (to keep the optimizer from dropping any of it).
    pub fn step(
        &self,
        x: &[f64; NX],
        u_prev: f64,
        preview: &[f64; NP],
        weights: &[f64],
        known: Known,
    ) -> ([f64; NV], f64, usize) {
        // 1. bounds along the free response
        let mut b = self.b_const;
        if self.by_table {
            self.bounds_by_table(x, preview, &mut b);
        } else {
            self.bounds_by_recursion(x, preview, &mut b);
        }
        self.rest_of_step(b, x, u_prev, preview, weights, known)
    }

    fn bound_row(c: usize, j: usize) -> usize {
        (2 * NM + 2 * NP * c + 2 * j).min(NC - 2)
    }

    fn bounds_by_table(&self, x: &[f64; NX], preview: &[f64; NP], b: &mut [f64; NC]) {
        for (c, rows) in self.response_x.chunks_exact(NP).enumerate() {
            let mut v = [0.0; NP];
            for j in 0..NP {
                let mut s = 0.0;
                for k in 0..NX {
                    s += rows[j][k] * x[k];
                }
                v[j] = s;
            }
            if let Some(h) = self.response_w.get(c) {
                for i in 0..NP {
                    let wi = preview[i];
                    for m in 0..NP - i {
                        v[i + m] += h[m] * wi;
                    }
                }
            }
            for j in 0..NP {
                let upper = Self::bound_row(c, j);
                b[upper] -= v[j];
                b[upper + 1] += v[j];
            }
        }
    }

    fn bounds_by_recursion(&self, x: &[f64; NX], preview: &[f64; NP], b: &mut [f64; NC]) {
        let mut xi = *x;
        for j in 0..NP {
            let mut next = [0.0; NX];
            for r in 0..NX {
                next[r] = dot_in_two(&self.pred_a[r], &xi);
            }
            if self.shape.preview {
                for r in 0..NX {
                    next[r] += self.pred_f[r] * preview[j];
                }
            }
            xi = next;
            for (c, row) in self.bound_c.iter().enumerate() {
                let v = dot_in_two(row, &xi);
                let upper = Self::bound_row(c, j);
                b[upper] -= v;
                b[upper + 1] += v;
            }
        }
    }

    fn rest_of_step(
        &self,
        b: [f64; NC],
        x: &[f64; NX],
        u_prev: f64,
        preview: &[f64; NP],
        weights: &[f64],
        known: Known,
    ) -> ([f64; NV], f64, usize) {
        let n_active = known.n_active;
        // 2. the cost
        let mut f = self.f_const;
        for (k, (fx, fu)) in self.fx.iter().zip(&self.fu).enumerate() {
            let q = weights.get(k).copied().unwrap_or(1.0);
            for i in 0..NM {
                let mut g = fu[i] * u_prev;
                for c in 0..NX {
                    g += fx[i][c] * x[c];
                }
                f[i] += q * g;
            }
        }
        // the preview maps by column, as the module stores them: the `NM` sums side by side
        for (k, fw) in self.fw.iter().enumerate() {
            let q = weights.get(k).copied().unwrap_or(1.0);
            let mut g = [0.0; NM];
            for c in 0..NP {
                let w = preview[c];
                for i in 0..NM {
                    g[i] += fw[c][i] * w;
                }
            }
            for i in 0..NM {
                f[i] += q * g[i];
            }
        }
        let scheduled;
        let (l, d_inv) = if self.shape.scheduled_weights > 0 {
            let mut h = self.h_const;
            for (k, basis) in self.h_bases.iter().enumerate() {
                let q = weights[k];
                for i in 0..NM {
                    for j in 0..=i {
                        h[i][j] += q * basis[i][j];
                    }
                }
            }
            scheduled = factor(&h);
            (&scheduled.0, &scheduled.1)
        } else {
            (&self.l, &self.d_inv)
        };
        // 3. the KKT solution on the working rows 0..n
        let mut b_hat = [0.0; NC];
        for i in 0..NC {
            b_hat[i] = b[i] * self.row_scale[i];
        }
        let mut vf = f;
        forward(l, &mut vf);
        let mut w = vf;
        for k in 0..NV {
            w[k] *= d_inv[k];
        }
        backward(l, &mut w);
        let n = n_active.min(NV);
        let mut rhs = [0.0; NV];
        for a in 0..n {
            let row = self.row(a);
            let mut d = b_hat[a];
            for k in 0..NV {
                d += row[k] * w[k];
            }
            rhs[a] = -d;
        }
        // `vᵢ` and the factor of `M_WW`: of a constant `H` and a working set known ahead they
        // are constants too (the generated fixed-weight step keeps them from the step before),
        // else computed here
        let computed;
        let (v, ml, md_inv) = match self.kept_kkt.get(n) {
            Some(kept) => kept,
            None => {
                computed = kkt_factor(self, l, d_inv, n);
                &computed
            }
        };
        let mut lam = rhs;
        solve_first(ml, md_inv, &mut lam, n);
        let mut y = vf;
        for a in 0..n {
            for k in 0..NV {
                y[k] += lam[a] * v[a][k];
            }
        }
        for k in 0..NV {
            y[k] *= d_inv[k];
        }
        backward(l, &mut y);
        // 4. every row's slack at z = −y, and their minimum: each block of four pairs screened
        // (`qp::PairedRows`: its bounds against the Hölder bound of its products), the pairs of
        // the blocks the module's screen did not pass (`known.screened_blocks` of them pass)
        // computed, a pair's rows sharing their move part up to sign; then the minimum over
        // four running minima (the compares overlap)
        let (head_max, tail_max) = (largest_magnitude(&y[..NM]), largest_magnitude(&y[NM..]));
        let mut mu = [0.0; NC];
        let mut passed = 0;
        for (block, &[hn, tn]) in self.block_norms.iter().enumerate() {
            let limit = lower::slack_screen::MARGIN * (hn * head_max + tn * tail_max);
            let rows = 8 * block..8 * block + 8;
            passed += usize::from(b_hat[rows.clone()].iter().all(|&b| b > limit));
            if block < known.screened_blocks {
                mu[rows].fill(f64::INFINITY);
            } else {
                self.pair_slacks(4 * block..4 * block + 4, &b_hat, &y, &mut mu);
            }
        }
        self.pair_slacks(
            4 * self.block_norms.len()..ND.min(NC / 2),
            &b_hat,
            &y,
            &mut mu,
        );
        for i in 2 * ND.min(NC / 2)..NC {
            let mut s = b_hat[i];
            for t in 0..NS {
                s += self.tails[i][t] * y[NM + t];
            }
            mu[i] = s;
        }
        let min = |a: f64, b: f64| if b < a { b } else { a };
        let mut m = [f64::INFINITY; 4];
        let quads = mu.chunks_exact(4);
        for &s in quads.remainder() {
            m[0] = min(m[0], s);
        }
        for q in quads {
            m = [
                min(m[0], q[0]),
                min(m[1], q[1]),
                min(m[2], q[2]),
                min(m[3], q[3]),
            ];
        }
        let worst = min(min(m[0], m[1]), min(m[2], m[3]));
        let mut z = y;
        for k in 0..NV {
            z[k] = -z[k];
        }
        (z, worst, passed)
    }

    /// The slacks of the pairs `pairs` (both rows of each) at `y`.
    fn pair_slacks(
        &self,
        pairs: std::ops::Range<usize>,
        b_hat: &[f64; NC],
        y: &[f64; NV],
        mu: &mut [f64; NC],
    ) {
        for p in pairs {
            let mut by_head = 0.0;
            for k in 0..NM {
                by_head += self.heads[p][k] * y[k];
            }
            let (i, j) = (2 * p, 2 * p + 1);
            let mut su = b_hat[i] + by_head;
            let mut sl = b_hat[j] - by_head;
            for t in 0..NS {
                su += self.tails[i][t] * y[NM + t];
                sl += self.tails[j][t] * y[NM + t];
            }
            mu[i] = su;
            mu[j] = sl;
        }
    }

    fn row(&self, i: usize) -> [f64; NV] {
        let mut row = [0.0; NV];
        if let Some(head) = self.heads.get(i / 2) {
            let sign = if i.is_multiple_of(2) { 1.0 } else { -1.0 };
            for k in 0..NM {
                row[k] = sign * head[k];
            }
        }
        row[NM..].copy_from_slice(&self.tails[i]);
        row
    }
}

/// `vᵢ = L⁻¹ âᵢ` of the working rows `0..n` and the `LDLᵀ` factor of `M_WW = [vᵢᵀ D⁻¹ vⱼ]`.
type KktFactor<const NV: usize> = ([[f64; NV]; NV], [[f64; NV]; NV], [f64; NV]);

fn kkt_factor<
    const NV: usize,
    const NC: usize,
    const NX: usize,
    const NP: usize,
    const NM: usize,
    const NS: usize,
    const ND: usize,
>(
    floor: &Floor<NV, NC, NX, NP, NM, NS, ND>,
    l: &[[f64; NV]; NV],
    d_inv: &[f64; NV],
    n: usize,
) -> KktFactor<NV> {
    let mut v = [[0.0; NV]; NV];
    for a in 0..n {
        v[a] = floor.row(a);
        forward(l, &mut v[a]);
    }
    let mut m = [[0.0; NV]; NV];
    for a in 0..n {
        for c in 0..=a {
            let mut s = 0.0;
            for k in 0..NV {
                s += v[a][k] * v[c][k] * d_inv[k];
            }
            m[a][c] = s;
        }
    }
    let (ml, md_inv) = factor_first(&m, n);
    (v, ml, md_inv)
}

/// `H = L D Lᵀ` of the lower triangle: `(L, D⁻¹)`, as the module's `Factor::refactor`
/// computes it: one product per term (`t_j = L_ij D_j`), four rows side by side where four
/// remain.
fn factor<const N: usize>(h: &[[f64; N]; N]) -> ([[f64; N]; N], [f64; N]) {
    let mut l = [[0.0; N]; N];
    let mut d_inv = [0.0; N];
    let mut t = [[0.0; N]; 4];
    let finish =
        |l: &mut [[f64; N]; N], d_inv: &mut [f64; N], t: &mut [f64; N], row: usize, from: usize| {
            for j in from..row {
                let mut s = h[row][j];
                for p in 0..j {
                    s -= t[p] * l[j][p];
                }
                t[j] = s;
                l[row][j] = s * d_inv[j];
            }
            let mut s = h[row][row];
            for p in 0..row {
                s -= t[p] * l[row][p];
            }
            l[row][row] = 1.0;
            d_inv[row] = 1.0 / s;
        };
    for block in 0..N / 4 {
        let i = 4 * block;
        for j in 0..i {
            let mut s = [h[i][j], h[i + 1][j], h[i + 2][j], h[i + 3][j]];
            for p in 0..j {
                let ljp = l[j][p];
                for r in 0..4 {
                    s[r] -= t[r][p] * ljp;
                }
            }
            for r in 0..4 {
                t[r][j] = s[r];
                l[i + r][j] = s[r] * d_inv[j];
            }
        }
        for r in 0..4 {
            finish(&mut l, &mut d_inv, &mut t[r], i + r, i);
        }
    }
    for row in 4 * (N / 4)..N {
        finish(&mut l, &mut d_inv, &mut t[0], row, 0);
    }
    (l, d_inv)
}

/// [`factor`] of the leading `n × n` block.
fn factor_first<const N: usize>(h: &[[f64; N]; N], n: usize) -> ([[f64; N]; N], [f64; N]) {
    let mut l = [[0.0; N]; N];
    let mut d = [0.0; N];
    let mut d_inv = [0.0; N];
    for i in 0..n {
        for j in 0..i {
            let mut s = h[i][j];
            for p in 0..j {
                s -= l[i][p] * l[j][p] * d[p];
            }
            l[i][j] = s * d_inv[j];
        }
        let mut s = h[i][i];
        for p in 0..i {
            s -= l[i][p] * l[i][p] * d[p];
        }
        l[i][i] = 1.0;
        d[i] = s;
        d_inv[i] = 1.0 / s;
    }
    (l, d_inv)
}

/// `x ← (L D Lᵀ)⁻¹ x` on the leading `n` entries.
fn solve_first<const N: usize>(l: &[[f64; N]; N], d_inv: &[f64; N], x: &mut [f64; N], n: usize) {
    forward_first(l, x, n);
    for i in 0..n {
        x[i] *= d_inv[i];
    }
    backward_first(l, x, n);
}

fn forward<const N: usize>(l: &[[f64; N]; N], x: &mut [f64; N]) {
    forward_first(l, x, N);
}

fn backward<const N: usize>(l: &[[f64; N]; N], x: &mut [f64; N]) {
    backward_first(l, x, N);
}

/// `x ← L⁻¹ x` on the leading `n` entries.
fn forward_first<const N: usize>(l: &[[f64; N]; N], x: &mut [f64; N], n: usize) {
    for i in 0..n {
        for p in 0..i {
            x[i] -= l[i][p] * x[p];
        }
    }
}

/// `x ← L⁻ᵀ x` on the leading `n` entries, by the rows of `L`, as the module solves it
/// (`qp::backward_in_place`).
fn backward_first<const N: usize>(l: &[[f64; N]; N], x: &mut [f64; N], n: usize) {
    for p in (1..n).rev() {
        let xp = x[p];
        for i in 0..p {
            x[i] -= l[p][i] * xp;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn known(n_active: usize) -> Known {
        Known {
            n_active,
            screened_blocks: 0,
        }
    }

    /// The floor's KKT solution is one: on its working rows the slacks vanish and the
    /// gradient `Hz + f` is `−Âᵀλ` there — checked against a dense solve of the same tables.
    /// Both forms of the free response give the bounds of a brute-force rollout.
    #[test]
    fn both_forms_of_the_free_response_give_the_rollout() {
        let shape = Shape {
            n_bounded: 2,
            scheduled_weights: 0,
            preview_bases: 1,
            preview: true,
        };
        let floor = Floor::<3, 46, 4, 10, 3, 0, 23>::new(shape);
        let x = [0.1, -0.2, 0.3, 0.05];
        let preview: [f64; 10] = core::array::from_fn(|i| 0.01 * (i as f64 - 4.0));
        let mut expected = floor.b_const;
        let mut xi = x;
        for j in 0..10 {
            xi = core::array::from_fn(|r| {
                (0..4).map(|c| floor.pred_a[r][c] * xi[c]).sum::<f64>()
                    + floor.pred_f[r] * preview[j]
            });
            for (c, row) in floor.bound_c.iter().enumerate() {
                let v: f64 = (0..4).map(|k| row[k] * xi[k]).sum();
                let upper = 2 * 3 + 2 * 10 * c + 2 * j;
                expected[upper] -= v;
                expected[upper + 1] += v;
            }
        }
        for by_table in [false, true] {
            let mut b = floor.b_const;
            if by_table {
                floor.bounds_by_table(&x, &preview, &mut b);
            } else {
                floor.bounds_by_recursion(&x, &preview, &mut b);
            }
            for i in 0..46 {
                let tol = 1e-12 * (1.0 + expected[i].abs());
                assert!((b[i] - expected[i]).abs() < tol, "{by_table}, row {i}");
            }
        }
    }

    /// The blocks a module's screen skips are slack: every row of a skipped block has
    /// `b̂ᵢ − âᵢ·z ≥ 0` (from the module's dense `A_HAT`), and the screen skips some blocks and
    /// keeps others over bounds from tight to loose.
    #[test]
    fn the_screened_blocks_of_a_module_are_slack() {
        use generated::vehicle_zoh::shared as m;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut skipped, mut kept) = (0, 0);
        for k in 0..600 {
            let scale = [0.02, 0.2, 1.0][k % 3];
            let z: [f64; m::N_VAR] = core::array::from_fn(|_| rng.random_range(-scale..scale));
            let b_hat: Vec<f64> = (0..m::N_CON)
                .map(|i| m::B_CONST[i] * m::ROW_SCALE[i] * rng.random_range(0.05..1.0))
                .collect();
            let flags = screened(
                &m::PAIR_BLOCK_NORMS,
                <f64 as synth_runtime::Real>::SCREEN_MARGIN,
                &b_hat,
                &z,
                m::N_MOVES,
            );
            for (block, &skip) in flags.iter().enumerate() {
                if !skip {
                    kept += 1;
                    continue;
                }
                skipped += 1;
                for i in 8 * block..8 * block + 8 {
                    let az: f64 = (0..m::N_VAR).map(|j| m::A_HAT[i][j] * z[j]).sum();
                    assert!(b_hat[i] - az >= 0.0, "row {i}: {} − {az}", b_hat[i]);
                }
            }
        }
        assert!(
            skipped > 100 && kept > 100,
            "skipped {skipped}, kept {kept}"
        );
    }

    /// The floor's `H` factor (four rows at a time) is the row-by-row one, to rounding.
    #[test]
    fn the_blocked_factor_is_the_factor() {
        fn check<const N: usize>(rng: &mut ChaCha8Rng) {
            let r: [[f64; N]; N] = core::array::from_fn(|_| fill(rng, 1.0));
            let h: [[f64; N]; N] = core::array::from_fn(|i| {
                core::array::from_fn(|j| {
                    (0..N).map(|k| r[i][k] * r[j][k]).sum::<f64>() + if i == j { 1.0 } else { 0.0 }
                })
            });
            let (l, d_inv) = factor(&h);
            let (l0, d0) = factor_first(&h, N);
            for i in 0..N {
                assert!((d_inv[i] - d0[i]).abs() < 1e-12 * d0[i].abs(), "N = {N}");
                for j in 0..N {
                    assert!((l[i][j] - l0[i][j]).abs() < 1e-12, "N = {N}, {i},{j}");
                }
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        check::<3>(&mut rng);
        check::<8>(&mut rng);
        check::<19>(&mut rng);
    }

    /// A fixed-weight floor's kept `vᵢ` and `M_WW` factors give the answer of computing them.
    #[test]
    fn the_kept_kkt_factors_are_the_computed_ones() {
        let shape = Shape {
            n_bounded: 2,
            scheduled_weights: 0,
            preview_bases: 1,
            preview: true,
        };
        let mut floor = Floor::<5, 12, 4, 2, 3, 2, 5>::new(shape);
        assert_eq!(floor.kept_kkt.len(), 6);
        let (x, preview) = ([0.1, -0.2, 0.3, 0.05], [0.01, -0.02]);
        let kept: Vec<_> = (0..=3)
            .map(|n| floor.step(&x, 0.3, &preview, &[], known(n)))
            .collect();
        floor.kept_kkt.clear();
        for (n, k) in kept.iter().enumerate() {
            assert_eq!(
                *k,
                floor.step(&x, 0.3, &preview, &[], known(n)),
                "{n} working rows"
            );
        }
    }

    #[test]
    fn the_floor_solves_the_kkt_system_of_its_working_rows() {
        const NV: usize = 5;
        const NC: usize = 12;
        let shape = Shape {
            n_bounded: 2,
            scheduled_weights: 3,
            preview_bases: 2,
            preview: true,
        };
        let x = [0.1, -0.2, 0.3, 0.05];
        let preview = [0.01, -0.02];
        let q = [1.0, 2.0, 0.5];
        for (by_table, n) in [false, true]
            .into_iter()
            .flat_map(|t| (0..=3).map(move |n| (t, n)))
        {
            let floor =
                Floor::<NV, NC, 4, 2, 3, 2, 5>::new(shape).with_free_response_by_table(by_table);
            let (z, _, _) = floor.step(&x, 0.3, &preview, &q, known(n));
            // rebuild H and f as the floor does, then check KKT with λ from the active rows
            let mut h = floor.h_const;
            for (k, basis) in floor.h_bases.iter().enumerate() {
                for i in 0..3 {
                    for j in 0..=i {
                        h[i][j] += q[k] * basis[i][j];
                    }
                }
            }
            let sym = |i: usize, j: usize| if j <= i { h[i][j] } else { h[j][i] };
            let (z2, _, _) = floor.step(&x, 0.3, &preview, &q, known(n));
            assert_eq!(z, z2, "deterministic");
            // the active rows hold with equality: âᵢ z = b̂ᵢ, i.e. the slacks of rows 0..n vanish
            let mut b = floor.b_const;
            let mut xi = x;
            for j in 0..2 {
                let mut next = [0.0; 4];
                for r in 0..4 {
                    next[r] = (0..4).map(|c| floor.pred_a[r][c] * xi[c]).sum::<f64>()
                        + floor.pred_f[r] * preview[j];
                }
                xi = next;
                for (c, row) in floor.bound_c.iter().enumerate() {
                    let v: f64 = (0..4).map(|k| row[k] * xi[k]).sum();
                    let upper = (2 * 3 + 2 * 2 * c + 2 * j).min(NC - 2);
                    b[upper] -= v;
                    b[upper + 1] += v;
                }
            }
            for a in 0..n {
                let row = floor.row(a);
                let az: f64 = (0..NV).map(|k| row[k] * z[k]).sum();
                let slack = b[a] * floor.row_scale[a] - az;
                assert!(slack.abs() < 1e-9, "row {a} of {n}: slack {slack}");
            }
            // with no working row, z is the unconstrained minimizer: Hz + f = 0
            if n == 0 {
                let mut f = floor.f_const;
                for k in 0..3 {
                    for i in 0..3 {
                        let g = floor.fu[k][i] * 0.3
                            + (0..4).map(|c| floor.fx[k][i][c] * x[c]).sum::<f64>();
                        f[i] += q[k] * g;
                    }
                }
                for k in 0..2 {
                    for i in 0..3 {
                        f[i] += q[k] * (0..2).map(|c| floor.fw[k][c][i] * preview[c]).sum::<f64>();
                    }
                }
                for i in 0..NV {
                    let g: f64 = (0..NV).map(|j| sym(i, j) * z[j]).sum::<f64>() + f[i];
                    assert!(g.abs() < 1e-9, "gradient {i}: {g}");
                }
            }
        }
    }
}
