//! The bit-rock boundary estimator: the boundary's stiffness `k` and damping `d` from the strain
//! one gauge measures, blow by blow (the paper's "next research step").
//!
//! # Data flow
//!
//! ```text
//! strain samples --BlowFinder--> blow record (baseline and noise from the quiet part)
//!     --Ringing: minus the earlier blows' ringing its own string model predicts----> record
//!     --TabulatedFit: F^ = P eps_inc (incident force), LM on (ln k, ln d), cov----> k, d, stds
//!     --WaveFit: R(w) from the separated windows, LM on (ln k, ln d)-------------> k, d, stds
//!     --Tracker: Kalman over blows, CUSUM on ln d--------------------------------> tracked, change
//! ```
//!
//! # The record of a blow
//!
//! With the gauge at `x_g` on a rod of length `L` and wave speed `c`, sampled every `dt`:
//!
//! ```text
//! W   = min(2 (L - x_g) / c, 2 x_g / c)     the window (as stress_wave.rs)
//! n_W = round(W / dt),  n_d = round(x_g / (c dt)),  n_lead = round(W / (8 dt))
//! record index 0: n_d + n_lead samples before the trigger (the drill-end force's time origin)
//! force support [0, n_W),  incident window [n_d, n_d + n_W),  reflected [n_d + n_W, n_d + 2 n_W)
//! ```
//!
//! The drill-end force is not measured on a rig: it is reconstructed from the incident window
//! ([`model_fit`]). The estimator never reads the boundary of the simulation that made its
//! input; it is given the string's geometry and material, and a starting boundary.
//!
//! # Streaming
//!
//! [`Estimator::push`] takes one sample and returns a [`BlowEstimate`] when a blow's record
//! closes. The default model fit ([`TabulatedFit`]) works on gauge responses tabulated once
//! on a grid of boundaries (one re-projection per node at construction, seconds); per blow,
//! the finder, the reconstruction, both fits and the tracker allocate nothing. The
//! re-projecting fit ([`ModelFit`], `ModelMethod::Reprojected`) is the exact reference: it
//! re-projects the string for each trial boundary, allocates, and costs about a thousand
//! times more (docs/model/estimator.md and docs/performance.md give the cost per blow).

pub mod blows;
pub mod deconvolution;
pub mod fft;
mod lm;
pub mod model_fit;
pub mod noise;
pub mod ringing;
pub mod tabulated;
pub mod tracking;
pub mod wave_fit;

pub use blows::{BlowFinder, BlowRecord};
pub use model_fit::ModelFit;
pub use noise::GaussianNoise;
pub use ringing::Ringing;
pub use tabulated::{GridSpec, TabulatedFit};
pub use tracking::{Tracked, Tracker, TrackingParams};
pub use wave_fit::WaveFit;

use crate::drill_string::{DrillStringModel, DrillStringParams, ModeSelection};
use crate::error::{all_of, check_param, check_positive, ModelError, SimError};

/// Sample counts and wave figures of one gauge's blow record (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlowGeometry {
    /// Index of the gauge in `drill_string.gauge_positions_m`.
    pub gauge: usize,
    /// dt: the sampling period \[s\].
    pub dt_s: f64,
    /// n_d: samples of travel from the drill end to the gauge.
    pub delay_steps: usize,
    /// n_W: samples of each window.
    pub window_steps: usize,
    /// n_lead: samples from the force's origin to its expected onset.
    pub lead_steps: usize,
    /// n_d + 2 n_W: samples of a record.
    pub record_steps: usize,
    /// Z: rod impedance `EA/c` \[N s/m\].
    pub rod_impedance: f64,
    /// Z_b: bit impedance \[N s/m\].
    pub bit_impedance: f64,
    /// c_b: bit wave speed \[m/s\].
    pub bit_wave_speed: f64,
    /// L_b: bit length \[m\].
    pub bit_length_m: f64,
    /// tau = 2 (L - x_g) / c: the gauge-to-rod-end round trip \[s\].
    pub round_trip_s: f64,
    /// c: rod wave speed \[m/s\].
    pub rod_wave_speed: f64,
    /// Rayleigh damping `(alpha [1/s], beta [s])` of the string, eq. (21).
    pub rayleigh: [f64; 2],
}

