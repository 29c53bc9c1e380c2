//! The wave string's loss filter: Rayleigh damping of the continuous rod over a length, as a
//! low-order recursive (IIR) filter on the stored waves (docs/model/wave.md, "Damping").
//!
//! # Theory
//!
//! The paper's damping `D = alpha M + beta K` (eq. 21) is, in the continuous rod, a drag and a
//! Kelvin-Voigt term: `rho A (u_tt + alpha u_t) = E A (u_xx + beta u_xxt)`. A wave
//! `e^(i (w t - kappa x))` has
//!
//! ```text
//! kappa(w) = (1/c) sqrt((w^2 - i alpha w)/(1 + i beta w))       (Im kappa < 0: it decays)
//! H_l(w) = exp(-i (kappa(w) - w/c) l)                            (over l, less the delay l/c)
//! |H_l| ~ exp(-(alpha + beta w^2) l / (2c))                       (beta w << 1)
//! ```
//!
//! so a pulse spreads and decays as it travels; its high frequencies also travel faster
//! (the phase of `H_l`).
//!
//! # Numerical form
//!
//! First the FIR filter ([`LossKernel`]): `H_l` sampled at `N = 4096` frequencies of the
//! step's grid and transformed back, `h_j = (1/N) sum_m H_l(w_m) e^(i w_m j dt)`, `j` the
//! delay in steps beyond `l/c` (negative: ahead of it, the Kelvin-Voigt precursor). The taps
//! within ten spreads `sqrt(beta l / c)` of the delay are computed, and those beyond `1e-9` of
//! the sum of their magnitudes at either end dropped. Its response
//! `sum_j h_j e^(-i w j dt)` equals `H_l` at the sampled frequencies up to the dropped taps and
//! the aliasing of `H_l` beyond the Nyquist frequency (500 kHz at 1 us, where
//! `|H_l|` is below 1e-30 over a metre of the paper's rod).
//!
//! Then the recursive filter ([`LossFilter`]) of the same response, read `m = -first` steps
//! ahead of the delay (the precursor: `z[k] = x[k - delay + m]`, `g_j = h_(j - m)` causal), by
//! the eigensystem realisation (Kung's method, a balanced truncation of the FIR): the Hankel
//! matrix `G_ij = g_(i+j+1)` and its SVD `U S V^T`, truncated to order `r`,
//!
//! ```text
//! A = S^(-1/2) U^T G' V S^(-1/2),  b = S^(1/2) V^T e_1,  c = e_1^T U S^(1/2)     (G'_ij = g_(i+j+2))
//! A = W diag(lambda) W^-1,  rho_i = (c W)_i (W^-1 b)_i
//! y[k] = g_0 z[k] + sum_i rho_i s_i[k],   s_i[k+1] = lambda_i s_i[k] + z[k]
//! ```
//!
//! one complex state per conjugate pair of poles (its real part taken twice), a real one per
//! real pole. The order is the lowest (up to [`MAX_ORDER`]) whose response is within
//! [`FIT_TOL`] of the FIR's from 0 to [`FIT_BAND_HZ`] and within ten times that to the Nyquist
//! frequency, with every pole inside the unit circle. A step then costs about `3 r`
//! multiply-adds whatever the length (the paper's rod: `r` about 16).
//!
//! # Energy
//!
//! A wave `z` entering the filter carries `z^2 dt/Z` per step, the output `y` takes
//! `y^2 dt/Z` away; the filter is passive (`|H| <= 1`: it only dissipates) and holds a
//! quadratic energy `E(s) = s^T P s` (times `dt/Z`) satisfying the dissipation inequality at
//! every step, whatever the input:
//!
//! ```text
//! E(s[k+1]) - E(s[k]) <= z[k]^2 - y[k]^2        (the step's dissipation, >= 0)
//! ```
//!
//! `P` is the available storage (the most energy the filter's state can give back), the
//! limit of the value iteration of the bounded-real Riccati equation from `P = 0`:
//!
//! ```text
//! P <- A^T P A + C^T C + L^T L / R,   L = B^T P A + D C,   R = 1 - D^2 - B^T P B > 0
//! ```
//!
//! (`A` the poles' rotations, `B` their unit inputs, `C` the gains, `D` the direct term, in
//! the real coordinates of the state). The fit can leave the gain above 1 by its error
//! (1e-7 near 0 Hz, where `|H_l|` falls from 1 as `beta w^2 l/(2c)`): such a filter is scaled
//! down by its peak gain (on a grid of 10 Hz to 10 kHz and 1 kHz above) and a margin of 1e-9
//! (grown a hundredfold while the iteration fails), well within the fit's error.

