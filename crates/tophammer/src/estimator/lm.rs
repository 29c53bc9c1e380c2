//! Levenberg-Marquardt on two parameters, shared by the model-based and the wave-based fit.
//!
//! ```text
//! (J^T J + mu diag(J^T J)) delta = J^T r,   theta <- clamp(theta + clamp(delta, +-0.7), lo, hi)
//! ```
//!
//! A trial is accepted when it does not raise the residual sum of squares; `mu` falls by 0.3
//! on acceptance and rises tenfold on rejection. The iteration stops when a step moves every
//! parameter by less than `1e-7` (in `ln k`, `ln d`: a relative 1e-7) or after `max_iterations`.

use crate::error::ModelError;

/// A two-parameter least-squares problem.
pub(crate) trait LeastSquares {
    /// The residual sum of squares at `theta`.
    fn rss(&mut self, theta: [f64; 2]) -> Result<f64, ModelError>;
    /// `J^T J` and `J^T r` at `theta`.
    fn normal(&mut self, theta: [f64; 2]) -> Result<([[f64; 2]; 2], [f64; 2]), ModelError>;
}

/// The inverse of a 2 x 2 matrix (infinite entries when it is singular).
pub(crate) fn inverse2(a: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    [
        [a[1][1] / det, -a[0][1] / det],
        [-a[1][0] / det, a[0][0] / det],
    ]
}

/// Where the iteration ended.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LmResult {
    pub theta: [f64; 2],
    pub rss: f64,
    pub iterations: usize,
}

/// Minimises from `theta` within `[lo, hi]`.
pub(crate) fn levenberg_marquardt(
    p: &mut impl LeastSquares,
    mut theta: [f64; 2],
    lo: [f64; 2],
    hi: [f64; 2],
    max_iterations: usize,
) -> Result<LmResult, ModelError> {
    let mut mu = 1e-3;
    let mut rss = p.rss(theta)?;
    let mut iterations = 0;
    'outer: while iterations < max_iterations {
        iterations += 1;
        let (jtj, g) = p.normal(theta)?;
        for _ in 0..10 {
            let inv = inverse2([
                [jtj[0][0] * (1.0 + mu), jtj[0][1]],
                [jtj[1][0], jtj[1][1] * (1.0 + mu)],
            ]);
            let step = [0, 1].map(|i| (inv[i][0] * g[0] + inv[i][1] * g[1]).clamp(-0.7, 0.7));
            if !(step[0].is_finite() && step[1].is_finite()) {
                break 'outer;
            }
            let trial = [0, 1].map(|i| (theta[i] + step[i]).clamp(lo[i], hi[i]));
            let r = p.rss(trial)?;
            if r <= rss {
                let moved = (0..2)
                    .map(|i| (trial[i] - theta[i]).abs())
                    .fold(0.0, f64::max);
                (theta, rss, mu) = (trial, r, (mu * 0.3).max(1e-9));
                if moved < 1e-7 {
                    break 'outer;
                }
                continue 'outer;
            }
            mu *= 10.0;
        }
        break;
    }
    Ok(LmResult {
        theta,
        rss,
        iterations,
    })
}
