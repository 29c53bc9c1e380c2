//! The bilinear indentation law of the bit on the rock (`rock.bit_contact = "indentation"`,
//! parameters `rock.indentation`): loading and unloading stiffnesses, no tension, a permanent
//! indentation after each blow (Lundberg's force-penetration law of percussive drilling).
//!
//! # Theory
//!
//! `z` is the bit's position in the ground \[m\] (positive down, 0 the hole bottom at the start;
//! `z = u_b + r`, the string's bit displacement plus the rigid feed motion of its frame, see
//! `BitState::frame_m`), `h` the hole bottom, `z_m` the deepest point of the blow under way
//! (`z_m = h` between blows), `v = dz/dt`:
//!
//! ```text
//! z_p = z_m − k_l (z_m − h) / k_u                   the permanent indentation's bottom
//! loading    (z ≥ z_m):        f_e = k_l (z − h)
//! unloading  (z_p ≤ z < z_m):  f_e = k_u (z − z_p)   (reloading follows it back to z_m)
//! f_c = max(0, f_e + d_c v)   while z ≥ z_p,   f_c = 0 below (the bit off the bottom)
//! ```
//!
//! When the bit leaves the bottom (`z < z_p` after a blow, `z_m > h`) the blow's crater is
//! done: the hole is `z_p − h` deeper (`h ← z_p`, `z_m ← h`) and the next blow loads fresh
//! rock along `k_l` from the new bottom (the rotation indexes the bit between blows; the
//! indexing's own contribution to the depth is not modelled). The work of a blow without
//! damping (`d_c = 0`) is the area of its loop, dissipated in the rock:
//!
//! ```text
//! W_crater = k_l (z_m − h)^2 / 2 · (1 − k_l / k_u)
//! ```
//!
//! The rest of the loading work, `F_max^2 / (2 k_u)`, is stored elastically and returns to
//! the string on unloading. `d_c` (default 0) is a dashpot in parallel while in contact, for
//! the radiation of waves into the rock; Lundberg's analyses take none (the rock's
//! irreversible work is the loop area), so neither does the default.
//!
//! # As a contact law
//!
//! Piecewise affine in `(z, v)` (`ContactLaw`): branch 0 loading `(k_l, d_c, −k_l h)`, branch
//! 1 unloading `(k_u, d_c, −k_u z_p)`, branch 2 free `(0, 0, 0)`.

use serde::{Deserialize, Serialize};

use crate::error::{all_of, check_non_negative, check_param, check_positive, ModelError};

/// Parameters of the indentation law (`rock.indentation`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IndentationParams {
    /// k_l: loading stiffness \[N/m\].
    pub loading_stiffness_n_per_m: f64,
    /// k_u: unloading stiffness \[N/m\] (>= k_l).
    pub unloading_stiffness_n_per_m: f64,
    /// d_c: damping in contact \[N s/m\].
    pub damping_n_s_per_m: f64,
}

impl Default for IndentationParams {
    fn default() -> Self {
        Self {
            // button bits in hard rock load at 0.3 to 2 GN/m (docs/model/rock.md, "Indentation
            // law"): 1 GN/m gives k T / Z = 2.9 for the paper's 200 us pulse on the 17 cm^2 rod
            loading_stiffness_n_per_m: 1.0e9,
            // unloading several times stiffer than loading: 3 leaves 2/3 of the loading work
            // in the rock
            unloading_stiffness_n_per_m: 3.0e9,
            // Lundberg's law has none: the rock's work is the loop's area
            damping_n_s_per_m: 0.0,
        }
    }
}

impl IndentationParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<(), ModelError> {
        all_of([
            check_positive(
                "rock_model.indentation.loading_stiffness_n_per_m",
                self.loading_stiffness_n_per_m,
            ),
            check_param(
                "rock_model.indentation.unloading_stiffness_n_per_m",
                self.unloading_stiffness_n_per_m,
                self.unloading_stiffness_n_per_m >= self.loading_stiffness_n_per_m,
                &format!(
                    "must be finite and >= rock.indentation.loading_stiffness_n_per_m = {} N/m \
                     (unloading is at least as stiff as loading)",
                    self.loading_stiffness_n_per_m
                ),
            ),
            check_non_negative(
                "rock_model.indentation.damping_n_s_per_m",
                self.damping_n_s_per_m,
            ),
        ])
    }
}

/// What the indentation law remembers: the hole bottom, the deepest point of the blow under
/// way, and the craters it made. Part of the run's state (`DrillState::bit`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Crater {
    /// h: the hole bottom in the ground \[m\] (0 at the start; never decreases).
    pub bottom_m: f64,
    /// z_m: the deepest point of the blow under way (`h` between blows) \[m\].
    pub deepest_m: f64,
    /// Craters completed (blows that indented the rock and were unloaded).
    pub craters: u64,
    /// Σ W_crater: the loop work of the completed craters \[J\].
    pub crater_work_j: f64,
}

/// The branches of the law: `(α, β, γ)` of `f_c = α z + β v + γ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Branch {
    Loading,
    Unloading,
    Free,
}

impl IndentationParams {
    /// z_p of `m` \[m\].
    #[inline]
    pub fn permanent_bottom_m(&self, m: &Crater) -> f64 {
        let (kl, ku) = (
            self.loading_stiffness_n_per_m,
            self.unloading_stiffness_n_per_m,
        );
        m.deepest_m - kl * (m.deepest_m - m.bottom_m) / ku
    }

