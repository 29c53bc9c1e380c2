//! Many steps at the cost of one: the outputs after `k` steps and the state after them, from
//! tables of the step's powers, for inputs held over the steps (and an optional bit-end force
//! that varies from step to step).
//!
//! # Theory
//!
//! With the modal step `z[k+1] = a z[k] + g0 u0 + g1 u1[k]` (complex-diagonal `a`, see the
//! parent module) and `u0`, and the held part of `u1`, constant, the state after `k` steps is
//! the closed form
//!
//! ```text
//! z[k] = a^k z[0] + S_k (g0 u0 + g1 u1) + sum_{j<k} a^(k-1-j) g1 b[j],   S_k = sum_{i<k} a^i
//! ```
//!
//! with `b[j]` the extra bit-end force over step `j + 1`, and an output `y = Re(h . z) + f . u`
//! (`f` the static correction's feedthrough of the step's inputs) after `k` steps is
//!
//! ```text
//! y[k] = Re((h a^k) . z[0]) + sum_c Re(h . S_k g_c) u_c + sum_{i<k} M_i b[k-1-i] + f . u[k],
//! M_i = Re(h . a^i g1)                     (the Markov parameters of the bit force)
//! ```
//!
//! The rows `h a^k`, the forced gains and `M_i` are tabulated once per model for `k` up to
//! [`HeldSteps::max_steps`], so an output after `k` steps costs one dot product over the modal
//! states (and `k` products for a varying bit force) instead of `k` steps. The powers are
//! formed by repeated multiplication, so they differ from `k` sequential steps only by
//! rounding (a few ulps per step: tested against stepping).
//!
//! The tables cover one family, the family of the rows; the other families must be at rest
//! with zero inputs ([`HeldSteps::applies`]).
//!
//! # Bounds over a span
//!
//! With every `|a_i| < 1` the held inputs have the fixed point `z* = (1 - a)^-1 (g0 u0 +
//! g1 u1)`, and `a^k z[0] + S_k (g0 u0 + g1 u1) = a^k w + z*` with `w = z[0] - z*`, so every
//! output of a span of `m` steps stays within
//!
//! ```text
//! |y[k] - c| <= sum_i |h_i| |w_i| + max_j |b[j]| (sum_{i<m} |M_i| + |f_1|),
//! c = Re(h . z*) + f . u                                   (k = 1..=m)
//! ```
//!
//! (`|a_i|^k <= 1`; [`HeldSteps::span_bounds`]: `O(r)` per row whatever the span's length,
//! with a margin of 1e-9 of the terms' moduli for rounding). The coupled loop uses it to skip
//! the gauges at the steps it does not record when no peak and no runaway bound can be
//! reached in the span.

use std::ops::Range;

use faer::c64;

use super::super::lanes::{self, Lane, RowLanes, StepLanes};
use super::{ReducedString, StringInputs, StringState};

/// Tables for evaluating held steps of one family of a [`ReducedString`] (see the module
/// documentation). Built by [`ReducedString::held_steps`]; immutable and allocation-free to
/// use.
#[derive(Debug, Clone)]
pub struct HeldSteps {
    /// Index of the family in the model.
    family: usize,
    chunks: Range<usize>,
    n: usize,
    /// The output indices, in the order of the `out` of [`HeldSteps::outputs_after`].
    rows: Vec<usize>,
    /// Per row: `Some((p, c))` if it is `c` times row `p < row` (a gauge's stress).
    multiple: Vec<Option<(usize, f64)>>,
    /// Per row, `h a^k` for `k = 1..=n`: entry `k - 1` holds the real chunks, then the
    /// imaginary ones (`2 * n_chunks` lanes per entry, contiguous over `k`).
    powers: Vec<Vec<Lane>>,
    /// `Re(h . S_k g_c)` for the two inputs, same index.
    forced: Vec<[f64; 2]>,
    /// `M_i` reversed: row `r`'s `M_i` at `r * n + (n - 1 - i)`.
    markov_rev: Vec<f64>,
    /// The jump to step `k`: `a^k`, `S_k g0`, `S_k g1` at `k - 1`.
    jumps: Vec<StepLanes>,
    /// `a^i g1` for `i = 0..n`.
    bit_gains: Vec<RowLanes>,
    /// The span bounds' coefficients, if every `|a_i| < 1`.
    bounds: Option<BoundTables>,
}