use faer::{c64, Mat};

use crate::error::ModelError;
use crate::linalg::complex_eigen;

/// Frequencies sampled for the inverse transform.
const N_FREQ: usize = 4096;
/// Taps at either end below this fraction of the sum of magnitudes are dropped.
const TAP_CUT: f64 = 1e-9;
/// Largest order of a recursive filter.
pub const MAX_ORDER: usize = 40;
/// Largest `|H_iir - H_fir|` accepted up to [`FIT_BAND_HZ`] (ten times it above).
pub const FIT_TOL: f64 = 1e-6;
/// The bound accepted where no order reaches [`FIT_TOL`] (the filters over a few centimetres:
/// gauges near a segment end), the best order taken.
pub const FIT_TOL_SHORT: f64 = 1e-3;
/// The band the recursive filter is fitted over \[Hz\]: the pulse's (issue 20: to 50 kHz).
pub const FIT_BAND_HZ: f64 = 50e3;
/// The filter's peak gain is brought this far below 1 (module doc, "Energy").
const PASSIVE_MARGIN: f64 = 1e-9;
/// Iterations of the storage's value iteration at most.
const STORAGE_ITERATIONS: usize = 200_000;

/// An FIR filter on a wave's history: `sum_j taps[j - first] x[age + j]`.
#[derive(Debug, Clone, PartialEq)]
pub struct LossKernel {
    /// Delay of the first tap in steps (negative: ahead of the pure delay).
    pub first: isize,
    /// The taps.
    pub taps: Vec<f64>,
}

/// `kappa(w) - w/c` times `c` for the Rayleigh coefficients (`w >= 0`).
fn excess_wavenumber_c(w: f64, alpha: f64, beta: f64) -> c64 {
    if w == 0.0 {
        return c64::new(0.0, 0.0);
    }
    let num = c64::new(w * w, -alpha * w);
    let den = c64::new(1.0, beta * w);
    (num / den).sqrt() - c64::new(w, 0.0)
}

impl LossKernel {
    /// The identity (no damping).
    pub fn identity() -> Self {
        Self {
            first: 0,
            taps: vec![1.0],
        }
    }

    /// The continuous rod's `H_l(w)` over `length` \[m\] at wave speed `c` \[m/s\]; for a
    /// strain gauge (`strain`) times `1/(1 + i beta w)`, the elastic part of the force.
    pub fn continuous(alpha: f64, beta: f64, c: f64, length: f64, w: f64, strain: bool) -> c64 {
        let e = excess_wavenumber_c(w.abs(), alpha, beta) * (length / c);
        let mut h = (c64::new(0.0, -1.0) * e).exp();
        if strain {
            h /= c64::new(1.0, beta * w.abs());
        }
        if w < 0.0 {
            h.conj()
        } else {
            h
        }
    }

    /// The filter for `length` \[m\] of a rod of wave speed `c` with Rayleigh `(alpha, beta)`,
    /// on steps of `dt` \[s\]; at most `max_ahead` taps ahead of the pure delay (the ages
    /// available); `strain`: as [`LossKernel::continuous`]. The identity when undamped.
    pub fn fit(
        alpha: f64,
        beta: f64,
        c: f64,
        (length, strain): (f64, bool),
        dt: f64,
        max_ahead: usize,
    ) -> Self {
        if alpha == 0.0 && beta == 0.0 || length == 0.0 && !strain {
            return Self::identity();
        }
        let n = N_FREQ;
        let dw = 2.0 * std::f64::consts::PI / (n as f64 * dt);
        let spectrum: Vec<c64> = (0..=n / 2)
            .map(|m| Self::continuous(alpha, beta, c, length, m as f64 * dw, strain))
            .collect();
        // h_j for j in -n/2..n/2 (real: the spectrum is Hermitian)
        let tap = |j: isize| {
            let mut s = spectrum[0].re + spectrum[n / 2].re * if j % 2 == 0 { 1.0 } else { -1.0 };
            for (m, h) in spectrum.iter().enumerate().take(n / 2).skip(1) {
                let phase = dw * m as f64 * j as f64 * dt;
                s += 2.0 * (h.re * phase.cos() - h.im * phase.sin());
            }
            s / n as f64
        };
        // the kernel's spread: sigma^2 = (alpha/w^2 + beta) l / c at leading order; ten of
        // them either side (and 20 steps) hold every tap above the cut
        let sigma = (beta * length / c).sqrt() / dt;
        let half = ((10.0 * sigma).ceil() as isize + 20).min((n / 4) as isize);
        let all: Vec<f64> = (-half..=half).map(tap).collect();
        let total: f64 = all.iter().map(|x| x.abs()).sum();
        let keep = |x: &f64| x.abs() > TAP_CUT * total;
        let lo = all.iter().position(keep).unwrap_or(half as usize);
        let hi = all.iter().rposition(keep).unwrap_or(half as usize);
        let lo = lo.max(half as usize - max_ahead.min(half as usize));
        Self {
            first: lo as isize - half,
            taps: all[lo..=hi].to_vec(),
        }
    }

