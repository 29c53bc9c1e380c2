//! The indentation law at the bit end (`rock.bit_contact = "indentation"`, `rock/indentation.rs`)
//! against Lundberg's closed forms for a rectangular pulse of force `F_i` and length `T` in a
//! rod of impedance `Z` onto a rigid bit on rock loaded with `k_l` and unloaded with `k_u`
//! (`docs/model/rock.md`, "Energy transfer of a rectangular pulse"):
//!
//! ```text
//! loading  (0 <= t <= T):  f = 2 F_i (1 − e^(−k_l t / Z)),   u = f / k_l
//! unloading (t > T):       f = f_max e^(−k_u (t − T) / Z),   u = u_p + f / k_u
//! u_p = u_max (1 − k_l / k_u),   W_rock = η E_i,   E_i = F_i^2 T / Z,
//! η = 2 (1 − e^(−x))^2 / x · (1 − k_l / k_u),   x = k_l T / Z
//! ```
//!
//! The "rigid bit" is the end of a uniform rod (the bit of the rod's section), without damping,
//! every axial mode kept: the FE end node's mass (0.11 kg, `m / Z` = 1.6 us) and the mesh's
//! dispersion at the sharp front are the only departures from the closed forms.

#[path = "wave_support.rs"]
mod support;

use support::uniform_rod;
use tophammer::drill_string::{DrillStringModel, StringInputs};
use tophammer::rock::{BitContact, BitEnd, BitState, IndentationParams, RockContact};

/// A blow's history at the bit: time, penetration, contact force; the rock work (trapezoid
/// of `f_c v_b`) and the law's memory at the end.
struct Blow {
    t: Vec<f64>,
    u: Vec<f64>,
    f: Vec<f64>,
    /// The law's hole bottom after each step.
    h: Vec<f64>,
    work_j: f64,
    bit: BitState<tophammer::rock::Crater>,
}

/// `n` steps of `model` with the compressive drill-end force `pulse(t)` \[N\] from rest, the
/// bit end under the indentation law `p`.
fn blow(
    model: &DrillStringModel,
    p: IndentationParams,
    pulse: impl Fn(f64) -> f64,
    n: usize,
) -> Blow {
    let s = &model.reduced;
    let i_u = s.output_index("string.bit.displacement").unwrap();
    let i_v = s.output_index("string.bit.velocity").unwrap();
    let b = s.boundary();
    let kd = (b.k_axial_n_per_m, b.d_axial_n_s_per_m);
    let law = RockContact {
        kind: BitContact::Indentation,
        indentation: p,
    };
    let bit = BitEnd::new(law, s);
    let mut bs = BitState::default();
    let mut inp = StringInputs::default();
    let mut st = s.zero_state();
    let mut r = Blow {
        t: Vec::with_capacity(n),
        u: Vec::with_capacity(n),
        f: Vec::with_capacity(n),
        h: Vec::with_capacity(n),
        work_j: 0.0,
        bit: bs,
    };
    let dt = s.dt();
    let mut p_last = 0.0;
    for k in 0..n {
        let tm = (k as f64 + 0.5) * dt;
        inp.drill_axial_force_n = pulse(tm);
        inp.bit_axial_force_n = bit.input(&bs, kd);
        s.step(&mut st, &inp);
        let uv = (s.output(&st, &inp, i_u), s.output(&st, &inp, i_v));
        let (cf, _) = bit.after_step(s, &mut st, &mut inp, &mut bs, kd, uv);
        let p = cf.rock_force_n * bs.v;
        r.work_j += 0.5 * (p + p_last) * dt;
        p_last = p;
        r.t.push((k + 1) as f64 * dt);
        r.u.push(bs.u);
        r.f.push(cf.rock_force_n);
        r.h.push(bs.memory.bottom_m);
    }
    r.bit = bs;
    r
}