/// What [`HeldSteps::span_bounds`] needs: the fixed points per unit input in lanes and, per
/// row, the moduli of its coefficients.
#[derive(Debug, Clone)]
struct BoundTables {
    /// `z*_c = (1 - a)^-1 g_c` of the two inputs: real, then imaginary chunks.
    fixed: [(Vec<Lane>, Vec<Lane>); 2],
    /// Per row: `|h_i|` in chunks.
    h_abs: Vec<Vec<Lane>>,
    /// Per row: `Re(h . z*_c)` and `sum_i |h_i| |z*_c,i|` of the two inputs.
    centre: Vec<[f64; 2]>,
    scale: Vec<[f64; 2]>,
    /// Per row: `sum_{i<k} |M_i|` at `k - 1`.
    markov_abs: Vec<Vec<f64>>,
}

/// Margin of [`HeldSteps::span_bounds`] for rounding, relative to the sum of the moduli of
/// an output's terms: the tables' values and the stepped states agree to about 1e-14 of it
/// (tested), so 1e-9 keeps the bound safe for the values either path computes.
const BOUND_MARGIN: f64 = 1e-9;

impl BoundTables {
    /// The tables for rows `hs` of a step `a`, `g0`, `g1` with Markov parameters `markov`, or
    /// `None` if a mode has `|a_i| >= 1` (no fixed point, or no decay to bound by).
    fn new(a: &[c64], g: [&[c64]; 2], hs: &[Vec<c64>], markov: &[Vec<f64>]) -> Option<Self> {
        if !a.iter().all(|x| x.norm() < 1.0) {
            return None;
        }
        let one = c64::new(1.0, 0.0);
        let fixed: [Vec<c64>; 2] =
            g.map(|gc| gc.iter().zip(a).map(|(g, a)| g / (one - a)).collect());
        let dot = |h: &[c64], z: &[c64]| -> f64 { h.iter().zip(z).map(|(x, y)| (x * y).re).sum() };
        let dot_abs = |h: &[c64], z: &[c64]| -> f64 {
            h.iter().zip(z).map(|(x, y)| x.norm() * y.norm()).sum()
        };
        let h_abs = hs
            .iter()
            .map(|h| {
                let moduli: Vec<c64> = h.iter().map(|x| c64::new(x.norm(), 0.0)).collect();
                lanes::to_lanes(&moduli).0
            })
            .collect();
        let centre = hs
            .iter()
            .map(|h| [dot(h, &fixed[0]), dot(h, &fixed[1])])
            .collect();
        let scale = hs
            .iter()
            .map(|h| [dot_abs(h, &fixed[0]), dot_abs(h, &fixed[1])])
            .collect();
        let markov_abs = markov
            .iter()
            .map(|mr| {
                mr.iter()
                    .scan(0.0, |s, x| {
                        *s += x.abs();
                        Some(*s)
                    })
                    .collect()
            })
            .collect();
        Some(Self {
            fixed: fixed.map(|z| lanes::to_lanes(&z)),
            h_abs,
            centre,
            scale,
            markov_abs,
        })
    }

    /// `sum_i |h_i| |w_i|` of row `r`, `w = z - z*_0 u0 - z*_1 u1` (NaN or infinite if a
    /// state is).
    fn free_radius(&self, r: usize, re: &[Lane], im: &[Lane], u: [f64; 2]) -> f64 {
        let [(f0r, f0i), (f1r, f1i)] = &self.fixed;
        let mut acc = [0.0; lanes::LANES];
        for c in 0..re.len() {
            let h = &self.h_abs[r][c];
            for l in 0..lanes::LANES {
                let wr = re[c][l] - f0r[c][l] * u[0] - f1r[c][l] * u[1];
                let wi = im[c][l] - f0i[c][l] * u[0] - f1i[c][l] * u[1];
                acc[l] += h[l] * (wr * wr + wi * wi).sqrt();
            }
        }
        acc.iter().sum()
    }
}

