//! The model-based fit on tabulated responses: the same least-squares problem as
//! [`super::model_fit`] (the string model's response to the reconstructed incident force,
//! fitted over the reflected window by Levenberg-Marquardt on `theta = (ln k, ln d)`), with the
//! model's impulse responses computed once per string on a grid of boundaries instead of a
//! re-projection and three simulations per trial.
//!
//! ```text
//! grid        ln k_i = ln k_lo + (i - 1) h_k,  ln d_j = ln d_lo + (j - 1) h_d  (one node beyond
//!             each end); node (i, j): the string re-projected to (k_i, d_j)
//!             (ReducedString::with_boundary, exact zero-order-hold stepping), its gauge
//!             response h_ij to a one-step unit drill-end force over the record, H_ij = DFT_N(h_ij)
//! per blow    F^ = P eps_inc (as the re-projecting fit), Fs = DFT_N(F^);
//!             a node's prediction y_ij = IDFT_N(H_ij Fs) on the reflected window, computed when
//!             the iteration first needs it (two nodes per complex transform)
//! trial theta y(theta) = sum_ab w_a(s) w_b(t) y_(i+a, j+b)   (Catmull-Rom in ln k and ln d,
//!             s, t the fractions within the cell); dy/dln k, dy/dln d from w'
//! covariance  H^T J = IDFT_N(conj(H(theta)) DFT_N(J)),  H(theta) = sum_ab w_a w_b H_(i+a, j+b)
//! ```
//!
//! `N` is the power of two at or above the record: the circular products wrap only into
//! samples before the reflected window (`N >= 2 n_W - 1`), so they equal the linear
//! convolutions there. The interpolation is the only approximation: exact at the nodes, its
//! error is `O(h^3)` between them (tested against the re-projecting fit). Outside the grid the
//! fit stops at its edge: the grid's range bounds the estimate.

use std::sync::Arc;

use super::deconvolution::Deconvolution;
use super::fft::Fft;
use super::lm::{levenberg_marquardt, LeastSquares};
use super::model_fit::impulse_response;
use super::{BlowGeometry, FitOutcome};
use crate::drill_string::{BoundaryParams, ReducedString};
use crate::error::{check_param, ModelError};

/// One axis of the grid, in `ln` of the boundary value.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    /// `ln` of the first node inside the range.
    lo: f64,
    /// Node spacing.
    h: f64,
    /// Cells inside the range.
    cells: usize,
}

impl Axis {
    fn new(range: [f64; 2], step: f64) -> Self {
        let span = (range[1] / range[0]).ln();
        let cells = ((span / step).ceil() as usize).max(1);
        Self {
            lo: range[0].ln(),
            h: span / cells as f64,
            cells,
        }
    }

    /// Nodes, with one beyond each end.
    fn nodes(&self) -> usize {
        self.cells + 3
    }

    fn value(&self, i: usize) -> f64 {
        (self.lo + (i as f64 - 1.0) * self.h).exp()
    }

    /// `ln` bounds of the range.
    fn bounds(&self) -> [f64; 2] {
        [self.lo, self.lo + self.cells as f64 * self.h]
    }

    /// The cell of `x` (its first node is `cell`, in node indices) and the fraction in it.
    fn locate(&self, x: f64) -> (usize, f64) {
        let u = ((x - self.lo) / self.h).clamp(0.0, self.cells as f64);
        let c = (u.floor() as usize).min(self.cells - 1);
        (c, u - c as f64)
    }
}

/// Catmull-Rom weights of the four nodes around fraction `s` and their derivatives in `s`.
fn catmull_rom(s: f64) -> ([f64; 4], [f64; 4]) {
    let (s2, s3) = (s * s, s * s * s);
    (
        [
            0.5 * (-s3 + 2.0 * s2 - s),
            0.5 * (3.0 * s3 - 5.0 * s2 + 2.0),
            0.5 * (-3.0 * s3 + 4.0 * s2 + s),
            0.5 * (s3 - s2),
        ],
        [
            0.5 * (-3.0 * s2 + 4.0 * s - 1.0),
            0.5 * (9.0 * s2 - 10.0 * s),
            0.5 * (-9.0 * s2 + 8.0 * s + 1.0),
            0.5 * (3.0 * s2 - 2.0 * s),
        ],
    )
}