impl BlowGeometry {
    /// The record of gauge `gauge` of `p` sampled every `dt_s`; errors name the key.
    pub fn new(
        p: &DrillStringParams,
        gauge: usize,
        dt_s: f64,
        max_dt_s: f64,
    ) -> Result<Self, ModelError> {
        let Some(&xg) = p.gauge_positions_m.get(gauge) else {
            return Err(ModelError::ParamOutOfRange {
                name: "estimator.gauge".into(),
                value: gauge as f64,
                allowed: format!("the string has {} gauges", p.gauge_positions_m.len()),
            });
        };
        let l = p.rod.length_m;
        let c = p.rod.wave_speed();
        check_param(
            &format!("drill_string.gauge_positions_m[{gauge}]"),
            xg,
            xg > 0.0 && xg < l,
            &format!("the estimator needs the gauge on the rod, in (0, {l}) m"),
        )?;
        check_param(
            "sample period [s]",
            dt_s,
            dt_s > 0.0 && dt_s <= max_dt_s,
            &format!(
                "the sampling rate must be at least {:.0} kHz (the wave's 20 us fronts)",
                1e-3 / max_dt_s
            ),
        )?;
        let w = (2.0 * (l - xg) / c).min(2.0 * xg / c);
        let window_steps = (w / dt_s).round() as usize;
        let delay_steps = (xg / (c * dt_s)).round() as usize;
        check_param(
            "estimator window [samples]",
            window_steps as f64,
            window_steps >= 20,
            "the gauge is too close to a rod end for this sampling rate (fewer than 20 samples)",
        )?;
        Ok(Self {
            gauge,
            dt_s,
            delay_steps,
            window_steps,
            lead_steps: (w / (8.0 * dt_s)).round() as usize,
            record_steps: delay_steps + 2 * window_steps,
            rod_impedance: p.rod.impedance(),
            bit_impedance: p.bit.impedance(),
            bit_wave_speed: p.bit.wave_speed(),
            bit_length_m: p.bit.length_m,
            round_trip_s: 2.0 * (l - xg) / c,
            rod_wave_speed: c,
            rayleigh: [p.rayleigh.alpha_per_s, p.rayleigh.beta_s],
        })
    }

    /// Record indices of the incident window.
    pub fn incident_range(&self) -> std::ops::Range<usize> {
        self.delay_steps..self.delay_steps + self.window_steps
    }

    /// Record indices of the reflected window.
    pub fn reflected_range(&self) -> std::ops::Range<usize> {
        self.delay_steps + self.window_steps..self.record_steps
    }
}

/// What a fit of one blow gives, in `ln k`, `ln d`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FitOutcome {
    /// `(ln k, ln d)`.
    pub theta: [f64; 2],
    /// Their covariance.
    pub cov: [[f64; 2]; 2],
    /// RMS of the residual over the fitted samples \[-\] (strain, or DFT units for the wave fit).
    pub residual_rms: f64,
    /// Iterations taken.
    pub iterations: usize,
}

impl FitOutcome {
    /// The outcome of the iteration `r` with covariance `cov` over `n` residuals.
    fn new(r: &lm::LmResult, cov: [[f64; 2]; 2], n: usize) -> Self {
        Self {
            theta: r.theta,
            cov,
            residual_rms: (r.rss / n.max(1) as f64).sqrt(),
            iterations: r.iterations,
        }
    }

    /// `k` \[N/m\].
    pub fn k(&self) -> f64 {
        self.theta[0].exp()
    }

    /// `d` \[N s/m\].
    pub fn d(&self) -> f64 {
        self.theta[1].exp()
    }

    /// Relative standard deviations of `k` and `d` (of `ln k`, `ln d`) \[-\].
    pub fn rel_std(&self) -> [f64; 2] {
        [
            self.cov[0][0].max(0.0).sqrt(),
            self.cov[1][1].max(0.0).sqrt(),
        ]
    }
}

