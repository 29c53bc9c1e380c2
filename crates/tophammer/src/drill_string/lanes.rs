//! The inner kernel of the modal step: complex-diagonal states in structure-of-arrays lanes.
//!
//! A family's `m` modal states are stored as real and imaginary parts in chunks of
//! [`LANES`] (`[f64; 8]`), padded with zero states (zero eigenvalue factor, zero gains, zero
//! output coefficients) that stay zero. One step is, per lane,
//!
//! ```text
//! z <- a z + g0 u0 + g1 u1        (complex a, g0, g1; real inputs u0, u1)
//! ```
//!
//! and an output is `y = sum_i Re(h_i z_i)`, summed in eight lane accumulators combined by a
//! fixed tree, so the order of every floating-point operation is fixed by the source: the
//! scalar build and the vectorised builds (AVX2 or AVX-512, chosen at run time by
//! [`pulp::Arch`]) give bit-identical results. The kernels use fused multiply-adds (rounded
//! once; the scalar path's `f64::mul_add` is the same operation), which halve the
//! floating-point instructions of a step.
//!
//! The kernels are written with pulp's vector operations (`S::f64s`), so that the dispatched
//! path is vectorised whatever the compiler's auto-vectoriser makes of it. A step fused with
//! its outputs in one pass over the states was tried and removed: it measured slower
//! (90.8 ns for a step and two outputs on the paper model) than the step followed by separate
//! dot products (73 ns): the states are in L1 either way.

use faer::c64;

/// Lanes per chunk: eight `f64`, one AVX-512 register or two AVX2 registers.
pub(crate) const LANES: usize = 8;
/// One chunk of lanes.
pub(crate) type Lane = [f64; LANES];

/// Number of chunks that hold `m` states.
pub(crate) fn chunks(m: usize) -> usize {
    m.div_ceil(LANES)
}

/// Complex values `v` in padded real and imaginary chunks.
pub(crate) fn to_lanes(v: &[c64]) -> (Vec<Lane>, Vec<Lane>) {
    let n = chunks(v.len());
    let (mut re, mut im) = (vec![[0.0; LANES]; n], vec![[0.0; LANES]; n]);
    for (i, x) in v.iter().enumerate() {
        re[i / LANES][i % LANES] = x.re;
        im[i / LANES][i % LANES] = x.im;
    }
    (re, im)
}

/// State `i` of padded chunks.
#[inline]
pub(crate) fn get(re: &[Lane], im: &[Lane], i: usize) -> c64 {
    c64::new(re[i / LANES][i % LANES], im[i / LANES][i % LANES])
}

/// Sets state `i` of padded chunks.
#[inline]
pub(crate) fn set(re: &mut [Lane], im: &mut [Lane], i: usize, v: c64) {
    re[i / LANES][i % LANES] = v.re;
    im[i / LANES][i % LANES] = v.im;
}

/// The step coefficients of one family: `a = e^(lambda dt)` and the two input gains.
#[derive(Debug, Clone, Default)]
pub(crate) struct StepLanes {
    pub a_re: Vec<Lane>,
    pub a_im: Vec<Lane>,
    pub g0_re: Vec<Lane>,
    pub g0_im: Vec<Lane>,
    pub g1_re: Vec<Lane>,
    pub g1_im: Vec<Lane>,
}

impl StepLanes {
    pub(crate) fn new(a: &[c64], g: &[[c64; 2]]) -> Self {
        let (a_re, a_im) = to_lanes(a);
        let g0: Vec<c64> = g.iter().map(|x| x[0]).collect();
        let g1: Vec<c64> = g.iter().map(|x| x[1]).collect();
        let (g0_re, g0_im) = to_lanes(&g0);
        let (g1_re, g1_im) = to_lanes(&g1);
        Self {
            a_re,
            a_im,
            g0_re,
            g0_im,
            g1_re,
            g1_im,
        }
    }

    /// Number of chunks.
    pub(crate) fn len(&self) -> usize {
        self.a_re.len()
    }
}

/// The coefficients of one output over a family's padded states.
#[derive(Debug, Clone, Default)]
pub(crate) struct RowLanes {
    pub h_re: Vec<Lane>,
    pub h_im: Vec<Lane>,
}

impl RowLanes {
    pub(crate) fn new(h: &[c64]) -> Self {
        let (h_re, h_im) = to_lanes(h);
        Self { h_re, h_im }
    }
}

