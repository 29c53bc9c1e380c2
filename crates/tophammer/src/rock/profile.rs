//! Rock along the hole: layers in depth with smooth transitions, and a variation in time.
//!
//! # Theory
//!
//! Each layer `i` covers depths `[from_i, to_i]` and carries the bit-rock boundary values of
//! Fig. 4 (`k`, `d` axial, optionally lateral and roll) and the rock-model factors (the
//! penetration factor η scaling the percussion term of eq. 29, the torque factor κ scaling the
//! rock's torque in eq. 30). Across the boundary `b` between layers `i` and `i+1` every value
//! `q` blends over a width `w`:
//!
//! ```text
//! u = (depth − (b − w/2)) / w,   s = 3u² − 2u³ (smoothstep, u clamped to [0, 1])
//! q = q_i + (q_{i+1} − q_i) s
//! k(t) = k(depth) m_k(t),   d(t) = d(depth) m_d(t)          (Figs. 7-8: a few percent)
//! ```
//!
//! so that `q` is continuous with a continuous slope, monotone across the transition, and
//! equal to the layer's value outside it. Depths above the first layer take its values; depths
//! below the last, the last's.
//!
//! # One boundary, declared once
//!
//! A layer that leaves out a spring or damper of the boundary takes the value of the drill
//! string's boundary (`drill_string.boundary`, the string model's own; [`RockProfile::resolved`],
//! which the drill applies when it is built). So the paper scenario declares its boundary once,
//! in `[drill_string.boundary]`, and `--set drill_string.boundary.d_axial_n_s_per_m=5e6`
//! changes the run; a scenario that gives the same value in both places is refused
//! (`Scenario::load`), naming both keys.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::drill_string::BoundaryParams;
use crate::error::{
    all_of, check_non_negative, check_param, check_positive, ConfigError, ModelError, Problems,
};
use crate::signal::Signal;

/// One rock layer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RockLayer {
    /// Depth where the layer starts \[m\] (along the hole from the collar).
    pub from_m: f64,
    /// Depth where the layer ends \[m\].
    pub to_m: f64,
    /// k_x: axial bit-rock spring \[N/m\], Fig. 4; `None` = the drill string's boundary's
    /// (see the module docs).
    pub k_axial_n_per_m: Option<f64>,
    /// d_x: axial bit-rock damper \[N s/m\], Fig. 4; also `b1` of eq. (29); `None` = the
    /// drill string's boundary's.
    pub d_axial_n_s_per_m: Option<f64>,
    /// k_y: lateral spring \[N/m\]; `None` = the drill string's boundary's.
    pub k_lateral_n_per_m: Option<f64>,
    /// d_y: lateral damper \[N s/m\]; `None` = the drill string's boundary's.
    pub d_lateral_n_s_per_m: Option<f64>,
    /// k_R: roll spring \[N m/rad\]; `None` = the drill string's boundary's.
    pub k_roll_n_m_per_rad: Option<f64>,
    /// d_R: roll damper \[N m s/rad\]; `None` = the drill string's boundary's.
    pub d_roll_n_m_s_per_rad: Option<f64>,
    /// η: penetration factor \[-\] scaling the percussion term of eq. (29); 1 = reference rock,
    /// lower = harder.
    pub penetration_factor: f64,
    /// κ: torque factor \[-\] scaling the rock's resisting terms of eq. (30); 1 = reference.
    pub torque_factor: f64,
}

impl Default for RockLayer {
    fn default() -> Self {
        Self {
            from_m: 0.0,
            // a long default layer: the whole of a production hole
            to_m: 100.0,
            // the drill string's boundary (Table I by default; its d = Table II's b1)
            k_axial_n_per_m: None,
            d_axial_n_s_per_m: None,
            k_lateral_n_per_m: None,
            d_lateral_n_s_per_m: None,
            k_roll_n_m_per_rad: None,
            d_roll_n_m_s_per_rad: None,
            // the reference rock of the calibration (docs/model/rock.md)
            penetration_factor: 1.0,
            torque_factor: 1.0,
        }
    }
}

/// The rock under the bit at one depth and time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RockProperties {
    /// Bit-rock boundary springs and dampers (Fig. 4), time multipliers applied.
    pub boundary: BoundaryParams,
    /// η: penetration factor \[-\], eq. (29).
    pub penetration_factor: f64,
    /// κ: torque factor \[-\], eq. (30).
    pub torque_factor: f64,
}

impl Default for RockProperties {
    fn default() -> Self {
        Self {
            // Table I
            boundary: BoundaryParams::default(),
            // reference rock
            penetration_factor: 1.0,
            torque_factor: 1.0,
        }
    }
}