/// The rod's impedance `Z = E A / c` \[N s/m\] and the pulse's arrival at the bit \[s\].
fn impedance_and_arrival(model: &DrillStringModel) -> (f64, f64) {
    let rod = &model.params.rod;
    let c = rod.wave_speed();
    (
        rod.youngs_modulus_pa * rod.area_m2 / c,
        model.params.total_length() / c,
    )
}

/// The rigid-bit theory for any incident force `f_in(τ)` (τ from the arrival at the bit), an
/// independent method: `Z dz/dτ = 2 f_in(τ) − f(z)` with the bilinear law (loading `k_l z`
/// while `z` grows past its deepest point, unloading `k_u (z − z_p)`), integrated by RK4 at
/// `h` = 10 ns to `tau_end` (the law `p`'s force: its loading and unloading lines, or its
/// power law). Returns the force at each multiple of `dt_out` and the rock
/// work `∫ f dz`.
fn rigid_bit(
    f_in: impl Fn(f64) -> f64,
    (p, z): (&IndentationParams, f64),
    tau_end: f64,
    dt_out: f64,
) -> (Vec<f64>, f64) {
    let h = 1e-8;
    let (mut y, mut y_max, mut work, mut t) = (0.0f64, 0.0f64, 0.0, 0.0);
    // the law's force of the blow's loop, the crater kept open (no new bottom within a blow)
    let force = |y: f64, y_max: f64| {
        let m = tophammer::rock::Crater {
            deepest_m: y_max,
            ..Default::default()
        };
        p.force(&m, (y, 0.0)).0
    };
    let per_out = (dt_out / h).round() as usize;
    let mut out = Vec::new();
    let n = (tau_end / h).round() as usize;
    for i in 0..n {
        if i % per_out == 0 {
            out.push(force(y, y_max));
        }
        let rate = |t: f64, y: f64| (2.0 * f_in(t) - force(y, y_max.max(y))) / z;
        let k1 = rate(t, y);
        let k2 = rate(t + h / 2.0, y + h / 2.0 * k1);
        let k3 = rate(t + h / 2.0, y + h / 2.0 * k2);
        let k4 = rate(t + h, y + h * k3);
        let y1 = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        work += 0.5 * (force(y, y_max) + force(y1, y_max.max(y1))) * (y1 - y);
        y_max = y_max.max(y1);
        y = y1;
        t += h;
    }
    (out, work)
}

/// A trapezoidal pulse of `f_i` \[N\]: `rise` \[s\] up, flat to `t_p − rise`, `rise` down
/// (the FE mesh resolves a 10 us front; a sharp one rings and leaves spurious micro-craters).
fn smooth_pulse(f_i: f64, t_p: f64, rise: f64) -> impl Fn(f64) -> f64 {
    move |t: f64| {
        if t <= 0.0 || t >= t_p {
            0.0
        } else {
            f_i * (t / rise).min(1.0).min((t_p - t) / rise)
        }
    }
}

fn law(k_l: f64, ratio: f64) -> IndentationParams {
    IndentationParams {
        loading_stiffness_n_per_m: k_l,
        unloading_stiffness_n_per_m: ratio * k_l,
        ..Default::default()
    }
}

/// The rock's work under the law `p` from its memory: the completed craters' loop work and
/// that of the blow under way.
fn loop_work(p: &IndentationParams, m: &tophammer::rock::Crater) -> f64 {
    m.crater_work_j + p.loop_work_j(m)
}