/// The fixed-order sum of eight lane accumulators.
#[inline(always)]
fn reduce(a: &Lane) -> f64 {
    ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
}

/// `S::f64s` vectors per [`Lane`] (8 for the scalar path, 2 for AVX2, 1 for AVX-512).
#[inline(always)]
fn per_lane<S: pulp::Simd>() -> usize {
    LANES / (core::mem::size_of::<S::f64s>() / core::mem::size_of::<f64>())
}

#[inline(always)]
fn vecs<S: pulp::Simd>(v: &[Lane]) -> &[S::f64s] {
    S::as_simd_f64s(v.as_flattened()).0
}

#[inline(always)]
fn vecs_mut<S: pulp::Simd>(v: &mut [Lane]) -> &mut [S::f64s] {
    S::as_mut_simd_f64s(v.as_flattened_mut()).0
}

/// The step of vector `i`: `z <- a z + g0 u0 + g1 u1`, in the order
/// `fnma(ai, xi, fma(ar, xr, fma(g0r, u0, g1r u1)))` and
/// `fma(ai, xr, fma(ar, xi, fma(g0i, u0, g1i u1)))` (fused multiply-adds, each rounded once:
/// the scalar path's `f64::mul_add` rounds alike). With `BIT = false` the bit input `u1` is
/// zero and its terms are left out (`fma(g0r, u0, 0) = g0r u0`: the same values).
#[inline(always)]
fn step_vec<S: pulp::Simd, const BIT: bool>(
    simd: S,
    s: &StepVecs<'_, S>,
    i: usize,
    zr: &mut S::f64s,
    zi: &mut S::f64s,
    u: (S::f64s, S::f64s),
) {
    let (xr, xi) = (*zr, *zi);
    let (ar, ai) = (s.ar[i], s.ai[i]);
    let (r, m) = if BIT {
        (
            simd.mul_add_f64s(s.g0r[i], u.0, simd.mul_f64s(s.g1r[i], u.1)),
            simd.mul_add_f64s(s.g0i[i], u.0, simd.mul_f64s(s.g1i[i], u.1)),
        )
    } else {
        (simd.mul_f64s(s.g0r[i], u.0), simd.mul_f64s(s.g0i[i], u.0))
    };
    let r = simd.mul_add_f64s(ar, xr, r);
    *zr = simd.negate_mul_add_f64s(ai, xi, r);
    let m = simd.mul_add_f64s(ar, xi, m);
    *zi = simd.mul_add_f64s(ai, xr, m);
}

/// The accumulators of one lane vector of an output row: the real and the imaginary part's
/// products, each split over even and odd chunks (four independent chains, so the fused
/// multiply-adds overlap instead of waiting on one another).
type Acc<V> = [V; 4];

/// `acc[2p] += hr zr`, `acc[2p + 1] -= hi zi` for vector `i` of a row (`p` the chunk's parity).
#[inline(always)]
fn acc_vec<S: pulp::Simd, const P: usize>(
    simd: S,
    acc: &mut Acc<S::f64s>,
    h: (&[S::f64s], &[S::f64s]),
    i: usize,
    z: (&[S::f64s], &[S::f64s]),
) {
    acc[2 * P] = simd.mul_add_f64s(h.0[i], z.0[i], acc[2 * P]);
    acc[2 * P + 1] = simd.negate_mul_add_f64s(h.1[i], z.1[i], acc[2 * P + 1]);
}

/// The four chains of a lane vector combined, `(re0 + re1) + (im0 + im1)`.
#[inline(always)]
fn combine<S: pulp::Simd>(simd: S, a: &Acc<S::f64s>) -> S::f64s {
    simd.add_f64s(simd.add_f64s(a[0], a[2]), simd.add_f64s(a[1], a[3]))
}

/// The lane accumulators (`per_lane` vectors) summed in the fixed order of [`reduce`].
#[inline(always)]
fn reduce_vecs<S: pulp::Simd>(acc: &[S::f64s]) -> f64 {
    let mut lane = [0.0; LANES];
    let v = S::as_mut_simd_f64s(&mut lane).0;
    v.copy_from_slice(&acc[..v.len()]);
    reduce(&lane)
}

