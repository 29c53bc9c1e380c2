//! Per-blow stress-wave analysis of a gauge's strain: the incident and the reflected wave
//! energies that a strain gauge on a real drill rod measures, blow by blow.
//!
//! # Theory
//!
//! A one-directional longitudinal wave in a uniform rod (modulus `E`, area `A`, wave speed
//! `c = sqrt(E/ρ)`) carries equal strain and kinetic energy; the energy flux through a
//! cross-section is `σ² A / (ρ c) = E A c ε²`. A gauge at `x_g` from the drill end sees a blow's
//! incident (compressive) wave first, and the wave reflected from the bit end
//! `2 ((L_rod − x_g)/c_rod + L_bit/c_bit)` later (the rod-bit junction's own echo already
//! `2 (L_rod − x_g)/c_rod` later). The two are separated at the gauge when the pulse is shorter
//! than the window
//!
//! ```text
//! W = min( 2 (L_rod − x_g)/c_rod ,  2 x_g / c_rod )
//! ```
//!
//! (the first echo from the bit side, the second: the reflected wave's own echo from the drill
//! end coming back as a new incident wave). With `t_b` the first step of a blow's force and
//! `t_a = t_b + x_g/c_rod − δ` (a lead `δ = W/8` catches the front that the mesh's dispersion
//! brings a little early):
//!
//! ```text
//! incident window   [t_a, t_a + W),     reflected window [t_a + R, t_a + R + W),
//! R = 2 (L_rod − x_g)/c_rod             (the echo from the bit side arrives R after the
//!                                        incident front; R = W for a gauge past mid-rod)
//! ε'(t)  = ε(t) − ε(t_a)                (the static strain of the feed force removed)
//! E_i    = E A c Σ_inc ε'² Δt,          E_r = E A c Σ_ref ε'² Δt
//! E_r,t  = E A c Σ_ref max(0, ε')² Δt   (the part reflected as tension: the bit off the rock)
//! ```
//!
//! A gauge nearer the drill end than mid-rod has `W = 2 x_g/c_rod < R`: its reflected window
//! closes when the reflected wave's own echo from the drill end comes back, and a reflection
//! longer than `W` (the pulse spread by the bit's reverberations) is cut. Where the drill end
//! is free after the pulse (the prescribed percussion force: no piston, no damper) and the
//! string's waves are the continuous rod's (the wave string,
//! [`crate::drill_string::StringModel::continuous_waves`]), that echo is the reflected wave
//! inverted and delayed by `2 x_g/c_rod`, and is removed (the echo removal):
//!
//! ```text
//! u(t) = ε'(t) + u(t − 2 x_g/c_rod)     (u = 0 before the reflected window; the up-going
//!                                        wave: the measured strain less the down-going echo)
//! reflected window [t_a + R, t_a + 2R)  (then the bit side's second echo arrives)
//! E_r = E A c Σ_ref u² Δt,  E_r,t = E A c Σ_ref max(0, u)² Δt
//! ```
//!
//! On the FE mesh the echo after a 2 x_g round trip is dispersed, not an inverted copy
//! (removing it read 0.942 instead of 0.927 at 0.6 m), so there the window is cut.
//!
//! A free bit end reflects the whole pulse as tension (`E_r = E_r,t = E_i`), a rigid one as
//! compression (`E_r = E_i`, `E_r,t = 0`), a dashpot matched to the impedance nothing; tensile
//! reflection is the classic sign of poor bit-rock contact.
//!
//! # Numerical form
//!
//! The analyser counts string steps from the blow's first step (`n_a = round((x_g/c − δ)/Δt)`,
//! `n_W = round(W/Δt)`) and sums the rectangle rule of each window as the samples arrive; it
//! allocates nothing while stepping (the echo removal keeps the last `n_W` values of `u` in a
//! ring sized when the analyser is made). A blow that starts before the previous
//! one's windows have closed abandons that analysis.
//!
//! With a gauge noise `σ` ([`BlowAnalyser::with_strain_noise`], the controller's
//! `sensors.strain_noise`), each analysed sample gets `σ n_k` (seeded Gaussian, SplitMix64 and
//! Box-Muller as the sensors). White noise adds on average `E A c 2σ² (n_W − 1) Δt` to `E_i`
//! (the baseline sample is noisy too) and `E A c 2σ² n_W Δt` to `E_r`.

use serde::{Deserialize, Serialize};

use crate::drill_string::DrillStringParams;
use crate::noise::SplitMix64;