/// Rock layers along the hole with smooth transitions and multipliers in time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RockProfile {
    /// Layers, contiguous and in increasing depth (`to_m` of one = `from_m` of the next).
    pub layers: Vec<RockLayer>,
    /// w: width of the smoothstep transition centred on each layer boundary \[m\]; 0 = a step.
    pub transition_m: f64,
    /// m_k(t): multiplier on every boundary spring \[-\] (> 0).
    pub k_multiplier: Signal,
    /// m_d(t): multiplier on every boundary damper \[-\] (> 0).
    pub d_multiplier: Signal,
}

impl Default for RockProfile {
    fn default() -> Self {
        Self {
            layers: vec![RockLayer::default()],
            // 0.2 m: a bit diameter or two of mixed face when crossing a contact
            transition_m: 0.2,
            // constant rock in time
            k_multiplier: Signal::Constant(1.0),
            d_multiplier: Signal::Constant(1.0),
        }
    }
}

fn smoothstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

fn lerp(a: f64, b: f64, s: f64) -> f64 {
    a + (b - a) * s
}

impl RockLayer {
    /// The layer's boundary, each value not given taken from `base`.
    pub fn boundary_on(&self, base: &BoundaryParams) -> BoundaryParams {
        BoundaryParams {
            k_axial_n_per_m: self.k_axial_n_per_m.unwrap_or(base.k_axial_n_per_m),
            d_axial_n_s_per_m: self.d_axial_n_s_per_m.unwrap_or(base.d_axial_n_s_per_m),
            k_lateral_n_per_m: self.k_lateral_n_per_m.unwrap_or(base.k_lateral_n_per_m),
            d_lateral_n_s_per_m: self.d_lateral_n_s_per_m.unwrap_or(base.d_lateral_n_s_per_m),
            k_roll_n_m_per_rad: self.k_roll_n_m_per_rad.unwrap_or(base.k_roll_n_m_per_rad),
            d_roll_n_m_s_per_rad: self
                .d_roll_n_m_s_per_rad
                .unwrap_or(base.d_roll_n_m_s_per_rad),
        }
    }

    /// The rock of the layer; a value not given (a profile not [`RockProfile::resolved`]) is
    /// the default drill string boundary's (Table I).
    fn props(&self) -> RockProperties {
        RockProperties {
            boundary: self.boundary_on(&BoundaryParams::default()),
            penetration_factor: self.penetration_factor,
            torque_factor: self.torque_factor,
        }
    }

    fn validate(&self, i: usize) -> Result<(), ModelError> {
        let k = |f: &str| format!("rock.layers[{i}].{f}");
        let mut p = Problems::new();
        p.check(all_of([
            check_param(&k("from_m"), self.from_m, true, "must be finite"),
            check_param(
                &k("to_m"),
                self.to_m,
                self.to_m > self.from_m,
                &format!("must be greater than from_m = {}", self.from_m),
            ),
        ]));
        if let Some(v) = self.k_axial_n_per_m {
            p.check(crate::drill_string::params::check_k_axial(
                &k("k_axial_n_per_m"),
                v,
            ));
        }
        if let Some(v) = self.d_axial_n_s_per_m {
            p.check(check_positive(&k("d_axial_n_s_per_m"), v));
        }
        for (name, v) in [
            ("k_lateral_n_per_m", self.k_lateral_n_per_m),
            ("d_lateral_n_s_per_m", self.d_lateral_n_s_per_m),
            ("k_roll_n_m_per_rad", self.k_roll_n_m_per_rad),
            ("d_roll_n_m_s_per_rad", self.d_roll_n_m_s_per_rad),
        ] {
            if let Some(v) = v {
                p.check(check_non_negative(&k(name), v));
            }
        }
        p.check(check_non_negative(
            &k("penetration_factor"),
            self.penetration_factor,
        ));
        p.check(check_non_negative(&k("torque_factor"), self.torque_factor));
        p.finish()
    }
}

fn blend(a: &RockProperties, b: &RockProperties, s: f64) -> RockProperties {
    let (x, y) = (&a.boundary, &b.boundary);
    RockProperties {
        boundary: BoundaryParams {
            k_axial_n_per_m: lerp(x.k_axial_n_per_m, y.k_axial_n_per_m, s),
            d_axial_n_s_per_m: lerp(x.d_axial_n_s_per_m, y.d_axial_n_s_per_m, s),
            k_lateral_n_per_m: lerp(x.k_lateral_n_per_m, y.k_lateral_n_per_m, s),
            d_lateral_n_s_per_m: lerp(x.d_lateral_n_s_per_m, y.d_lateral_n_s_per_m, s),
            k_roll_n_m_per_rad: lerp(x.k_roll_n_m_per_rad, y.k_roll_n_m_per_rad, s),
            d_roll_n_m_s_per_rad: lerp(x.d_roll_n_m_s_per_rad, y.d_roll_n_m_s_per_rad, s),
        },
        penetration_factor: lerp(a.penetration_factor, b.penetration_factor, s),
        torque_factor: lerp(a.torque_factor, b.torque_factor, s),
    }
}

