//! SI conversion helpers. Everything inside the library is SI (m, kg, s, Pa, N, rad, m^3/s);
//! these helpers convert at the edges (scenario files, plots, reports).

/// 1 bar in pascals.
pub const BAR: f64 = 1.0e5;
/// 1 MPa in pascals.
pub const MPA: f64 = 1.0e6;
/// 1 GPa in pascals.
pub const GPA: f64 = 1.0e9;
/// 1 cm^2 in m^2.
pub const CM2: f64 = 1.0e-4;
/// 1 litre per minute in m^3/s.
pub const LPM: f64 = 1.0e-3 / 60.0;
/// 1 cm^3 in m^3 (displacements are often quoted in cm^3/rev).
pub const CM3: f64 = 1.0e-6;
/// 1 rpm in rad/s.
pub const RPM: f64 = 2.0 * std::f64::consts::PI / 60.0;
/// 1 m/min in m/s.
pub const M_PER_MIN: f64 = 1.0 / 60.0;

/// Converts a displacement in cm^3 per revolution to m^3 per radian.
pub fn cm3_per_rev_to_m3_per_rad(v: f64) -> f64 {
    v * CM3 / (2.0 * std::f64::consts::PI)
}

/// The unit suffixes of scenario keys and summary fields, longest first where one ends
/// another (`_n_s_per_m` before `_m`).
const UNIT_SUFFIXES: [(&str, &str); 16] = [
    ("_m3_per_s", "m^3/s"),
    ("_n_s_per_m", "N s/m"),
    ("_n_per_m", "N/m"),
    ("_m_per_min", "m/min"),
    ("_m_per_s", "m/s"),
    ("_rad_per_s", "rad/s"),
    ("_rpm", "rpm"),
    ("_pa", "Pa"),
    ("_nm", "N m"),
    ("_j", "J"),
    ("_n", "N"),
    ("_hz", "Hz"),
    ("_kg", "kg"),
    ("_rad", "rad"),
    ("_m", "m"),
    ("_s", "s"),
];

/// The unit of a scenario key or summary field `name` from the suffix of its last part
/// (`drill_string.boundary.d_axial_n_s_per_m`: `N s/m`), `-` when it has none.
pub fn unit_of(name: &str) -> &'static str {
    let last = name.rsplit('.').next().unwrap_or(name);
    UNIT_SUFFIXES
        .iter()
        .find(|(s, _)| last.ends_with(s))
        .map_or("-", |(_, u)| u)
}

/// The unit a plot shows an SI channel in, and the factor from SI: pressures in bar, flows in
/// L/min, speeds of rotation in rpm, feed speeds in m/min; others as they are.
pub fn display_unit(si_unit: &'static str) -> (&'static str, f64) {
    match si_unit {
        "Pa" => ("bar", 1.0 / BAR),
        "m^3/s" => ("L/min", 1.0 / LPM),
        "rad/s" => ("rpm", 1.0 / RPM),
        "m/s" => ("m/min", 1.0 / M_PER_MIN),
        u => (u, 1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_are_exact_where_they_should_be() {
        assert_eq!(100.0 * BAR, 10.0 * MPA);
        assert!((60.0 * RPM - 2.0 * std::f64::consts::PI).abs() < 1e-15);
        assert!((60.0 * LPM - 1e-3).abs() < 1e-18);
        let v = cm3_per_rev_to_m3_per_rad(2.0 * std::f64::consts::PI);
        assert!((v - 1e-6).abs() < 1e-21);
    }
}
