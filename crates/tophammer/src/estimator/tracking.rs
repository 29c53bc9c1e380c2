//! Tracking over blows and change detection for layer boundaries.
//!
//! ```text
//! state      x = (ln k, ln d), a random walk: x[b+1] = x[b] + w,  w ~ N(0, q^2 I)
//! measurement z[b] = x[b] + v,  v ~ N(0, C[b])  (the blow's fit covariance)
//! Kalman     P- = P + q^2 I,  S = P- + C,  K = P- S^-1,  x = x + K (z - x),  P = (I - K) P-
//! CUSUM      nu = (z_d - x_d) / sqrt(S_dd);  g+ = max(0, g+ + nu - kappa),  g- = max(0, g- - nu - kappa)
//!            alarm when g+ or g- exceeds h; then the filter restarts at z with covariance C
//! ```
//!
//! The CUSUM watches `ln d` only (the observable one); `kappa` = 1 and `h` = 12 by default:
//! a doubled `d` with a 3 % per-blow spread gives `nu` near 23 and an alarm at the first blow,
//! while under constant rock the normalised innovation is standard normal and an alarm needs a
//! 12-sigma excursion.

use super::lm::inverse2;

/// The tracking filter's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingParams {
    /// q: random-walk spread of `ln k` and `ln d` per blow \[-\].
    pub process_std_per_blow: f64,
    /// kappa: CUSUM drift, in innovation standard deviations \[-\].
    pub cusum_drift: f64,
    /// h: CUSUM alarm threshold \[-\].
    pub cusum_threshold: f64,
}

impl Default for TrackingParams {
    fn default() -> Self {
        Self {
            process_std_per_blow: 0.01, // chosen: slow drift of the rock between layers
            cusum_drift: 1.0,
            cusum_threshold: 12.0,
        }
    }
}

/// The tracked boundary after a blow.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tracked {
    /// Tracked `ln k`, `ln d`.
    pub theta: [f64; 2],
    /// Their covariance.
    pub cov: [[f64; 2]; 2],
    /// True when this blow raised a change alarm.
    pub change: bool,
}

/// The recursive filter over blows.
#[derive(Debug, Clone)]
pub struct Tracker {
    p: TrackingParams,
    state: Option<Tracked>,
    g_up: f64,
    g_down: f64,
}

impl Tracker {
    /// A tracker with no blow yet.
    pub fn new(p: TrackingParams) -> Self {
        Self {
            p,
            state: None,
            g_up: 0.0,
            g_down: 0.0,
        }
    }

    /// The current estimate, if any blow has been seen.
    pub fn current(&self) -> Option<Tracked> {
        self.state
    }

    /// Updates with a blow's `z = (ln k, ln d)` and covariance `c`.
    pub fn update(&mut self, z: [f64; 2], c: [[f64; 2]; 2]) -> Tracked {
        let Some(prev) = self.state else {
            let t = Tracked {
                theta: z,
                cov: c,
                change: false,
            };
            self.state = Some(t);
            return t;
        };
        let q2 = self.p.process_std_per_blow.powi(2);
        let pm = [
            [prev.cov[0][0] + q2, prev.cov[0][1]],
            [prev.cov[1][0], prev.cov[1][1] + q2],
        ];
        let s = [0, 1].map(|i| [0, 1].map(|j| pm[i][j] + c[i][j]));
        let nu = (z[1] - prev.theta[1]) / s[1][1].sqrt();
        self.g_up = (self.g_up + nu - self.p.cusum_drift).max(0.0);
        self.g_down = (self.g_down - nu - self.p.cusum_drift).max(0.0);
        if self.g_up > self.p.cusum_threshold || self.g_down > self.p.cusum_threshold {
            (self.g_up, self.g_down) = (0.0, 0.0);
            let t = Tracked {
                theta: z,
                cov: c,
                change: true,
            };
            self.state = Some(t);
            return t;
        }
        let si = inverse2(s);
        let k = [0, 1].map(|i| [0, 1].map(|j| pm[i][0] * si[0][j] + pm[i][1] * si[1][j]));
        let innov = [z[0] - prev.theta[0], z[1] - prev.theta[1]];
        let theta = [0, 1].map(|i| prev.theta[i] + k[i][0] * innov[0] + k[i][1] * innov[1]);
        let cov =
            [0, 1].map(|i| [0, 1].map(|j| pm[i][j] - (k[i][0] * pm[0][j] + k[i][1] * pm[1][j])));
        let t = Tracked {
            theta,
            cov,
            change: false,
        };
        self.state = Some(t);
        t
    }
}
