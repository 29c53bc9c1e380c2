//! The lateral family as an Euler-Bernoulli beam (issue 23): natural frequencies against the
//! closed forms of a uniform beam and their convergence order, the feed force's geometric
//! stiffness and the buckling load, a mid-span impulse against the analytic modal series, and
//! mesh independence of the paper string's lateral response.

use std::f64::consts::PI;

use tophammer::drill_string::{
    AssembledString, DrillEndSupport, DrillStringModel, DrillStringParams, Family, LateralElement,
    OutputDef, SegmentParams, StringInputs, StringModes,
};
use tophammer::error::ModelError;

/// A bit lateral spring so stiff that the bit end is pinned: its compliance changes the
/// frequencies of the first five modes by less than 1e-4 relative (the beam's end stiffness
/// for mode 5 is about `EI (beta L)^3 / L^3 = 2e7 N/m`).
const PIN_N_PER_M: f64 = 1e12;

/// A uniform beam of the rod's section, `rod_m` + `bit_m` long in `n_rod` + `n_bit` elements
/// (the bit segment has the rod's section), no static force, the given supports.
fn uniform_beam(
    (rod_m, n_rod): (f64, usize),
    (bit_m, n_bit): (f64, usize),
    drill_end: DrillEndSupport,
    k_bit_n_per_m: f64,
) -> DrillStringParams {
    let mut p = DrillStringParams::default();
    p.rod.length_m = rod_m;
    p.rod.n_elements = n_rod;
    p.bit = SegmentParams {
        length_m: bit_m,
        n_elements: n_bit,
        ..p.rod.clone()
    };
    p.boundary.k_lateral_n_per_m = k_bit_n_per_m;
    p.lateral.drill_end = drill_end;
    p.static_axial_force_n = 0.0;
    p
}

/// The paper's lengths and mesh (3.1 m in 90 + 0.15 m in 4 elements), uniform section.
fn paper_length_beam(drill_end: DrillEndSupport, k_bit_n_per_m: f64) -> DrillStringParams {
    uniform_beam((3.1, 90), (0.15, 4), drill_end, k_bit_n_per_m)
}

/// `EI` \[N m^2\], `rho A` \[kg/m\] and `L` \[m\] of a uniform beam.
fn section(p: &DrillStringParams) -> (f64, f64, f64) {
    let r = &p.rod;
    (
        r.youngs_modulus_pa * r.area_moment(),
        r.density_kg_per_m3 * r.area_m2,
        p.total_length(),
    )
}

/// Closed-form frequency \[Hz\] of a uniform beam mode of wavenumber `beta_l = beta L`.
fn beam_frequency(p: &DrillStringParams, beta_l: f64) -> f64 {
    let (ei, rho_a, l) = section(p);
    beta_l * beta_l / (l * l) * (ei / rho_a).sqrt() / (2.0 * PI)
}

/// The lateral frequencies \[Hz\] of a model's string, ascending.
fn lateral_frequencies(p: &DrillStringParams) -> Vec<f64> {
    let s = AssembledString::new(p).expect("the beam assembles");
    let modes = StringModes::new(&s).expect("the modes solve");
    let lat = modes.family(Family::Lateral);
    (0..lat.omega2.len()).map(|i| lat.frequency_hz(i)).collect()
}

/// `beta_n L` of the first five modes of each support case (roots of the frequency
/// equations: `cos cosh = -1` clamped-free, `n pi` pinned-pinned, `tan = tanh`
/// clamped-pinned).
const CASES: [(&str, DrillEndSupport, f64, [f64; 5]); 3] = [
    (
        "clamped-free",
        DrillEndSupport::Clamped,
        0.0,
        [
            1.875_104_068_711_961,
            4.694_091_132_974_175,
            7.854_757_438_237_613,
            10.995_540_734_875_47,
            14.137_168_391_046_47,
        ],
    ),
    (
        "pinned-pinned",
        DrillEndSupport::Pinned,
        PIN_N_PER_M,
        [PI, 2.0 * PI, 3.0 * PI, 4.0 * PI, 5.0 * PI],
    ),
    (
        "clamped-pinned",
        DrillEndSupport::Clamped,
        PIN_N_PER_M,
        [
            3.926_602_312_047_919,
            7.068_582_745_628_732,
            10.210_176_122_813_03,
            13.351_768_777_756_62,
            16.493_361_431_346_41,
        ],
    ),
];