/// The windows of a gauge, in string steps after the first step of a blow's force.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BlowWindows {
    /// `n_a`: steps from the blow's first step to the incident window \[-\].
    pub lead_steps: u64,
    /// `n_W`: steps of each window \[-\].
    pub window_steps: u64,
    /// `n_R`: steps from the incident window's start to the reflected window's, the round trip
    /// from the gauge to the rod-bit junction and back (`>= n_W`) \[-\].
    pub reflected_offset_steps: u64,
    /// Steps of the reflected window: `n_W`, or `n_R` with the echo removed \[-\].
    pub reflected_steps: u64,
    /// `n_E`: the drill-end echo's delay `2 x_g/c` in steps when it is removed (it is `n_W`
    /// then), 0 when not \[-\].
    pub echo_steps: u64,
    /// Δt: the string's step \[s\].
    pub dt_s: f64,
    /// `E A c` of the rod \[N m/s\]: energy flux per unit squared strain.
    pub flux_per_strain2_w: f64,
}

impl BlowWindows {
    /// The windows of gauge `gauge` of `p` (its position from the drill end), or `None` if the
    /// gauge is not on the rod or the windows would be shorter than 10 steps.
    pub fn for_gauge(p: &DrillStringParams, gauge: usize) -> Option<Self> {
        let xg = *p.gauge_positions_m.get(gauge)?;
        let l = p.rod.length_m;
        if !(xg > 0.0 && xg < l) {
            return None;
        }
        let c = p.rod.wave_speed();
        let w = (2.0 * (l - xg) / c).min(2.0 * xg / c);
        let dt = p.time_step_s;
        let window_steps = (w / dt).round() as u64;
        if window_steps < 10 {
            return None;
        }
        let lead = xg / c - w / 8.0;
        let round_trip = 2.0 * (l - xg) / c;
        Some(Self {
            lead_steps: (lead / dt).round().max(0.0) as u64,
            window_steps,
            reflected_offset_steps: ((round_trip / dt).round() as u64).max(window_steps),
            reflected_steps: window_steps,
            echo_steps: 0,
            dt_s: dt,
            flux_per_strain2_w: p.rod.youngs_modulus_pa * p.rod.area_m2 * c,
        })
    }

    /// These windows with the drill-end echo removed (module docs), for a gauge nearer the
    /// drill end than mid-rod (`n_W < n_R`); the same windows elsewhere. Only where the drill
    /// end is free after the pulse and the waves are the continuous rod's.
    pub fn with_echo_removal(self) -> Self {
        if self.window_steps >= self.reflected_offset_steps {
            return self;
        }
        Self {
            reflected_steps: self.reflected_offset_steps,
            echo_steps: self.window_steps,
            ..self
        }
    }

    /// W: the duration of each window \[s\].
    pub fn window_s(&self) -> f64 {
        self.window_steps as f64 * self.dt_s
    }
}

/// The wave energies of one blow at the gauge.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct BlowEnergies {
    /// Time of the blow's first step \[s\].
    pub t_blow_s: f64,
    /// E_i: energy of the incident wave \[J\].
    pub incident_j: f64,
    /// E_r: energy of the reflected wave \[J\].
    pub reflected_j: f64,
    /// E_r,t: energy of the reflected wave's tensile part \[J\].
    pub reflected_tension_j: f64,
}

impl BlowEnergies {
    /// `E_r / E_i` \[-\] (0 without an incident wave).
    pub fn reflected_fraction(&self) -> f64 {
        if self.incident_j > 0.0 {
            self.reflected_j / self.incident_j
        } else {
            0.0
        }
    }
    /// `E_r,t / E_i` \[-\] (0 without an incident wave).
    pub fn tension_fraction(&self) -> f64 {
        if self.incident_j > 0.0 {
            self.reflected_tension_j / self.incident_j
        } else {
            0.0
        }
    }
}

/// The per-blow analyser of one gauge's strain, fed every string step while it
/// [`BlowAnalyser::wants`] the sample. `Clone` and serialisable: an open window is part of a
/// run's state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlowAnalyser {
    w: BlowWindows,
    /// step index of the blow's first step, while an analysis is open
    start: Option<u64>,
    base: f64,
    acc: BlowEnergies,
    last: Option<BlowEnergies>,
    /// the first blow analysed: the only one that meets a rod at rest
    first: Option<BlowEnergies>,
    completed: u64,
    total: BlowEnergies,
    /// σ and the noise stream, if the gauge is noisy
    noise: Option<(f64, SplitMix64)>,
    /// the last `n_E` values of the up-going wave `u` in the reflected window (echo removal)
    echo: Vec<f64>,
}

