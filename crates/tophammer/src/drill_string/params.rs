//! Parameters of the drill-string model: plain serde data with documented defaults (Table I).

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_non_negative, check_param, ModelError};

/// One uniform segment of the string (the rod or the bit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentParams {
    /// L: segment length \[m\].
    pub length_m: f64,
    /// A: cross-section area \[m^2\].
    pub area_m2: f64,
    /// n: number of finite elements in the segment \[-\].
    pub n_elements: usize,
    /// E: Young's modulus \[Pa\].
    pub youngs_modulus_pa: f64,
    /// G: shear modulus \[Pa\].
    pub shear_modulus_pa: f64,
    /// J: polar moment of area \[m^4\], eq. (14).
    pub polar_moment_m4: f64,
    /// I: area moment of inertia \[m^4\], eq. (14); when absent `J/2` (circular section).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area_moment_m4: Option<f64>,
    /// rho: density \[kg/m^3\].
    pub density_kg_per_m3: f64,
}

impl SegmentParams {
    /// The paper's drill rod, Table I: 17 cm^2, 3.1 m, 90 elements, steel.
    pub fn paper_rod() -> Self {
        Self {
            length_m: 3.1,              // Table I
            area_m2: 17e-4,             // Table I, 17 cm^2
            n_elements: 90,             // Table I
            youngs_modulus_pa: 210e9,   // Table I
            shear_modulus_pa: 79.3e9,   // Table I
            polar_moment_m4: 1.2791e-6, // Table I (a 64/44 mm tube)
            area_moment_m4: None,       // not in the paper: J/2 for a circular tube
            density_kg_per_m3: 7850.0,  // Table I
        }
    }

    /// The paper's bit, Table I: 42 cm^2, 0.15 m. The paper gives no modulus, polar moment or
    /// element count: steel (the bit body; it makes the bit impedance 170.5 kN s/m of the model
    /// notes), the polar moment of a tube with the rod's 44 mm bore and 42 cm^2 of steel
    /// (outer diameter 85.3 mm), and 4 elements (3.75 cm, close to the rod's 3.44 cm).
    pub fn paper_bit() -> Self {
        Self {
            length_m: 0.15,            // Table I
            area_m2: 42e-4,            // Table I, 42 cm^2
            n_elements: 4,             // chosen: element length close to the rod's
            youngs_modulus_pa: 210e9,  // not in the paper: steel bit body
            shear_modulus_pa: 79.3e9,  // not in the paper: steel bit body
            polar_moment_m4: 4.84e-6,  // derived: tube 85.3/44 mm
            area_moment_m4: None,      // J/2
            density_kg_per_m3: 7850.0, // steel
        }
    }

    /// I \[m^4\]: the given area moment or `J/2`.
    pub fn area_moment(&self) -> f64 {
        self.area_moment_m4.unwrap_or(self.polar_moment_m4 / 2.0)
    }

    /// Bar wave speed `c = sqrt(E/rho)` \[m/s\].
    pub fn wave_speed(&self) -> f64 {
        (self.youngs_modulus_pa / self.density_kg_per_m3).sqrt()
    }

    /// Axial impedance `Z = EA/c` \[N s/m\].
    pub fn impedance(&self) -> f64 {
        self.youngs_modulus_pa * self.area_m2 / self.wave_speed()
    }