/// The range and spacing of the grid of boundaries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    /// Range of `k` \[N/m\].
    pub k_n_per_m: [f64; 2],
    /// Range of `d` \[N s/m\].
    pub d_n_s_per_m: [f64; 2],
    /// Largest node spacing in `ln k` and `ln d` \[-\].
    pub step: [f64; 2],
}

/// The tabulated spectra of one string and gauge: immutable, shared by clones.
#[derive(Debug)]
struct Tables {
    axes: [Axis; 2],
    fft: Fft,
    /// Half spectra `H_ij[0..=N/2]` of every node, node `i * n_d + j`: real, then imaginary.
    spectra: Vec<(Vec<f64>, Vec<f64>)>,
}

impl Tables {
    fn new(
        reference: &ReducedString,
        gauge: usize,
        n_rec: usize,
        g: &GridSpec,
    ) -> Result<Self, ModelError> {
        let axes = [
            Axis::new(g.k_n_per_m, g.step[0]),
            Axis::new(g.d_n_s_per_m, g.step[1]),
        ];
        let n = n_rec.next_power_of_two().max(2);
        let fft = Fft::new(n);
        let mut spectra = Vec::with_capacity(axes[0].nodes() * axes[1].nodes());
        let (mut re, mut im) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..axes[0].nodes() {
            for j in 0..axes[1].nodes() {
                let b = BoundaryParams {
                    k_axial_n_per_m: axes[0].value(i),
                    d_axial_n_s_per_m: axes[1].value(j),
                    ..*reference.boundary()
                };
                let s = reference.with_boundary(&b)?;
                re.fill(0.0);
                im.fill(0.0);
                impulse_response(&s, gauge, n_rec, &mut re[..n_rec]);
                fft.forward(&mut re, &mut im);
                spectra.push((re[..=n / 2].to_vec(), im[..=n / 2].to_vec()));
            }
        }
        Ok(Self { axes, fft, spectra })
    }

    fn node(&self, i: usize, j: usize) -> usize {
        i * self.axes[1].nodes() + j
    }

    /// `out[k] = (a[k] + i b[k]) x[k]`, `k < N`, with `a`, `b` half spectra of real signals
    /// (Hermitian symmetry above `N/2`) and `x` a full spectrum.
    fn combine(a: Half<'_>, b: Half<'_>, x: Full<'_>, out: FullMut<'_>) {
        let n = x.0.len();
        let (or, oi) = out;
        for k in 0..n {
            // a[k] for k > N/2 is conj(a[N - k])
            let (j, s) = if k <= n / 2 { (k, 1.0) } else { (n - k, -1.0) };
            let (ar, ai, br, bi) = (a.0[j], s * a.1[j], b.0[j], s * b.1[j]);
            let (gr, gi) = (ar - bi, ai + br);
            let (xr, xi) = (x.0[k], x.1[k]);
            or[k] = gr * xr - gi * xi;
            oi[k] = gr * xi + gi * xr;
        }
    }
}

/// A half spectrum (real, imaginary), a full one, and a full one to write.
type Half<'a> = (&'a [f64], &'a [f64]);
type Full<'a> = (&'a [f64], &'a [f64]);
type FullMut<'a> = (&'a mut [f64], &'a mut [f64]);

/// Where a trial `theta` lies: the 16 nodes and their weights.
#[derive(Debug, Clone, Copy)]
struct Stencil {
    nodes: [usize; 16],
    /// Weights of the value, of `d/d ln k` and of `d/d ln d`.
    w: [[f64; 16]; 3],
}

/// No prediction of this node in the slots.
const NONE: u32 = u32::MAX;

/// The tabulated model-based fit (module doc).
#[derive(Debug, Clone)]
pub struct TabulatedFit {
    tables: Arc<Tables>,
    geo: BlowGeometry,
    /// `F^ = P eps_inc`.
    pub deconvolution: Deconvolution,
    /// Full spectrum of `F^` of the current blow.
    fs: (Vec<f64>, Vec<f64>),
    buf: (Vec<f64>, Vec<f64>),
    /// A half spectrum of scratch (the interpolated `H(theta)`; zeros for a lone node).
    hsum: (Vec<f64>, Vec<f64>),
    slot_of: Vec<u32>,
    slots: Vec<f64>,
    used: Vec<usize>,
    refl: Vec<f64>,
    y: Vec<f64>,
    jac: [Vec<f64>; 2],
    hj: [Vec<f64>; 2],
    /// Iteration limit.
    pub max_iterations: usize,
}