#[test]
fn uniform_beam_frequencies_match_the_closed_forms_within_half_a_percent() {
    // Issue 23: the first five modes within 0.5 % at the default mesh (94 elements). The
    // Hermite element's error is about (beta h)^4 / 1440, below 1e-5 here, so 0.5 % leaves room
    // only for a wrong element or wrong boundary conditions.
    for (name, support, k_bit, roots) in CASES {
        let p = paper_length_beam(support, k_bit);
        let f = lateral_frequencies(&p);
        for (n, &root) in roots.iter().enumerate() {
            let expected = beam_frequency(&p, root);
            let rel = (f[n] - expected).abs() / expected;
            assert!(
                rel <= 5e-3,
                "{name} mode {}: frequency {:.4} Hz, expected {expected:.4} Hz, error {rel:.2e}, \
                 tolerance 5e-3",
                n + 1,
                f[n]
            );
        }
    }
}

#[test]
fn beam_frequency_error_converges_at_the_fourth_order() {
    // Hermite cubics with the consistent mass: the frequency error is O(h^4) (eigenvalue error
    // O(h^(2(p+1-m))) with p = 3, m = 2). Halving every element (24+2, 48+4, 96+8) must divide
    // the change of the third frequency by about 16: the observed order
    // log2((f_h - f_h/2) / (f_h/2 - f_h/4)) lies in [3.7, 4.3]. Measured from the differences
    // (Richardson), so the finite pin spring, part of the discrete and the continuous problem
    // alike, does not enter; the smallest difference (1e-6 relative) is far above the
    // eigensolver's accuracy (1e-8).
    for (name, support, k_bit, _) in CASES {
        let f: Vec<f64> = [2, 4, 8]
            .into_iter()
            .map(|s| {
                lateral_frequencies(&uniform_beam((3.1, 12 * s), (0.15, s), support, k_bit))[2]
            })
            .collect();
        let (d1, d2) = (f[0] - f[1], f[1] - f[2]);
        let order = (d1 / d2).log2();
        assert!(
            (3.7..=4.3).contains(&order),
            "{name} mode 3: observed order {order:.3} (frequencies {f:?} Hz), expected 4 within \
             0.3"
        );
    }
}

/// `pi^2 EI / L^2` \[N\].
fn euler_load(p: &DrillStringParams) -> f64 {
    let (ei, _, l) = section(p);
    PI * PI * ei / (l * l)
}

#[test]
fn compression_lowers_the_first_frequency_as_one_minus_p_over_p_cr() {
    // Pinned-pinned: the mode shape sin(pi x/L) does not change with the axial force, so
    // f(P)^2 = f(0)^2 (1 - P/P_cr) exactly for the continuous beam. The FE value follows to
    // the element's error (1e-5); 0.5 % of (1 - P/P_cr) is the tolerance.
    let base = paper_length_beam(DrillEndSupport::Pinned, PIN_N_PER_M);
    let p_cr = euler_load(&base);
    let f0 = lateral_frequencies(&base)[0];
    for ratio in [0.25, 0.5, 0.9] {
        let mut p = base.clone();
        p.static_axial_force_n = -ratio * p_cr;
        let f = lateral_frequencies(&p)[0];
        let measured = (f / f0).powi(2);
        let expected = 1.0 - ratio;
        assert!(
            (measured - expected).abs() <= 5e-3 * expected,
            "P/P_cr = {ratio}: (f/f0)^2 = {measured:.6}, expected {expected:.6}, tolerance 0.5 %"
        );
    }
}