    fn validate(&self, name: &str) -> Result<(), ModelError> {
        let k = |f: &str| format!("{name}.{f}");
        let within = |f: &str, v: f64, (lo, hi): (f64, f64), unit: &str| {
            check_param(
                &k(f),
                v,
                v > lo && v <= hi,
                &format!(
                    "must be > {} and <= {} {unit} (physically plausible values)",
                    short(lo),
                    short(hi)
                ),
            )
        };
        all_of([
            within("length_m", self.length_m, LENGTH_RANGE_M, "m"),
            within("area_m2", self.area_m2, SECTION_RANGE_M2, "m^2"),
            check_param(
                &k("n_elements"),
                self.n_elements as f64,
                self.n_elements >= 1,
                &format!("must be an integer >= 1 (rod and bit together at most {MAX_ELEMENTS})"),
            ),
            within(
                "youngs_modulus_pa",
                self.youngs_modulus_pa,
                MODULUS_RANGE_PA,
                "Pa",
            ),
            within(
                "shear_modulus_pa",
                self.shear_modulus_pa,
                MODULUS_RANGE_PA,
                "Pa",
            ),
            within(
                "polar_moment_m4",
                self.polar_moment_m4,
                MOMENT_RANGE_M4,
                "m^4",
            ),
            self.area_moment_m4.map_or(Ok(()), |i| {
                within("area_moment_m4", i, MOMENT_RANGE_M4, "m^4")
            }),
            within(
                "density_kg_per_m3",
                self.density_kg_per_m3,
                DENSITY_RANGE_KG_PER_M3,
                "kg/m^3",
            ),
        ])
    }
}

/// `x` short: plain from 0.01 to 1000 (`0`, `1`, `100`), else the exponent form (`1e3`,
/// `1.2e12`).
fn short(x: f64) -> String {
    if x == 0.0 || (0.01..1e3).contains(&x) {
        x.to_string()
    } else {
        format!("{x:e}")
    }
}

/// Plausible segment length (exclusive, inclusive) \[m\]: rods are 3 to 6 m, extension strings
/// tens of metres; 1 km bounds every drill string while keeping the eigen-solver's numbers far
/// from overflow (a length of 1e300 failed inside it with a residual message and no key).
pub const LENGTH_RANGE_M: (f64, f64) = (0.0, 1e3);
/// Plausible cross-section (exclusive, inclusive) \[m^2\]: top-hammer rods are 5 to 50 cm^2.
pub const SECTION_RANGE_M2: (f64, f64) = (0.0, 1.0);
/// Plausible Young's and shear moduli (exclusive, inclusive) \[Pa\]: from stiff polymers
/// (about 1 GPa) to diamond (1.2 TPa); steel is 210 GPa.
pub const MODULUS_RANGE_PA: (f64, f64) = (1e8, 1.2e12);
/// Plausible polar and area moments (exclusive, inclusive) \[m^4\]: a rod of 1 m^2 has about
/// 0.16 m^4.
pub const MOMENT_RANGE_M4: (f64, f64) = (0.0, 1.0);
/// Plausible density (exclusive, inclusive) \[kg/m^3\]: from polymers to osmium (22.6 t/m^3);
/// steel is 7850.
pub const DENSITY_RANGE_KG_PER_M3: (f64, f64) = (100.0, 25e3);
/// Most finite elements of the rod and of the bit together. The model build holds dense
/// matrices of each DOF family (about n + 1 rows each) and decomposes them: memory grows as
/// n^2 and time as n^3. Measured (`tophammer validate`, paper scenario, peak resident memory,
/// 2 cores shared with other work): n = 500: 10 s (2 s of CPU), 0.16 GB; 1000: 56 s, 0.6 GB;
/// 2000: 11 min, 2.4 GB; 20000 would need 240 GB.
pub const MAX_ELEMENTS: usize = 2000;

/// Peak memory of the model build for `n` elements in all \[bytes\]: 600 n^2, fitted to the
/// measured peaks of [`MAX_ELEMENTS`] (587 n^2 at 1000, 588 n^2 at 2000).
pub fn build_memory_bytes(n: usize) -> f64 {
    600.0 * (n as f64).powi(2)
}

/// Smallest axial bit-rock spring k_x \[N/m\]. The string is free axially at the drill end
/// (Fig. 4), so k_x = 0 leaves a rigid-body axial mode of zero frequency that the modal
/// form cannot step (a run gave 7e14 J per blow, marked complete). Rock contacts are 1e8 to
/// 1e9 N/m; 1e3 N/m is five orders below and still a proper (if very low) mode.
pub const MIN_K_AXIAL_N_PER_M: f64 = 1e3;

