//! The circuits' analytic Jacobians (`FeedModel::jacobian`, `RotationModel::jacobian`, used by
//! the TR-BDF2 Newton matrix) against central differences of their right-hand sides, at random
//! states (fixed seed) drawn to cover every branch of the model: spool in both directions and
//! neutral; compensator, PRV, relief valve and pump angle closed, throttling and saturated;
//! make-up check valves passing and shut; laminar and turbulent orifices; friction in stick
//! (|v| below the Stribeck velocity) and slip; both end stops pushing and released; the
//! chamber-volume guard floor. Each branch is counted and must be visited.
//!
//! Tolerance per entry, derived from the difference quotients' own error: with steps `h` and
//! `h/2`, the central difference `D(h/2)` is off by about `|D(h) − D(h/2)|/3` (its error is
//! O(h^2)), plus rounding noise, which shows up in the same difference. Allowed:
//! `8 |D(h) − D(h/2)|` (the margin also covers a kink farther than h/8 from the state; nearer
//! ones are detected and skipped, see `compare`), plus a floor of 1e-7 of the row's typical size
//! (`Σ_k |J_ik| typ_k / typ_j`, `typ` the states' typical magnitudes, the integrator's), plus
//! 1e-7 relative. A missing, doubled or mis-signed term changes an entry by a sizeable
//! fraction of itself and fails. (Checked by hand, one change at a time: dropping the make-up
//! conductance, the LS tap on the fed port, the Stribeck slope g', the volume term ∂ṗ_A/∂x,
//! the end-stop damping, the pump leakage, the pressure valves' opening slope or the
//! compensator opening's slope in ∂Q_C/∂p_C, or flipping the sign of the motor leakage in
//! ∂ṗ_B/∂p_A: each fails both tests or the one it concerns.)

use tophammer::hydraulics::*;
use tophammer::units::BAR;

/// A fixed-seed generator: the library's SplitMix64 (`tophammer::noise`).
struct Rng(tophammer::noise::SplitMix64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform in [a, b).
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    /// True with probability `p`.
    fn chance(&mut self, p: f64) -> bool {
        self.range(0.0, 1.0) < p
    }
}

