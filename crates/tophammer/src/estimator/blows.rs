//! The blow finder: cuts a stream of gauge strain samples into blow records.
//!
//! ```text
//! baseline b  = mean of the last n_q samples (the quiet part, DC offset and feed strain)
//! trigger     : eps[i] - b < -max(trigger_strain, trigger_fraction * |peak of the last blow|)
//!               (the incident wave is compressive) and i >= the end of the hold-off
//! record      : samples [i - n_d - n_lead, i - n_d - n_lead + n_rec), minus b
//! noise sigma : 1.4826 median(|eps[j+1] - eps[j]|) / sqrt(2) over the quiet part
//! clipped     : the record's most extreme raw value repeats over 3 or more samples
//! ```
//!
//! The noise figure is robust (a median of differences): a slow drift or a small echo in the
//! quiet part hardly moves it. The finder keeps a ring of `n_q + n_rec` samples and allocates
//! nothing after construction.

use super::BlowGeometry;

/// One blow cut from the stream (views into the finder's buffers).
#[derive(Debug, Clone, Copy)]
pub struct BlowRecord<'a> {
    /// Index of the record's first sample in the stream \[-\].
    pub start_sample: u64,
    /// Strain minus the baseline, `n_rec` samples \[-\].
    pub strain: &'a [f64],
    /// Baseline removed (mean of the quiet part) \[-\].
    pub baseline: f64,
    /// The quiet part before the record, raw, `n_q` samples \[-\].
    pub quiet: &'a [f64],
    /// Noise standard deviation measured on the quiet part \[-\].
    pub noise_std: f64,
    /// True when the signal saturated within the record.
    pub clipped: bool,
}

/// Streaming blow finder.
#[derive(Debug, Clone)]
pub struct BlowFinder {
    geo: BlowGeometry,
    quiet_steps: usize,
    hold_off_steps: u64,
    trigger_strain: f64,
    trigger_fraction: f64,
    ring: Vec<f64>,
    quiet_sum: f64,
    seen: u64,
    /// Stream index where the current record ends (exclusive), when collecting.
    collecting_until: Option<u64>,
    armed_from: u64,
    last_peak: f64,
    record: Vec<f64>,
    quiet: Vec<f64>,
    scratch: Vec<f64>,
}

impl BlowFinder {
    /// A finder for records of `geo`, with `quiet_steps` quiet samples before each record.
    pub fn new(
        geo: BlowGeometry,
        quiet_steps: usize,
        hold_off_steps: u64,
        trigger_strain: f64,
        trigger_fraction: f64,
    ) -> Self {
        let cap = quiet_steps + geo.record_steps + 1;
        Self {
            geo,
            quiet_steps,
            hold_off_steps,
            trigger_strain,
            trigger_fraction,
            ring: vec![0.0; cap],
            quiet_sum: 0.0,
            seen: 0,
            collecting_until: None,
            armed_from: 0,
            last_peak: 0.0,
            record: vec![0.0; geo.record_steps],
            quiet: vec![0.0; quiet_steps],
            scratch: vec![0.0; quiet_steps.saturating_sub(1)],
        }
    }

    fn at(&self, i: u64) -> f64 {
        self.ring[(i % self.ring.len() as u64) as usize]
    }

    /// Samples from the trigger back to the record's start.
    fn pre_trigger(&self) -> u64 {
        (self.geo.delay_steps + self.geo.lead_steps) as u64
    }

    /// Feeds one sample; returns a record when a blow's record closes. Allocation-free.
    pub fn push(&mut self, eps: f64) -> Option<BlowRecord<'_>> {
        let i = self.seen;
        let q = self.quiet_steps as u64;
        let cap = self.ring.len() as u64;
        self.ring[(i % cap) as usize] = eps;
        self.seen += 1;
        if let Some(end) = self.collecting_until {
            if self.seen == end {
                self.collecting_until = None;
                return Some(self.cut(end - self.geo.record_steps as u64));
            }
            return None;
        }
        // the running mean of the quiet part: samples [i - q, i)
        if i >= q {
            let b = self.quiet_sum / q as f64;
            let thr = self
                .trigger_strain
                .max(self.trigger_fraction * self.last_peak);
            let pre = self.pre_trigger();
            if i >= self.armed_from && i >= q + pre && eps - b < -thr {
                let start = i - pre;
                self.collecting_until = Some(start + self.geo.record_steps as u64);
            }
            self.quiet_sum -= self.at(i - q);
        }
        self.quiet_sum += eps;
        None
    }

    fn cut(&mut self, start: u64) -> BlowRecord<'_> {
        let q = self.quiet_steps as u64;
        let n = self.geo.record_steps;
        for k in 0..self.quiet.len() {
            self.quiet[k] = self.at(start - q + k as u64);
        }
        let baseline = self.quiet.iter().sum::<f64>() / q as f64;
        let noise_std = robust_noise(&self.quiet, &mut self.scratch);
        let (mut extreme, mut run, mut best_run, mut prev) = (0.0_f64, 0, 0, f64::NAN);
        for k in 0..n {
            let raw = self.at(start + k as u64);
            self.record[k] = raw - baseline;
            run = if raw == prev { run + 1 } else { 1 };
            prev = raw;
            if raw.abs() > extreme.abs() {
                (extreme, best_run) = (raw, run);
            } else if raw == extreme {
                best_run = best_run.max(run);
            }
        }
        let inc = self.geo.incident_range();
        self.last_peak = self.record[inc].iter().fold(0.0_f64, |a, v| a.max(-v));
        self.armed_from = start + self.pre_trigger() + self.hold_off_steps;
        // the quiet sum restarts from the samples after the record
        self.quiet_sum = (start + n as u64 - q..start + n as u64)
            .map(|j| self.at(j))
            .sum();
        BlowRecord {
            start_sample: start,
            strain: &self.record,
            baseline,
            quiet: &self.quiet,
            noise_std,
            clipped: best_run >= 3,
        }
    }

    /// Samples fed so far.
    pub fn samples_seen(&self) -> u64 {
        self.seen
    }
}

/// The noise standard deviation of `x` from its differences (module doc): `1.4826
/// median |x[j+1] - x[j]| / sqrt(2)`, robust to a slow drift. `scratch` holds `x.len() - 1`
/// values (allocation-free); zero for fewer than two samples.
pub fn robust_noise(x: &[f64], scratch: &mut [f64]) -> f64 {
    let n = x.len().saturating_sub(1).min(scratch.len());
    if n == 0 {
        return 0.0;
    }
    for (s, w) in scratch.iter_mut().zip(x.windows(2)) {
        *s = (w[1] - w[0]).abs();
    }
    let (_, m, _) = scratch[..n].select_nth_unstable_by(n / 2, f64::total_cmp);
    1.4826 * *m / std::f64::consts::SQRT_2
}