/// Checks an axial bit-rock spring `name` against [`MIN_K_AXIAL_N_PER_M`].
pub fn check_k_axial(name: &str, k: f64) -> Result<(), ModelError> {
    check_param(
        name,
        k,
        k >= MIN_K_AXIAL_N_PER_M,
        &format!(
            "must be >= {MIN_K_AXIAL_N_PER_M:e} N/m (k = 0 leaves the string a free rigid body axially, which cannot be simulated)"
        ),
    )
}

/// Smallest string time step \[s\]: 1 ns is a thousandth of the default 1 us and resolves
/// waves in elements of 5 um; below it a run cannot finish (and one exchange interval would
/// take minutes, deaf to an interrupt).
pub const MIN_TIME_STEP_S: f64 = 1e-9;

/// Most string steps a run may take (its duration over the string's time step). A step costs
/// a few microseconds (docs/performance.md: a 600 s hole, 6e8 steps, took 42 min), so 1e10
/// steps are about half a day; more is refused up front with the count.
pub const MAX_STRING_STEPS: f64 = 1e10;

/// A `[drill_string.rod]` or `[drill_string.bit]` table as written: every key optional, the
/// missing ones taken from the paper's segment ([`SegmentParams::paper_rod`] or
/// [`SegmentParams::paper_bit`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentPatch {
    length_m: Option<f64>,
    area_m2: Option<f64>,
    n_elements: Option<usize>,
    youngs_modulus_pa: Option<f64>,
    shear_modulus_pa: Option<f64>,
    polar_moment_m4: Option<f64>,
    area_moment_m4: Option<f64>,
    density_kg_per_m3: Option<f64>,
}

impl SegmentPatch {
    fn over(self, base: SegmentParams) -> SegmentParams {
        SegmentParams {
            length_m: self.length_m.unwrap_or(base.length_m),
            area_m2: self.area_m2.unwrap_or(base.area_m2),
            n_elements: self.n_elements.unwrap_or(base.n_elements),
            youngs_modulus_pa: self.youngs_modulus_pa.unwrap_or(base.youngs_modulus_pa),
            shear_modulus_pa: self.shear_modulus_pa.unwrap_or(base.shear_modulus_pa),
            polar_moment_m4: self.polar_moment_m4.unwrap_or(base.polar_moment_m4),
            area_moment_m4: self.area_moment_m4.or(base.area_moment_m4),
            density_kg_per_m3: self.density_kg_per_m3.unwrap_or(base.density_kg_per_m3),
        }
    }
}

fn partial_rod<'de, D: serde::Deserializer<'de>>(d: D) -> Result<SegmentParams, D::Error> {
    Ok(SegmentPatch::deserialize(d)?.over(SegmentParams::paper_rod()))
}

fn partial_bit<'de, D: serde::Deserializer<'de>>(d: D) -> Result<SegmentParams, D::Error> {
    Ok(SegmentPatch::deserialize(d)?.over(SegmentParams::paper_bit()))
}

/// The bit-rock boundary of Fig. 4: spring-damper pairs from the bit-end node to ground.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoundaryParams {
    /// k_x: axial spring \[N/m\] (Table I "300 MNm" read as 300 MN/m).
    pub k_axial_n_per_m: f64,
    /// d_x: axial damper \[N s/m\] (Table I).
    pub d_axial_n_s_per_m: f64,
    /// k_y: lateral spring \[N/m\].
    pub k_lateral_n_per_m: f64,
    /// d_y: lateral damper \[N s/m\].
    pub d_lateral_n_s_per_m: f64,
    /// k_R: roll spring \[N m/rad\].
    pub k_roll_n_m_per_rad: f64,
    /// d_R: roll damper \[N m s/rad\].
    pub d_roll_n_m_s_per_rad: f64,
}

