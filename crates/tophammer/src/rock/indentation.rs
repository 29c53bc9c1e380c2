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
//! # Power-law loading
//!
//! With `α = loading_exponent ≠ 1` (`δ = z − h`, `δ_m = z_m − h`, `δ_r = reference_depth_m`):
//!
//! ```text
//! loading    (z ≥ z_m):        f_e = F_l(δ) = k_l δ_r (δ/δ_r)^α,   F_m = F_l(δ_m)
//! unloading  (z_p ≤ z < z_m):  f_e = k (z − z_p),   k = max(k_u, α F_m / δ_m),   z_p = z_m − F_m / k
//! W_crater = F_m δ_m / (α + 1) − F_m (z_m − z_p) / 2
//! ```
//!
//! `α = 1` takes the bilinear formulas above, bit for bit. The loading branch the implicit
//! step solves is the tangent at `z_m` (first order in the step, below).
//!
//! # As a contact law
//!
//! Piecewise affine in `(z, v)` (`ContactLaw`): branch 0 loading `(k_l, d_c, −k_l h)`, branch
//! 1 unloading `(k_u, d_c, −k_u z_p)`, branch 2 free `(0, 0, 0)`. Under a power law branch 0
//! is the tangent at the deepest point, where a loading step starts,
//! `(α F_m/δ_m, d_c, F_m − α F_m/δ_m z_m)` (slope 0 at `δ_m = 0`): its error over a step is
//! `F_l'' Δz² / 2`; the force reported and remembered is the power law's own.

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
    /// α: the loading exponent \[-\] (1: the linear law).
    pub loading_exponent: f64,
    /// δ_r: the depth at which `k_l` is the power law's secant stiffness \[m\] (read for
    /// `α ≠ 1` only).
    pub reference_depth_m: f64,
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
            // the linear law of Lundberg's analyses
            loading_exponent: 1.0,
            // a tenth of a millimetre: the order of a blow's indentation in hard rock
            reference_depth_m: 1.0e-4,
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
            check_param(
                "rock_model.indentation.loading_exponent",
                self.loading_exponent,
                (1.0..=3.0).contains(&self.loading_exponent),
                "must be in [1, 3] (1: linear; 1.5: Hertz's sphere; below 1 the tangent of \
                 the loading branch at the hole bottom is infinite)",
            ),
            check_positive(
                "rock_model.indentation.reference_depth_m",
                self.reference_depth_m,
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
    /// Whether the loading is linear (`α = 1`: every formula the bilinear law's, bit for bit).
    #[inline]
    fn linear(&self) -> bool {
        self.loading_exponent == 1.0
    }

    /// F_l(δ) = k_l δ_r (δ/δ_r)^α: the loading force at depth `δ >= 0` below the bottom \[N\].
    #[inline]
    pub fn loading_force_n(&self, depth: f64) -> f64 {
        let (kl, dr) = (self.loading_stiffness_n_per_m, self.reference_depth_m);
        if self.linear() {
            kl * depth
        } else {
            kl * dr * (depth.max(0.0) / dr).powf(self.loading_exponent)
        }
    }

    /// The unloading line of `m`: its stiffness and z_p \[N/m, m\]. From the peak
    /// `(z_m, F_m)` along `k = max(k_u, α F_m / δ_m)`, `z_p = z_m − F_m / k`: never shallower
    /// than the loading curve's tangent at the peak (a power law stiffens with depth), so
    /// `z_p >= z_m − δ_m / α >= h` and the loop's work is never negative.
    #[inline]
    fn unloading(&self, m: &Crater) -> (f64, f64) {
        let (kl, ku) = (
            self.loading_stiffness_n_per_m,
            self.unloading_stiffness_n_per_m,
        );
        let depth = m.deepest_m - m.bottom_m;
        if self.linear() {
            return (ku, m.deepest_m - kl * depth / ku);
        }
        if depth <= 0.0 {
            return (ku, m.deepest_m);
        }
        let f_m = self.loading_force_n(depth);
        let k = ku.max(self.loading_exponent * f_m / depth);
        (k, m.deepest_m - f_m / k)
    }

    /// z_p of `m` \[m\].
    #[inline]
    pub fn permanent_bottom_m(&self, m: &Crater) -> f64 {
        self.unloading(m).1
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
        let (kl, d) = (self.loading_stiffness_n_per_m, self.damping_n_s_per_m);
        match b {
            Branch::Loading if self.linear() => [kl, d, -kl * m.bottom_m],
            Branch::Loading => {
                // the tangent at the deepest point, where a loading step starts
                let depth = m.deepest_m - m.bottom_m;
                let f_m = self.loading_force_n(depth);
                let slope = if depth > 0.0 {
                    self.loading_exponent * f_m / depth
                } else {
                    0.0
                };
                [slope, d, f_m - slope * m.deepest_m]
            }
            Branch::Unloading => {
                let (k, z_p) = self.unloading(m);
                [k, d, -k * z_p]
            }
            Branch::Free => [0.0, 0.0, 0.0],
        }
    }

    /// The force of branch `b` at `(z, v)` \[N\]: its affine form, but the power law itself
    /// on loading.
    #[inline]
    fn branch_force(&self, m: &Crater, b: Branch, (z, v): (f64, f64)) -> f64 {
        if b == Branch::Loading && !self.linear() {
            return self.loading_force_n(z - m.bottom_m) + self.damping_n_s_per_m * v;
        }
        let [a, bt, g] = self.coefficients(m, b);
        a * z + bt * v + g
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
        if self.branch_force(m, b, (z, v)) >= 0.0 {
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
        (self.branch_force(m, b, (z, v)), b == Branch::Free)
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

    /// W_crater of the blow under way \[J\]: `k_l (z_m − h)^2 / 2 (1 − k_l/k_u)` (linear),
    /// `k_l δ_r^(1−α) δ_m^(α+1) / (α+1) − F_m (z_m − z_p) / 2` (power law, `δ_m = z_m − h`).
    #[inline]
    pub fn loop_work_j(&self, m: &Crater) -> f64 {
        let (kl, ku) = (
            self.loading_stiffness_n_per_m,
            self.unloading_stiffness_n_per_m,
        );
        let depth = m.deepest_m - m.bottom_m;
        if self.linear() {
            return 0.5 * kl * depth * depth * (1.0 - kl / ku);
        }
        let f_m = self.loading_force_n(depth);
        let loading = f_m * depth / (self.loading_exponent + 1.0);
        loading - 0.5 * f_m * (m.deepest_m - self.permanent_bottom_m(m))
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
            ..Default::default()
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

    #[test]
    fn a_power_law_loop_loads_along_k_l_delta_r_power_alpha_and_its_work_is_the_loops_area() {
        // alpha = 1.5 (Hertz's sphere), k_l = 1 GN/m secant at delta_r = 0.1 mm, k_u = 3 GN/m:
        // quasi-statically to 0.2 mm and back. The peak F_m = 1e9 * 1e-4 * 2^1.5 = 282.8 kN;
        // its tangent 1.5 F_m / 0.2 mm = 2.12 GN/m < k_u, so z_p = z_m - F_m / k_u.
        let p = IndentationParams {
            loading_exponent: 1.5,
            ..Default::default()
        };
        let (z_max, n) = (2e-4, 20_000);
        let mut m = Crater::default();
        // the loop's area by the trapezoid in z along the path, an independent measure
        let (mut area, mut last) = (0.0, (0.0, 0.0));
        let path = (0..=n)
            .map(|i| z_max * i as f64 / n as f64)
            .chain((0..=n).rev().map(|i| z_max * i as f64 / n as f64));
        for z in path {
            let (f, _) = p.force(&m, (z, 0.0));
            if z >= m.deepest_m && z > 0.0 {
                let expected = 1e9 * 1e-4 * (z / 1e-4_f64).powf(1.5);
                // rounding of the power: 1e-12 relative
                assert!(
                    (f - expected).abs() <= 1e-12 * expected,
                    "loading force at z = {z} m: measured {f} N, expected {expected} N"
                );
            }
            area += 0.5 * (f + last.1) * (z - last.0);
            last = (z, f);
            p.remember(&mut m, z);
        }
        let f_m = 1e9 * 1e-4 * 2f64.powf(1.5);
        let z_p = z_max - f_m / 3e9;
        // the crater closed once the bit was above z_p: exact to rounding
        assert!(
            (m.bottom_m - z_p).abs() <= 1e-15,
            "permanent bottom: measured {} m, expected z_m - F_m/k_u = {z_p} m, tol 1e-15 m",
            m.bottom_m
        );
        // closed form F_m z_m / (alpha + 1) - F_m (z_m - z_p) / 2 against the trapezoid's
        // area: its error is of order (z_max / n)^2 F'' (1e-8 relative at n = 2e4; the kink
        // at z_p within one interval adds F_m dz / 2 at most: 5e-5 relative)
        let w = f_m * z_max / 2.5 - 0.5 * f_m * (z_max - z_p);
        assert!(
            (m.crater_work_j - w).abs() <= 1e-12 * w,
            "loop work: measured {} J, expected the closed form {w} J",
            m.crater_work_j
        );
        assert!(
            (area - w).abs() <= 1e-4 * w,
            "loop work: closed form {w} J, the path's trapezoid {area} J, tol 1e-4 relative"
        );
    }

    #[test]
    fn the_power_laws_loading_branch_is_its_tangent_at_the_deepest_point() {
        // the affine branch the implicit step solves: exact at z_m, error of second order in
        // the step (F'' dz^2 / 2), so the step converges to first order in dt
        let p = IndentationParams {
            loading_exponent: 1.5,
            ..Default::default()
        };
        let m = Crater {
            deepest_m: 1e-4,
            ..Default::default()
        };
        let [a, _, g] = p.coefficients(&m, Branch::Loading);
        let exact = |z: f64| p.loading_force_n(z);
        assert!(
            (a * 1e-4 + g - exact(1e-4)).abs() <= 1e-9,
            "the tangent at z_m: {} N against F(z_m) = {} N",
            a * 1e-4 + g,
            exact(1e-4)
        );
        let err = |dz: f64| (a * (1e-4 + dz) + g - exact(1e-4 + dz)).abs();
        let ratio = err(2e-7) / err(1e-7);
        // second order: the ratio 4 to 1e-2 (the third-order term of dz / z_m = 1e-3)
        assert!(
            (ratio - 4.0).abs() < 1e-2,
            "tangent error ratio for a doubled step: measured {ratio}, expected 4 (second order)"
        );
    }
}