/// The estimator's settings (Rust API; the CLI sets a few by flags).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorParams {
    /// Which gauge of the string the strain comes from.
    pub gauge: usize,
    /// Absolute trigger: compressive strain below the baseline that starts a blow \[-\].
    pub trigger_strain: f64,
    /// Adaptive trigger: fraction of the last blow's incident peak (ignores ringing) \[-\].
    pub trigger_fraction: f64,
    /// No new blow within this time after a trigger \[s\].
    pub hold_off_s: f64,
    /// Quiet part before each record, for the baseline and the noise \[s\].
    pub quiet_s: f64,
    /// Upper frequency of the wave fit \[Hz\].
    pub band_hz: f64,
    /// Ridge of the incident deconvolution, relative to the mean diagonal of `T^T T` \[-\].
    pub ridge: f64,
    /// Iteration limit of each fit.
    pub max_iterations: usize,
    /// Allowed `k` \[N/m\].
    pub k_bounds_n_per_m: [f64; 2],
    /// Allowed `d` \[N s/m\].
    pub d_bounds_n_s_per_m: [f64; 2],
    /// `k` is reported identifiable when its relative standard deviation is below this \[-\].
    pub k_identifiable_rel_std: f64,
    /// Which model-based fit runs.
    pub method: ModelMethod,
    /// The tabulated fit's grid: range of `k` \[N/m\] (also the fit's range of `k`).
    pub grid_k_n_per_m: [f64; 2],
    /// The tabulated fit's grid: range of `d` \[N s/m\] (also the fit's range of `d`).
    pub grid_d_n_s_per_m: [f64; 2],
    /// The tabulated fit's largest node spacing in `ln k` and `ln d` \[-\].
    pub grid_step: [f64; 2],
    /// Subtract the ringing of earlier blows predicted by the estimator's own model.
    pub subtract_ringing: bool,
    /// The ringing model is re-projected when the tracked `k` or `d` moves by more than this
    /// fraction \[-\].
    pub ringing_rebuild_rel: f64,
    /// Floor of the noise the fits assume, relative to the blow's incident peak \[-\]: the
    /// model's own error (grid interpolation, the ridge-smoothed force), so that noise-free
    /// input gives bounds, and `k`'s identifiability, of that precision instead of zero.
    pub noise_floor_rel: f64,
    /// Longest sampling period accepted \[s\].
    pub max_sample_period_s: f64,
    /// The filter over blows.
    pub tracking: TrackingParams,
}

impl Default for EstimatorParams {
    fn default() -> Self {
        Self {
            gauge: 0,
            trigger_strain: 1e-4, // 10 % of the paper's 200 MPa incident wave (0.95e-3)
            trigger_fraction: 0.5,
            hold_off_s: 10e-3, // blow rates up to 100 Hz
            quiet_s: 200e-6,
            band_hz: 8e3,
            ridge: 1e-4, // chosen: docs/model/estimator.md (1e-6 amplified the noise)
            max_iterations: 20,
            k_bounds_n_per_m: [1e6, 1e11],
            d_bounds_n_s_per_m: [1e4, 1e9],
            k_identifiable_rel_std: 0.3,
            method: ModelMethod::Tabulated,
            // chosen: the issue's range (100 to 1000 MN/m, 0.5 to 10 MN s/m) with a margin
            grid_k_n_per_m: [30e6, 3e9],
            grid_d_n_s_per_m: [0.2e6, 20e6],
            grid_step: [0.5, 0.35], // docs/model/estimator.md: the interpolation error (0.2 % of d)
            subtract_ringing: true,
            ringing_rebuild_rel: 0.1, // chosen: 10 %, a re-projection only at a layer change
            noise_floor_rel: 1e-3,    // chosen: docs/model/estimator.md (the noise-free residual)
            max_sample_period_s: 5e-6, // 200 kHz: four samples on a 20 us front
            tracking: TrackingParams::default(),
        }
    }
}