impl RockProfile {
    /// A single layer of the given rock everywhere.
    pub fn uniform(layer: RockLayer) -> Self {
        Self {
            layers: vec![layer],
            ..Default::default()
        }
    }

    /// The profile with every boundary value a layer leaves out taken from `base`, the drill
    /// string's boundary (`drill_string.boundary`).
    pub fn resolved(&self, base: &BoundaryParams) -> Self {
        let mut p = self.clone();
        for l in &mut p.layers {
            let b = l.boundary_on(base);
            l.k_axial_n_per_m = Some(b.k_axial_n_per_m);
            l.d_axial_n_s_per_m = Some(b.d_axial_n_s_per_m);
            l.k_lateral_n_per_m = Some(b.k_lateral_n_per_m);
            l.d_lateral_n_s_per_m = Some(b.d_lateral_n_s_per_m);
            l.k_roll_n_m_per_rad = Some(b.k_roll_n_m_per_rad);
            l.d_roll_n_m_s_per_rad = Some(b.d_roll_n_m_s_per_rad);
        }
        p
    }

    /// Checks the layers (at least one, each valid, contiguous in increasing depth, each at
    /// least `transition_m` thick) and the multipliers (finite, > 0, files loaded).
    pub fn validate(&self) -> Result<(), ModelError> {
        let mut p = Problems::new();
        p.check(check_param(
            "rock.layers (number of layers)",
            self.layers.len() as f64,
            !self.layers.is_empty(),
            "needs at least one layer",
        ));
        p.check(check_non_negative("rock.transition_m", self.transition_m));
        for (i, l) in self.layers.iter().enumerate() {
            if p.part(l.validate(i)).is_some() {
                p.check(check_param(
                    &format!("rock.layers[{i}] thickness (to_m - from_m)"),
                    l.to_m - l.from_m,
                    l.to_m - l.from_m >= self.transition_m,
                    &format!("must be >= transition_m = {}", self.transition_m),
                ));
            }
            if i > 0 {
                let prev = self.layers[i - 1].to_m;
                p.check(check_param(
                    &format!("rock.layers[{i}].from_m"),
                    l.from_m,
                    l.from_m == prev,
                    &format!("must equal the previous layer's to_m = {prev} (contiguous layers)"),
                ));
            }
        }
        let positive = |v: f64| v > 0.0;
        p.check(
            self.k_multiplier
                .validate_values("rock.k_multiplier", positive, "must be > 0"),
        );
        p.check(
            self.d_multiplier
                .validate_values("rock.d_multiplier", positive, "must be > 0"),
        );
        p.finish()
    }

    /// Loads multipliers given as CSV files (relative paths against `base_dir`).
    pub fn resolve_files(&mut self, base_dir: &Path) -> Result<(), ConfigError> {
        self.k_multiplier.resolve_file(base_dir, "k_multiplier")?;
        self.d_multiplier.resolve_file(base_dir, "d_multiplier")
    }

    /// The rock under the bit at hole depth `depth_m` \[m\] and time `t` \[s\]. Allocates nothing;
    /// call [`RockProfile::validate`] once before (an empty profile gives the defaults).
    pub fn at(&self, depth_m: f64, t: f64) -> RockProperties {
        let n = self.layers.len();
        if n == 0 {
            return RockProperties::default();
        }
        let i = self
            .layers
            .partition_point(|l| l.from_m <= depth_m)
            .saturating_sub(1);
        let w = self.transition_m;
        let mut p = self.layers[i].props();
        if w > 0.0 {
            if i + 1 < n && depth_m > self.layers[i].to_m - w / 2.0 {
                let u = (depth_m - (self.layers[i].to_m - w / 2.0)) / w;
                p = blend(&p, &self.layers[i + 1].props(), smoothstep(u));
            } else if i > 0 && depth_m < self.layers[i].from_m + w / 2.0 {
                let u = (depth_m - (self.layers[i].from_m - w / 2.0)) / w;
                p = blend(&self.layers[i - 1].props(), &p, smoothstep(u));
            }
        }
        let mk = self.k_multiplier.value_at(t);
        let md = self.d_multiplier.value_at(t);
        let b = &mut p.boundary;
        b.k_axial_n_per_m *= mk;
        b.k_lateral_n_per_m *= mk;
        b.k_roll_n_m_per_rad *= mk;
        b.d_axial_n_s_per_m *= md;
        b.d_lateral_n_s_per_m *= md;
        b.d_roll_n_m_s_per_rad *= md;
        p
    }
}