    /// The filter's response at `w` \[rad/s\], less the pure delay.
    pub fn response(&self, w: f64, dt: f64) -> c64 {
        self.taps
            .iter()
            .enumerate()
            .fold(c64::new(0.0, 0.0), |s, (i, h)| {
                let j = (self.first + i as isize) as f64;
                s + c64::new(0.0, -w * j * dt).exp() * *h
            })
    }
}

/// A recursive loss filter (module doc): `y = g_0 z + sum_i Re(rho_i s_i)` with
/// `s_i <- lambda_i s_i + z`, `z` the wave read `-first` steps ahead of the pure delay. Its
/// state is `2 r` numbers (the real parts of the states, then the imaginary ones), kept by
/// the caller.
#[derive(Debug, Clone, PartialEq)]
pub struct LossFilter {
    /// Delay of `z` beyond the pure delay in steps (negative: ahead of it), as the FIR's.
    pub first: isize,
    /// g_0: the direct term.
    direct: f64,
    /// Re and Im of the poles lambda_i (one per conjugate pair).
    pole_re: Vec<f64>,
    pole_im: Vec<f64>,
    /// Re and Im of the gains (rho_i, doubled for a pair; Im(rho) taken with a minus sign).
    gain_re: Vec<f64>,
    gain_im: Vec<f64>,
    /// P: the storage function's matrix (row-major, `state_len` square): the energy the
    /// filter holds is `s^T P s` in the input's units squared times steps (module doc,
    /// "Energy").
    storage: Vec<f64>,
}

impl LossFilter {
    /// The identity (no damping): `y = z`, no state.
    pub fn identity() -> Self {
        Self::direct_only(0, 1.0)
    }

    fn direct_only(first: isize, direct: f64) -> Self {
        Self {
            first,
            direct,
            pole_re: Vec::new(),
            pole_im: Vec::new(),
            gain_re: Vec::new(),
            gain_im: Vec::new(),
            storage: Vec::new(),
        }
    }

    /// The recursive filter of `kernel`'s response (module doc), on steps of `dt` \[s\]:
    /// the lowest order within [`FIT_TOL`], else the best order if within [`FIT_TOL_SHORT`].
    /// Errors if no order up to [`MAX_ORDER`] is.
    pub fn fit(kernel: &LossKernel, dt: f64) -> Result<Self, ModelError> {
        let g = &kernel.taps;
        if g.len() == 1 {
            return Self::direct_only(kernel.first, g[0]).passive(dt);
        }
        let era = Realisation::new(g)?;
        let mut best: Option<(f64, LossFilter)> = None;
        for r in 1..=era.max_order() {
            let Some(f) = era.filter(kernel.first, g[0], r) else {
                continue;
            };
            let e = f.error_against(kernel, dt);
            if e <= FIT_TOL {
                return f.passive(dt);
            }
            if best.as_ref().is_none_or(|b| e < b.0) {
                best = Some((e, f));
            }
        }
        // a short length (a gauge within centimetres of an end): the best order, if within
        // the looser bound
        let worst = best.as_ref().map_or(f64::INFINITY, |b| b.0);
        if let Some((e, f)) = best {
            if e <= FIT_TOL_SHORT {
                return f.passive(dt);
            }
        }
        Err(ModelError::Numerical {
            what: "recursive loss filter of the Rayleigh damping (drill_string.rayleigh)".into(),
            detail: format!(
                "no order up to {MAX_ORDER} fits the {} taps of the FIR within {FIT_TOL_SHORT:e} \
                 (best {worst:e}): damping too strong for the time step",
                g.len()
            ),
        })
    }