#[test]
fn the_buckling_load_is_where_the_first_eigenvalue_reaches_zero() {
    // P_cr = pi^2 EI/L^2 (pinned-pinned) and (4.4934/L)^2 EI (clamped-pinned, tan(bL) = bL)
    // within 0.5 %: (a) from the assembly's buckling eigenproblem, (b) pinned-pinned, where
    // w^2 falls linearly in P, from the zero of the line through w^2 at 0.3 and 0.6 P_cr.
    let pinned = paper_length_beam(DrillEndSupport::Pinned, PIN_N_PER_M);
    let clamped = paper_length_beam(DrillEndSupport::Clamped, PIN_N_PER_M);
    let cp_root: f64 = 4.493_409_457_909_064;
    let clamped_pinned = cp_root * cp_root / (PI * PI) * euler_load(&clamped);
    for (name, p, expected) in [
        ("pinned-pinned", &pinned, euler_load(&pinned)),
        ("clamped-pinned", &clamped, clamped_pinned),
    ] {
        let s = AssembledString::new(p).unwrap();
        let p_cr = s
            .buckling_load_n
            .expect("a supported beam has a buckling load");
        assert!(
            (p_cr - expected).abs() <= 5e-3 * expected,
            "{name}: buckling load {p_cr:.6e} N, expected {expected:.6e} N, tolerance 0.5 %"
        );
    }
    let p_euler = euler_load(&pinned);
    let w2 = |ratio: f64| {
        let mut p = pinned.clone();
        p.static_axial_force_n = -ratio * p_euler;
        lateral_frequencies(&p)[0].powi(2)
    };
    let (p1, p2) = (0.3 * p_euler, 0.6 * p_euler);
    let (y1, y2) = (w2(0.3), w2(0.6));
    let zero = p1 - y1 * (p2 - p1) / (y2 - y1);
    assert!(
        (zero - p_euler).abs() <= 5e-3 * p_euler,
        "zero of f^2(P): {zero:.6e} N, expected pi^2 EI/L^2 = {p_euler:.6e} N, tolerance 0.5 %"
    );
}

#[test]
fn a_feed_force_above_the_buckling_load_is_an_error_naming_the_key() {
    let mut p = paper_length_beam(DrillEndSupport::Pinned, PIN_N_PER_M);
    p.static_axial_force_n = -1.01 * euler_load(&p);
    match AssembledString::new(&p) {
        Err(ModelError::ParamOutOfRange {
            name,
            value,
            allowed,
        }) => {
            assert_eq!(name, "static_axial_force_n");
            assert_eq!(value, p.static_axial_force_n);
            assert!(allowed.contains("buckling load"), "message: {allowed}");
        }
        other => panic!("expected the buckling error, got {other:?}"),
    }
}

#[test]
fn the_paper_strings_buckling_load_is_where_its_first_lateral_eigenvalue_vanishes() {
    // The paper string (rod and stiffer bit, clamped at the shank, the bit on its 300 MN/m
    // lateral spring): P_cr from the buckling eigenproblem lies between the clamped-free
    // (pi^2 EI/(4 L^2)) and clamped-clamped (4 pi^2 EI/L^2) loads of the rod's section over the
    // whole length; at 0.99 P_cr the first lateral eigenvalue w^2 is still positive and below
    // 3 % of its value at P = 0 (1 % for a shape that does not change with P), and at
    // 1.001 P_cr the build refuses the force. The 15 kN feed force is 5 % to 10 % of P_cr.
    let p = DrillStringParams::default();
    let p_cr = AssembledString::new(&p).unwrap().buckling_load_n.unwrap();
    let (ei, _, l) = section(&p);
    let (lo, hi) = (PI * PI * ei / (4.0 * l * l), 4.0 * PI * PI * ei / (l * l));
    assert!(
        (lo..=hi).contains(&p_cr),
        "paper string: P_cr {p_cr:.4e} N, expected in [{lo:.4e}, {hi:.4e}] N"
    );
    let w2 = |force: f64| {
        let mut q = p.clone();
        q.static_axial_force_n = force;
        lateral_frequencies(&q)[0].powi(2)
    };
    let ratio = w2(-0.99 * p_cr) / w2(0.0);
    assert!(
        ratio > 0.0 && ratio < 0.03,
        "w^2(0.99 P_cr) / w^2(0) = {ratio:.4}, expected in (0, 0.03)"
    );
    let mut over = p.clone();
    over.static_axial_force_n = -1.001 * p_cr;
    assert!(
        AssembledString::new(&over).is_err(),
        "1.001 P_cr must be refused"
    );
    let share = -p.static_axial_force_n / p_cr;
    assert!(
        (0.05..=0.10).contains(&share),
        "feed force share of P_cr {share:.4}, expected in [0.05, 0.10]"
    );
}