impl EstimatorParams {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        let ordered = |b: [f64; 2]| b[0] > 0.0 && b[1] > b[0];
        all_of([
            check_positive("estimator.trigger_strain", self.trigger_strain),
            check_param(
                "estimator.trigger_fraction",
                self.trigger_fraction,
                (0.0..1.0).contains(&self.trigger_fraction),
                "must be in [0, 1)",
            ),
            check_positive("estimator.hold_off_s", self.hold_off_s),
            check_positive("estimator.quiet_s", self.quiet_s),
            check_positive("estimator.band_hz", self.band_hz),
            check_positive("estimator.ridge", self.ridge),
            check_param(
                "estimator.k_bounds_n_per_m[0]",
                self.k_bounds_n_per_m[0],
                ordered(self.k_bounds_n_per_m),
                "need 0 < low < high",
            ),
            check_param(
                "estimator.d_bounds_n_s_per_m[0]",
                self.d_bounds_n_s_per_m[0],
                ordered(self.d_bounds_n_s_per_m),
                "need 0 < low < high",
            ),
            check_positive(
                "estimator.k_identifiable_rel_std",
                self.k_identifiable_rel_std,
            ),
            check_param(
                "estimator.noise_floor_rel",
                self.noise_floor_rel,
                self.noise_floor_rel >= 0.0,
                "must be at least 0",
            ),
            check_positive("estimator.max_sample_period_s", self.max_sample_period_s),
            check_positive("estimator.ringing_rebuild_rel", self.ringing_rebuild_rel),
        ])
    }
}

/// Which model-based fit the estimator runs (docs/model/estimator.md compares them).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ModelMethod {
    /// Responses tabulated once on a grid of boundaries ([`TabulatedFit`]): the default.
    #[default]
    Tabulated,
    /// The string re-projected for every trial boundary ([`ModelFit`]): the reference, about
    /// a thousand times slower.
    Reprojected,
}

/// The model-based fit in use.
#[derive(Debug, Clone)]
enum ModelPath {
    Tabulated(Box<TabulatedFit>),
    Reprojected(Box<ModelFit>),
}

impl ModelPath {
    fn force(&self) -> &[f64] {
        match self {
            Self::Tabulated(f) => &f.deconvolution.force,
            Self::Reprojected(f) => &f.deconvolution.force,
        }
    }
}

/// One fitted boundary with its standard deviations.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct BoundaryEstimate {
    /// k \[N/m\].
    pub k_n_per_m: f64,
    /// Standard deviation of k \[N/m\].
    pub k_std_n_per_m: f64,
    /// d \[N s/m\].
    pub d_n_s_per_m: f64,
    /// Standard deviation of d \[N s/m\].
    pub d_std_n_s_per_m: f64,
    /// True when the relative standard deviation of k is below the threshold.
    pub k_identifiable: bool,
}

impl BoundaryEstimate {
    fn of(theta: [f64; 2], cov: [[f64; 2]; 2], k_rel_std_max: f64) -> Self {
        let rel = [cov[0][0].max(0.0).sqrt(), cov[1][1].max(0.0).sqrt()];
        let (k, d) = (theta[0].exp(), theta[1].exp());
        Self {
            k_n_per_m: k,
            k_std_n_per_m: k * rel[0],
            d_n_s_per_m: d,
            d_std_n_s_per_m: d * rel[1],
            k_identifiable: rel[0] < k_rel_std_max,
        }
    }
}

/// The estimate of one blow.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct BlowEstimate {
    /// Blow number, from 0.
    pub blow: u64,
    /// Time of the record's first sample (the force's time origin) \[s\].
    pub t_s: f64,
    /// Model-based fit.
    pub model: BoundaryEstimate,
    /// RMS residual of the model fit over the reflected window \[-\].
    pub model_residual_rms: f64,
    /// Iterations of the model fit.
    pub model_iterations: usize,
    /// Wave-based fit.
    pub wave: BoundaryEstimate,
    /// Tracked boundary (from the model fit) after this blow.
    pub tracked: BoundaryEstimate,
    /// True when this blow raised a change alarm.
    pub change: bool,
    /// Noise standard deviation measured on the quiet part \[-\].
    pub noise_std: f64,
    /// Most compressive incident strain (as a positive number) \[-\].
    pub incident_peak: f64,
    /// True when the signal saturated: no fit, the tracked value is carried over.
    pub clipped: bool,
}

/// The streaming estimator of one gauge.
#[derive(Debug, Clone)]
pub struct Estimator {
    p: EstimatorParams,
    geo: BlowGeometry,
    finder: BlowFinder,
    model: ModelPath,
    wave: WaveFit,
    tracker: Tracker,
    ringing: Option<Ringing>,
    start: [f64; 2],
    record: Vec<f64>,
    /// The quiet part minus the predicted ringing, and the noise measure's scratch.
    quiet_residual: Vec<f64>,
    noise_scratch: Vec<f64>,
    blows: u64,
}