#[test]
fn the_rigid_bit_theory_gives_lundbergs_closed_form_for_a_rectangular_pulse() {
    // The independent integration (RK4 at 10 ns) of the rigid-bit equation for a rectangular
    // pulse against the closed forms: f_max = 2 F_i (1 - e^-x) and eta = 2 (1 - e^-x)^2 / x
    // (1 - k_l/k_u), at x = 0.5, 1.2564 and 3 with k_u = 4 k_l. Tolerance 1e-4 relative: the
    // integration's error (RK4 on a kinked right-hand side, the kinks at T and at the turn).
    let (z, t_p, f_i) = (69.0e3, 200e-6, 150e3);
    let e_i = f_i * f_i * t_p / z;
    for x in [0.5, 1.2564, 3.0] {
        let k_l = x * z / t_p;
        let rect = |t: f64| if t < t_p { f_i } else { 0.0 };
        let (f, w) = rigid_bit(rect, (&law(k_l, 4.0), z), t_p + 600e-6, 1e-6);
        let f_max = f.iter().cloned().fold(0.0, f64::max);
        let want_f = 2.0 * f_i * (1.0 - (-x).exp());
        let eta = 2.0 * (1.0 - (-x).exp()).powi(2) / x * 0.75;
        assert!(
            (f_max / want_f - 1.0).abs() < 1e-4 && (w / e_i / eta - 1.0).abs() < 1e-4,
            "x = {x}: f_max {f_max:.6e} N against {want_f:.6e} N, eta {:.6} against {eta:.6} \
             (tolerance 1e-4)",
            w / e_i
        );
    }
}

#[test]
fn a_single_blow_follows_the_bilinear_loop_of_the_rigid_bit_theory() {
    // F_i = 200 kN, 200 us (10 us fronts) into the 17 cm^2 rod (Z = 69.0 kN s/m), k_l =
    // 1 GN/m (x = 2.90), k_u = 3 k_l. The FE bit end against the rigid-bit theory of the same
    // pulse: peak force and deepest indentation within 2 %, the permanent indentation within
    // 2 % (measured 1.5 %, 1.5 %, 1.6 %: the FE end node's mass, m / Z = 1.6 us, and the
    // mesh's dispersion on a 10 us front), the force history within 7 % of the peak away
    // from the pulse's corners (the end node rings on the 1 GN/m contact); every point of the loop on its loading or
    // unloading line within 1 % of the peak (the law itself; the tolerance is the step's
    // sampling of the turn).
    let model = uniform_rod(300e6, 4.63e6);
    let (z, t_a) = impedance_and_arrival(&model);
    let (f_i, t_p, k_l, ratio) = (200e3, 200e-6, 1e9, 3.0);
    let dt = model.reduced.dt();
    let n = ((t_a + t_p + 600e-6) / dt) as usize;
    let pulse = smooth_pulse(f_i, t_p, 10e-6);
    let b = blow(&model, law(k_l, ratio), &pulse, n);
    let (f_ref, _) = rigid_bit(&pulse, (&law(k_l, ratio), z), t_p + 600e-6, dt);
    let f_max = f_ref.iter().cloned().fold(0.0, f64::max);
    let u_max = f_max / k_l;
    let u_p = u_max * (1.0 - 1.0 / ratio);
    let peak = b.f.iter().cloned().fold(0.0, f64::max);
    // the deepest point, from the bottom the blow started on (the end node's ringing on the
    // contact before the main loading can leave small craters: the bottom moves)
    let i_max = (0..b.u.len()).fold(0, |m, i| if b.u[i] > b.u[m] { i } else { m });
    let h0 = b.h[i_max];
    let deepest = b.u[i_max] - h0;
    let m = &b.bit.memory;
    // the crater completed (the bit left z_p: the law's bottom moved there) or is still open
    let permanent = if m.bottom_m > h0 {
        m.bottom_m - h0
    } else {
        (m.deepest_m - m.bottom_m) * (1.0 - 1.0 / ratio)
    };
    eprintln!(
        "peak {peak:.5e} N (theory {f_max:.5e}), deepest {deepest:.5e} m (theory {u_max:.5e}), \
         permanent {permanent:.5e} m (theory {u_p:.5e}), bottom before the blow {h0:.3e} m, \
         craters {}",
        m.craters
    );
    let close = |what: &str, got: f64, want: f64, tol: f64| {
        assert!(
            (got - want).abs() <= tol * want.abs(),
            "{what}: measured {got:.5e}, expected {want:.5e}, tolerance {tol}"
        );
    };
    close("peak contact force [N]", peak, f_max, 0.02);
    close("deepest indentation [m]", deepest, u_max, 0.02);
    close("permanent indentation [m]", permanent, u_p, 0.02);
    for (i, &t) in b.t.iter().enumerate() {
        let k = ((t - t_a) / dt).round();
        // away from the pulse's corners (0, 10, 190, 200 us), where a front's arrival, spread
        // by the mesh's dispersion, meets a turn of the force
        let corner = [0.0, 10e-6, 190e-6, 200e-6]
            .iter()
            .any(|&c| (t - t_a - c).abs() < 15e-6);
        if corner || k < 0.0 || k as usize >= f_ref.len() {
            continue;
        }
        let want = f_ref[k as usize];
        assert!(
            (b.f[i] - want).abs() <= 0.07 * f_max,
            "contact force {:.1} us after arrival: measured {:.4e} N, rigid-bit theory \
             {want:.4e} N, tolerance 7 % of the peak {f_max:.4e} N",
            (t - t_a) * 1e6,
            b.f[i]
        );
    }
    // every point on the loop: loading f = k_l u up to the deepest point, then unloading
    let u_p_law = h0 + deepest * (1.0 - 1.0 / ratio);
    let i_start = (0..i_max)
        .rev()
        .find(|&i| b.h[i] != h0)
        .map_or(0, |i| i + 1);
    for i in i_start..b.t.len().min(i_max + 400) {
        let on_line = if i <= i_max {
            k_l * (b.u[i] - h0).max(0.0)
        } else {
            (ratio * k_l * (b.u[i] - u_p_law)).max(0.0)
        };
        assert!(
            (b.f[i] - on_line).abs() <= 0.01 * f_max,
            "loop point {i}: u = {:.4e} m, f = {:.4e} N, the law's line gives {on_line:.4e} N \
             (tolerance 1 % of the peak)",
            b.u[i],
            b.f[i]
        );
    }
}

