//! Natural frequencies of the FE drill string against closed forms and an exact frequency
//! equation (issue 2, "Must show").

use tophammer::drill_string::{
    AssembledString, BoundaryParams, DrillStringParams, Family, RayleighParams, SegmentParams,
    StringModes,
};

/// A uniform rod: the bit made identical to the rod, so the string is one 3.25 m steel bar.
fn uniform(n_rod: usize, n_bit: usize, k_end: f64) -> DrillStringParams {
    let rod = SegmentParams::paper_rod();
    let mut rod = SegmentParams {
        n_elements: n_rod,
        ..rod
    };
    rod.area_moment_m4 = None;
    let bit = SegmentParams {
        length_m: 0.15,
        n_elements: n_bit,
        ..rod.clone()
    };
    DrillStringParams {
        rod,
        bit,
        boundary: BoundaryParams {
            k_axial_n_per_m: k_end,
            d_axial_n_s_per_m: 0.0,
            ..Default::default()
        },
        rayleigh: RayleighParams {
            alpha_per_s: 0.0,
            beta_s: 0.0,
        },
        static_axial_force_n: 0.0,
        ..Default::default()
    }
}

fn axial_frequencies(p: &DrillStringParams) -> Vec<f64> {
    let s = AssembledString::new(p).unwrap();
    let m = StringModes::new(&s).unwrap();
    let fm = m.family(Family::Axial);
    (0..fm.omega2.len()).map(|i| fm.frequency_hz(i)).collect()
}

/// Clamping by a spring of 1e16 N/m: the clamp's compliance shifts the frequencies by about
/// EA/(k L) = 1e-8 relative, far below the discretisation error being tested.
const CLAMP: f64 = 1e16;

#[test]
fn fixed_free_rod_axial_frequencies_within_half_percent_at_default_mesh() {
    // Free at the drill end, clamped at the bit end: f_n = (2n - 1) c / (4 L).
    // Default mesh: 90 rod + 4 bit elements (h = 3.44 and 3.75 cm). Linear elements with
    // consistent mass overestimate f_n by about (k h)^2 / 24, 0.43 % at mode 10: hence 0.5 %.
    let p = uniform(90, 4, CLAMP);
    let c = p.rod.wave_speed();
    let l = p.total_length();
    let f = axial_frequencies(&p);
    for n in 1..=10 {
        let exact = (2 * n - 1) as f64 * c / (4.0 * l);
        let err = (f[n - 1] - exact) / exact;
        assert!(
            err.abs() < 5e-3,
            "mode {n}: FE {:.2} Hz, exact {exact:.2} Hz, error {:.3} % (tolerance 0.5 %)",
            f[n - 1],
            err * 100.0
        );
        assert!(err > 0.0, "consistent mass must overestimate mode {n}");
    }
}

#[test]
fn axial_frequencies_converge_at_second_order() {
    // Doubling the elements must divide the error of mode 5 by about 4 (O(h^2)); the band
    // [3.6, 4.4] allows the higher-order terms at these meshes.
    let mut errs = Vec::new();
    for scale in [1, 2, 4] {
        // h = 10 cm (rod) and 5 cm (bit) at scale 1, halved at each refinement.
        let p = uniform(31 * scale, 3 * scale, CLAMP);
        let c = p.rod.wave_speed();
        let l = p.total_length();
        let f = axial_frequencies(&p);
        let exact = 9.0 * c / (4.0 * l);
        errs.push((f[4] - exact) / exact);
    }
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (3.6..=4.4).contains(&ratio),
            "error ratio {ratio:.3} on doubling the mesh (errors {errs:?}), expected about 4"
        );
    }
}

