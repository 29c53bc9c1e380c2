//! The two-node, three-DOF drill-string element, eqs. (14)-(18).
//!
//! # Theory
//!
//! Each node carries three DOF in this order: axial displacement `u` \[m\], lateral (shear)
//! displacement `w` \[m\] and roll (torsion) angle `phi` \[rad\]. For an element of length `L`:
//!
//! ```text
//! stiffness, eq. (14):      axial  (EA/L)     [ 1 -1; -1  1]
//!                           lateral (12EI/L^3) [ 1 -1; -1  1]
//!                           roll   (GJ/L)     [ 1 -1; -1  1]      (paper prints G/(JL): erratum)
//! geometric stiffness (15): (N/L) * axial [1 -1; -1 1], lateral (6/5)[1 -1; -1 1], roll 0
//!                           (row 5 made symmetric: erratum; N < 0 in compression)
//! consistent mass, eq. (18): axial  rho A L [1/3 1/6; 1/6 1/3]
//!                           lateral rho A L [78/210 27/210; 27/210 78/210]
//!                           roll   rho J L [1/3 1/6; 1/6 1/3]
//! transformation (16)-(17): k_global = T^T k_local T,  T = diag(t, t),
//!                           t = [cos th  sin th  0; -sin th  cos th  0; 0  0  1]
//! ```
//!
//! The lateral term of eqs. (14), (15), (18) has no bending-rotation DOF: it is a chain of
//! shear springs rather than an Euler-Bernoulli element (see `docs/model.md`, "Deviations from
//! the paper"), and its frequencies depend on the mesh. It is kept as the paper prints it
//! (`lateral.element = "paper"`); the axial and roll parts are the standard linear bar and
//! shaft elements, whose frequencies converge as `O(h^2)`.
//!
//! # Euler-Bernoulli bending element (the default lateral element)
//!
//! Transverse displacement `w` \[m\] and bending rotation `theta = dw/dx` \[rad\] at each
//! node, Hermite cubic shape functions, DOF order `[w1, theta1, w2, theta2]`:
//!
//! ```text
//! stiffness:            (EI/L^3)    [ 12    6L   -12    6L  ;  6L  4L^2  -6L   2L^2 ;
//!                                    -12   -6L    12   -6L  ;  6L  2L^2  -6L   4L^2 ]
//! consistent mass:      (rhoAL/420) [ 156   22L   54   -13L ; 22L  4L^2  13L  -3L^2 ;
//!                                      54   13L  156   -22L ; -13L -3L^2 -22L  4L^2 ]
//! geometric stiffness:  (N/(30L))   [ 36    3L   -36    3L  ;  3L  4L^2  -3L   -L^2 ;
//!                                    -36   -3L    36   -3L  ;  3L  -L^2  -3L   4L^2 ]
//! ```
//!
//! The geometric stiffness is `N int (dw/dx)^2 dx` (tension `N > 0` stiffens, compression
//! lowers the bending frequencies). All three share one pattern (see [`hermite_pattern`]).
//! Rotary inertia and shear deformation (Timoshenko) are neglected. They lower a mode of
//! wavenumber `beta` by about `(beta r_g)^2 (1 + E/(k_s G))/2` in frequency, `r_g = sqrt(I/A)`
//! (1.94 cm for the paper's rod), `k_s` about 0.5 for a thick tube: about 0.2 % on the first
//! clamped-pinned mode of the paper's string (`beta L = 3.93`) and 3 % on the fifth
//! (`beta L = 16.5`).

/// A 6 x 6 element matrix in the DOF order `[u1, w1, phi1, u2, w2, phi2]`.
pub type ElementMatrix = [[f64; 6]; 6];

/// Section and material of one element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamElement {
    /// L: element length \[m\].
    pub length: f64,
    /// A: cross-section area \[m^2\].
    pub area: f64,
    /// E: Young's modulus \[Pa\].
    pub youngs_modulus: f64,
    /// G: shear modulus \[Pa\].
    pub shear_modulus: f64,
    /// J: polar moment of area \[m^4\].
    pub polar_moment: f64,
    /// I: area moment of inertia \[m^4\].
    pub area_moment: f64,
    /// rho: density \[kg/m^3\].
    pub density: f64,
}