impl Estimator {
    /// An estimator for gauge `p.gauge` of the string `string` (geometry and material; its
    /// boundary is the starting guess) sampled every `sample_period_s`.
    pub fn new(
        string: &DrillStringParams,
        sample_period_s: f64,
        p: &EstimatorParams,
    ) -> Result<Self, ModelError> {
        p.validate()?;
        let geo = BlowGeometry::new(string, p.gauge, sample_period_s, p.max_sample_period_s)?;
        let reference = axial_model(string, sample_period_s)?;
        let model = match p.method {
            ModelMethod::Tabulated => {
                let grid = GridSpec {
                    k_n_per_m: p.grid_k_n_per_m,
                    d_n_s_per_m: p.grid_d_n_s_per_m,
                    step: p.grid_step,
                };
                let mut f = TabulatedFit::new(&reference, geo, p.ridge, &grid)?;
                f.max_iterations = p.max_iterations;
                ModelPath::Tabulated(Box::new(f))
            }
            ModelMethod::Reprojected => {
                let mut f = ModelFit::new(&reference, geo, p.ridge)?;
                f.max_iterations = p.max_iterations;
                ModelPath::Reprojected(Box::new(f))
            }
        };
        let wave = WaveFit::new(geo, p.band_hz)?;
        let quiet = quiet_steps(p, sample_period_s);
        let hold = (p.hold_off_s / sample_period_s).round() as u64;
        let ringing = if p.subtract_ringing {
            check_param(
                "estimator.hold_off_s",
                p.hold_off_s,
                hold as usize >= quiet + geo.record_steps,
                &format!(
                    "with subtract_ringing the records may not overlap: at least {:e} s (the \
                     quiet part and a record)",
                    (quiet + geo.record_steps) as f64 * sample_period_s
                ),
            )?;
            let gauge = gauge_row(&reference, geo.gauge)?;
            let r = Ringing::new(
                &reference,
                gauge,
                quiet,
                geo.record_steps,
                p.ringing_rebuild_rel,
            );
            Some(r)
        } else {
            None
        };
        let b = &string.boundary;
        Ok(Self {
            p: *p,
            geo,
            finder: BlowFinder::new(geo, quiet, hold, p.trigger_strain, p.trigger_fraction),
            model,
            wave,
            tracker: Tracker::new(p.tracking),
            ringing,
            start: [b.k_axial_n_per_m, b.d_axial_n_s_per_m],
            record: vec![0.0; geo.record_steps],
            quiet_residual: vec![0.0; quiet],
            noise_scratch: vec![0.0; quiet],
            blows: 0,
        })
    }

    /// The record geometry.
    pub fn geometry(&self) -> &BlowGeometry {
        &self.geo
    }

    /// Feeds one strain sample; returns the blow's estimate when its record closes.
    pub fn push(&mut self, strain: f64) -> Result<Option<BlowEstimate>, SimError> {
        let t = self.finder.samples_seen() as f64 * self.geo.dt_s;
        if !strain.is_finite() {
            return Err(SimError::NonFinite {
                subsystem: "estimator".into(),
                quantity: "gauge strain sample".into(),
                value: strain,
                t,
            });
        }
        let Some(rec) = self.finder.push(strain) else {
            return Ok(None);
        };
        self.record.copy_from_slice(rec.strain);
        let (start, mut noise, clipped) = (rec.start_sample, rec.noise_std, rec.clipped);
        if let Some(r) = &mut self.ringing {
            r.predict(start);
            let nq = rec.quiet.len();
            let q = &mut self.quiet_residual;
            minus(q, rec.quiet, &r.predicted[..nq]);
            let shift = q.iter().sum::<f64>() / nq as f64 - rec.baseline;
            self.record
                .iter_mut()
                .zip(&r.predicted[nq..])
                .for_each(|(e, p)| *e -= p + shift);
            // the noise of the quiet part without the ringing: the ringing's own slope in
            // the differences would read as noise (and hide k's identifiability)
            noise = blows::robust_noise(q, &mut self.noise_scratch);
        }
        let e = self.estimate(start, noise, clipped)?;
        if let Some(r) = &mut self.ringing {
            let b = e.tracked;
            if b.k_n_per_m > 0.0 && b.d_n_s_per_m > 0.0 {
                r.follow(b.k_n_per_m, b.d_n_s_per_m)?;
            }
            r.add_blow(start, self.model.force());
        }
        Ok(Some(e))
    }