#[test]
fn mode_numbers_count_the_nodes_of_each_bending_mode() {
    // Sturm: the n-th bending mode of a beam has n - 1 interior nodes, so the listed bending
    // number of lateral mode n (1-based) is n for the first ten modes of every support case.
    for (name, support, k_bit, _) in CASES {
        let p = paper_length_beam(support, k_bit);
        let modes = StringModes::new(&AssembledString::new(&p).unwrap()).unwrap();
        let numbers = &modes.family(Family::Lateral).bending_number[..10];
        let expected: Vec<usize> = (1..=10).collect();
        assert_eq!(numbers, &expected[..], "{name}: bending numbers");
    }
}

#[test]
fn the_paper_element_is_the_shear_spring_chain_as_printed() {
    // `lateral.element = "paper"`: no rotation DOF (one lateral DOF per free node) and the
    // stiffness 12EI/L^3 [1 -1; -1 1] per element (plus (6/5) N/L, zero here): an interior
    // diagonal entry is exactly 2 * 12EI/L^3, its neighbour -12EI/L^3.
    let mut p = paper_length_beam(DrillEndSupport::Clamped, 0.0);
    p.lateral.element = LateralElement::Paper;
    let s = AssembledString::new(&p).unwrap();
    let lat = s.family(Family::Lateral);
    assert_eq!(lat.n(), 94, "lateral DOF of 95 nodes, drill end fixed");
    assert!(lat.rotation.iter().all(|r| !r), "no rotation DOF");
    let el = &s.mesh.elements[10];
    let k = 12.0 * el.youngs_modulus * el.area_moment / el.length.powi(3);
    let (i, j) = (lat.dof_of_node(11).unwrap(), lat.dof_of_node(12).unwrap());
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(lat.k_structure[(i, i)], 2.0 * k) < 1e-12, "diagonal");
    assert!(rel(lat.k_structure[(i, j)], -k) < 1e-12, "off-diagonal");
}

/// A lateral displacement output at node `node`.
fn lateral_at(model: &DrillStringModel, node: usize, name: &str) -> OutputDef {
    let dof = model.assembled.family(Family::Lateral).dof_of_node(node);
    OutputDef {
        name: name.into(),
        unit: "m".into(),
        family: Family::Lateral,
        displacement: vec![(dof.expect("a free node"), 1.0)],
        velocity: vec![],
    }
}