impl Default for BoundaryParams {
    fn default() -> Self {
        Self {
            k_axial_n_per_m: 300e6,       // Table I
            d_axial_n_s_per_m: 4.63e6,    // Table I
            k_lateral_n_per_m: 300e6,     // Table I
            d_lateral_n_s_per_m: 4.63e6,  // Table I
            k_roll_n_m_per_rad: 300e6,    // Table I
            d_roll_n_m_s_per_rad: 4.63e6, // Table I
        }
    }
}

impl BoundaryParams {
    /// Spring and damper of one DOF family.
    pub fn of(&self, family: Family) -> (f64, f64) {
        match family {
            Family::Axial => (self.k_axial_n_per_m, self.d_axial_n_s_per_m),
            Family::Lateral => (self.k_lateral_n_per_m, self.d_lateral_n_s_per_m),
            Family::Roll => (self.k_roll_n_m_per_rad, self.d_roll_n_m_s_per_rad),
        }
    }

    fn validate(&self) -> Result<(), ModelError> {
        all_of([
            check_non_negative("boundary.k_axial_n_per_m", self.k_axial_n_per_m),
            check_non_negative("boundary.d_axial_n_s_per_m", self.d_axial_n_s_per_m),
            check_non_negative("boundary.k_lateral_n_per_m", self.k_lateral_n_per_m),
            check_non_negative("boundary.d_lateral_n_s_per_m", self.d_lateral_n_s_per_m),
            check_non_negative("boundary.k_roll_n_m_per_rad", self.k_roll_n_m_per_rad),
            check_non_negative("boundary.d_roll_n_m_s_per_rad", self.d_roll_n_m_s_per_rad),
        ])
    }
}

/// The element of the lateral (bending) family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LateralElement {
    /// Euler-Bernoulli beam: transverse displacement and bending rotation at every node,
    /// Hermite cubic shape functions (the standard 4 x 4 stiffness, consistent mass and
    /// geometric stiffness). Frequencies converge as `O(h^4)`.
    EulerBernoulli,
    /// The paper's eq. (14) term `12EI/L^3 [1 -1; -1 1]` with no rotation DOF: a chain of shear
    /// springs whose frequencies depend on the mesh. Kept for comparison.
    Paper,
}

/// How the drill end (the shank in the chuck) holds the string laterally (Fig. 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DrillEndSupport {
    /// Displacement and bending rotation fixed (`w_0 = 0`, `theta_0 = 0`).
    Clamped,
    /// Displacement fixed, rotation free (`w_0 = 0`, zero moment).
    Pinned,
}

/// The lateral (bending) family: element, drill-end support and the bit's rotational spring.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LateralParams {
    /// Element of the lateral family; the paper's shear-spring chain as `"paper"`.
    pub element: LateralElement,
    /// Lateral support of the drill end.
    pub drill_end: DrillEndSupport,
    /// k_theta: rotational spring from the bit-end bending rotation to ground \[N m/rad\]
    /// (0: the bit end is free to rotate, pinned on the lateral spring of
    /// [`BoundaryParams`]). Only with the Euler-Bernoulli element (the paper's has no rotation).
    pub k_bit_rotation_n_m_per_rad: f64,
}

impl Default for LateralParams {
    fn default() -> Self {
        Self {
            element: LateralElement::EulerBernoulli, // issue 23: the paper's element is no beam
            drill_end: DrillEndSupport::Clamped,     // the shank held in the chuck and bushing
            k_bit_rotation_n_m_per_rad: 0.0,         // the bit seats in its hole, free to tilt
        }
    }
}

impl LateralParams {
    /// Whether the element carries a bending rotation at every node.
    pub fn has_rotations(&self) -> bool {
        self.element == LateralElement::EulerBernoulli
    }

    /// Lateral DOF of a mesh of `nodes` nodes: `2 nodes` minus the drill-end constraints with
    /// rotations (2 clamped, 1 pinned), `nodes - 1` for the paper's element.
    pub fn dof_count(&self, nodes: usize) -> usize {
        match (self.has_rotations(), self.drill_end) {
            (false, _) => nodes.saturating_sub(1),
            (true, DrillEndSupport::Clamped) => (2 * nodes).saturating_sub(2),
            (true, DrillEndSupport::Pinned) => (2 * nodes).saturating_sub(1),
        }
    }
}