    /// The worst `|H_iir - H_fir|` up to [`FIT_BAND_HZ`] (500 Hz apart), and a tenth of the
    /// worst above it to the Nyquist frequency (5 kHz apart); infinite if a pole is not
    /// inside the unit circle.
    pub fn error_against(&self, kernel: &LossKernel, dt: f64) -> f64 {
        let stable = self.pole_re.iter().zip(&self.pole_im);
        if stable.into_iter().any(|(a, b)| a * a + b * b >= 1.0) {
            return f64::INFINITY;
        }
        let nyquist = 0.5 / dt;
        let band = (0..=(FIT_BAND_HZ / 500.0) as usize).map(|i| (i as f64 * 500.0, 1.0));
        let above = (0..=((nyquist - FIT_BAND_HZ) / 5e3) as usize)
            .map(|i| (FIT_BAND_HZ + i as f64 * 5e3, 0.1));
        band.chain(above)
            .map(|(f, weight)| {
                let w = 2.0 * std::f64::consts::PI * f;
                weight * (self.response(w, dt) - kernel.response(w, dt)).norm()
            })
            .fold(0.0, f64::max)
    }

    /// The filter made passive and given its storage (module doc, "Energy"): scaled down
    /// where the fit left its gain above 1 (by that excess and a margin), then the storage
    /// matrix by value iteration; the margin grows if the iteration fails.
    fn passive(self, dt: f64) -> Result<Self, ModelError> {
        let peak = self.peak_gain(dt);
        // as fitted if its gain is at most 1 (the identity: exactly), else scaled
        let mut margin = if peak <= 1.0 { 0.0 } else { PASSIVE_MARGIN };
        for _ in 0..4 {
            let mut f = self.scaled(((1.0 - margin) / peak).min(1.0));
            if let Some(p) = f.available_storage() {
                f.storage = p;
                return Ok(f);
            }
            margin = (margin * 100.0).max(PASSIVE_MARGIN);
        }
        Err(ModelError::Numerical {
            what: "storage of the loss filter (drill_string.rayleigh)".into(),
            detail: format!(
                "no storage function within a gain margin of {margin:e} (peak gain {peak}): \
                 the recursive filter is not passive"
            ),
        })
    }

    /// The largest `|H|` on a grid: every 10 Hz to 10 kHz (where `|H_l|` falls from 1 by
    /// less than the fit's error), every 1 kHz above to the Nyquist frequency.
    fn peak_gain(&self, dt: f64) -> f64 {
        let nyquist = 0.5 / dt;
        let low = (0..=1000).map(|i| i as f64 * 10.0);
        let high = (11..=(nyquist / 1e3) as usize).map(|i| i as f64 * 1e3);
        low.chain(high)
            .map(|f| self.response(2.0 * std::f64::consts::PI * f, dt).norm())
            .fold(0.0, f64::max)
    }

    /// The filter times `k` (its direct term and gains).
    fn scaled(&self, k: f64) -> Self {
        let mut f = self.clone();
        f.direct *= k;
        f.gain_re.iter_mut().for_each(|g| *g *= k);
        f.gain_im.iter_mut().for_each(|g| *g *= k);
        f
    }