impl BlowAnalyser {
    /// An analyser with the windows `w`.
    pub fn new(w: BlowWindows) -> Self {
        Self {
            w,
            start: None,
            base: 0.0,
            acc: BlowEnergies::default(),
            last: None,
            first: None,
            completed: 0,
            total: BlowEnergies::default(),
            noise: None,
            echo: vec![0.0; w.echo_steps as usize],
        }
    }

    /// The analyser of a noisy gauge: each analysed strain sample gets Gaussian noise of
    /// standard deviation `sigma` \[-\] from the stream seeded by `seed` (none if `sigma` is 0).
    pub fn with_strain_noise(mut self, sigma: f64, seed: u64) -> Self {
        self.noise = (sigma > 0.0).then_some((sigma, SplitMix64(seed)));
        self
    }

    /// The windows.
    pub fn windows(&self) -> &BlowWindows {
        &self.w
    }

    /// A blow's force starts in the string step `step` (the step from `step Δt` to
    /// `(step + 1) Δt`); an analysis still open is abandoned.
    pub fn start_blow(&mut self, step: u64) {
        self.start = Some(step);
        self.echo.fill(0.0);
        self.acc = BlowEnergies {
            t_blow_s: step as f64 * self.w.dt_s,
            ..Default::default()
        };
    }

    /// Whether the strain of the state after step `step` (at `(step + 1) Δt`) is needed.
    #[inline]
    pub fn wants(&self, step: u64) -> bool {
        match self.start {
            Some(s) => {
                let k = step.wrapping_sub(s);
                let (a, n, r, m) = self.spans();
                (k >= a && k < a + n) || (k >= a + r && k < a + r + m)
            }
            None => false,
        }
    }

    /// The strain `eps` \[-\] of the state after step `step`; returns the blow's energies when
    /// its reflected window closes with this sample.
    pub fn push(&mut self, step: u64, eps: f64) -> Option<BlowEnergies> {
        let s = self.start?;
        let k = step.checked_sub(s)?;
        let (a, n, r, m) = self.spans();
        let incident = k >= a && k < a + n;
        let reflected = k >= a + r && k < a + r + m;
        if !(incident || reflected) {
            return None;
        }
        let eps = match self.noise.as_mut() {
            Some((sigma, rng)) => eps + *sigma * rng.normal(),
            None => eps,
        };
        if k == a {
            self.base = eps;
        }
        let e = eps - self.base;
        let de = self.w.flux_per_strain2_w * e * e * self.w.dt_s;
        if incident {
            self.acc.incident_j += de;
            return None;
        }
        let (u, de) = match self.echo.len() {
            0 => (e, de),
            n_e => {
                // u(t) = e(t) + u(t - 2 x/c): the slot holds u of n_E steps ago (0 before)
                let j = ((k - a - r) % n_e as u64) as usize;
                let u = e + self.echo[j];
                self.echo[j] = u;
                (u, self.w.flux_per_strain2_w * u * u * self.w.dt_s)
            }
        };
        self.acc.reflected_j += de;
        if u > 0.0 {
            self.acc.reflected_tension_j += de;
        }
        if k + 1 < a + r + m {
            return None;
        }
        self.start = None;
        self.completed += 1;
        self.total.incident_j += self.acc.incident_j;
        self.total.reflected_j += self.acc.reflected_j;
        self.total.reflected_tension_j += self.acc.reflected_tension_j;
        self.last = Some(self.acc);
        self.first.get_or_insert(self.acc);
        self.last
    }

    /// `(n_a, n_W, n_R, reflected window)` in steps.
    #[inline]
    fn spans(&self) -> (u64, u64, u64, u64) {
        let w = &self.w;
        (
            w.lead_steps,
            w.window_steps,
            w.reflected_offset_steps,
            w.reflected_steps,
        )
    }

    /// Whether a blow's windows are open (its analysis has started and not yet ended).
    pub fn window_open(&self) -> bool {
        self.start.is_some()
    }

    /// The last blow analysed to its end.
    pub fn last(&self) -> Option<&BlowEnergies> {
        self.last.as_ref()
    }

    /// The first blow analysed (`None` before it): struck into the rod at rest, so its
    /// windows hold its own incident and reflected waves only, without the ringing of earlier
    /// blows.
    pub fn first(&self) -> Option<&BlowEnergies> {
        self.first.as_ref()
    }

    /// Blows analysed to their end.
    pub fn completed(&self) -> u64 {
        self.completed
    }