impl TabulatedFit {
    /// Tabulates the gauge responses of `reference` (built at the gauge's sampling period) on
    /// the grid `grid` and precomputes the deconvolution. Costs one re-projection per node.
    pub fn new(
        reference: &ReducedString,
        geo: BlowGeometry,
        ridge: f64,
        grid: &GridSpec,
    ) -> Result<Self, ModelError> {
        for (name, r) in [
            ("estimator.grid_k_n_per_m[1]", grid.k_n_per_m),
            ("estimator.grid_d_n_s_per_m[1]", grid.d_n_s_per_m),
        ] {
            check_param(name, r[1], r[0] > 0.0 && r[1] > r[0], "need 0 < low < high")?;
        }
        for (c, s) in grid.step.iter().enumerate() {
            check_param(
                &format!("estimator.grid_step[{c}]"),
                *s,
                *s > 0.01 && *s <= 1.0,
                "must be in (0.01, 1] (node spacing in ln k, ln d)",
            )?;
        }
        let gauge = super::gauge_row(reference, geo.gauge)?;
        let (nd, nw, n_rec) = (geo.delay_steps, geo.window_steps, geo.record_steps);
        let nf = geo.reflected_range().len();
        let mut h = vec![0.0; n_rec];
        impulse_response(reference, gauge, n_rec, &mut h);
        let tables = Tables::new(reference, gauge, n_rec, grid)?;
        let n = tables.fft.len();
        let nodes = tables.spectra.len();
        Ok(Self {
            tables: Arc::new(tables),
            geo,
            deconvolution: Deconvolution::new(&h, nd, nw, ridge)?,
            fs: (vec![0.0; n], vec![0.0; n]),
            buf: (vec![0.0; n], vec![0.0; n]),
            hsum: (vec![0.0; n / 2 + 1], vec![0.0; n / 2 + 1]),
            slot_of: vec![NONE; nodes],
            // a slot for every node: each node's prediction is made at most once a blow
            slots: vec![0.0; nodes * nf],
            used: Vec::with_capacity(nodes),
            refl: vec![0.0; nf],
            y: vec![0.0; nf],
            jac: [vec![0.0; nf], vec![0.0; nf]],
            hj: [vec![0.0; nw], vec![0.0; nw]],
            max_iterations: 20,
        })
    }

    /// `ln` bounds of the grid: `[[ln k_lo, ln k_hi], [ln d_lo, ln d_hi]]`.
    pub fn grid_bounds(&self) -> [[f64; 2]; 2] {
        self.tables.axes.map(|a| a.bounds())
    }

    /// Takes a blow's record (strain minus baseline): reconstructs `F^`, its spectrum, and
    /// forgets the node predictions of the last blow. Allocation-free.
    pub fn prepare(&mut self, record: &[f64]) {
        self.deconvolution.reconstruct(record);
        let (re, im) = &mut self.fs;
        re.fill(0.0);
        im.fill(0.0);
        re[..self.geo.window_steps].copy_from_slice(&self.deconvolution.force);
        self.tables.fft.forward(re, im);
        self.refl
            .copy_from_slice(&record[self.geo.reflected_range()]);
        for &n in &self.used {
            self.slot_of[n] = NONE;
        }
        self.used.clear();
    }

    /// Fits `(k, d)` from `start` within `bounds` (and the grid) to the record of the last
    /// [`TabulatedFit::prepare`]; `noise_std` is the noise measured on the quiet part.
    pub fn fit(
        &mut self,
        start: [f64; 2],
        bounds: [[f64; 2]; 2],
        noise_std: f64,
    ) -> Result<FitOutcome, ModelError> {
        let g = self.grid_bounds();
        let lo = [0, 1].map(|c| bounds[c][0].ln().clamp(g[c][0], g[c][1]));
        let hi = [0, 1].map(|c| bounds[c][1].ln().clamp(g[c][0], g[c][1]));
        let theta0 = [0, 1].map(|c| start[c].ln().clamp(lo[c], hi[c]));
        let r = levenberg_marquardt(self, theta0, lo, hi, self.max_iterations)?;
        let (jtj, _) = self.normal(r.theta)?;
        let cov = self.covariance(r.theta, jtj, noise_std);
        Ok(FitOutcome::new(&r, cov, self.y.len()))
    }