/// Fills the pattern `s * [1 -1; -1 1]` for one DOF family (0 axial, 1 lateral, 2 roll).
fn add_pair(m: &mut ElementMatrix, family: usize, diag: f64, off: f64) {
    let (a, b) = (family, family + 3);
    m[a][a] += diag;
    m[b][b] += diag;
    m[a][b] += off;
    m[b][a] += off;
}

impl BeamElement {
    /// Local elastic stiffness, eq. (14) with the torsion term `GJ/L`.
    pub fn stiffness_local(&self) -> ElementMatrix {
        let l = self.length;
        let ka = self.area * self.youngs_modulus / l;
        let kl = 12.0 * self.youngs_modulus * self.area_moment / (l * l * l);
        let kr = self.shear_modulus * self.polar_moment / l;
        let mut k = [[0.0; 6]; 6];
        add_pair(&mut k, 0, ka, -ka);
        add_pair(&mut k, 1, kl, -kl);
        add_pair(&mut k, 2, kr, -kr);
        k
    }

    /// Local geometric stiffness, eq. (15) with its row 5 made symmetric; `axial_force` is `N`
    /// \[N\], negative in compression.
    pub fn geometric_stiffness_local(&self, axial_force: f64) -> ElementMatrix {
        let s = axial_force / self.length;
        let mut k = [[0.0; 6]; 6];
        add_pair(&mut k, 0, s, -s);
        add_pair(&mut k, 1, 1.2 * s, -1.2 * s);
        k
    }

    /// Local consistent mass, eq. (18).
    pub fn mass_local(&self) -> ElementMatrix {
        let ml = self.density * self.area * self.length;
        let mj = self.density * self.polar_moment * self.length;
        let mut m = [[0.0; 6]; 6];
        add_pair(&mut m, 0, ml / 3.0, ml / 6.0);
        add_pair(&mut m, 1, 78.0 * ml / 210.0, 27.0 * ml / 210.0);
        add_pair(&mut m, 2, mj / 3.0, mj / 6.0);
        m
    }
}

/// A 4 x 4 bending element matrix in the DOF order `[w1, theta1, w2, theta2]`.
pub type BendingMatrix = [[f64; 4]; 4];

/// The symmetric pattern shared by the Hermite bending matrices:
///
/// ```text
/// s [ a    bL    c    dL  ;  bL   eL^2  -dL   fL^2 ;
///     c   -dL    a   -bL  ;  dL   fL^2  -bL   eL^2 ]
/// ```
///
/// for `[a, b, c, d, e, f]` (the mirror symmetry of a uniform element about its centre).
pub fn hermite_pattern(s: f64, l: f64, [a, b, c, d, e, f]: [f64; 6]) -> BendingMatrix {
    let (bl, dl, el, fl) = (b * l, d * l, e * l * l, f * l * l);
    [
        [a, bl, c, dl],
        [bl, el, -dl, fl],
        [c, -dl, a, -bl],
        [dl, fl, -bl, el],
    ]
    .map(|row| row.map(|x| s * x))
}

impl BeamElement {
    /// Euler-Bernoulli bending stiffness `(EI/L^3) [12 6L -12 6L; ...]`.
    pub fn bending_stiffness(&self) -> BendingMatrix {
        let l = self.length;
        let s = self.youngs_modulus * self.area_moment / (l * l * l);
        hermite_pattern(s, l, [12.0, 6.0, -12.0, 6.0, 4.0, 2.0])
    }

    /// Consistent bending mass `(rho A L/420) [156 22L 54 -13L; ...]` (no rotary inertia).
    pub fn bending_mass(&self) -> BendingMatrix {
        let l = self.length;
        let s = self.density * self.area * l / 420.0;
        hermite_pattern(s, l, [156.0, 22.0, 54.0, -13.0, 4.0, -3.0])
    }