#[test]
fn rock_work_of_a_pulse_is_the_rigid_bit_efficiency_and_peaks_at_lundbergs_optimum() {
    // The FE bit end's rock work for a 200 us pulse (10 us fronts) against the rigid-bit
    // theory of the same pulse, at x = k_l T / Z = 0.5, 1.2564 (Lundberg's optimum for a
    // rectangle) and 3, k_u = 4 k_l: the trapezoid of f_c v_b and the law's loop work within
    // 7 % of the theory's (measured -2.1 %, -0.6 %, +5.1 %: the FE end node's mass ringing on
    // the contact, growing with k_l, and the front's dispersion), and within 2.5 % of each
    // other (measured 0.9 %, 1.1 %, 1.6 %) (the implicit step's order-dt work at the turns; the elastic part has returned
    // by 600 us after the pulse). The efficiency W / E_i is highest at x* = 1.2564, as the closed form
    // says.
    let model = uniform_rod(300e6, 4.63e6);
    let (z, t_a) = impedance_and_arrival(&model);
    let (f_i, t_p, ratio) = (150e3, 200e-6, 4.0);
    let dt = model.reduced.dt();
    let pulse = smooth_pulse(f_i, t_p, 10e-6);
    let e_i = (0..(t_p / 1e-7) as usize)
        .map(|k| pulse((k as f64 + 0.5) * 1e-7).powi(2) * 1e-7 / z)
        .sum::<f64>();
    let n = ((t_a + t_p + 600e-6) / dt) as usize;
    let mut etas = Vec::new();
    for x in [0.5, 1.2564, 3.0] {
        let k_l = x * z / t_p;
        let p = law(k_l, ratio);
        let b = blow(&model, p, &pulse, n);
        let (_, w_ref) = rigid_bit(&pulse, (&law(k_l, ratio), z), t_p + 600e-6, dt);
        let loop_j = loop_work(&p, &b.bit.memory);
        eprintln!(
            "x = {x}: trapezoid {:.4} E_i, loop {:.4} E_i, rigid-bit theory {:.4} E_i, craters {}",
            b.work_j / e_i,
            loop_j / e_i,
            w_ref / e_i,
            b.bit.memory.craters
        );
        for (what, w) in [
            ("trapezoid of f_c v_b", b.work_j),
            ("law's loop work", loop_j),
        ] {
            assert!(
                (w - w_ref).abs() <= 0.07 * w_ref,
                "x = {x}: rock work ({what}) {w:.4} J, rigid-bit theory {w_ref:.4} J, \
                 tolerance 7 %"
            );
        }
        assert!(
            (b.work_j - loop_j).abs() <= 0.025 * loop_j,
            "x = {x}: trapezoid {:.5} J against loop work {loop_j:.5} J, tolerance 2.5 %",
            b.work_j
        );
        etas.push(b.work_j / e_i);
    }
    assert!(
        etas[1] > etas[0] && etas[1] > etas[2],
        "the efficiency peaks at x* = 1.2564: measured {etas:?} at x = 0.5, 1.2564, 3"
    );
}