    /// The available storage `P` (module doc, "Energy") by value iteration from 0, or `None`
    /// if it does not converge (the filter is not passive, or barely).
    fn available_storage(&self) -> Option<Vec<f64>> {
        let n = self.state_len();
        let p = n / 2;
        if n == 0 {
            return (self.direct.abs() <= 1.0).then(Vec::new);
        }
        // x -> A x in place on a row or column: the 2 x 2 rotation-scaling of each pole
        let (a, b) = (&self.pole_re, &self.pole_im);
        let c: Vec<f64> = self.gain_re.iter().chain(&self.gain_im).copied().collect();
        let d = self.direct;
        let mut pm = vec![0.0; n * n];
        let mut pa = vec![0.0; n * n];
        let mut next = vec![0.0; n * n];
        let mut l = vec![0.0; n];
        for _ in 0..STORAGE_ITERATIONS {
            // PA: columns re_j, im_j of P A
            for r in 0..n {
                let row = &pm[r * n..(r + 1) * n];
                for j in 0..p {
                    let (x, y) = (row[j], row[p + j]);
                    pa[r * n + j] = x * a[j] + y * b[j];
                    pa[r * n + p + j] = y * a[j] - x * b[j];
                }
            }
            // L = B^T P A + D C, B^T P B, R
            let mut bpb = 0.0;
            for (col, lc) in l.iter_mut().enumerate() {
                *lc = d * c[col] + (0..p).map(|i| pa[i * n + col]).sum::<f64>();
            }
            for i in 0..p {
                bpb += (0..p).map(|j| pm[i * n + j]).sum::<f64>();
            }
            let rr = 1.0 - d * d - bpb;
            if rr.is_nan() || rr <= 0.0 {
                return None;
            }
            // next = A^T (P A) + C^T C + L^T L / R
            let mut change: f64 = 0.0;
            let mut size: f64 = 0.0;
            for col in 0..n {
                for j in 0..p {
                    let (x, y) = (pa[j * n + col], pa[(p + j) * n + col]);
                    next[j * n + col] = a[j] * x + b[j] * y;
                    next[(p + j) * n + col] = a[j] * y - b[j] * x;
                }
            }
            for r in 0..n {
                for col in 0..n {
                    let v = next[r * n + col] + c[r] * c[col] + l[r] * l[col] / rr;
                    next[r * n + col] = v;
                }
            }
            for r in 0..n {
                for col in 0..n {
                    let v = 0.5 * (next[r * n + col] + next[col * n + r]);
                    change = change.max((v - pm[r * n + col]).abs());
                    size = size.max(v.abs());
                    pa[r * n + col] = v;
                }
            }
            std::mem::swap(&mut pm, &mut pa);
            if !size.is_finite() {
                return None;
            }
            if change <= 1e-15 * size {
                return Some(pm);
            }
        }
        None
    }

    /// The energy the filter holds in the state `s`, `s^T P s` (module doc, "Energy"), in the
    /// input's units squared times steps.
    pub fn stored(&self, s: &[f64]) -> f64 {
        let n = self.state_len();
        (0..n)
            .map(|r| s[r] * (0..n).map(|c| self.storage[r * n + c] * s[c]).sum::<f64>())
            .sum()
    }

    /// The order `r`: the number of poles, a conjugate pair counting two.
    pub fn order(&self) -> usize {
        self.pole_im
            .iter()
            .map(|&b| if b == 0.0 { 1 } else { 2 })
            .sum()
    }

    /// Length of the filter's state (`2` per stored pole).
    pub fn state_len(&self) -> usize {
        2 * self.pole_re.len()
    }

    /// The filter's response at `w` \[rad/s\], less the pure delay.
    pub fn response(&self, w: f64, dt: f64) -> c64 {
        let zi = c64::new(0.0, -w * dt).exp(); // z^-1
        let mut h = c64::new(self.direct, 0.0);
        for i in 0..self.pole_re.len() {
            let lambda = c64::new(self.pole_re[i], self.pole_im[i]);
            // sum_j>=1 lambda^(j-1) z^-j = z^-1/(1 - lambda z^-1); Re(rho s) from the gains
            let t = zi / (c64::new(1.0, 0.0) - lambda * zi);
            let rho = c64::new(self.gain_re[i], -self.gain_im[i]);
            h += if self.pole_im[i] == 0.0 {
                t * rho.re
            } else {
                // a pair: (rho t + conj(rho) conj-pole term) / 2 each, the gain doubled
                let tc = zi / (c64::new(1.0, 0.0) - lambda.conj() * zi);
                (rho * t + rho.conj() * tc) * 0.5
            };
        }
        h * c64::new(0.0, w * dt * self.first as f64).exp().conj()
    }

    /// The output for the input `z` of this step on the state `s`.
    #[inline]
    pub fn output(&self, z: f64, s: &[f64]) -> f64 {
        let n = self.pole_re.len();
        let (re, im) = s.split_at(n);
        let mut y = self.direct * z;
        for i in 0..n {
            y += self.gain_re[i] * re[i] + self.gain_im[i] * im[i];
        }
        y
    }

    /// The state after the input `z` of this step.
    #[inline]
    pub fn advance(&self, z: f64, s: &mut [f64]) {
        let n = self.pole_re.len();
        let (re, im) = s.split_at_mut(n);
        for i in 0..n {
            let (a, b) = (self.pole_re[i], self.pole_im[i]);
            let (x, y) = (re[i], im[i]);
            re[i] = a * x - b * y + z;
            im[i] = a * y + b * x;
        }
    }
}