/// Exact axial frequencies of the continuous two-segment rod, free at the drill end, with a
/// spring `k` to ground at the bit end, by transfer matrices of `(u, N = EA u')`:
/// `u(x) = u0 cos(b x) + N0 sin(b x) / (EA b)`, `N(x) = -EA b u0 sin(b x) + N0 cos(b x)`,
/// `b = w / c`; start with `(1, 0)` (free end) and find the roots of `N(L) + k u(L) = 0`.
fn exact_two_segment(p: &DrillStringParams, k: f64, n_roots: usize) -> Vec<f64> {
    let char_fn = |w: f64| {
        let (mut u, mut n) = (1.0f64, 0.0f64);
        for seg in [&p.rod, &p.bit] {
            let ea = seg.youngs_modulus_pa * seg.area_m2;
            let b = w / seg.wave_speed();
            let (s, c) = (b * seg.length_m).sin_cos();
            let (u1, n1) = (u * c + n * s / (ea * b), -ea * b * u * s + n * c);
            u = u1;
            n = n1;
        }
        n + k * u
    };
    let mut roots = Vec::new();
    let dw = 2.0 * std::f64::consts::PI * 5.0; // 5 Hz scan: roots are ~800 Hz apart
    let mut w0 = dw;
    let mut f0 = char_fn(w0);
    while roots.len() < n_roots {
        let w1 = w0 + dw;
        let f1 = char_fn(w1);
        if f0 * f1 < 0.0 {
            let (mut a, mut b, mut fa) = (w0, w1, f0);
            for _ in 0..100 {
                let m = 0.5 * (a + b);
                let fm = char_fn(m);
                if fa * fm <= 0.0 {
                    b = m;
                } else {
                    a = m;
                    fa = fm;
                }
            }
            roots.push(0.5 * (a + b) / (2.0 * std::f64::consts::PI));
        }
        w0 = w1;
        f0 = f1;
    }
    roots
}

#[test]
fn rod_plus_bit_with_spring_end_matches_the_exact_frequency_equation() {
    // The paper's string (Table I: 17 cm^2 rod, 42 cm^2 bit, k = 300 MN/m), undamped. The FE
    // frequencies carry the O(h^2) error of the fixed-free test (< 0.5 % to mode 10); the
    // root finder is exact to 1e-12.
    let p = DrillStringParams {
        rayleigh: RayleighParams {
            alpha_per_s: 0.0,
            beta_s: 0.0,
        },
        static_axial_force_n: 0.0,
        ..Default::default()
    };
    let k = p.boundary.k_axial_n_per_m;
    let fe = axial_frequencies(&p);
    let exact = exact_two_segment(&p, k, 10);
    for (n, (a, b)) in fe.iter().zip(&exact).enumerate() {
        let err = (a - b) / b;
        assert!(
            err.abs() < 5e-3,
            "mode {}: FE {a:.2} Hz, exact {b:.2} Hz, error {:.3} % (tolerance 0.5 %)",
            n + 1,
            err * 100.0
        );
    }
}

#[test]
fn torsion_frequencies_fixed_free_shaft() {
    // Roll is fixed at the drill end; with a free bit end (k_R = 0) and a uniform shaft,
    // f_n = (2n - 1) c_t / (4 L), c_t = sqrt(G / rho): checks GJ/L (eq. 14 erratum) and the
    // rho J mass terms of eq. 18. Same O(h^2) error budget as the axial test: 0.5 %.
    let mut p = uniform(90, 4, 0.0);
    p.boundary.k_roll_n_m_per_rad = 0.0;
    let s = AssembledString::new(&p).unwrap();
    let m = StringModes::new(&s).unwrap();
    let fm = m.family(Family::Roll);
    let ct = (p.rod.shear_modulus_pa / p.rod.density_kg_per_m3).sqrt();
    let l = p.total_length();
    for n in 1..=10 {
        let exact = (2 * n - 1) as f64 * ct / (4.0 * l);
        let got = fm.frequency_hz(n - 1);
        let err = (got - exact) / exact;
        assert!(
            err.abs() < 5e-3,
            "roll mode {n}: FE {got:.2} Hz, exact {exact:.2} Hz, error {:.3} %",
            err * 100.0
        );
    }
}

#[test]
fn lowest_selection_counts_modes_by_frequency() {
    // "Lowest 50 overall" must take exactly the 50 lowest frequencies of the merged list.
    let p = DrillStringParams::default();
    let s = AssembledString::new(&p).unwrap();
    let m = StringModes::new(&s).unwrap();
    let mut mp = p.modes;
    mp.selection = tophammer::drill_string::ModeSelection::Lowest;
    mp.count = 50;
    let counts = m.kept_counts(&mp).unwrap();
    assert_eq!(counts.iter().sum::<usize>(), 50);
    let sorted = m.all_sorted();
    let f50 = sorted[49].frequency_hz;
    for f in Family::ALL {
        let fm = m.family(f);
        let below = (0..fm.omega2.len())
            .filter(|&i| fm.frequency_hz(i) <= f50)
            .count();
        assert_eq!(below, counts[f.index()], "family {}", f.name());
    }
    mp.count = 10_000;
    assert!(
        m.kept_counts(&mp).is_err(),
        "more modes than DOF must be refused"
    );
}