/// A family's step coefficients as `S::f64s` vectors.
struct StepVecs<'a, S: pulp::Simd> {
    ar: &'a [S::f64s],
    ai: &'a [S::f64s],
    g0r: &'a [S::f64s],
    g0i: &'a [S::f64s],
    g1r: &'a [S::f64s],
    g1i: &'a [S::f64s],
}

impl<'a, S: pulp::Simd> StepVecs<'a, S> {
    #[inline(always)]
    fn new(s: &'a StepLanes) -> Self {
        Self {
            ar: vecs::<S>(&s.a_re),
            ai: vecs::<S>(&s.a_im),
            g0r: vecs::<S>(&s.g0_re),
            g0i: vecs::<S>(&s.g0_im),
            g1r: vecs::<S>(&s.g1_re),
            g1i: vecs::<S>(&s.g1_im),
        }
    }
}

// Each kernel is a `pulp::WithSimd` operation, written with pulp's vector operations so that
// it is vectorised for the instruction set pulp dispatches to (AVX2 here), with the scalar
// path (`S::f64s = f64`) doing the same operations lane by lane.

struct StepOp<'a> {
    s: &'a StepLanes,
    re: &'a mut [Lane],
    im: &'a mut [Lane],
    u: [f64; 2],
}

impl pulp::WithSimd for StepOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let Self { s, re, im, u } = self;
        let n = s.len() * per_lane::<S>();
        let c = StepVecs::<S>::new(s);
        let (zr, zi) = (vecs_mut::<S>(re), vecs_mut::<S>(im));
        let bit = u[1] != 0.0;
        let u = (simd.splat_f64s(u[0]), simd.splat_f64s(u[1]));
        let states = zr.iter_mut().zip(zi.iter_mut()).enumerate().take(n);
        if bit {
            states.for_each(|(i, (r, m))| step_vec::<S, true>(simd, &c, i, r, m, u));
        } else {
            states.for_each(|(i, (r, m))| step_vec::<S, false>(simd, &c, i, r, m, u));
        }
    }
}

/// One step of a family's states `(re, im)` (chunks `0..s.len()`).
#[inline]
pub(crate) fn step(arch: pulp::Arch, s: &StepLanes, re: &mut [Lane], im: &mut [Lane], u: [f64; 2]) {
    arch.dispatch(StepOp { s, re, im, u })
}

struct DotOp<'a> {
    row: HSlices<'a>,
    re: &'a [Lane],
    im: &'a [Lane],
}

/// The real and imaginary coefficient chunks of an output row.
pub(crate) type HSlices<'a> = (&'a [Lane], &'a [Lane]);

impl RowLanes {
    pub(crate) fn slices(&self) -> HSlices<'_> {
        (&self.h_re, &self.h_im)
    }
}

/// `sum_i Re(h_i z_i)` of each of `R` rows over the same padded states `z`, their operations
/// interleaved (each state vector loaded once, `4 R` independent chains). Per row the order of
/// every operation is fixed and does not depend on `R`: four chains (real and imaginary
/// parts, even and odd chunks) per lane vector, combined, then the lanes summed by
/// [`reduce`]; so each row has the same bits alone or with others.
#[inline(always)]
fn dot_rows<S: pulp::Simd, const R: usize>(
    simd: S,
    rows: [HSlices<'_>; R],
    re: &[Lane],
    im: &[Lane],
) -> [f64; R] {
    let v = per_lane::<S>();
    let n = rows[0].0.len();
    debug_assert!(rows.iter().all(|r| r.0.len() == n));
    let h = rows.map(|r| (vecs::<S>(r.0), vecs::<S>(r.1)));
    let z = (vecs::<S>(re), vecs::<S>(im));
    let zero = simd.splat_f64s(0.0);
    let mut out = [[zero; LANES]; R];
    for j in 0..v {
        let mut acc: [Acc<S::f64s>; R] = [[zero; 4]; R];
        let mut c = 0;
        while c + 1 < n {
            for r in 0..R {
                acc_vec::<S, 0>(simd, &mut acc[r], h[r], c * v + j, z);
                acc_vec::<S, 1>(simd, &mut acc[r], h[r], (c + 1) * v + j, z);
            }
            c += 2;
        }
        if c < n {
            for r in 0..R {
                acc_vec::<S, 0>(simd, &mut acc[r], h[r], c * v + j, z);
            }
        }
        for r in 0..R {
            out[r][j] = combine(simd, &acc[r]);
        }
    }
    out.map(|o| reduce_vecs::<S>(&o))
}

/// `sum_i Re(h_i z_i)` over the padded states `z` (the body of [`DotOp`] and [`DotsOp`]).
#[inline(always)]
fn dot_body<S: pulp::Simd>(simd: S, row: HSlices<'_>, re: &[Lane], im: &[Lane]) -> f64 {
    dot_rows(simd, [row], re, im)[0]
}

impl pulp::WithSimd for DotOp<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> f64 {
        dot_body(simd, self.row, self.re, self.im)
    }
}