/// Singular values and the left and right singular vectors (columns).
type SvdParts = (Vec<f64>, Mat<f64>, Mat<f64>);

/// `A = U diag(s) V^T` by faer's bidiagonal QR path (its divide-and-conquer path, from
/// n = 128, is the one that gave wrong vectors for the symmetric eigenproblem:
/// `linalg::sym_eigen`, docs of the stack).
fn svd_qr(a: faer::MatRef<f64>) -> Result<SvdParts, ModelError> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::svd::{self, ComputeSvdVectors, SvdParams};
    let n = a.nrows().min(a.ncols());
    let params: faer::Spec<SvdParams, f64> = faer::Spec::new(SvdParams {
        recursion_threshold: usize::MAX,
        ..faer::auto!(f64)
    });
    let (mut u, mut v) = (Mat::zeros(a.nrows(), n), Mat::zeros(a.ncols(), n));
    let mut s = faer::diag::Diag::<f64>::zeros(n);
    let thin = ComputeSvdVectors::Thin;
    let scratch = svd::svd_scratch::<f64>(a.nrows(), a.ncols(), thin, thin, faer::Par::Seq, params);
    let mut buf = MemBuffer::new(scratch);
    svd::svd(
        a,
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        faer::Par::Seq,
        MemStack::new(&mut buf),
        params,
    )
    .map_err(|e| ModelError::Numerical {
        what: "SVD of the loss filter's Hankel matrix".into(),
        detail: format!("{e:?}"),
    })?;
    let s = (0..n).map(|i| s.column_vector()[i]).collect();
    Ok((s, u, v))
}

/// The balanced realisation of a causal impulse response `g` (module doc): the Hankel
/// matrix's SVD and `U^T G' V` to the largest order.
struct Realisation {
    /// sqrt of the singular values.
    root_s: Vec<f64>,
    /// `(U^T G' V)` on the leading `max_order` columns and rows.
    shifted: Mat<f64>,
    /// First row of `U` and of `V` (leading columns).
    u0: Vec<f64>,
    v0: Vec<f64>,
}

impl Realisation {
    fn new(g: &[f64]) -> Result<Self, ModelError> {
        // n = the response's length: every row holds the whole response (zero beyond it);
        // half of it (every lag still in the square) gave 1e-2 at order 12 on the paper's
        // rod where this gives 9e-6
        let n = g.len();
        let at = |i: usize| g.get(i).copied().unwrap_or(0.0);
        let hankel = Mat::from_fn(n, n, |i, j| at(i + j + 1));
        let (s, u, v) = svd_qr(hankel.as_ref())?;
        let s0 = s[0].max(f64::MIN_POSITIVE);
        let m = (0..n.min(MAX_ORDER))
            .take_while(|&i| s[i] > 1e-15 * s0)
            .count();
        // G' V on the leading m columns, then U^T of it
        let gv = Mat::from_fn(n, m, |i, j| {
            (0..n).map(|l| at(i + l + 2) * v[(l, j)]).sum::<f64>()
        });
        let shifted = Mat::from_fn(m, m, |i, j| {
            (0..n).map(|l| u[(l, i)] * gv[(l, j)]).sum::<f64>()
        });
        Ok(Self {
            root_s: (0..m).map(|i| s[i].sqrt()).collect(),
            shifted,
            u0: (0..m).map(|j| u[(0, j)]).collect(),
            v0: (0..m).map(|j| v[(0, j)]).collect(),
        })
    }

    fn max_order(&self) -> usize {
        self.root_s.len()
    }