    fn stencil(&self, theta: [f64; 2]) -> Stencil {
        let [ak, ad] = self.tables.axes;
        let ((ci, s), (cj, t)) = (ak.locate(theta[0]), ad.locate(theta[1]));
        let ((wk, dk), (wd, dd)) = (catmull_rom(s), catmull_rom(t));
        let mut st = Stencil {
            nodes: [0; 16],
            w: [[0.0; 16]; 3],
        };
        for a in 0..4 {
            for b in 0..4 {
                let q = 4 * a + b;
                st.nodes[q] = self.tables.node(ci + a, cj + b);
                st.w[0][q] = wk[a] * wd[b];
                st.w[1][q] = dk[a] / ak.h * wd[b];
                st.w[2][q] = wk[a] * dd[b] / ad.h;
            }
        }
        st
    }

    /// Makes sure the predictions of `nodes` are in the slots (two per transform).
    fn ensure(&mut self, nodes: &[usize; 16]) {
        let mut missing = [0usize; 16];
        let mut m = 0;
        for &n in nodes {
            if self.slot_of[n] == NONE && !missing[..m].contains(&n) {
                missing[m] = n;
                m += 1;
            }
        }
        for pair in missing[..m].chunks(2) {
            self.predict_pair(pair);
        }
    }

    /// `y = IDFT(H Fs)` of one or two nodes (`Z = (H_a + i H_b) Fs`: `y_a + i y_b`).
    fn predict_pair(&mut self, pair: &[usize]) {
        let t = &self.tables;
        // a lone node is paired with zeros
        self.hsum.0.fill(0.0);
        let zeros = self.hsum.0.as_slice();
        let half = |node: usize| {
            let (r, i) = &t.spectra[node];
            (r.as_slice(), i.as_slice())
        };
        let b = pair.get(1).map_or((zeros, zeros), |&n| half(n));
        let (re, im) = &mut self.buf;
        Tables::combine(half(pair[0]), b, (&self.fs.0, &self.fs.1), (re, im));
        t.fft.inverse(re, im);
        let range = self.geo.reflected_range();
        let nf = range.len();
        for (c, &node) in pair.iter().enumerate() {
            let slot = self.used.len();
            let src = if c == 0 { &self.buf.0 } else { &self.buf.1 };
            self.slots[slot * nf..(slot + 1) * nf].copy_from_slice(&src[range.clone()]);
            self.slot_of[node] = slot as u32;
            self.used.push(node);
        }
    }

    /// The prediction (and with `with_jac` the sensitivities) at `theta`; returns the RSS.
    fn evaluate(&mut self, theta: [f64; 2], with_jac: bool) -> f64 {
        let st = self.stencil(theta);
        self.ensure(&st.nodes);
        let nf = self.y.len();
        self.y.fill(0.0);
        for c in 0..2 {
            self.jac[c].fill(0.0);
        }
        for (q, &node) in st.nodes.iter().enumerate() {
            let s = self.slot_of[node] as usize;
            let yn = &self.slots[s * nf..(s + 1) * nf];
            axpy(&mut self.y, st.w[0][q], yn);
            if with_jac {
                axpy(&mut self.jac[0], st.w[1][q], yn);
                axpy(&mut self.jac[1], st.w[2][q], yn);
            }
        }
        self.refl
            .iter()
            .zip(&self.y)
            .map(|(e, y)| (e - y).powi(2))
            .sum()
    }