/// `sum_i Re(h_i z_i)` over a family's states.
#[inline]
pub(crate) fn dot(arch: pulp::Arch, row: HSlices<'_>, re: &[Lane], im: &[Lane]) -> f64 {
    arch.dispatch(DotOp { row, re, im })
}

/// A row to evaluate with [`dots`]: its coefficients and the chunks of its family.
pub(crate) type DotRow<'a> = Option<(HSlices<'a>, std::ops::Range<usize>)>;

struct DotsOp<'a> {
    rows: &'a [DotRow<'a>],
    re: &'a [Lane],
    im: &'a [Lane],
    out: &'a mut [f64],
}

impl pulp::WithSimd for DotsOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let Self { rows, re, im, out } = self;
        // rows of the same family in pairs (one pass over their states), the rest alone
        let mut pending: Option<(usize, HSlices<'_>, &std::ops::Range<usize>)> = None;
        for (k, r) in rows.iter().enumerate().take(out.len()) {
            let Some((row, c)) = r else { continue };
            match pending.take() {
                Some((p, prow, pc)) if pc == c => {
                    let (zr, zi) = (&re[c.clone()], &im[c.clone()]);
                    let [a, b] = dot_rows(simd, [prow, *row], zr, zi);
                    out[p] = a;
                    out[k] = b;
                }
                Some((p, prow, pc)) => {
                    out[p] = dot_body(simd, prow, &re[pc.clone()], &im[pc.clone()]);
                    pending = Some((k, *row, c));
                }
                None => pending = Some((k, *row, c)),
            }
        }
        if let Some((p, prow, pc)) = pending {
            out[p] = dot_body(simd, prow, &re[pc.clone()], &im[pc.clone()]);
        }
    }
}

/// [`dot`] of several rows in one dispatch: `out[k]` is the dot product of `rows[k]`, a row
/// and the chunks of its family in `(re, im)`, or left as it is where `rows[k]` is `None`.
#[inline]
pub(crate) fn dots(
    arch: pulp::Arch,
    rows: &[DotRow<'_>],
    re: &[Lane],
    im: &[Lane],
    out: &mut [f64],
) {
    arch.dispatch(DotsOp { rows, re, im, out })
}

struct SpanOp<'a> {
    rows: &'a [Option<&'a [Lane]>],
    re: &'a [Lane],
    im: &'a [Lane],
    out: &'a mut [f64],
}

impl pulp::WithSimd for SpanOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let Self { rows, re, im, out } = self;
        let (n, nr) = (re.len(), rows.len());
        // the rows in pairs of consecutive ones (one pass over the states each), planned once
        let mut jobs = [(0, None); 8];
        let mut n_jobs = 0;
        let mut i = 0;
        while i < nr {
            if rows[i].is_some() {
                let pair = i + 1 < nr && rows[i + 1].is_some();
                jobs[n_jobs] = (i, pair.then_some(i + 1));
                n_jobs += 1;
                i += if pair { 2 } else { 1 };
            } else {
                i += 1;
            }
        }
        let jobs = &jobs[..n_jobs];
        for (k, o) in out.chunks_exact_mut(nr).enumerate() {
            let entry = |r: usize| -> HSlices<'_> {
                let t = rows[r].unwrap_or_default();
                t[2 * n * k..2 * n * (k + 1)].split_at(n)
            };
            for &(a, b) in jobs {
                match b {
                    Some(b) => [o[a], o[b]] = dot_rows(simd, [entry(a), entry(b)], re, im),
                    None => o[a] = dot_body(simd, entry(a), re, im),
                }
            }
        }
    }
}