#[test]
fn a_single_blow_on_a_power_law_follows_the_rigid_bit_theory_of_the_same_law() {
    // The pulse of the bilinear test above on loading_exponent 1.5 (delta_r = 0.1 mm, k_l the
    // secant there, k_u = 3 GN/m): the FE bit end, stepped with the power law's tangent at the
    // deepest point, against the rigid-bit ODE integrated with the law itself (RK4, 10 ns).
    // The permanent indentation within 3 % (measured 1.7 %; the bilinear case's 2 % for the
    // end node's mass and the mesh's dispersion, plus the tangent's first-order error); the
    // peak force within 7 % (measured 5.8 % high: the bilinear test's bound for the end node
    // ringing on the contact, here up to 3 GN/m stiff at the peak; the cause of the excess
    // is not isolated from the tangent's error: a convergence in dt is not done).
    let model = uniform_rod(300e6, 4.63e6);
    let (z, t_a) = impedance_and_arrival(&model);
    let (f_i, t_p) = (200e3, 200e-6);
    let p = IndentationParams {
        loading_exponent: 1.5,
        ..law(1e9, 3.0)
    };
    let dt = model.reduced.dt();
    let n = ((t_a + t_p + 600e-6) / dt) as usize;
    let pulse = smooth_pulse(f_i, t_p, 10e-6);
    let b = blow(&model, p, &pulse, n);
    let (f_ref, _) = rigid_bit(&pulse, (&p, z), t_p + 600e-6, dt);
    let f_max = f_ref.iter().cloned().fold(0.0, f64::max);
    // the theory's permanent indentation from its peak, by the law's unloading line
    let deepest_ref = 1e-4 * (f_max / (1e9 * 1e-4)).powf(1.0 / 1.5);
    let m_ref = tophammer::rock::Crater {
        deepest_m: deepest_ref,
        ..Default::default()
    };
    let u_p = p.permanent_bottom_m(&m_ref);
    let peak = b.f.iter().cloned().fold(0.0, f64::max);
    let m = &b.bit.memory;
    let i_max = (0..b.u.len()).fold(0, |k, i| if b.u[i] > b.u[k] { i } else { k });
    let h0 = b.h[i_max];
    let permanent = if m.bottom_m > h0 {
        m.bottom_m - h0
    } else {
        p.permanent_bottom_m(m) - m.bottom_m
    };
    eprintln!(
        "peak {peak:.5e} N (theory {f_max:.5e}), permanent {permanent:.5e} m (theory {u_p:.5e})"
    );
    for (what, got, want, tol) in [
        ("peak contact force [N]", peak, f_max, 0.07),
        ("permanent indentation [m]", permanent, u_p, 0.03),
    ] {
        assert!(
            (got - want).abs() <= tol * want,
            "{what}: measured {got:.5e}, expected the rigid-bit theory's {want:.5e}, tol {tol}"
        );
    }
}