    fn estimate(
        &mut self,
        start: u64,
        noise: f64,
        clipped: bool,
    ) -> Result<BlowEstimate, ModelError> {
        let p = self.p;
        let bounds = [p.k_bounds_n_per_m, p.d_bounds_n_s_per_m];
        let incident_peak = self.record[self.geo.incident_range()]
            .iter()
            .fold(0.0_f64, |a, v| a.max(-v));
        // the fits' noise: the measured one, floored at the model's own error (module doc)
        let measured = noise;
        let noise = noise.max(p.noise_floor_rel * incident_peak);
        let mut e = BlowEstimate {
            blow: self.blows,
            t_s: start as f64 * self.geo.dt_s,
            noise_std: measured,
            incident_peak,
            clipped,
            ..Default::default()
        };
        self.blows += 1;
        let guess = self
            .tracker
            .current()
            .map_or(self.start, |t| t.theta.map(f64::exp));
        let kmax = p.k_identifiable_rel_std;
        match &mut self.model {
            ModelPath::Tabulated(f) => f.prepare(&self.record),
            ModelPath::Reprojected(f) => f.deconvolution.reconstruct(&self.record),
        }
        if !clipped {
            let m = self.fit_staged(true, guess, bounds, noise)?;
            let w = self.fit_staged(false, guess, bounds, noise)?;
            e.model = BoundaryEstimate::of(m.theta, m.cov, kmax);
            e.model_residual_rms = m.residual_rms;
            e.model_iterations = m.iterations;
            e.wave = BoundaryEstimate::of(w.theta, w.cov, kmax);
            let tr = self.tracker.update(m.theta, m.cov);
            e.tracked = BoundaryEstimate::of(tr.theta, tr.cov, kmax);
            e.change = tr.change;
        } else if let Some(tr) = self.tracker.current() {
            e.tracked = BoundaryEstimate::of(tr.theta, tr.cov, kmax);
        }
        Ok(e)
    }

    /// One fit of the record by the model (`model`) or the wave method.
    fn fit_once(
        &mut self,
        model: bool,
        start: [f64; 2],
        bounds: [[f64; 2]; 2],
        noise: f64,
    ) -> Result<FitOutcome, ModelError> {
        if model {
            match &mut self.model {
                ModelPath::Tabulated(f) => f.fit(start, bounds, noise),
                ModelPath::Reprojected(f) => f.fit(&self.record, start, bounds, noise),
            }
        } else {
            self.wave
                .fit(&self.record, start, bounds, noise, self.p.max_iterations)
        }
    }

    /// Fits in two stages: `d` alone with `k` held at the guess, then, if the first stage's
    /// bound on `k` is below twice the threshold, both from there. When a stage does not bound `k`
    /// (relative standard deviation above the threshold), the first stage's outcome is kept, with `k` at the guess and its unconditional variance
    /// (what the blow can tell about `k`), and `d` with its variance given `k` (the Schur
    /// complement `C_dd - C_dk^2 / C_kk`, the inverse of `d`'s Fisher information for white
    /// noise). Fitting `d` first keeps an unidentifiable `k` from wandering to a bound and
    /// dragging `d` with it.
    fn fit_staged(
        &mut self,
        model: bool,
        guess: [f64; 2],
        bounds: [[f64; 2]; 2],
        noise: f64,
    ) -> Result<FitOutcome, ModelError> {
        let held = [[guess[0], guess[0]], bounds[1]];
        let mut first = self.fit_once(model, guess, held, noise)?;
        let threshold = self.p.k_identifiable_rel_std;
        let mut var_k = first.cov[0][0];
        // the first stage's bound is taken at the guessed k: a margin of 2 before giving up
        if first.rel_std()[0] < 2.0 * threshold {
            let both = self.fit_once(model, [guess[0], first.d()], bounds, noise)?;
            if both.rel_std()[0] < threshold {
                return Ok(both);
            }
            var_k = var_k.max(both.cov[0][0]);
        }
        let c = first.cov;
        let var_d = if c[0][0] > 0.0 {
            c[1][1] - c[0][1] * c[0][1] / c[0][0]
        } else {
            c[1][1]
        };
        first.cov = [[var_k, 0.0], [0.0, var_d]];
        Ok(first)
    }