/// Rows at each of `m = out.len() / rows.len()` consecutive entries of their tables, over the
/// same states `(re, im)` of `n` chunks: `out[k * rows.len() + r]` is the dot product of entry
/// `k` of `rows[r]` (its real chunks at `2 n k..2 n k + n`, then its imaginary ones), with the
/// bits of [`dot`]; rows given as `None` are left as they are. Consecutive rows go in pairs
/// (one pass over the states each).
#[inline]
pub(crate) fn span_dots(
    arch: pulp::Arch,
    rows: &[Option<&[Lane]>],
    re: &[Lane],
    im: &[Lane],
    out: &mut [f64],
) {
    debug_assert!(!rows.is_empty() && rows.len() <= 8 && out.len() % rows.len() == 0);
    arch.dispatch(SpanOp { rows, re, im, out })
}

struct RealDotOp<'a, const R: usize> {
    a: [&'a [f64]; R],
    b: &'a [f64],
}

impl<const R: usize> pulp::WithSimd for RealDotOp<'_, R> {
    type Output = [f64; R];
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> [f64; R] {
        let v = per_lane::<S>();
        let zero = simd.splat_f64s(0.0);
        let mut acc = [[zero; LANES]; R];
        let mut lane = |r: usize, x: &[f64], y: &[f64]| {
            let (x, y) = (S::as_simd_f64s(x).0, S::as_simd_f64s(y).0);
            for j in 0..v {
                acc[r][j] = simd.mul_add_f64s(x[j], y[j], acc[r][j]);
            }
        };
        let full = self.b.len() / LANES * LANES;
        for c in (0..full).step_by(LANES) {
            let y = &self.b[c..c + LANES];
            for r in 0..R {
                lane(r, &self.a[r][c..c + LANES], y);
            }
        }
        if full < self.b.len() {
            // the last, partial chunk zero-padded: fma(0, 0, acc) = acc
            let mut y = [0.0; LANES];
            y[..self.b.len() - full].copy_from_slice(&self.b[full..]);
            for r in 0..R {
                let mut x = [0.0; LANES];
                x[..self.b.len() - full].copy_from_slice(&self.a[r][full..]);
                lane(r, &x, &y);
            }
        }
        std::array::from_fn(|r| {
            let mut sum = [0.0; LANES];
            S::as_mut_simd_f64s(&mut sum)
                .0
                .copy_from_slice(&acc[r][..v]);
            reduce(&sum)
        })
    }
}

/// `sum_j a_j b_j` of two real slices of equal length, summed in eight lane accumulators
/// (lane `j % 8`) combined by the fixed tree of [`reduce`]: the same bits on every dispatch
/// path.
#[inline]
pub(crate) fn dot_real(arch: pulp::Arch, a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    arch.dispatch(RealDotOp { a: [a], b })[0]
}

/// [`dot_real`] of two slices with the same `b`, in one pass (each result has the bits of its
/// own [`dot_real`]).
#[inline]
pub(crate) fn dot_real2(arch: pulp::Arch, a: [&[f64]; 2], b: &[f64]) -> [f64; 2] {
    debug_assert!(a[0].len() == b.len() && a[1].len() == b.len());
    arch.dispatch(RealDotOp { a, b })
}

struct AxpysOp<'a> {
    gains: &'a [RowLanes],
    b: &'a [f64],
    re: &'a mut [Lane],
    im: &'a mut [Lane],
}

impl pulp::WithSimd for AxpysOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let Self { gains, b, re, im } = self;
        let k = b.len();
        let (zr, zi) = (vecs_mut::<S>(re), vecs_mut::<S>(im));
        for (i, (r, m)) in zr.iter_mut().zip(zi.iter_mut()).enumerate() {
            let (mut xr, mut xi) = (*r, *m);
            for (j, &bj) in b.iter().enumerate() {
                if bj == 0.0 {
                    continue;
                }
                let g = &gains[k - 1 - j];
                let bv = simd.splat_f64s(bj);
                xr = simd.mul_add_f64s(vecs::<S>(&g.h_re)[i], bv, xr);
                xi = simd.mul_add_f64s(vecs::<S>(&g.h_im)[i], bv, xi);
            }
            *r = xr;
            *m = xi;
        }
    }
}