    /// The covariance at `theta` (module doc), `jac` filled there.
    fn covariance(&mut self, theta: [f64; 2], jtj: [[f64; 2]; 2], noise: f64) -> [[f64; 2]; 2] {
        let st = self.stencil(theta);
        let t = &self.tables;
        let n = t.fft.len();
        let (re, im) = &mut self.buf;
        re.fill(0.0);
        im.fill(0.0);
        let fitted = self.geo.reflected_range();
        re[fitted.clone()].copy_from_slice(&self.jac[0]);
        im[fitted].copy_from_slice(&self.jac[1]);
        t.fft.forward(re, im);
        // H(theta), half spectrum
        let (hr, hi) = &mut self.hsum;
        hr.fill(0.0);
        hi.fill(0.0);
        for (q, &node) in st.nodes.iter().enumerate() {
            let (sr, si) = &t.spectra[node];
            axpy(hr, st.w[0][q], sr);
            axpy(hi, st.w[0][q], si);
        }
        for k in 0..n {
            // conj(H[k]) Z[k], H[k] = conj(H[N - k]) above N/2
            let (a, b) = if k <= n / 2 {
                (hr[k], -hi[k])
            } else {
                (hr[n - k], hi[n - k])
            };
            let (zr, zi) = (re[k], im[k]);
            re[k] = a * zr - b * zi;
            im[k] = a * zi + b * zr;
        }
        t.fft.inverse(re, im);
        let nw = self.geo.window_steps;
        self.hj[0].copy_from_slice(&re[..nw]);
        self.hj[1].copy_from_slice(&im[..nw]);
        let [h0, h1] = &self.hj;
        self.deconvolution.covariance(jtj, [h0, h1], noise)
    }
}

fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    if a != 0.0 {
        y.iter_mut().zip(x).for_each(|(y, x)| *y += a * x);
    }
}

impl LeastSquares for TabulatedFit {
    fn rss(&mut self, theta: [f64; 2]) -> Result<f64, ModelError> {
        Ok(self.evaluate(theta, false))
    }

    fn normal(&mut self, theta: [f64; 2]) -> Result<([[f64; 2]; 2], [f64; 2]), ModelError> {
        self.evaluate(theta, true);
        let mut jtj = [[0.0; 2]; 2];
        let mut g = [0.0; 2];
        for n in 0..self.y.len() {
            let j = [self.jac[0][n], self.jac[1][n]];
            let r = self.refl[n] - self.y[n];
            for a in 0..2 {
                g[a] += j[a] * r;
                for b in 0..2 {
                    jtj[a][b] += j[a] * j[b];
                }
            }
        }
        Ok((jtj, g))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catmull_rom_reproduces_quadratics_and_its_derivative_is_the_weights_slope() {
        // Catmull-Rom interpolates nodes of a quadratic exactly (it is exact to degree 2);
        // its derivative weights are the analytic slope of the value weights (checked
        // against a central difference, 1e-7 for the step 1e-5's truncation).
        let f = |x: f64| 0.3 * x * x - 1.2 * x + 0.5;
        for s in [0.0, 0.13, 0.5, 0.77, 0.999] {
            let (w, dw) = catmull_rom(s);
            let v: f64 = (0..4).map(|a| w[a] * f(a as f64 - 1.0)).sum();
            assert!(
                (v - f(s)).abs() < 1e-12,
                "value at {s}: {v}, exact {}",
                f(s)
            );
            let slope: f64 = (0..4).map(|a| dw[a] * f(a as f64 - 1.0)).sum();
            assert!(
                (slope - (0.6 * s - 1.2)).abs() < 1e-12,
                "slope at {s}: {slope}"
            );
            let h = 1e-5;
            let (wp, _) = catmull_rom(s + h);
            let (wm, _) = catmull_rom(s - h);
            for a in 0..4 {
                let fd = (wp[a] - wm[a]) / (2.0 * h);
                assert!(
                    (fd - dw[a]).abs() < 1e-7,
                    "weight {a} at {s}: {fd} against {}",
                    dw[a]
                );
            }
        }
    }

    #[test]
    fn axis_locates_cells_and_clamps_at_the_ends() {
        let a = Axis::new([1.0, 100.0], 0.5);
        assert_eq!(a.cells, 10, "ln 100 = 4.6 over a step of 0.5: 10 cells");
        let (c, s) = a.locate(a.lo + 3.25 * a.h);
        assert!(c == 3 && (s - 0.25).abs() < 1e-12, "cell {c}, fraction {s}");
        assert_eq!(
            a.locate(-10.0),
            (0, 0.0),
            "below the range: the first cell's start"
        );
        let (c, s) = a.locate(1e3);
        assert!(
            c == 9 && (s - 1.0).abs() < 1e-12,
            "above: the last cell's end ({c}, {s})"
        );
        assert!((a.value(1) - 1.0).abs() < 1e-12 && (a.value(11) - 100.0).abs() < 1e-9);
    }
}