/// Counts of the visited branches, by name.
#[derive(Default)]
struct Coverage(Vec<(&'static str, usize)>);

impl Coverage {
    fn hit(&mut self, name: &'static str, cond: bool) {
        match self.0.iter_mut().find(|e| e.0 == name) {
            Some(e) => e.1 += cond as usize,
            None => self.0.push((name, cond as usize)),
        }
    }
    fn assert_all(&self, circuit: &str, at_least: usize) {
        for (name, n) in &self.0 {
            assert!(
                *n >= at_least,
                "{circuit}: branch '{name}' visited {n} times, want at least {at_least}"
            );
        }
        eprintln!("{circuit} branch coverage: {:?}", self.0);
    }
}

/// Result of one comparison.
#[derive(Default)]
struct Comparison {
    /// Largest share of the tolerance used, and its entry (row, column).
    worst: (f64, usize, usize),
    /// Entries compared.
    checked: usize,
    /// Entries skipped because a kink of the model lies inside the difference stencil.
    skipped: usize,
}

/// Compares the analytic Jacobian `jf` (row-major n x n) with central differences of `f` at
/// `y`; `typ` are the states' typical magnitudes.
///
/// With steps `h` and `h/2`, `D(h) − D(h/2) = h^2 f'''/8` where the model is smooth, and
/// `D(h/2)` is off by a third of that; allowed `8 |D(h) − D(h/2)|` (rounding noise shows in the
/// same difference), plus floors. An entry where the analytic Jacobian's second difference
/// across the stencil, `J(y + h e_j) − 2 J(y) + J(y − h e_j)` (`h^2 f''' = 8 |D(h) − D(h/2)|`
/// where smooth), exceeds twice that tolerance has a kink of the model (a clamp, `max` or
/// `|v|`) within about h/8 of `y`, where the central difference averages two slopes and is
/// no reference: it is skipped and counted (a kink farther out leaves `D(h/2)` within the
/// tolerance). A wrong term gives no such jump and is not skipped.
fn compare(
    label: &str,
    f: &dyn Fn(&[f64], &mut [f64]),
    jf: &dyn Fn(&[f64], &mut [f64]),
    y: &[f64],
    typ: &[f64],
    out: &mut Comparison,
) {
    let n = y.len();
    let mut jac = vec![0.0; n * n];
    jf(y, &mut jac);
    let shifted = |j: usize, h: f64| -> Vec<f64> {
        let mut yh = y.to_vec();
        yh[j] += h;
        yh
    };
    let column = |j: usize, h: f64| -> Vec<f64> {
        let (yp, ym) = (shifted(j, h), shifted(j, -h));
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        f(&yp, &mut fp);
        f(&ym, &mut fm);
        let h2 = yp[j] - ym[j];
        (0..n).map(|i| (fp[i] - fm[i]) / h2).collect()
    };
    let mut d1 = vec![0.0; n * n];
    let mut d2 = vec![0.0; n * n];
    let mut jump = vec![0.0; n * n];
    let (mut jp, mut jm) = (vec![0.0; n * n], vec![0.0; n * n]);
    for j in 0..n {
        let h = 1e-6 * typ[j];
        let (c1, c2) = (column(j, h), column(j, 0.5 * h));
        jf(&shifted(j, h), &mut jp);
        jf(&shifted(j, -h), &mut jm);
        for i in 0..n {
            d1[i * n + j] = c1[i];
            d2[i * n + j] = c2[i];
            jump[i * n + j] = (jp[i * n + j] - 2.0 * jac[i * n + j] + jm[i * n + j]).abs();
        }
    }
    for i in 0..n {
        let row: f64 = (0..n).map(|k| d2[i * n + k].abs() * typ[k]).sum();
        for j in 0..n {
            let (a, d, e) = (
                jac[i * n + j],
                d2[i * n + j],
                (d1[i * n + j] - d2[i * n + j]).abs(),
            );
            let tol = 8.0 * e + 1e-7 * row / typ[j] + 1e-7 * d.abs();
            if jump[i * n + j] > 2.0 * tol {
                out.skipped += 1;
                continue;
            }
            out.checked += 1;
            let share = (a - d).abs() / tol;
            if share > out.worst.0 {
                out.worst = (share, i, j);
            }
            assert!(
                (a - d).abs() <= tol,
                "{label}: J[{i}][{j}] analytic {a:e}, central difference {d:e} (with h: {:e}), \
                 difference {:e} > tolerance {tol:e}\ny = {y:?}",
                d1[i * n + j],
                (a - d).abs()
            );
        }
    }
}

impl Comparison {
    fn report(&self, circuit: &str) {
        eprintln!(
            "{circuit}: {} entries compared, {} skipped at kinks; largest share of the \
             tolerance used {:.3} at J[{}][{}]",
            self.checked, self.skipped, self.worst.0, self.worst.1, self.worst.2
        );
        // kinks within h = 1e-6 typ of a random state are rare: allow 1 entry in 10^4
        assert!(
            self.skipped * 10_000 <= self.checked,
            "{circuit}: {} of {} entries skipped at kinks, bound 1e-4",
            self.skipped,
            self.checked
        );
    }
}

/// A pressure drawn to straddle the thresholds of the section: near tank, in the laminar band,
/// or anywhere up to 300 bar.
fn pressure(rng: &mut Rng) -> f64 {
    if rng.chance(0.2) {
        rng.range(-1.0, 0.3) * BAR
    } else {
        rng.range(-1.0, 300.0) * BAR
    }
}

/// Section states `[p_S, w, p_C, p_LS, p_A, p_B]`, the spool and `p_RS`, drawn to visit each
/// branch of the pump, relief valve, compensator, LS line and valve.
fn section_sample(
    rng: &mut Rng,
    pump: &pump::PumpParams,
    comp: &compensator::CompensatorParams,
    ls: &circuits::LoadSenseParams,
    cov: &mut Coverage,
) -> ([f64; 6], f64, f64) {
    let s = match rng.next_u64() % 6 {
        0 => 0.0,
        1 => 1.0,
        2 => -1.0,
        _ => rng.range(-1.0, 1.0),
    };
    let relief = &pump.relief;
    let p_s = if rng.chance(0.3) {
        rng.range(
            relief.opening_pressure_pa - 5.0 * BAR,
            relief.full_opening_pressure_pa + 5.0 * BAR,
        )
    } else {
        pressure(rng)
    };
    let mut p_a = pressure(rng);
    let p_b = pressure(rng);
    let p_src = if s > 0.0 {
        p_a
    } else if s < 0.0 {
        p_b
    } else {
        0.0
    };
    let p_ls = if rng.chance(0.3) {
        rng.range(
            ls.prv.opening_pressure_pa - 2.0 * BAR,
            ls.prv.full_opening_pressure_pa + 2.0 * BAR,
        )
    } else if rng.chance(0.15) {
        // across the LS orifice's laminar band
        p_src + rng.range(-0.15, 0.15) * BAR
    } else {
        pressure(rng)
    };
    let k_c = comp.spring_stiffness_pa;
    let p_c = if rng.chance(0.6) {
        p_ls + comp.spring_preload_pa + k_c * rng.range(-1.0, 2.0)
    } else {
        pressure(rng)
    };
    if rng.chance(0.1) {
        // across the P→A path's laminar band
        p_a = p_c + rng.range(-0.15, 0.15) * BAR;
    }
    let p_rs = rng.range(0.0, 300.0) * BAR;
    // w chosen for a raw pump angle in [-0.5, 1.5]: closed, throttling and full stroke
    let r = pump.lead_time_constant_s / pump.lag_time_constant_s;
    let raw = rng.range(-0.5, 1.5);
    let w = (raw / pump.angle_gain_per_pa - r * (p_rs - p_s)) / (1.0 - r);
    let u_c = (p_ls + comp.spring_preload_pa + k_c - p_c) / k_c;
    let u_prv = (p_ls - ls.prv.opening_pressure_pa)
        / (ls.prv.full_opening_pressure_pa - ls.prv.opening_pressure_pa);
    let u_h = (p_s - relief.opening_pressure_pa)
        / (relief.full_opening_pressure_pa - relief.opening_pressure_pa);
    cov.hit("spool > 0", s > 0.0);
    cov.hit("spool < 0", s < 0.0);
    cov.hit("spool = 0", s == 0.0);
    cov.hit("pump angle 0", raw <= 0.0);
    cov.hit("pump angle inside", raw > 0.0 && raw < 1.0);
    cov.hit("pump angle 1", raw >= 1.0);
    for (name, u) in [("compensator", u_c), ("PRV", u_prv), ("relief", u_h)] {
        cov.hit(leak(format!("{name} closed")), u <= 0.0);
        cov.hit(leak(format!("{name} throttling")), u > 0.0 && u < 1.0);
        cov.hit(leak(format!("{name} open")), u >= 1.0);
    }
    cov.hit("make-up A passing", p_a < 0.0);
    cov.hit("make-up B passing", p_b < 0.0);
    cov.hit("laminar P-A", (p_c - p_a).abs() < 0.1 * BAR);
    cov.hit("laminar A-T", p_a.abs() < 0.1 * BAR);
    let p_src = if s > 0.0 {
        p_a
    } else if s < 0.0 {
        p_b
    } else {
        0.0
    };
    cov.hit("laminar LS orifice", (p_src - p_ls).abs() < 0.1 * BAR);
    ([p_s, w, p_c, p_ls, p_a, p_b], s, p_rs)
}

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

const SAMPLES: usize = 4000;

#[test]
fn feed_jacobian_matches_central_differences_on_every_branch() {
    let c = FeedCircuit::new(FeedCircuitParams::default()).unwrap();
    let p = &c.params;
    let cyl = &p.cylinder;
    let fr = &cyl.friction;
    let typ = [1e7, 1e6, 1e7, 1e7, 1e7, 1e7, 1.0, 0.1, 1e-4];
    let mut rng = Rng(tophammer::noise::SplitMix64(0x5EED_F00D));
    let mut cov = Coverage::default();
    let mut cmp = Comparison::default();
    for k in 0..SAMPLES {
        let (sec, s, p_rs) =
            section_sample(&mut rng, &p.pump, &p.compensator, &p.load_sense, &mut cov);
        let l = cyl.stroke_m;
        let (k_s, d_s) = (
            cyl.end_stop_stiffness_n_per_m,
            cyl.end_stop_damping_n_s_per_m,
        );
        let area_a = std::f64::consts::FRAC_PI_4 * cyl.bore_diameter_m.powi(2);
        let floor_x = -0.999 * cyl.dead_volume_a_m3 / area_a;
        let x = match rng.next_u64() % 8 {
            0 => rng.range(-2e-3, 0.0),
            1 => rng.range(l, l + 2e-3),
            2 => rng.range(1.2 * floor_x, 0.9 * floor_x),
            _ => rng.range(0.0, l),
        };
        let vs = fr.stribeck_velocity_m_per_s;
        let v = if x < 0.0 && x > floor_x && rng.chance(0.5) {
            // around the release of the retracted stop: k_s (−x) − d_s v = 0
            (k_s * -x / d_s) * rng.range(-1.0, 3.0)
        } else if x > l && rng.chance(0.5) {
            (k_s * (l - x) / d_s) * rng.range(-1.0, 3.0)
        } else if rng.chance(0.5) {
            rng.range(-3.0 * vs, 3.0 * vs)
        } else {
            rng.range(-0.3, 0.3)
        };
        let z = rng.range(-1.2, 1.2) * fr.static_force_n / fr.bristle_stiffness_n_per_m;
        let inp = FeedInputs {
            valve_command: s,
            requested_supply_pressure_pa: p_rs,
            external_force_n: rng.range(-2e4, 6e4),
        };
        cov.hit("friction stick (|v| < v_s/3)", v.abs() < vs / 3.0);
        cov.hit("friction slip (|v| > 3 v_s)", v.abs() > 3.0 * vs);
        cov.hit(
            "retracted stop pushing",
            x < 0.0 && k_s * -x - d_s * v > 0.0,
        );
        cov.hit(
            "retracted stop released",
            x < 0.0 && k_s * -x - d_s * v <= 0.0,
        );
        cov.hit(
            "extended stop pushing",
            x > l && k_s * (x - l) + d_s * v > 0.0,
        );
        cov.hit(
            "extended stop released",
            x > l && k_s * (x - l) + d_s * v <= 0.0,
        );
        cov.hit("volume A on its guard floor", x < floor_x);
        let y = [sec[0], sec[1], sec[2], sec[3], sec[4], sec[5], x, v, z];
        let f = |y: &[f64], dy: &mut [f64]| {
            c.model.eval(y, s, &inp, dy);
        };
        let jf = |y: &[f64], jac: &mut [f64]| c.model.jacobian(y, s, &inp, jac);
        compare(
            &format!("feed sample {k} (s = {s})"),
            &f,
            &jf,
            &y,
            &typ,
            &mut cmp,
        );
    }
    cmp.report("feed");
    cov.assert_all("feed", 20);
}

#[test]
fn rotation_jacobian_matches_central_differences_on_every_branch() {
    let c = RotationCircuit::new(RotationCircuitParams::default()).unwrap();
    let p = &c.params;
    let typ = [1e7, 1e6, 1e7, 1e7, 1e7, 1e7, 1.0, 10.0];
    let mut rng = Rng(tophammer::noise::SplitMix64(0x0B0E_5EED));
    let mut cov = Coverage::default();
    let mut cmp = Comparison::default();
    for k in 0..SAMPLES {
        let (sec, s, p_rs) =
            section_sample(&mut rng, &p.pump, &p.compensator, &p.load_sense, &mut cov);
        let y = [
            sec[0],
            sec[1],
            sec[2],
            sec[3],
            sec[4],
            sec[5],
            rng.range(-10.0, 10.0),
            rng.range(-30.0, 30.0),
        ];
        let inp = RotationInputs {
            valve_command: s,
            requested_supply_pressure_pa: p_rs,
            load_torque_nm: rng.range(-500.0, 1500.0),
        };
        let f = |y: &[f64], dy: &mut [f64]| {
            c.model.eval(y, s, &inp, dy);
        };
        let jf = |y: &[f64], jac: &mut [f64]| c.model.jacobian(y, s, &inp, jac);
        compare(
            &format!("rotation sample {k} (s = {s})"),
            &f,
            &jf,
            &y,
            &typ,
            &mut cmp,
        );
    }
    cmp.report("rotation");
    cov.assert_all("rotation", 20);
}