#[test]
fn a_mid_span_impulse_follows_the_analytic_modal_series() {
    // Pinned-pinned uniform beam, L = 3.2 m in 64 elements of 5 cm, no damping; an impulse
    // I = 1 N s at x = L/2 gives
    //   w(x, t) = sum_n 2 I sin(n pi/2) sin(n pi x/L) sin(w_n t) / (rho A L w_n),
    //   w_n = (n pi/L)^2 sqrt(EI/(rho A)).
    // The FE model keeps its 10 lowest lateral modes (the exact ZOH step carries them without
    // error) and the series is summed to n = 10 alike; one period of mode 1 (65 ms) in 20 us
    // steps. The difference is the FE error of frequencies and shapes (1e-4 for mode 9, a
    // phase error of 0.01 rad after 81 of its periods on 1/81 of the amplitude): 1 % of the
    // peak deflection.
    let mut p = uniform_beam((3.0, 60), (0.2, 4), DrillEndSupport::Pinned, PIN_N_PER_M);
    p.rayleigh.alpha_per_s = 0.0;
    p.rayleigh.beta_s = 0.0;
    p.boundary.d_lateral_n_s_per_m = 0.0;
    p.time_step_s = 2e-5;
    p.modes.axial = 1;
    p.modes.lateral = 10;
    p.modes.roll = 1;
    let mut model = DrillStringModel::new(&p).unwrap();
    let mid = 32;
    let out = model
        .reduced
        .add_output(lateral_at(&model, mid, "mid"))
        .unwrap();
    let impulse = 1.0;
    let lat = model.assembled.family(Family::Lateral);
    let mid_dof = lat.dof_of_node(mid).unwrap();
    let shapes = &model.modes.family(Family::Lateral).shapes;
    // q' = P^T M v0 = P^T (I e_mid): the modal velocities of the impulse.
    let qd: Vec<f64> = (0..10).map(|j| shapes[(mid_dof, j)] * impulse).collect();
    let mut state = model.reduced.zero_state();
    model
        .reduced
        .set_reduced_coordinates(&mut state, Family::Lateral, &[0.0; 10], &qd)
        .unwrap();
    let (ei, rho_a, l) = section(&p);
    let analytic = |t: f64| -> f64 {
        (1..=10)
            .map(|n| {
                let k = n as f64 * PI / l;
                let w = k * k * (ei / rho_a).sqrt();
                2.0 * impulse * (k * l / 2.0).sin().powi(2) * (w * t).sin() / (rho_a * l * w)
            })
            .sum()
    };
    let steps = (2.0 * PI / ((PI / l).powi(2) * (ei / rho_a).sqrt()) / p.time_step_s) as usize;
    let zero = StringInputs::default();
    let (mut worst, mut peak) = (0.0_f64, 0.0_f64);
    for k in 1..=steps {
        model.reduced.step(&mut state, &zero);
        let t = k as f64 * p.time_step_s;
        let a = analytic(t);
        worst = worst.max((model.reduced.output(&state, &zero, out) - a).abs());
        peak = peak.max(a.abs());
    }
    assert!(
        worst <= 1e-2 * peak,
        "mid-span deflection: largest difference {worst:.3e} m against the series, peak \
         {peak:.3e} m, tolerance 1 % of the peak"
    );
}

#[test]
fn the_paper_strings_lateral_response_is_mesh_independent() {
    // The paper string (Table I) with 90 and 180 rod elements: the five kept lateral
    // frequencies, and the mid-rod (x = 1.55 m, a node of both meshes) and bit-end lateral
    // deflections under a 1 kN step force at the bit over 20 ms, agree within 1 % (frequencies
    // relative, deflections of the peak). The shear-spring chain this replaces differed by
    // 70 % in its first frequency.
    let run = |n_rod: usize| {
        let mut p = DrillStringParams::default();
        p.rod.n_elements = n_rod;
        let mut model = DrillStringModel::new(&p).unwrap();
        let mid = lateral_at(&model, n_rod / 2, "mid");
        let bit_node = model.assembled.mesh.n_nodes() - 1;
        let bit = lateral_at(&model, bit_node, "bit");
        let rows = [mid, bit].map(|d| model.reduced.add_output(d).unwrap());
        let lat = model.modes.family(Family::Lateral);
        let freqs: Vec<f64> = (0..5).map(|i| lat.frequency_hz(i)).collect();
        let push = StringInputs {
            bit_lateral_force_n: 1e3,
            ..Default::default()
        };
        let mut state = model.reduced.zero_state();
        let mut trace = Vec::new();
        for k in 1..=20_000 {
            model.reduced.step(&mut state, &push);
            if k % 100 == 0 {
                trace.push(rows.map(|r| model.reduced.output(&state, &push, r)));
            }
        }
        (freqs, trace)
    };
    let (f90, t90) = run(90);
    let (f180, t180) = run(180);
    for (i, (a, b)) in f90.iter().zip(&f180).enumerate() {
        assert!(
            (a - b).abs() <= 1e-2 * b,
            "lateral mode {}: {a:.3} Hz (90) against {b:.3} Hz (180), tolerance 1 %",
            i + 1
        );
    }
    for (c, name) in ["mid-rod", "bit"].into_iter().enumerate() {
        let peak = t180.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
        let worst = t90
            .iter()
            .zip(&t180)
            .map(|(a, b)| (a[c] - b[c]).abs())
            .fold(0.0, f64::max);
        assert!(
            peak > 0.0 && worst <= 1e-2 * peak,
            "{name} lateral deflection: largest difference {worst:.3e} m, peak {peak:.3e} m, \
             tolerance 1 % of the peak"
        );
    }
}