impl ReducedString {
    /// The tables of [`HeldSteps`] for outputs `rows` (indices of
    /// [`ReducedString::outputs`], all of one family) and up to `n` steps. Allocates
    /// (about `n` times 2 kB per row on the paper's model).
    ///
    /// # Panics
    /// If `rows` is empty, names outputs of different families or an index out of range, or
    /// `n` is 0 (programmer errors).
    pub fn held_steps(&self, rows: &[usize], n: usize) -> HeldSteps {
        assert!(!rows.is_empty() && n > 0, "held_steps: no rows or no steps");
        let fi = self.rows[rows[0]].family;
        assert!(
            rows.iter().all(|&i| self.rows[i].family == fi),
            "held_steps: the rows must be of one family"
        );
        let f = &self.families[fi];
        let ls = &f.lanes;
        let m = f.m();
        let pick = |re: &[lanes::Lane], im: &[lanes::Lane]| -> Vec<c64> {
            (0..m).map(|i| lanes::get(re, im, i)).collect()
        };
        let a = pick(&ls.a_re, &ls.a_im);
        let g0 = pick(&ls.g0_re, &ls.g0_im);
        let g1 = pick(&ls.g1_re, &ls.g1_im);
        let hs: Vec<Vec<c64>> = rows
            .iter()
            .map(|&i| pick(&self.rows[i].h.h_re, &self.rows[i].h.h_im))
            .collect();
        let multiple = (0..rows.len()).map(|k| self.multiple_in(rows, k)).collect();
        let nr = rows.len();
        let re_dot =
            |h: &[c64], v: &[c64]| -> f64 { h.iter().zip(v).map(|(x, y)| (x * y).re).sum() };
        let nch = ls.len();
        let mut powers = vec![Vec::with_capacity(2 * nch * n); nr];
        let mut forced = Vec::with_capacity(n * nr);
        let mut jumps = Vec::with_capacity(n);
        let mut bit_gains = Vec::with_capacity(n);
        let mut markov = vec![vec![0.0; n]; nr];
        // a^k and S_k, k = 0 first
        let mut ak = vec![c64::new(1.0, 0.0); m];
        let mut sk = vec![c64::new(0.0, 0.0); m];
        for k in 1..=n {
            // a^(k-1) g1 and M_(k-1) before stepping the powers on
            let gk: Vec<c64> = ak.iter().zip(&g1).map(|(p, g)| p * g).collect();
            for (r, h) in hs.iter().enumerate() {
                markov[r][k - 1] = re_dot(h, &gk);
            }
            bit_gains.push(RowLanes::new(&gk));
            for i in 0..m {
                sk[i] += ak[i];
                ak[i] *= a[i];
            }
            let sg0: Vec<c64> = sk.iter().zip(&g0).map(|(s, g)| s * g).collect();
            let sg1: Vec<c64> = sk.iter().zip(&g1).map(|(s, g)| s * g).collect();
            for (h, table) in hs.iter().zip(powers.iter_mut()) {
                let hp: Vec<c64> = h.iter().zip(&ak).map(|(x, p)| x * p).collect();
                let (re, im) = lanes::to_lanes(&hp);
                table.extend(re);
                table.extend(im);
                forced.push([re_dot(h, &sg0), re_dot(h, &sg1)]);
            }
            let g: Vec<[c64; 2]> = sg0.iter().zip(&sg1).map(|(&x, &y)| [x, y]).collect();
            jumps.push(StepLanes::new(&ak, &g));
        }
        let markov_rev = markov
            .iter()
            .flat_map(|mr| mr.iter().rev().copied())
            .collect();
        let bounds = BoundTables::new(&a, [&g0, &g1], &hs, &markov);
        HeldSteps {
            family: fi,
            chunks: f.chunk_range(),
            n,
            rows: rows.to_vec(),
            multiple,
            powers,
            forced,
            markov_rev,
            jumps,
            bit_gains,
            bounds,
        }
    }
}

impl HeldSteps {
    /// The largest number of steps the tables cover.
    pub fn max_steps(&self) -> usize {
        self.n
    }

    /// The output indices, in the order of [`HeldSteps::outputs_after`]'s `out`.
    pub fn rows(&self) -> &[usize] {
        &self.rows
    }