    /// The last record (strain minus baseline): its incident and reflected windows are the
    /// separated waves at the gauge.
    pub fn last_record(&self) -> &[f64] {
        &self.record
    }

    /// The drill-end force reconstructed for the last blow \[N\].
    pub fn incident_force(&self) -> &[f64] {
        self.model.force()
    }
}

/// `out = a - b`, element by element.
fn minus(out: &mut [f64], a: &[f64], b: &[f64]) {
    out.iter_mut()
        .zip(a.iter().zip(b))
        .for_each(|(o, (a, b))| *o = a - b);
}

/// The row of gauge `gauge`'s strain in `model`.
fn gauge_row(
    model: &crate::drill_string::ReducedString,
    gauge: usize,
) -> Result<usize, ModelError> {
    model
        .output_index(&format!("string.gauge_{gauge}.strain"))
        .ok_or_else(|| ModelError::ParamOutOfRange {
            name: "estimator.gauge".into(),
            value: gauge as f64,
            allowed: "the string model must have this gauge".into(),
        })
}

/// The axial family of `string` alone (the gauge strain does not depend on the others: the
/// families are decoupled), stepped every `dt_s`: the estimator's reference model.
fn axial_model(
    string: &DrillStringParams,
    dt_s: f64,
) -> Result<crate::drill_string::ReducedString, ModelError> {
    let mut sp = string.clone();
    sp.time_step_s = dt_s;
    let axial = match sp.modes.selection {
        ModeSelection::PerFamily => sp.modes.axial,
        ModeSelection::Lowest => DrillStringModel::new(&sp)?.reduced.kept_counts()[0],
    };
    sp.modes.selection = ModeSelection::PerFamily;
    (sp.modes.axial, sp.modes.lateral, sp.modes.roll) = (axial, 0, 0);
    Ok(DrillStringModel::new(&sp)?.reduced)
}

/// Runs the estimator over a whole signal sampled every `sample_period_s`.
pub fn estimate_signal(
    string: &DrillStringParams,
    sample_period_s: f64,
    strain: &[f64],
    p: &EstimatorParams,
) -> Result<Vec<BlowEstimate>, SimError> {
    p.validate()?;
    let geo = BlowGeometry::new(string, p.gauge, sample_period_s, p.max_sample_period_s)?;
    check_length(
        strain.len(),
        geo.record_steps + quiet_steps(p, sample_period_s),
    )?;
    Estimator::new(string, sample_period_s, p)?.run(strain)
}

fn check_length(len: usize, need: usize) -> Result<(), ModelError> {
    check_param(
        "signal length [samples]",
        len as f64,
        len >= need,
        &format!("a blow needs at least {need} samples (quiet part and record)"),
    )
}

fn quiet_steps(p: &EstimatorParams, dt_s: f64) -> usize {
    ((p.quiet_s / dt_s).round() as usize).max(8)
}

impl Estimator {
    /// Feeds a whole signal; returns the estimates of the blows whose records close in it.
    pub fn run(&mut self, strain: &[f64]) -> Result<Vec<BlowEstimate>, SimError> {
        check_length(strain.len(), self.geo.record_steps + self.finder_quiet())?;
        let mut out = Vec::new();
        for &s in strain {
            if let Some(b) = self.push(s)? {
                out.push(b);
            }
        }
        Ok(out)
    }
}

impl Estimator {
    fn finder_quiet(&self) -> usize {
        quiet_steps(&self.p, self.geo.dt_s)
    }

    /// Samples the finder needs before a blow's front (quiet part and record lead): a signal
    /// whose first blow starts at once (`tophammer impact`) is padded with this many copies of
    /// its first sample.
    pub fn pre_samples(&self) -> usize {
        self.finder_quiet() + self.geo.delay_steps + self.geo.lead_steps
    }
}