    /// The branch of index `i` (the order the implicit step tries them in).
    pub(crate) fn branch_of(i: usize) -> Option<Branch> {
        [Branch::Loading, Branch::Unloading, Branch::Free]
            .get(i)
            .copied()
    }

    /// `(α, β, γ)` of branch `b`.
    #[inline]
    pub(crate) fn coefficients(&self, m: &Crater, b: Branch) -> [f64; 3] {
        let (kl, ku, d) = (
            self.loading_stiffness_n_per_m,
            self.unloading_stiffness_n_per_m,
            self.damping_n_s_per_m,
        );
        match b {
            Branch::Loading => [kl, d, -kl * m.bottom_m],
            Branch::Unloading => [ku, d, -ku * self.permanent_bottom_m(m)],
            Branch::Free => [0.0, 0.0, 0.0],
        }
    }

    /// The branch that holds at `(z, v)`.
    #[inline]
    pub(crate) fn branch_at(&self, m: &Crater, (z, v): (f64, f64)) -> Branch {
        let b = if z >= m.deepest_m {
            Branch::Loading
        } else if z >= self.permanent_bottom_m(m) {
            Branch::Unloading
        } else {
            return Branch::Free;
        };
        let [a, bt, g] = self.coefficients(m, b);
        if a * z + bt * v + g >= 0.0 {
            b
        } else {
            Branch::Free
        }
    }

    /// Whether branch `b` holds at `(z, v)`: loading at or beyond `z_m`, unloading at or
    /// beyond `z_p`, either with a force `>= 0`; free always.
    #[inline]
    pub(crate) fn holds(&self, m: &Crater, b: Branch, (z, v): (f64, f64)) -> bool {
        let reach = match b {
            Branch::Loading => z >= m.deepest_m,
            Branch::Unloading => z >= self.permanent_bottom_m(m),
            Branch::Free => return true,
        };
        let [a, bt, g] = self.coefficients(m, b);
        reach && a * z + bt * v + g >= 0.0
    }

    /// f_c at `(z, v)` \[N\], and whether the bit is off the rock (no force).
    #[inline]
    pub fn force(&self, m: &Crater, (z, v): (f64, f64)) -> (f64, bool) {
        let b = self.branch_at(m, (z, v));
        let [a, bt, g] = self.coefficients(m, b);
        let f = a * z + bt * v + g;
        (f, b == Branch::Free)
    }

    /// The memory after a step ended at `z`: a deeper point on loading; the crater done once
    /// the bit is above its permanent bottom.
    #[inline]
    pub fn remember(&self, m: &mut Crater, z: f64) {
        if z > m.deepest_m {
            m.deepest_m = z;
        } else if m.deepest_m > m.bottom_m && z < self.permanent_bottom_m(m) {
            m.crater_work_j += self.loop_work_j(m);
            m.craters += 1;
            m.bottom_m = self.permanent_bottom_m(m);
            m.deepest_m = m.bottom_m;
        }
    }

    /// W_crater of the blow under way, `k_l (z_m − h)^2 / 2 (1 − k_l/k_u)` \[J\].
    #[inline]
    pub fn loop_work_j(&self, m: &Crater) -> f64 {
        let (kl, ku) = (
            self.loading_stiffness_n_per_m,
            self.unloading_stiffness_n_per_m,
        );
        let depth = m.deepest_m - m.bottom_m;
        0.5 * kl * depth * depth * (1.0 - kl / ku)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_loading_unloading_cycle_leaves_the_permanent_indentation_and_the_loop_work() {
        // k_l = 1 GN/m, k_u = 4 GN/m: loading to 40 um gives 40 kN; unloading along 4 GN/m
        // reaches zero force at 40 - 10 = 30 um; the loop's area 40e3 * 40e-6 / 2 * (3/4) =
        // 0.6 J. Exact arithmetic up to rounding: 1e-12 relative.
        let p = IndentationParams {
            loading_stiffness_n_per_m: 1e9,
            unloading_stiffness_n_per_m: 4e9,
            damping_n_s_per_m: 0.0,
        };
        let mut m = Crater::default();
        for z in [10e-6, 25e-6, 40e-6] {
            let (f, off) = p.force(&m, (z, 0.0));
            assert!(
                !off && (f - 1e9 * z).abs() < 1e-12 * f,
                "loading f({z}) = {f}"
            );
            p.remember(&mut m, z);
        }
        let (f, _) = p.force(&m, (35e-6, 0.0));
        assert!(
            (f - 20e3).abs() < 1e-8,
            "unloading f(35 um) = {f} N, expected 20 kN"
        );
        let (f, off) = p.force(&m, (29e-6, 0.0));
        assert!(
            f == 0.0 && off,
            "below z_p = 30 um: no force, off the rock ({f})"
        );
        p.remember(&mut m, 29e-6);
        assert!(
            (m.bottom_m - 30e-6).abs() < 1e-18,
            "bottom {} m",
            m.bottom_m
        );
        assert!((m.crater_work_j - 0.6).abs() < 1e-12, "{}", m.crater_work_j);
        assert_eq!((m.craters, m.deepest_m), (1, m.bottom_m));
        // the next blow loads fresh rock from the new bottom
        let (f, _) = p.force(&m, (35e-6, 0.0));
        assert!(
            (f - 5e3).abs() < 1e-8,
            "reloading f(35 um) = {f} N, expected 5 kN"
        );
    }
}