    /// The filter of order `r` in diagonal form, or `None` if `A` does not diagonalise well.
    fn filter(&self, first: isize, direct: f64, r: usize) -> Option<LossFilter> {
        let q = &self.root_s;
        let a = Mat::from_fn(r, r, |i, j| self.shifted[(i, j)] / (q[i] * q[j]));
        let eig = complex_eigen(a.as_ref()).ok()?;
        let (w, wi) = (&eig.vectors, &eig.inverse);
        let mut f = LossFilter::direct_only(first, direct);
        for (i, lambda) in eig.eigenvalues.iter().enumerate() {
            if lambda.im < 0.0 {
                continue; // the partner of a pair: its conjugate is kept
            }
            let cw: c64 = (0..r).map(|l| w[(l, i)] * (self.u0[l] * q[l])).sum();
            let wb: c64 = (0..r).map(|l| wi[(i, l)] * (self.v0[l] * q[l])).sum();
            let rho = cw * wb * if lambda.im > 0.0 { 2.0 } else { 1.0 };
            f.pole_re.push(lambda.re);
            f.pole_im.push(lambda.im);
            // Re(rho s) = rho_re s_re - rho_im s_im
            f.gain_re.push(rho.re);
            f.gain_im.push(-rho.im);
        }
        Some(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table I's Rayleigh damping and the paper's steel rod, 1 us steps.
    const TABLE_I: (f64, f64, f64, f64) = (76.28e-8, 156.06e-8, 5172.19, 1e-6);

    /// The worst `|H - H_l|` from 0 to 50 kHz (500 Hz apart) of a response `h`.
    fn worst_to_50_khz(l: f64, strain: bool, h: impl Fn(f64) -> c64) -> f64 {
        let (alpha, beta, c, _) = TABLE_I;
        (0..=100)
            .map(|i| {
                let w = 2.0 * std::f64::consts::PI * 500.0 * i as f64;
                (h(w) - LossKernel::continuous(alpha, beta, c, l, w, strain)).norm()
            })
            .fold(0.0, f64::max)
    }

    /// The paper's rod (3.1 m), the bit (0.15 m), 5 cm, and a gauge's strain at 1.55 m.
    const LENGTHS: [(f64, bool); 4] = [(3.1, false), (0.15, false), (0.05, false), (1.55, true)];

    #[test]
    fn the_filters_match_the_continuous_rod_to_50_khz() {
        // the FIR within 1e-6 of H_l up to 50 kHz (dropped taps of 1e-9 of the sum; aliasing:
        // |H_l| at 500 kHz is below 1e-30 over 5 cm, but 0.2 over 1 mm: a gauge within 1 cm
        // of a segment end reads a filter of larger error); the recursive filter within
        // FIT_TOL of the FIR, so within 2e-6 of H_l, of an order at most 24
        let (alpha, beta, c, dt) = TABLE_I;
        for (l, strain) in LENGTHS {
            let k = LossKernel::fit(alpha, beta, c, (l, strain), dt, 10_000);
            let fir = worst_to_50_khz(l, strain, |w| k.response(w, dt));
            assert!(
                fir < 1e-6,
                "FIR loss filter over {l} m: worst |H_fir - H| to 50 kHz {fir:e}, tolerance 1e-6 ({} taps)",
                k.taps.len()
            );
            let f = LossFilter::fit(&k, dt).expect("recursive fit");
            let iir = worst_to_50_khz(l, strain, |w| f.response(w, dt));
            eprintln!(
                "{l} m (strain {strain}): {} FIR taps, FIR error {fir:.2e}; order {}, \
                 {} ahead, IIR error {iir:.2e}",
                k.taps.len(),
                f.order(),
                -f.first
            );
            // FIT_TOL of the FIR plus the FIR's 1e-6, at an order of at most 24; over 5 cm no
            // order reaches FIT_TOL (the sharper kernel: measured 3.3e-5 at order 40 over the
            // band, more above it): FIT_TOL_SHORT
            let (tol, max_order) = if l < 0.1 {
                (FIT_TOL_SHORT, MAX_ORDER)
            } else {
                (2e-6, 24)
            };
            assert!(
                iir < tol && f.order() <= max_order,
                "recursive loss filter over {l} m: worst |H_iir - H| to 50 kHz {iir:e}, \
                 tolerance {tol:e}; order {} (at most {max_order})",
                f.order()
            );
        }
    }

    #[test]
    fn the_recursion_has_the_response_it_reports() {
        // the impulse response of output/advance, transformed, equals response(): the hot
        // path against the transfer function, independently; the rod's filter has poles
        // within 0.97 of the unit circle, so 3000 steps leave 1e-39 of the response out
        let (alpha, beta, c, dt) = TABLE_I;
        let k = LossKernel::fit(alpha, beta, c, (3.1, false), dt, 10_000);
        let f = LossFilter::fit(&k, dt).unwrap();
        let mut s = vec![0.0; f.state_len()];
        let y: Vec<f64> = (0..3000)
            .map(|j| {
                let z = if j == 0 { 1.0 } else { 0.0 };
                let y = f.output(z, &s);
                f.advance(z, &mut s);
                y
            })
            .collect();
        for hz in [0.0, 2e3, 1e4, 3e4, 2e5] {
            let w = 2.0 * std::f64::consts::PI * hz;
            let h = y.iter().enumerate().fold(c64::new(0.0, 0.0), |a, (j, y)| {
                a + c64::new(0.0, -w * (j as isize + f.first) as f64 * dt).exp() * *y
            });
            let e = (h - f.response(w, dt)).norm();
            assert!(
                e < 1e-12,
                "response at {hz} Hz: impulse {h} vs transfer {}, |diff| {e:e}, tolerance 1e-12",
                f.response(w, dt)
            );
        }
    }

    /// The rod's filter (3.1 m, Table I) and a seeded input: a smooth pulse, then noise.
    fn rod_filter_and_input() -> (LossFilter, Vec<f64>) {
        let (alpha, beta, c, dt) = TABLE_I;
        let k = LossKernel::fit(alpha, beta, c, (3.1, false), dt, 10_000);
        let f = LossFilter::fit(&k, dt).unwrap();
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let z = (0..4000)
            .map(|j| {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                let noise = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                let pulse = (std::f64::consts::PI * j as f64 / 100.0).sin().powi(4);
                if j < 100 {
                    pulse
                } else if (1000..2000).contains(&j) {
                    noise
                } else {
                    0.0
                }
            })
            .collect();
        (f, z)
    }

    #[test]
    fn the_filter_dissipates_at_every_step_what_its_storage_does_not_hold() {
        // the dissipation inequality z^2 - y^2 >= E(s') - E(s) step by step, for a pulse and
        // for noise (every frequency); round-off of sums of some 30^2 products of the state:
        // 1e-12 of the input's energy
        let (f, z) = rod_filter_and_input();
        let mut s = vec![0.0; f.state_len()];
        let total: f64 = z.iter().map(|z| z * z).sum();
        let mut worst = f64::INFINITY;
        for &zk in &z {
            let (y, e0) = (f.output(zk, &s), f.stored(&s));
            f.advance(zk, &mut s);
            worst = worst.min(zk * zk - y * y - (f.stored(&s) - e0));
        }
        assert!(
            worst >= -1e-12 * total,
            "rod's loss filter: least dissipation in a step {worst:e}, expected >= 0 \
             (tolerance {:e})",
            1e-12 * total
        );
    }

    #[test]
    fn a_pulse_loses_the_energy_parseval_gives_over_the_rod() {
        // sum z^2 - sum y^2 = (1/pi) int_0^pi (1 - |H_l|^2) |Z|^2 dw (Parseval) for the
        // continuous rod's H_l, 4096 frequencies (Z of a 100-step pulse is smooth); the
        // recursive filter's |H| is within 1e-6 of |H_l|: 2e-6 of the pulse's energy, so
        // 1e-5 of the pulse's energy
        let (f, z) = rod_filter_and_input();
        let (alpha, beta, c, dt) = TABLE_I;
        let z = &z[..100];
        let mut s = vec![0.0; f.state_len()];
        let mut out = 0.0;
        for j in 0..3000 {
            let zk = z.get(j).copied().unwrap_or(0.0);
            out += f.output(zk, &s).powi(2);
            f.advance(zk, &mut s);
        }
        let e_in: f64 = z.iter().map(|z| z * z).sum();
        let n = 4096;
        let lost_closed: f64 = (0..n)
            .map(|m| {
                let w = std::f64::consts::PI * (m as f64 + 0.5) / n as f64;
                let zw = z.iter().enumerate().fold(c64::new(0.0, 0.0), |a, (j, z)| {
                    a + c64::new(0.0, -w * j as f64).exp() * *z
                });
                let h = LossKernel::continuous(alpha, beta, c, 3.1, w / dt, false);
                (1.0 - h.norm_sqr()) * zw.norm_sqr()
            })
            .sum::<f64>()
            / n as f64;
        let lost = e_in - out;
        assert!(
            (lost - lost_closed).abs() <= 1e-5 * e_in && lost > 0.01 * e_in,
            "energy a smooth 100 us pulse loses over 3.1 m: {lost:e} (of {e_in:e}), \
             Parseval {lost_closed:e}, tolerance {:e}",
            1e-5 * e_in
        );
    }
}
