//! The incident force from the incident window, and the noise it carries into a prediction;
//! shared by the two model-based fits ([`super::model_fit`], [`super::tabulated`]).
//!
//! ```text
//! F^ = argmin |T F - eps_inc|^2 + lambda |F|^2 = P eps_inc,   P = (T^T T + lambda I)^-1 T^T
//! T[i][j] = h[n_d + i - j]   (h: the gauge's response to a one-step unit drill-end force)
//! covariance  C = s^2 (J^T J)^-1 (J^T J + B^T B) (J^T J)^-1,  B = P^T (H^T J)
//! ```
//!
//! `H^T J` (`hj` below: the sensitivities correlated with the fitted model's impulse response
//! over the reflected window) is the caller's; `B` carries the noise of the incident window
//! into the prediction through `F^`. `lambda` is relative to the mean diagonal of `T^T T`.

use std::sync::Arc;

use super::lm::inverse2;
use crate::error::ModelError;

/// `P` of one record geometry and the reconstructed force.
#[derive(Debug, Clone)]
pub struct Deconvolution {
    nd: usize,
    nw: usize,
    /// `P`, row-major `n_W x n_W` (shared by clones: it is immutable).
    p: Arc<Vec<f64>>,
    /// The reconstructed incident force `F^` \[N\] of the last record.
    pub force: Vec<f64>,
    v: [Vec<f64>; 2],
}

impl Deconvolution {
    /// `P` for the impulse response `h` (at least `n_d + n_W` samples) and ridge `ridge`.
    pub fn new(h: &[f64], nd: usize, nw: usize, ridge: f64) -> Result<Self, ModelError> {
        Ok(Self {
            nd,
            nw,
            p: Arc::new(matrix(h, nd, nw, ridge)?),
            force: vec![0.0; nw],
            v: [vec![0.0; nw], vec![0.0; nw]],
        })
    }

    /// `F^ = P eps_inc` from a record (strain minus baseline). Allocation-free.
    pub fn reconstruct(&mut self, record: &[f64]) {
        let (nd, nw) = (self.nd, self.nw);
        let inc = &record[nd..nd + nw];
        for (a, f) in self.force.iter_mut().enumerate() {
            let row = &self.p[a * nw..(a + 1) * nw];
            *f = row.iter().zip(inc).map(|(p, e)| p * e).sum();
        }
    }

    /// `C` (module doc) from `J^T J`, the two columns of `H^T J` and the noise `s`.
    pub fn covariance(
        &mut self,
        jtj: [[f64; 2]; 2],
        hj: [&[f64]; 2],
        noise_std: f64,
    ) -> [[f64; 2]; 2] {
        let nw = self.nw;
        // B = P^T (H^T J): row i of P scaled by hj[i], accumulated over i
        for v in &mut self.v {
            v.fill(0.0);
        }
        for i in 0..nw {
            let row = &self.p[i * nw..(i + 1) * nw];
            for c in 0..2 {
                let w = hj[c][i];
                self.v[c].iter_mut().zip(row).for_each(|(v, p)| *v += p * w);
            }
        }
        let mut btb = [[0.0; 2]; 2];
        for x in 0..2 {
            for y in 0..2 {
                btb[x][y] = self.v[x].iter().zip(&self.v[y]).map(|(a, b)| a * b).sum();
            }
        }
        let inv = inverse2(jtj);
        let mid = [0, 1].map(|x| [0, 1].map(|y| jtj[x][y] + btb[x][y]));
        let s2 = noise_std * noise_std;
        [0, 1].map(|x| {
            [0, 1].map(|y| {
                let mut acc = 0.0;
                for a in 0..2 {
                    for c in 0..2 {
                        acc += inv[x][a] * mid[a][c] * inv[c][y];
                    }
                }
                s2 * acc
            })
        })
    }
}

/// Cholesky factor (lower, in place) of a symmetric positive definite row-major matrix.
fn cholesky(a: &mut [f64], n: usize) -> Result<(), ModelError> {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return Err(ModelError::Numerical {
                what: "estimator: incident deconvolution".into(),
                detail: format!("normal matrix not positive definite at column {j} ({d:e})"),
            });
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    Ok(())
}

/// `P = (T^T T + lambda I)^-1 T^T`, `T[i][j] = h[n_d + i - j]`.
fn matrix(h: &[f64], nd: usize, nw: usize, ridge: f64) -> Result<Vec<f64>, ModelError> {
    let t = |i: usize, j: usize| if nd + i >= j { h[nd + i - j] } else { 0.0 };
    let mut tt = vec![0.0; nw * nw];
    for a in 0..nw {
        for b in 0..=a {
            let s: f64 = (0..nw).map(|i| t(i, a) * t(i, b)).sum();
            tt[a * nw + b] = s;
            tt[b * nw + a] = s;
        }
    }
    let scale = (0..nw).map(|a| tt[a * nw + a]).sum::<f64>() / nw as f64;
    for a in 0..nw {
        tt[a * nw + a] += ridge * scale;
    }
    cholesky(&mut tt, nw)?;
    // columns of P: solve (L L^T) p = T^T e_i for each data sample i
    let mut p = vec![0.0; nw * nw];
    let mut col = vec![0.0; nw];
    for i in 0..nw {
        for (a, c) in col.iter_mut().enumerate() {
            *c = t(i, a);
        }
        solve_llt(&tt, nw, &mut col);
        for a in 0..nw {
            p[a * nw + i] = col[a];
        }
    }
    Ok(p)
}

fn solve_llt(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[i * n + k] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[k * n + i] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
}