    /// Whether `state` and `inputs` are within what the tables evaluate: every other family
    /// at rest with zero inputs.
    pub fn applies(
        &self,
        string: &ReducedString,
        state: &StringState,
        inputs: &StringInputs,
    ) -> bool {
        string.families.iter().enumerate().all(|(fi, f)| {
            fi == self.family || (!state.moving[fi] && inputs.of(f.family) == [0.0, 0.0])
        })
    }

    /// Rows `rows` (positions in [`HeldSteps::rows`]) after `k` steps from `state`
    /// (`1 <= k <= max_steps`) into `out` (of the same length), with `inputs` held over every
    /// step and, if `bit` is not empty (then `bit.len() == k`), the extra bit-end force
    /// `bit[j]` over step `j + 1`; each as [`ReducedString::output`] of the stepped state with
    /// the last step's inputs (to rounding; a row that is a multiple of an earlier one in
    /// `rows` is that multiple of its value). Allocation-free.
    ///
    /// # Panics
    /// If `k` or `rows` is out of range, `out` has another length than `rows`, or `bit` has
    /// another non-zero length (programmer errors).
    // the state, the step count, the held and the varying inputs, and the rows: each is needed
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn outputs_after(
        &self,
        string: &ReducedString,
        state: &StringState,
        k: usize,
        inputs: &StringInputs,
        bit: &[f64],
        rows: Range<usize>,
        out: &mut [f64],
    ) {
        assert!(rows.end <= self.rows.len() && out.len() == rows.len());
        /// Rows evaluated in one dispatch.
        const MAX: usize = 8;
        let first = rows.start;
        // `Some((p, c))` for a multiple of row `first + p`
        let multiple =
            |r: usize| self.multiple[r].and_then(|(p, c)| (p >= first).then_some((p - first, c)));
        let mut refs: [lanes::DotRow<'_>; MAX] = Default::default();
        for (i, slot) in refs.iter_mut().enumerate().take(out.len().min(MAX)) {
            if multiple(first + i).is_none() {
                *slot = Some((self.entry(first + i, k), self.chunks.clone()));
            }
        }
        let head = out.len().min(MAX);
        lanes::dots(
            string.arch,
            &refs[..head],
            &state.re,
            &state.im,
            &mut out[..head],
        );
        for i in 0..out.len() {
            let r = first + i;
            out[i] = match multiple(r) {
                Some((p, c)) => c * out[p],
                None => {
                    let dynamic = if i < MAX {
                        out[i]
                    } else {
                        let c = self.chunks.clone();
                        let h = self.entry(r, k);
                        lanes::dot(string.arch, h, &state.re[c.clone()], &state.im[c])
                    };
                    self.complete(string, r, k, dynamic, inputs, bit)
                }
            };
        }
    }

    /// The modal parts `Re((h a^k) . z[0])` of the first `n_rows` rows (at most 8) after each
    /// of `k = 1..=m` steps from `state` (`m = out.len() / n_rows <= max_steps`), into
    /// `out[(k - 1) * n_rows + r]` (rows that are multiples of earlier ones are left as they
    /// are), in one pass per step over the states; [`HeldSteps::complete`],
    /// [`HeldSteps::complete2`] and [`HeldSteps::span_complete`] add the inputs' terms.
    /// Allocation-free.
    ///
    /// # Panics
    /// If `n_rows` or `m` is out of range or `out.len()` is not a multiple of `n_rows`
    /// (programmer errors).
    #[inline]
    pub fn span_dynamic(
        &self,
        string: &ReducedString,
        state: &StringState,
        n_rows: usize,
        out: &mut [f64],
    ) {
        assert!((1..=self.rows.len().min(8)).contains(&n_rows));
        assert!(out.len() % n_rows == 0 && out.len() / n_rows <= self.n);
        let mut tables: [Option<&[Lane]>; 8] = [None; 8];
        for (r, t) in tables.iter_mut().enumerate().take(n_rows) {
            if self.multiple[r].is_none() {
                *t = Some(&self.powers[r]);
            }
        }
        let c = self.chunks.clone();
        let (re, im) = (&state.re[c.clone()], &state.im[c]);
        lanes::span_dots(string.arch, &tables[..n_rows], re, im, out);
    }

    /// The last `out.len()` of the rows whose modal parts after `k` steps are `dynamic` (one
    /// step's entries of [`HeldSteps::span_dynamic`], rows `0..dynamic.len()`), completed as
    /// [`HeldSteps::complete`] (a multiple of an earlier row among them is that multiple of
    /// its value).
    ///
    /// # Panics
    /// As [`HeldSteps::complete`], or if `out` is longer than `dynamic` (programmer errors).
    #[inline]
    pub fn span_complete(
        &self,
        string: &ReducedString,
        k: usize,
        dynamic: &[f64],
        inputs: &StringInputs,
        bit: &[f64],
        out: &mut [f64],
    ) {
        let first = dynamic.len() - out.len();
        for i in 0..out.len() {
            let r = first + i;
            out[i] = match self.multiple[r] {
                Some((p, c)) if p >= first => c * out[p - first],
                _ => self.complete(string, r, k, dynamic[r], inputs, bit),
            };
        }
    }

    /// Row `r` after `k` steps from its modal part `dynamic` (as [`HeldSteps::span_dynamic`]
    /// gives it): plus the held inputs' forced response, the varying bit forces' (`bit`, as in
    /// [`HeldSteps::outputs_after`]) and the feedthrough of the last step's inputs.
    ///
    /// # Panics
    /// If `k` is out of range or `bit` has another non-zero length (programmer errors).
    #[inline]
    pub fn complete(
        &self,
        string: &ReducedString,
        r: usize,
        k: usize,
        dynamic: f64,
        inputs: &StringInputs,
        bit: &[f64],
    ) -> f64 {
        assert!((1..=self.n).contains(&k));
        assert!(bit.is_empty() || bit.len() == k, "`bit` must hold k forces");
        let conv = bit
            .last()
            .map(|&b| (lanes::dot_real(string.arch, self.markov(r, k), bit), b));
        self.finish(string, r, k, dynamic, inputs, conv)
    }

    /// [`HeldSteps::complete`] of the first two rows (the bit forces' products in one pass).
    #[inline]
    pub fn complete2(
        &self,
        string: &ReducedString,
        k: usize,
        dynamic: [f64; 2],
        inputs: &StringInputs,
        bit: &[f64],
    ) -> [f64; 2] {
        assert!((1..=self.n).contains(&k) && self.rows.len() >= 2);
        assert!(bit.is_empty() || bit.len() == k, "`bit` must hold k forces");
        let conv = bit.last().map(|&b| {
            let m = [self.markov(0, k), self.markov(1, k)];
            (lanes::dot_real2(string.arch, m, bit), b)
        });
        std::array::from_fn(|r| {
            let c = conv.map(|(c, b)| (c[r], b));
            self.finish(string, r, k, dynamic[r], inputs, c)
        })
    }

    /// Row `r`'s `M_(k-1), ..., M_0`, against `b[0..k]`.
    #[inline]
    fn markov(&self, r: usize, k: usize) -> &[f64] {
        &self.markov_rev[r * self.n + self.n - k..(r + 1) * self.n]
    }

    /// Row `r` after `k` steps from its modal part, with `conv` the bit forces' products and
    /// the last bit force, if any.
    #[inline(always)]
    fn finish(
        &self,
        string: &ReducedString,
        r: usize,
        k: usize,
        dynamic: f64,
        inputs: &StringInputs,
        conv: Option<(f64, f64)>,
    ) -> f64 {
        let u = inputs.of(string.families[self.family].family);
        let [f0, f1] = self.forced[(k - 1) * self.rows.len() + r];
        let mut y = dynamic + f0 * u[0] + f1 * u[1];
        let mut u1 = u[1];
        if let Some((c, b)) = conv {
            y += c;
            u1 += b;
        }
        let feed = string.rows[self.rows[r]].feed;
        if feed != [0.0, 0.0] {
            y += feed[0] * u[0] + feed[1] * u1;
        }
        y
    }

    /// Bounds `(c, rad)` of rows `rows` (positions in [`HeldSteps::rows`]) over the `m` steps
    /// of a span from `state` with `inputs` held and the bit forces `bit` (empty, or the
    /// span's `m` forces as in [`HeldSteps::advance`]), into `out` (of the length of `rows`):
    /// every value of a row after steps `1..=m`, as [`HeldSteps::outputs_after`] computes it,
    /// is within `rad` of `c` (module docs). A row that is `c` times an earlier one is bounded
    /// as that. Returns `false` (`out` unspecified) if the model has no such bound (a mode
    /// with `|a_i| >= 1`). `O(r)` per row; allocation-free.
    ///
    /// # Panics
    /// If `m` or `rows` is out of range, `out` has another length than `rows`, or `bit` has
    /// another non-zero length (programmer errors).
    // the state, the span, its inputs and the rows: each is needed
    #[allow(clippy::too_many_arguments)]
    pub fn span_bounds(
        &self,
        string: &ReducedString,
        state: &StringState,
        m: usize,
        inputs: &StringInputs,
        bit: &[f64],
        rows: Range<usize>,
        out: &mut [(f64, f64)],
    ) -> bool {
        assert!((1..=self.n).contains(&m) && rows.end <= self.rows.len());
        assert!(out.len() == rows.len() && (bit.is_empty() || bit.len() == m));
        let Some(bt) = &self.bounds else {
            return false;
        };
        let u = inputs.of(string.families[self.family].family);
        let b_max = bit.iter().fold(0.0f64, |x, b| x.max(b.abs()));
        let c = self.chunks.clone();
        let (re, im) = (&state.re[c.clone()], &state.im[c]);
        let first = rows.start;
        for (i, r) in rows.enumerate() {
            out[i] = match self.multiple[r] {
                Some((p, k)) if p >= first => {
                    let (cp, rp) = out[p - first];
                    let centre = k * cp;
                    (
                        centre,
                        k.abs() * rp + BOUND_MARGIN * (centre.abs() + k.abs() * rp),
                    )
                }
                _ => {
                    let free = bt.free_radius(r, re, im, u);
                    let feed = string.rows[self.rows[r]].feed;
                    let [c0, c1] = bt.centre[r];
                    let [s0, s1] = bt.scale[r];
                    let centre = (c0 + feed[0]) * u[0] + (c1 + feed[1]) * u[1];
                    let forced = b_max * (bt.markov_abs[r][m - 1] + feed[1].abs());
                    let terms = free
                        + forced
                        + (s0 + feed[0].abs()) * u[0].abs()
                        + (s1 + feed[1].abs()) * u[1].abs();
                    (centre, free + forced + BOUND_MARGIN * terms)
                }
            };
        }
        true
    }

    /// Entry `k` of row `r`'s table of powers.
    #[inline]
    fn entry(&self, r: usize, k: usize) -> lanes::HSlices<'_> {
        assert!((1..=self.n).contains(&k));
        let nch = self.chunks.len();
        let at = &self.powers[r][2 * nch * (k - 1)..2 * nch * k];
        at.split_at(nch)
    }

    /// Advances `state` by `k` steps (`1 <= k <= max_steps`) with `inputs` held and the extra
    /// bit-end forces `bit` as in [`HeldSteps::outputs_after`]. Allocation-free.
    ///
    /// # Panics
    /// As [`HeldSteps::outputs_after`].
    #[inline]
    pub fn advance(
        &self,
        string: &ReducedString,
        state: &mut StringState,
        k: usize,
        inputs: &StringInputs,
        bit: &[f64],
    ) {
        assert!((1..=self.n).contains(&k));
        assert!(
            bit.is_empty() || bit.len() == k,
            "advance: `bit` must hold k forces"
        );
        let u = inputs.of(string.families[self.family].family);
        let c = self.chunks.clone();
        let (re, im) = (&mut state.re[c.clone()], &mut state.im[c]);
        lanes::step(string.arch, &self.jumps[k - 1], re, im, u);
        if !bit.is_empty() {
            lanes::axpys(string.arch, &self.bit_gains[..k], bit, re, im);
        }
        if u != [0.0, 0.0] || bit.iter().any(|&b| b != 0.0) {
            state.moving[self.family] = true;
        }
        state.step += k as u64;
    }
}