/// Rayleigh damping `D = alpha M + beta K`, eq. (21).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RayleighParams {
    /// alpha: mass-proportional coefficient \[1/s\].
    pub alpha_per_s: f64,
    /// beta: stiffness-proportional coefficient \[s\].
    pub beta_s: f64,
}

impl Default for RayleighParams {
    fn default() -> Self {
        Self {
            alpha_per_s: 76.28e-8, // Table I
            beta_s: 156.06e-8,     // Table I
        }
    }
}

/// The three decoupled DOF families of the straight string.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// Axial (x) displacement: the stress wave.
    Axial,
    /// Lateral (y) displacement.
    Lateral,
    /// Roll (torsion) angle.
    Roll,
}

impl Family {
    /// All families in DOF order.
    pub const ALL: [Family; 3] = [Family::Axial, Family::Lateral, Family::Roll];

    /// DOF index within a node (0, 1, 2).
    pub fn index(self) -> usize {
        match self {
            Family::Axial => 0,
            Family::Lateral => 1,
            Family::Roll => 2,
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Family::Axial => "axial",
            Family::Lateral => "lateral",
            Family::Roll => "roll",
        }
    }
}

/// How the kept modes are chosen, eq. (28).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeSelection {
    /// The `count` lowest natural frequencies over all families (the paper's choice).
    Lowest,
    /// The lowest `axial`, `lateral` and `roll` modes of each family.
    PerFamily,
}

/// Modal reduction settings, section III.A.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModesParams {
    /// How modes are chosen.
    pub selection: ModeSelection,
    /// r: number of modes kept with `selection = "lowest"` \[-\].
    pub count: usize,
    /// Axial modes kept with `selection = "per_family"` \[-\].
    pub axial: usize,
    /// Lateral modes kept with `selection = "per_family"` \[-\].
    pub lateral: usize,
    /// Roll modes kept with `selection = "per_family"` \[-\].
    pub roll: usize,
    /// Add the static response of the truncated modes to displacement outputs (strain, bit
    /// displacement, boundary force): the mode-acceleration correction. Not in the paper.
    pub static_correction: bool,
}

impl Default for ModesParams {
    fn default() -> Self {
        // The paper's r = 50 given to the axial family, which carries the stress wave, plus 5
        // lateral and 5 roll modes: the lowest 50 overall are 25 roll, 8 lateral and only 17
        // axial modes (up to 13 kHz), too few for the 20 us fronts the gauge measures
        // (docs/model.md, "Deviations from the paper").
        Self {
            selection: ModeSelection::PerFamily,
            count: 50,
            axial: 50,
            lateral: 5,
            roll: 5,
            static_correction: true,
        }
    }
}

/// Which model of the string `impact`, `run` and `sweep` step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StringModelKind {
    /// The finite-element string reduced to modes and stepped exactly (section III).
    #[default]
    FeModal,
    /// The axial string as travelling waves (method of characteristics,
    /// [`WaveString`](super::WaveString)): exact for the continuous rod, lateral and roll
    /// motion not modelled.
    Wave,
}

/// All parameters of the drill string.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrillStringParams {
    /// The string model: the FE modal string (the paper's, the default) or the wave string.
    pub model: StringModelKind,
    /// The drill rod, from the drill (shank) end. A partial table changes only the keys given;
    /// the others are the paper's rod.
    #[serde(deserialize_with = "partial_rod")]
    pub rod: SegmentParams,
    /// The bit, at the rock end. A partial table changes only the keys given; the others are
    /// the paper's bit.
    #[serde(deserialize_with = "partial_bit")]
    pub bit: SegmentParams,
    /// Bit-rock boundary springs and dampers (Fig. 4).
    pub boundary: BoundaryParams,
    /// Rayleigh damping, eq. (21).
    pub rayleigh: RayleighParams,
    /// N: static axial force in every element for eq. (15) \[N\], negative in compression
    /// (the static feed force). Default -15 kN: a mid-size rig's feed force (not in the paper).
    pub static_axial_force_n: f64,
    /// Modal reduction, eq. (28).
    pub modes: ModesParams,
    /// The lateral family's element and supports (issue 23; not the paper's element).
    pub lateral: LateralParams,
    /// Delta t: the string's time step \[s\], eq. (25). 1 us resolves a 20 us rise.
    pub time_step_s: f64,
    /// Strain-gauge positions measured from the drill end \[m\]; each must lie on the string.
    pub gauge_positions_m: Vec<f64>,
}