    /// The sums over the blows analysed (`t_blow_s` unused).
    pub fn total(&self) -> &BlowEnergies {
        &self.total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn windows() -> BlowWindows {
        BlowWindows {
            lead_steps: 5,
            window_steps: 100,
            reflected_offset_steps: 100,
            reflected_steps: 100,
            echo_steps: 0,
            dt_s: 1e-6,
            flux_per_strain2_w: 2.0e12,
        }
    }

    #[test]
    fn the_drill_end_echo_is_removed_from_a_reflection_longer_than_the_window() {
        // A gauge nearer the drill end: n_W = n_E = 100, n_R = 300. The up-going reflection u
        // lasts 150 steps (80 of +5e-4, 70 of -2e-4), longer than n_W, and its echo from the
        // free drill end, -u delayed by n_E, passes the gauge on top of it: the gauge reads
        // u(j) - u(j - 100). With the echo removed the reflected window (300 steps) holds u
        // alone: E_r = 2e12 ((5e-4)^2 80 + (2e-4)^2 70) 1e-6 = 45.6 J, E_r,t = 40 J (sums of
        // exact squares: 1e-9 relative). The plain windows see neither.
        let w = BlowWindows {
            reflected_offset_steps: 300,
            ..windows()
        };
        let u = |j: i64| match j {
            0..=79 => 5e-4,
            80..=149 => -2e-4,
            _ => 0.0,
        };
        let strain = |k: u64| {
            let j = k as i64 - 305;
            let incident = if (10..50).contains(&k) { -1e-3 } else { 0.0 };
            -1e-4 + incident + u(j) - u(j - 100)
        };
        let blow = |w: BlowWindows| {
            let mut a = BlowAnalyser::new(w);
            a.start_blow(0);
            let mut out = None;
            for k in 0..1000 {
                if a.wants(k) {
                    out = out.or(a.push(k, strain(k)));
                }
            }
            out.expect("the blow completes")
        };
        let e = blow(w.with_echo_removal());
        let close = |x: f64, y: f64| (x - y).abs() < 1e-9 * y;
        assert!(close(e.incident_j, 80.0), "E_i = {}", e.incident_j);
        assert!(close(e.reflected_j, 45.6), "E_r = {}", e.reflected_j);
        assert!(
            close(e.reflected_tension_j, 40.0),
            "E_r,t = {}",
            e.reflected_tension_j
        );
        let plain = blow(w);
        assert!(
            !close(plain.reflected_j, 45.6),
            "the plain 100-step window cuts the reflection: E_r = {}",
            plain.reflected_j
        );
        // a gauge past mid-rod (n_W = n_R) keeps its windows
        assert_eq!(windows().with_echo_removal(), windows());
    }

    #[test]
    fn rectangular_pulses_give_their_closed_form_energies() {
        // Incident: a 40-step pulse of strain -1e-3 on a -1e-4 static strain; reflected: 20
        // steps of +5e-4 (tension) and 10 of -2e-4 (compression). Energies by hand:
        // E_i = 2e12 (1e-3)^2 40e-6 = 80 J, E_r,t = 2e12 (5e-4)^2 20e-6 = 10 J,
        // E_r = 10 + 2e12 (2e-4)^2 10e-6 = 10.8 J (sums of exact squares: 1e-12 relative).
        let w = windows();
        let mut a = BlowAnalyser::new(w);
        a.start_blow(1000);
        let strain = |k: u64| {
            let base = -1e-4;
            match k {
                10..=49 => base - 1e-3,
                120..=139 => base + 5e-4,
                150..=159 => base - 2e-4,
                _ => base,
            }
        };
        let mut out = None;
        for k in 0..400 {
            let step = 1000 + k;
            let wanted = a.wants(step);
            assert_eq!(wanted, (5..205).contains(&k), "wants at k = {k}");
            if wanted {
                if let Some(e) = a.push(step, strain(k)) {
                    assert!(out.is_none(), "one result per blow");
                    out = Some(e);
                }
            }
        }
        let e = out.expect("the blow completes");
        let close = |x: f64, y: f64| (x - y).abs() < 1e-9 * y;
        assert!(close(e.incident_j, 80.0), "E_i = {}", e.incident_j);
        assert!(
            close(e.reflected_tension_j, 10.0),
            "E_r,t = {}",
            e.reflected_tension_j
        );
        assert!(close(e.reflected_j, 10.8), "E_r = {}", e.reflected_j);
        assert!(close(e.tension_fraction(), 0.125));
        assert_eq!(a.completed(), 1);
        assert_eq!(e.t_blow_s, 1000.0 * 1e-6);
    }

    #[test]
    fn gauge_noise_adds_its_closed_form_energy_and_follows_its_seed() {
        // Zero strain, σ = 1e-5, 1600 blows of 100-step windows: the mean E_i must be
        // E A c 2σ² (n_W - 1) Δt = 2e12 2e-10 99e-6 = 0.0396 J within 6 %, E_r likewise with
        // n_W terms. The spread is set by the baseline sample every term shares: per blow
        // Σ(n_k - n_a)² varies by about (n_W - 1) σ² sqrt(2) around its mean 2 (n_W - 1) σ²,
        // 71 %, so the mean of 1600 blows by 1.8 %; 6 % is 3.4 standard errors. The same seed
        // must give the same bits, another seed others.
        let run = |seed: u64| {
            let mut a = BlowAnalyser::new(windows()).with_strain_noise(1e-5, seed);
            for b in 0..1600u64 {
                let s0 = b * 1000;
                a.start_blow(s0);
                for k in s0..s0 + 300 {
                    if a.wants(k) {
                        a.push(k, 0.0);
                    }
                }
            }
            assert_eq!(a.completed(), 1600);
            *a.total()
        };
        let t = run(3);
        let per = |e: f64| e / 1600.0;
        let (ei, er) = (2e12 * 2e-10 * 99e-6, 2e12 * 2e-10 * 100e-6);
        assert!(
            (per(t.incident_j) - ei).abs() < 0.06 * ei,
            "E_i {}",
            per(t.incident_j)
        );
        assert!(
            (per(t.reflected_j) - er).abs() < 0.06 * er,
            "E_r {}",
            per(t.reflected_j)
        );
        assert_eq!(t, run(3));
        assert_ne!(t, run(4));
    }

    #[test]
    fn a_new_blow_abandons_the_open_analysis() {
        let mut a = BlowAnalyser::new(windows());
        a.start_blow(0);
        for k in 5..50 {
            assert!(a.push(k, -1e-3).is_none());
        }
        a.start_blow(50);
        let mut n = 0;
        for k in 50..400 {
            if a.wants(k) && a.push(k, 0.0).is_some() {
                n += 1;
            }
        }
        assert_eq!((n, a.completed()), (1, 1));
        assert_eq!(a.last().unwrap().incident_j, 0.0);
    }

    #[test]
    fn a_gauge_near_the_drill_end_waits_for_the_echo_of_the_bit_side() {
        // Gauge at 1.0 m of 3.1 m: W = 2 x/c (the reflected wave's own echo from the drill
        // end limits it) but the echo from the rod-bit junction arrives R = 2 (L - x)/c =
        // 0.812 ms after the incident front, not W = 0.387 ms after.
        let p = DrillStringParams {
            gauge_positions_m: vec![1.0],
            ..Default::default()
        };
        let c = p.rod.wave_speed();
        let w = BlowWindows::for_gauge(&p, 0).unwrap();
        let (n_w, n_r) = (
            (2.0 * 1.0 / c / 1e-6).round() as u64,
            (2.0 * 2.1 / c / 1e-6).round() as u64,
        );
        assert_eq!((w.window_steps, w.reflected_offset_steps), (n_w, n_r));
        let mut a = BlowAnalyser::new(w);
        a.start_blow(0);
        let l = w.lead_steps;
        assert!(a.wants(l) && a.wants(l + n_w - 1) && !a.wants(l + n_w));
        assert!(!a.wants(l + n_r - 1) && a.wants(l + n_r) && !a.wants(l + n_r + n_w));
    }

    #[test]
    fn the_paper_gauge_windows_follow_the_rod() {
        // Gauge at mid-rod (1.55 m of 3.1 m): W = 2 x_g / c = 0.599 ms; lead x_g/c - W/8.
        let p = DrillStringParams {
            gauge_positions_m: vec![1.55],
            ..Default::default()
        };
        let c = p.rod.wave_speed();
        let w = BlowWindows::for_gauge(&p, 0).unwrap();
        let expect_w = 2.0 * 1.55 / c;
        assert!(
            (w.window_s() - expect_w).abs() <= 0.5e-6,
            "{}",
            w.window_s()
        );
        assert_eq!(
            w.lead_steps,
            ((1.55 / c - expect_w / 8.0) / 1e-6).round() as u64
        );
        assert!(BlowWindows::for_gauge(&p, 1).is_none());
        let on_bit = DrillStringParams {
            gauge_positions_m: vec![3.2],
            ..Default::default()
        };
        assert!(BlowWindows::for_gauge(&on_bit, 0).is_none());
    }
}