    /// Bending geometric stiffness `(N/(30L)) [36 3L -36 3L; ...]`; `axial_force` is `N` \[N\],
    /// negative in compression.
    pub fn bending_geometric_stiffness(&self, axial_force: f64) -> BendingMatrix {
        let l = self.length;
        hermite_pattern(
            axial_force / (30.0 * l),
            l,
            [36.0, 3.0, -36.0, 3.0, 4.0, -1.0],
        )
    }
}

/// The element transformation `T = diag(t, t)` of eqs. (16)-(17) for an element at angle
/// `theta` \[rad\] to the global x axis.
pub fn transformation(theta: f64) -> ElementMatrix {
    let (s, c) = theta.sin_cos();
    let mut t = [[0.0; 6]; 6];
    for o in [0, 3] {
        t[o][o] = c;
        t[o][o + 1] = s;
        t[o + 1][o] = -s;
        t[o + 1][o + 1] = c;
        t[o + 2][o + 2] = 1.0;
    }
    t
}

/// `T^T k T`, eq. (17).
pub fn to_global(k_local: &ElementMatrix, theta: f64) -> ElementMatrix {
    let t = transformation(theta);
    let mut kt = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            kt[i][j] = (0..6).map(|m| k_local[i][m] * t[m][j]).sum();
        }
    }
    let mut g = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            g[i][j] = (0..6).map(|m| t[m][i] * kt[m][j]).sum();
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel() -> BeamElement {
        BeamElement {
            length: 3.1 / 90.0,
            area: 17e-4,
            youngs_modulus: 210e9,
            shear_modulus: 79.3e9,
            polar_moment: 1.2791e-6,
            area_moment: 1.2791e-6 / 2.0,
            density: 7850.0,
        }
    }

    #[test]
    fn element_matrices_are_symmetric() {
        fn check<const N: usize>(m: &[[f64; N]; N], what: &str) {
            for i in 0..N {
                for j in 0..N {
                    assert_eq!(m[i][j], m[j][i], "{what}: entry ({i},{j}) not symmetric");
                }
            }
        }
        let e = steel();
        check(&e.stiffness_local(), "stiffness");
        check(&e.geometric_stiffness_local(-1e4), "geometric stiffness");
        check(&e.mass_local(), "mass");
        check(&e.bending_stiffness(), "bending stiffness");
        check(&e.bending_mass(), "bending mass");
        check(
            &e.bending_geometric_stiffness(-1e4),
            "bending geometric stiffness",
        );
    }

    #[test]
    fn rigid_translation_and_rotation_carry_no_elastic_force() {
        // A rigid motion (equal DOF at both nodes) must produce zero element force: this is
        // what makes the element consistent; exact up to round-off.
        let e = steel();
        let k = e.stiffness_local();
        for family in 0..3 {
            let mut v = [0.0; 6];
            v[family] = 1.0;
            v[family + 3] = 1.0;
            for (i, row) in k.iter().enumerate() {
                let f: f64 = row.iter().zip(v).map(|(a, b)| a * b).sum();
                let scale = row.iter().map(|a| a.abs()).fold(0.0, f64::max);
                assert!(
                    f.abs() <= 1e-12 * scale,
                    "row {i}, family {family}: force {f}"
                );
            }
        }
    }

    #[test]
    fn mass_matrix_carries_the_element_mass_and_inertia() {
        // Kinetic energy of a rigid unit velocity must equal m/2 (axial, lateral) and
        // rho J L / 2 (roll): conservation of mass and rotational inertia.
        let e = steel();
        let m = e.mass_local();
        let mass = e.density * e.area * e.length;
        let inertia = e.density * e.polar_moment * e.length;
        for (family, expected) in [(0, mass), (1, mass), (2, inertia)] {
            let (a, b) = (family, family + 3);
            let total = m[a][a] + m[a][b] + m[b][a] + m[b][b];
            assert!(
                (total - expected).abs() <= 1e-12 * expected,
                "family {family}: rigid mass {total}, expected {expected}"
            );
        }
    }

    #[test]
    fn torsion_uses_gj_over_l() {
        let e = steel();
        let k = e.stiffness_local();
        let expected = e.shear_modulus * e.polar_moment / e.length;
        assert!((k[2][2] - expected).abs() <= 1e-9 * expected);
        assert_eq!(k[2][5], -k[2][2]);
    }

    /// `v^T m v`.
    fn quadratic(m: &BendingMatrix, v: [f64; 4]) -> f64 {
        (0..4)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| v[i] * m[i][j] * v[j])
            .sum()
    }

    #[test]
    fn rigid_bending_motions_carry_no_elastic_force() {
        // A rigid translation (w = 1) and a rigid rotation (w = x, theta = 1) bend nothing:
        // the elastic force K v vanishes up to round-off (1e-12 of the row's largest entry).
        let e = steel();
        let k = e.bending_stiffness();
        for v in [[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, e.length, 1.0]] {
            for (i, row) in k.iter().enumerate() {
                let f: f64 = row.iter().zip(v).map(|(a, b)| a * b).sum();
                let scale = row.iter().map(|a| a.abs()).fold(0.0, f64::max) * e.length;
                assert!(f.abs() <= 1e-12 * scale, "rigid {v:?}: row {i} force {f}");
            }
        }
    }

    #[test]
    fn bending_energies_of_rigid_motions_match_their_integrals() {
        // Kinetic energy of a unit translation: 2 T = rho A L (conservation of mass); the
        // geometric work of a unit rigid rotation: N int (w')^2 dx = N L; the strain energy of
        // a uniform curvature kappa (w = kappa x^2/2): 2 U = EI kappa^2 L. Each is exact for
        // Hermite cubics (the fields are in the element's space): 1e-12 relative.
        let e = steel();
        let l = e.length;
        let n = -1e4;
        let kappa = 0.3;
        let cases = [
            (
                "rigid mass",
                quadratic(&e.bending_mass(), [1.0, 0.0, 1.0, 0.0]),
                e.density * e.area * l,
            ),
            (
                "geometric work",
                quadratic(&e.bending_geometric_stiffness(n), [0.0, 1.0, l, 1.0]),
                n * l,
            ),
            (
                "bending energy",
                quadratic(
                    &e.bending_stiffness(),
                    [0.0, 0.0, kappa * l * l / 2.0, kappa * l],
                ),
                e.youngs_modulus * e.area_moment * kappa * kappa * l,
            ),
        ];
        for (what, got, expected) in cases {
            assert!(
                (got - expected).abs() <= 1e-12 * expected.abs(),
                "{what}: measured {got}, expected {expected}, tolerance 1e-12 relative"
            );
        }
    }

    #[test]
    fn transformation_is_orthogonal_and_rotation_invariant() {
        // T is orthogonal, so T^T k T has the same eigenvalues (trace and Frobenius norm are
        // invariants we can check without an eigen-solver); theta = 0 is the identity.
        let e = steel();
        let k = e.stiffness_local();
        let g0 = to_global(&k, 0.0);
        assert_eq!(g0, k);
        let th = 0.7;
        let t = transformation(th);
        for i in 0..6 {
            for j in 0..6 {
                let tt: f64 = (0..6).map(|m| t[m][i] * t[m][j]).sum();
                let id = if i == j { 1.0 } else { 0.0 };
                assert!((tt - id).abs() < 1e-15, "T^T T ({i},{j}) = {tt}");
            }
        }
        let g = to_global(&k, th);
        let trace = |m: &ElementMatrix| (0..6).map(|i| m[i][i]).sum::<f64>();
        let frob = |m: &ElementMatrix| m.iter().flatten().map(|a| a * a).sum::<f64>().sqrt();
        let tol = 1e-12 * frob(&k);
        assert!((trace(&g) - trace(&k)).abs() < tol);
        assert!((frob(&g) - frob(&k)).abs() < tol);
    }
}
