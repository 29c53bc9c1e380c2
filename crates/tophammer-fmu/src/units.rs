//! The units of the FMU's variables as FMI 3.0 `unitDefinitions`: each unit string of the
//! library's channels (`Pa`, `m^3/s`, `N s/m`, ...) with its SI base-unit exponents and the
//! display units a control engineer reads (bar, L/min, rpm, mm).
//!
//! ```text
//! value in display unit = factor * value in SI unit      (FMI 3.0, DisplayUnit)
//! ```

use tophammer::units::{BAR, LPM, RPM};

/// One unit: the library's unit string, the name in the model description, the exponents
/// of the SI base units `(kg, m, s, rad)` and the display units `(name, factor)`.
#[derive(Debug, Clone, Copy)]
pub struct UnitDef {
    /// The unit as the library's channel tables write it.
    pub library: &'static str,
    /// The unit's name in `modelDescription.xml`.
    pub name: &'static str,
    /// Exponents of kg, m, s and rad.
    pub base: [i32; 4],
    /// Display units: name and factor from the SI value.
    pub display: &'static [(&'static str, f64)],
}

/// Every unit the FMU's variables use (a dimensionless variable has none).
pub const UNITS: &[UnitDef] = &[
    UnitDef {
        library: "s",
        name: "s",
        base: [0, 0, 1, 0],
        display: &[("ms", 1e3)],
    },
    UnitDef {
        library: "m",
        name: "m",
        base: [0, 1, 0, 0],
        display: &[("mm", 1e3)],
    },
    UnitDef {
        library: "m^2",
        name: "m2",
        base: [0, 2, 0, 0],
        display: &[("cm2", 1e4)],
    },
    UnitDef {
        library: "m/s",
        name: "m/s",
        base: [0, 1, -1, 0],
        display: &[("mm/s", 1e3), ("m/min", 60.0)],
    },
    UnitDef {
        library: "Pa",
        name: "Pa",
        base: [1, -1, -2, 0],
        display: &[("bar", 1.0 / BAR), ("MPa", 1e-6)],
    },
    UnitDef {
        library: "m^3/s",
        name: "m3/s",
        base: [0, 3, -1, 0],
        display: &[("L/min", 1.0 / LPM)],
    },
    UnitDef {
        library: "rad/s",
        name: "rad/s",
        base: [0, 0, -1, 1],
        display: &[("rpm", 1.0 / RPM)],
    },
    UnitDef {
        library: "N",
        name: "N",
        base: [1, 1, -2, 0],
        display: &[("kN", 1e-3)],
    },
    UnitDef {
        library: "N m",
        name: "N.m",
        base: [1, 2, -2, 0],
        display: &[],
    },
    UnitDef {
        library: "J",
        name: "J",
        base: [1, 2, -2, 0],
        display: &[],
    },
    UnitDef {
        library: "N/m",
        name: "N/m",
        base: [1, 0, -2, 0],
        display: &[("MN/m", 1e-6)],
    },
    UnitDef {
        library: "N s/m",
        name: "N.s/m",
        base: [1, 0, -1, 0],
        display: &[("MN.s/m", 1e-6)],
    },
];

/// The unit of the library's unit string `library` (`None` for `-`, dimensionless).
pub fn unit_for(library: &str) -> Option<&'static UnitDef> {
    UNITS.iter().find(|u| u.library == library)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every display factor converts the SI value of a known quantity to the named unit: 1 bar
    /// is 1e5 Pa, 1 L/min is 1/60000 m^3/s, 1 rpm is 2 pi / 60 rad/s.
    #[test]
    fn display_factors_convert_known_quantities() {
        let f = |lib: &str, name: &str| {
            unit_for(lib)
                .and_then(|u| u.display.iter().find(|d| d.0 == name))
                .map(|d| d.1)
                .unwrap_or_else(|| panic!("display unit {name} of {lib}"))
        };
        // exact to rounding of one division
        let tol = 1e-12;
        for (got, want, what) in [
            (f("Pa", "bar") * 1e5, 1.0, "1e5 Pa in bar"),
            (
                f("m^3/s", "L/min") / 60000.0,
                1.0,
                "1 m^3/s in L/min / 60000",
            ),
            (
                f("rad/s", "rpm") * 2.0 * std::f64::consts::PI / 60.0,
                1.0,
                "2 pi/60 rad/s in rpm",
            ),
        ] {
            assert!(
                (got - want).abs() <= tol,
                "{what}: measured {got}, expected {want}, tolerance {tol}"
            );
        }
        assert!(unit_for("-").is_none(), "`-` is dimensionless: no unit");
    }
}