impl Default for DrillStringParams {
    fn default() -> Self {
        Self {
            model: StringModelKind::FeModal, // the paper's model
            rod: SegmentParams::paper_rod(),
            bit: SegmentParams::paper_bit(),
            boundary: BoundaryParams::default(),
            rayleigh: RayleighParams::default(),
            static_axial_force_n: -15e3,
            modes: ModesParams::default(),
            lateral: LateralParams::default(),
            time_step_s: 1e-6,
            gauge_positions_m: vec![1.55], // mid-rod; the paper does not say where its gauge is
        }
    }
}

impl DrillStringParams {
    /// Total length \[m\].
    pub fn total_length(&self) -> f64 {
        self.rod.length_m + self.bit.length_m
    }

    /// The segment a gauge at `x` \[m\] from the drill end measures: the rod up to its end
    /// (`x <= rod.length_m`), the bit beyond.
    pub fn segment_at(&self, x: f64) -> &SegmentParams {
        if x <= self.rod.length_m {
            &self.rod
        } else {
            &self.bit
        }
    }

    /// What gauge `i` measures, as the recording describes its channels: its position from
    /// the drill end and the section there (modulus, area, density, bar-wave speed
    /// `c = sqrt(E / rho)`), so that strain can be turned into force (`E A eps`) and wave
    /// energy (`E A c sum eps^2 dt`) without looking the string up. `None` for no such gauge.
    pub fn gauge_properties(&self, i: usize) -> Option<[(&'static str, f64); 5]> {
        let x = *self.gauge_positions_m.get(i)?;
        let s = self.segment_at(x);
        Some([
            ("position_m", x),
            ("youngs_modulus_pa", s.youngs_modulus_pa),
            ("area_m2", s.area_m2),
            ("density_kg_per_m3", s.density_kg_per_m3),
            (
                "bar_wave_speed_m_per_s",
                (s.youngs_modulus_pa / s.density_kg_per_m3).sqrt(),
            ),
        ])
    }

    /// Degrees of freedom of each family (axial, lateral, roll) of the mesh these parameters
    /// make, without building it: `n_rod + n_bit + 1` nodes, roll fixed at the drill end
    /// (Fig. 4), axial free, lateral as [`LateralParams::dof_count`].
    pub fn dof_counts(&self) -> [usize; 3] {
        let nodes = self
            .rod
            .n_elements
            .saturating_add(self.bit.n_elements)
            .saturating_add(1);
        [nodes, self.lateral.dof_count(nodes), nodes - 1]
    }

    /// Checks the mode counts against the degrees of freedom ([`Self::dof_counts`]), with the
    /// same rules as the model build (eq. (28)).
    fn validate_modes(&self) -> Result<(), ModelError> {
        let avail = self.dof_counts();
        let m = &self.modes;
        match m.selection {
            ModeSelection::Lowest => {
                let total: usize = avail.iter().sum();
                check_param(
                    "modes.count",
                    m.count as f64,
                    (1..=total).contains(&m.count),
                    &format!("must be in 1..={total} (the degrees of freedom of the mesh)"),
                )
            }
            ModeSelection::PerFamily => {
                let want = [m.axial, m.lateral, m.roll];
                all_of(
                    Family::ALL
                        .into_iter()
                        .map(|f| {
                            let (w, a) = (want[f.index()], avail[f.index()]);
                            check_param(
                                &format!("modes.{}", f.name()),
                                w as f64,
                                w <= a,
                                &format!(
                                    "must be in 0..={a} (the {} degrees of freedom of the mesh)",
                                    f.name()
                                ),
                            )
                        })
                        .chain([check_param(
                            "modes.axial",
                            m.axial as f64,
                            want.iter().sum::<usize>() > 0,
                            "at least one mode must be kept (axial + lateral + roll > 0)",
                        )]),
                )
            }
        }
    }

    /// Every problem of the parameters, one error per group (rod, bit, boundary, damping,
    /// static force, time step, modes against the DOF of the mesh, each gauge), so that all
    /// can be reported together at load time.
    pub fn validate_all(&self) -> Vec<ModelError> {
        self.problems(true)
    }

    fn problems(&self, with_modes: bool) -> Vec<ModelError> {
        let mut errors = Vec::new();
        let segments_ok = [("rod", &self.rod), ("bit", &self.bit)]
            .into_iter()
            .map(|(name, seg)| {
                seg.validate(name)
                    .map_err(|e| errors.extend(e.into_list()))
                    .is_ok()
            })
            .fold(true, |a, b| a & b);
        let checks = [
            self.boundary.validate(),
            check_non_negative("rayleigh.alpha_per_s", self.rayleigh.alpha_per_s),
            check_non_negative("rayleigh.beta_s", self.rayleigh.beta_s),
            check_non_negative(
                "lateral.k_bit_rotation_n_m_per_rad",
                self.lateral.k_bit_rotation_n_m_per_rad,
            ),
            check_param(
                "static_axial_force_n",
                self.static_axial_force_n,
                true,
                "must be finite",
            ),
            check_param(
                "time_step_s",
                self.time_step_s,
                self.time_step_s >= MIN_TIME_STEP_S && self.time_step_s <= 1e-3,
                &format!("must be in [{MIN_TIME_STEP_S:e}, 1e-3] s"),
            ),
        ];
        errors.extend(
            checks
                .into_iter()
                .filter_map(Result::err)
                .flat_map(ModelError::into_list),
        );
        if segments_ok {
            // Element counts are valid, so the DOF counts are meaningful.
            if with_modes {
                if let Err(e) = self.validate_modes() {
                    errors.extend(e.into_list());
                }
            }
            let n = self.rod.n_elements.saturating_add(self.bit.n_elements);
            if n > MAX_ELEMENTS {
                errors.push(ModelError::ParamOutOfRange {
                    name: "rod.n_elements + bit.n_elements".into(),
                    value: n as f64,
                    allowed: format!(
                        "must be at most {MAX_ELEMENTS}: the model build would need about {:.1} GB of memory and hours (it grows as n^2 and n^3; {MAX_ELEMENTS} elements take 2.4 GB and minutes)",
                        build_memory_bytes(n) / 1e9
                    ),
                });
            }
            let len = self.total_length();
            if self.gauge_positions_m.is_empty() {
                errors.push(ModelError::ParamOutOfRange {
                    name: "gauge_positions_m (number of gauges)".into(),
                    value: 0.0,
                    allowed: "needs at least one gauge: the wave analysis of a run (energy per blow, reflected fraction) and its strain runaway check read gauge 0".into(),
                });
            }
            for (i, &x) in self.gauge_positions_m.iter().enumerate() {
                if let Err(e) = check_param(
                    &format!("gauge_positions_m[{i}]"),
                    x,
                    (0.0..=len).contains(&x),
                    &format!("must lie on the string, in [0, {len}] m"),
                ) {
                    errors.push(e);
                }
            }
        }
        errors
    }

    /// Checks every value and its range except the mode counts (the assembly and a modal
    /// analysis need none; the model build checks them against the computed modes); the error
    /// names the parameter.
    pub fn validate(&self) -> Result<(), ModelError> {
        all_of(self.problems(false).into_iter().map(Err))
    }
}