/// `z += sum_j gains[k - 1 - j] b[j]` over a family's states (`k = b.len()`, complex gains,
/// real `b`; zero `b[j]` skipped), in one pass: per state the fused multiply-adds of
/// [`axpy`] for `j = 0, 1, ...` in turn, so the same bits as those calls one after another.
#[inline]
pub(crate) fn axpys(
    arch: pulp::Arch,
    gains: &[RowLanes],
    b: &[f64],
    re: &mut [Lane],
    im: &mut [Lane],
) {
    debug_assert!(b.len() <= gains.len());
    arch.dispatch(AxpysOp { gains, b, re, im })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize, seed: f64) -> Vec<c64> {
        (0..n)
            .map(|i| {
                let x = (i as f64 + seed).sin();
                c64::new(0.9 * x, 0.3 * (i as f64 * 1.7 + seed).cos())
            })
            .collect()
    }

    /// The lane kernels against plain complex arithmetic in index order: the step must agree
    /// exactly (same operations in the same order per state); the dot product is summed in
    /// another order, so it agrees to rounding (1e-14 of the sum of magnitudes).
    #[test]
    fn lanes_match_plain_complex_arithmetic_and_dispatch_paths_agree_bitwise() {
        let m = 19; // not a multiple of 8: padding is exercised
        let a = sample(m, 0.1);
        let g: Vec<[c64; 2]> = sample(m, 0.2)
            .into_iter()
            .zip(sample(m, 0.3))
            .map(|(x, y)| [x, y])
            .collect();
        let h = sample(m, 0.4);
        let z0 = sample(m, 0.5);
        // with a bit input, and without (the kernel leaves its terms out)
        for u in [[2.5, -1.25], [2.5, 0.0]] {
            check_kernels(&a, &g, &h, &z0, u);
        }
    }

    /// `dot_real` against the plain sum (to rounding: 1e-14 of the sum of magnitudes) for
    /// lengths around the chunk size, the same bits on the scalar and the dispatched path,
    /// `dot_real2` as two `dot_real`s, and `axpys` exactly as its fused multiply-adds in turn.
    #[test]
    fn real_dots_and_axpys_match_plain_arithmetic_on_every_path() {
        for n in [0, 1, 7, 8, 9, 17, 100] {
            let a: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 1.3 + 0.2).cos()).collect();
            let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            let mag: f64 = a.iter().zip(&b).map(|(x, y)| (x * y).abs()).sum();
            let s = dot_real(pulp::Arch::Scalar, &a, &b);
            let d = dot_real(pulp::Arch::new(), &a, &b);
            assert_eq!(s.to_bits(), d.to_bits(), "length {n}: paths differ");
            assert!(
                (s - plain).abs() <= 1e-14 * mag,
                "length {n}: {s} vs {plain}"
            );
        }
        let (a, a2, b): (Vec<f64>, Vec<f64>, Vec<f64>) = (0..21)
            .map(|i| {
                let x = i as f64;
                ((0.3 * x).sin(), (0.9 * x).cos(), (1.1 * x + 0.4).sin())
            })
            .fold(
                (vec![], vec![], vec![]),
                |(mut p, mut q, mut r), (x, y, z)| {
                    p.push(x);
                    q.push(y);
                    r.push(z);
                    (p, q, r)
                },
            );
        for arch in [pulp::Arch::Scalar, pulp::Arch::new()] {
            let two = dot_real2(arch, [&a, &a2], &b);
            assert_eq!(two[0].to_bits(), dot_real(arch, &a, &b).to_bits());
            assert_eq!(two[1].to_bits(), dot_real(arch, &a2, &b).to_bits());
        }
        let z0 = sample(19, 0.7);
        // axpys: per state the fused multiply-adds in turn, zero forces skipped
        let gains: Vec<Vec<c64>> = (0..3).map(|i| sample(19, 0.2 * i as f64)).collect();
        let rows: Vec<RowLanes> = gains.iter().map(|g| RowLanes::new(g)).collect();
        let forces = [1.5, 0.0, -0.75];
        for arch in [pulp::Arch::Scalar, pulp::Arch::new()] {
            let (mut re, mut im) = to_lanes(&z0);
            axpys(arch, &rows, &forces, &mut re, &mut im);
            for i in 0..19 {
                let mut want = z0[i];
                for (j, &f) in forces.iter().enumerate() {
                    if f != 0.0 {
                        let g = gains[forces.len() - 1 - j][i];
                        want = c64::new(g.re.mul_add(f, want.re), g.im.mul_add(f, want.im));
                    }
                }
                assert_eq!(get(&re, &im, i), want, "state {i}");
            }
        }
    }

    /// `dots` (rows of one family in pairs, one pass over the states each) and `span_dots`
    /// give each row the bits of its own `dot`, on every path, with rows left out (`None`)
    /// and an odd count.
    #[test]
    fn paired_dots_give_each_row_its_own_bits() {
        let m = 19;
        let z0 = sample(m, 0.5);
        let (re, im) = to_lanes(&z0);
        let hs: Vec<RowLanes> = (0..5)
            .map(|i| RowLanes::new(&sample(m, 0.1 * i as f64)))
            .collect();
        let c = 0..chunks(m);
        // a table of two entries per row: the row, then the row of the next
        let tables: Vec<Vec<Lane>> = (0..5)
            .map(|i| {
                let next = &hs[(i + 1) % 5];
                [&hs[i].h_re, &hs[i].h_im, &next.h_re, &next.h_im]
                    .into_iter()
                    .flat_map(|v| v.iter().copied())
                    .collect()
            })
            .collect();
        for arch in [pulp::Arch::Scalar, pulp::Arch::new()] {
            let own: Vec<f64> = hs.iter().map(|h| dot(arch, h.slices(), &re, &im)).collect();
            let rows: Vec<DotRow<'_>> = vec![
                Some((hs[0].slices(), c.clone())),
                Some((hs[1].slices(), c.clone())),
                None,
                Some((hs[2].slices(), c.clone())),
                Some((hs[3].slices(), c.clone())),
                Some((hs[4].slices(), c.clone())),
            ];
            let mut out = [f64::NAN; 6];
            dots(arch, &rows, &re, &im, &mut out);
            for (k, want) in [(0, 0), (1, 1), (3, 2), (4, 3), (5, 4)] {
                assert_eq!(out[k].to_bits(), own[want].to_bits(), "row {k}");
            }
            assert!(out[2].is_nan(), "a row left out is left as it was");
            let t: Vec<Option<&[Lane]>> = vec![
                Some(&tables[0]),
                None,
                Some(&tables[2]),
                Some(&tables[3]),
                Some(&tables[4]),
            ];
            let mut span = [f64::NAN; 10];
            span_dots(arch, &t, &re, &im, &mut span);
            for (k, r) in [(0, 0), (2, 2), (3, 3), (4, 4)] {
                assert_eq!(span[k].to_bits(), own[r].to_bits(), "entry 0 of row {r}");
                let next = own[(r + 1) % 5].to_bits();
                assert_eq!(span[5 + k].to_bits(), next, "entry 1 of row {r}");
            }
            assert!(span[1].is_nan() && span[6].is_nan(), "a row left out");
        }
    }

    fn check_kernels(a: &[c64], g: &[[c64; 2]], h: &[c64], z0: &[c64], u: [f64; 2]) {
        let m = a.len();

        // the kernel's order of fused multiply-adds (`step_vec`)
        let mut plain = z0.to_vec();
        for i in 0..m {
            let (x, a, g0, g1) = (plain[i], a[i], g[i][0], g[i][1]);
            let re = g0.re.mul_add(u[0], g1.re * u[1]);
            let re = (-a.im).mul_add(x.im, a.re.mul_add(x.re, re));
            let im = g0.im.mul_add(u[0], g1.im * u[1]);
            let im = a.im.mul_add(x.re, a.re.mul_add(x.im, im));
            plain[i] = c64::new(re, im);
        }
        let y_plain: f64 = h.iter().zip(&plain).map(|(h, z)| (h * z).re).sum();
        let mag: f64 = h.iter().zip(&plain).map(|(h, z)| (h * z).norm()).sum();

        let s = StepLanes::new(a, g);
        let row = RowLanes::new(h);
        let mut results = Vec::new();
        for arch in [pulp::Arch::Scalar, pulp::Arch::new()] {
            let (mut re, mut im) = to_lanes(z0);
            step(arch, &s, &mut re, &mut im, u);
            for i in 0..m {
                assert_eq!(get(&re, &im, i), plain[i], "state {i}");
            }
            for i in m..chunks(m) * LANES {
                assert_eq!(get(&re, &im, i), c64::new(0.0, 0.0), "padding {i}");
            }
            let y = dot(arch, row.slices(), &re, &im);
            assert!((y - y_plain).abs() <= 1e-14 * mag, "{y} vs {y_plain}");
            results.push(y.to_bits());
        }
        assert_eq!(results[0], results[1], "scalar and dispatched paths differ");
    }
}
