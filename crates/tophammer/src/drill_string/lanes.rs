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
//! scalar build and the vectorised builds (AVX2, AVX-512, chosen at run time by
//! [`pulp::Arch`]) give bit-identical results. No fused multiply-add is used (Rust never
//! contracts `a * b + c`).
//!
//! [`step_observe`] steps and evaluates up to `N` outputs of the new state in the same pass over
//! the data, which is how the coupled loop reads the bit motion every step.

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

#[inline(always)]
fn step_chunk(s: &StepLanes, c: usize, zr: &mut Lane, zi: &mut Lane, u0: f64, u1: f64) {
    let (ar, ai) = (&s.a_re[c], &s.a_im[c]);
    let (g0r, g0i) = (&s.g0_re[c], &s.g0_im[c]);
    let (g1r, g1i) = (&s.g1_re[c], &s.g1_im[c]);
    for k in 0..LANES {
        let (xr, xi) = (zr[k], zi[k]);
        zr[k] = ar[k] * xr - ai[k] * xi + g0r[k] * u0 + g1r[k] * u1;
        zi[k] = ar[k] * xi + ai[k] * xr + g0i[k] * u0 + g1i[k] * u1;
    }
}

#[inline(always)]
fn accumulate(acc: &mut Lane, row: &RowLanes, c: usize, zr: &Lane, zi: &Lane) {
    let (hr, hi) = (&row.h_re[c], &row.h_im[c]);
    for k in 0..LANES {
        acc[k] += hr[k] * zr[k] - hi[k] * zi[k];
    }
}

// Each kernel is a `pulp::WithSimd` operation: its body is monomorphised for each
// instruction set inside pulp's `#[target_feature]` entry point, where it is vectorised.

struct StepOp<'a> {
    s: &'a StepLanes,
    re: &'a mut [Lane],
    im: &'a mut [Lane],
    u: [f64; 2],
}

impl pulp::WithSimd for StepOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let Self { s, re, im, u } = self;
        for (c, (zr, zi)) in re.iter_mut().zip(im.iter_mut()).enumerate().take(s.len()) {
            step_chunk(s, c, zr, zi, u[0], u[1]);
        }
    }
}

/// One step of a family's states `(re, im)` (chunks `0..s.len()`).
#[inline]
pub(crate) fn step(arch: pulp::Arch, s: &StepLanes, re: &mut [Lane], im: &mut [Lane], u: [f64; 2]) {
    arch.dispatch(StepOp { s, re, im, u })
}

struct DotOp<'a> {
    row: &'a RowLanes,
    re: &'a [Lane],
    im: &'a [Lane],
}

impl pulp::WithSimd for DotOp<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> f64 {
        let Self { row, re, im } = self;
        let mut acc = [0.0; LANES];
        for (c, (zr, zi)) in re.iter().zip(im).enumerate().take(row.h_re.len()) {
            accumulate(&mut acc, row, c, zr, zi);
        }
        reduce(&acc)
    }
}

/// `sum_i Re(h_i z_i)` over a family's states.
#[inline]
pub(crate) fn dot(arch: pulp::Arch, row: &RowLanes, re: &[Lane], im: &[Lane]) -> f64 {
    arch.dispatch(DotOp { row, re, im })
}

/// Most outputs [`step_observe`] evaluates in its pass.
pub(crate) const MAX_FUSED: usize = 8;

struct StepObserveOp<'a, 'r> {
    s: &'a StepLanes,
    re: &'a mut [Lane],
    im: &'a mut [Lane],
    u: [f64; 2],
    rows: &'a [&'r RowLanes],
    out: &'a mut [f64],
}

impl pulp::WithSimd for StepObserveOp<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let Self {
            s,
            re,
            im,
            u,
            rows,
            out,
        } = self;
        let n = rows.len().min(MAX_FUSED);
        let mut acc = [[0.0; LANES]; MAX_FUSED];
        for (c, (zr, zi)) in re.iter_mut().zip(im.iter_mut()).enumerate().take(s.len()) {
            step_chunk(s, c, zr, zi, u[0], u[1]);
            for (a, row) in acc.iter_mut().zip(rows).take(n) {
                accumulate(a, row, c, zr, zi);
            }
        }
        for (o, a) in out.iter_mut().zip(&acc).take(n) {
            *o = reduce(a);
        }
    }
}

/// One step, then `sum_i Re(h_i z_i)` of the new state for each row `rows[j]` into `out[j]`,
/// in one pass (`rows.len() <= MAX_FUSED`). Bit-identical to [`step`] followed by [`dot`] for
/// each row.
#[inline]
pub(crate) fn step_observe(
    arch: pulp::Arch,
    s: &StepLanes,
    re: &mut [Lane],
    im: &mut [Lane],
    u: [f64; 2],
    rows: &[&RowLanes],
    out: &mut [f64],
) {
    arch.dispatch(StepObserveOp {
        s,
        re,
        im,
        u,
        rows,
        out,
    })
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
        let u = [2.5, -1.25];

        let mut plain = z0.clone();
        for i in 0..m {
            plain[i] = a[i] * plain[i] + g[i][0] * u[0] + g[i][1] * u[1];
        }
        let y_plain: f64 = h.iter().zip(&plain).map(|(h, z)| (h * z).re).sum();
        let mag: f64 = h.iter().zip(&plain).map(|(h, z)| (h * z).norm()).sum();

        let s = StepLanes::new(&a, &g);
        let row = RowLanes::new(&h);
        let mut results = Vec::new();
        for arch in [pulp::Arch::Scalar, pulp::Arch::new()] {
            let (mut re, mut im) = to_lanes(&z0);
            step(arch, &s, &mut re, &mut im, u);
            for i in 0..m {
                assert_eq!(get(&re, &im, i), plain[i], "state {i}");
            }
            for i in m..chunks(m) * LANES {
                assert_eq!(get(&re, &im, i), c64::new(0.0, 0.0), "padding {i}");
            }
            let y = dot(arch, &row, &re, &im);
            assert!((y - y_plain).abs() <= 1e-14 * mag, "{y} vs {y_plain}");
            let (mut re2, mut im2) = to_lanes(&z0);
            let mut y2 = [0.0; 2];
            step_observe(arch, &s, &mut re2, &mut im2, u, &[&row, &row], &mut y2);
            assert_eq!((re2.clone(), im2.clone()), (re.clone(), im.clone()));
            assert_eq!(y2.map(f64::to_bits), [y.to_bits(); 2]);
            results.push(y.to_bits());
        }
        assert_eq!(results[0], results[1], "scalar and dispatched paths differ");
    }
}
