//! Mesh and global matrices, eqs. (19)-(21), with the boundary conditions of Fig. 4.
//!
//! # Theory
//!
//! The string is a straight line of `n_rod + n_bit` elements from the drill end (node 0) to the
//! bit end (node `n`). Element matrices (eqs. 14, 15, 18) are rotated to global axes (eq. 17;
//! `theta = 0` on a straight string) and summed, eq. (19):
//!
//! ```text
//! M = sum_i m_global^i,   K = sum_i (k_global^i + k_g^i),   D = alpha M + beta K   (eq. 21)
//! ```
//!
//! With every `theta = 0` the axial, lateral and roll DOF do not couple (the cross-family
//! entries of every element matrix are exactly zero; checked here), so the global matrices are
//! stored as three independent family blocks, each tridiagonal in node order.
//!
//! Boundary conditions (Fig. 4):
//! - drill end, lateral: fixed (`w_0 = 0`, the DOF is removed);
//! - drill end, roll: driven at a constant speed. The string is modelled in the frame that
//!   rotates with the drive, where the roll DOF is the twist relative to the rigid rotation and
//!   the drill end is fixed (`phi_0 = 0`, removed);
//! - drill end, axial: free, loaded by the impact and feed force (input);
//! - bit end: spring `k` and damper `d` to ground in each family, added to the corresponding
//!   diagonal cells of `K` and `D` after Rayleigh damping is formed, so `D` stays
//!   `alpha M + beta K_structure + d e e^T` (the boundary damper is not proportional).

use faer::Mat;

use super::element::{to_global, BeamElement, ElementMatrix};
use super::params::{DrillStringParams, Family, SegmentParams};
use crate::error::ModelError;

/// Node positions and elements of the string.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// x of every node from the drill end \[m\].
    pub node_x: Vec<f64>,
    /// Element `i` joins nodes `i` and `i + 1`.
    pub elements: Vec<BeamElement>,
}

impl Mesh {
    /// Builds the rod-then-bit mesh.
    pub fn new(params: &DrillStringParams) -> Self {
        let mut node_x = vec![0.0];
        let mut elements = Vec::new();
        let mut x0 = 0.0;
        for seg in [&params.rod, &params.bit] {
            let el = segment_element(seg);
            for j in 1..=seg.n_elements {
                node_x.push(x0 + seg.length_m * j as f64 / seg.n_elements as f64);
                elements.push(el);
            }
            x0 += seg.length_m;
        }
        Self { node_x, elements }
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.node_x.len()
    }

    /// The element containing `x` and the local coordinate `xi` in \[0, 1\].
    pub fn locate(&self, x: f64) -> (usize, f64) {
        let n = self.elements.len();
        let i = match self.node_x.partition_point(|&xn| xn <= x) {
            0 => 0,
            p => (p - 1).min(n - 1),
        };
        let xi = (x - self.node_x[i]) / (self.node_x[i + 1] - self.node_x[i]);
        (i, xi.clamp(0.0, 1.0))
    }
}

fn segment_element(seg: &SegmentParams) -> BeamElement {
    BeamElement {
        length: seg.length_m / seg.n_elements as f64,
        area: seg.area_m2,
        youngs_modulus: seg.youngs_modulus_pa,
        shear_modulus: seg.shear_modulus_pa,
        polar_moment: seg.polar_moment_m4,
        area_moment: seg.area_moment(),
        density: seg.density_kg_per_m3,
    }
}

/// The matrices of one DOF family.
#[derive(Debug, Clone)]
pub struct FamilyMatrices {
    /// Which family.
    pub family: Family,
    /// Node index of each DOF of this family (constrained nodes are absent).
    pub node_of_dof: Vec<usize>,
    /// M, eq. (19) \[kg or kg m^2\].
    pub m: Mat<f64>,
    /// Structural stiffness, elastic plus geometric (eqs. 14, 15), without the boundary spring.
    pub k_structure: Mat<f64>,
    /// Rayleigh damping `alpha M + beta K_structure`, eq. (21), without the boundary damper.
    pub d_rayleigh: Mat<f64>,
    /// Boundary spring at the bit-end DOF.
    pub k_boundary: f64,
    /// Boundary damper at the bit-end DOF.
    pub d_boundary: f64,
}

impl FamilyMatrices {
    /// Number of DOF.
    pub fn n(&self) -> usize {
        self.node_of_dof.len()
    }

    /// Index of the bit-end DOF (the last node).
    pub fn bit_dof(&self) -> usize {
        self.n() - 1
    }

    /// DOF index of a node, if the node is not constrained.
    pub fn dof_of_node(&self, node: usize) -> Option<usize> {
        self.node_of_dof.iter().position(|&n| n == node)
    }

    /// K with the boundary spring.
    pub fn k(&self) -> Mat<f64> {
        let mut k = self.k_structure.clone();
        let b = self.bit_dof();
        k[(b, b)] += self.k_boundary;
        k
    }

    /// D with the boundary damper.
    pub fn d(&self) -> Mat<f64> {
        let mut d = self.d_rayleigh.clone();
        let b = self.bit_dof();
        d[(b, b)] += self.d_boundary;
        d
    }
}

/// The assembled string.
#[derive(Debug, Clone)]
pub struct AssembledString {
    /// Mesh.
    pub mesh: Mesh,
    /// Family blocks in the order axial, lateral, roll.
    pub families: [FamilyMatrices; 3],
}

impl AssembledString {
    /// Assembles eqs. (14)-(21) with the boundary conditions of Fig. 4.
    pub fn new(params: &DrillStringParams) -> Result<Self, ModelError> {
        params.validate()?;
        let mesh = Mesh::new(params);
        let n_nodes = mesh.n_nodes();
        let n_axial = params.static_axial_force_n;

        let globals: Vec<(ElementMatrix, ElementMatrix)> = mesh
            .elements
            .iter()
            .map(|e| {
                let mut k = e.stiffness_local();
                let kg = e.geometric_stiffness_local(n_axial);
                for i in 0..6 {
                    for j in 0..6 {
                        k[i][j] += kg[i][j];
                    }
                }
                (to_global(&k, 0.0), to_global(&e.mass_local(), 0.0))
            })
            .collect();
        check_decoupled(&globals)?;

        let families = Family::ALL.map(|family| {
            let f = family.index();
            // Lateral and roll are fixed at the drill end (Fig. 4); axial is free there.
            let first = if family == Family::Axial { 0 } else { 1 };
            let node_of_dof: Vec<usize> = (first..n_nodes).collect();
            let n = node_of_dof.len();
            let mut m = Mat::<f64>::zeros(n, n);
            let mut k = Mat::<f64>::zeros(n, n);
            for (e, (ke, me)) in globals.iter().enumerate() {
                for (a, node_a) in [e, e + 1].into_iter().enumerate() {
                    for (b, node_b) in [e, e + 1].into_iter().enumerate() {
                        if node_a < first || node_b < first {
                            continue;
                        }
                        let (ia, ib) = (node_a - first, node_b - first);
                        k[(ia, ib)] += ke[3 * a + f][3 * b + f];
                        m[(ia, ib)] += me[3 * a + f][3 * b + f];
                    }
                }
            }
            let mut d = Mat::<f64>::zeros(n, n);
            for i in 0..n {
                for j in 0..n {
                    d[(i, j)] = params.rayleigh.alpha_per_s * m[(i, j)]
                        + params.rayleigh.beta_s * k[(i, j)];
                }
            }
            let (kb, db) = params.boundary.of(family);
            FamilyMatrices {
                family,
                node_of_dof,
                m,
                k_structure: k,
                d_rayleigh: d,
                k_boundary: kb,
                d_boundary: db,
            }
        });
        Ok(Self { mesh, families })
    }

    /// The block of one family.
    pub fn family(&self, family: Family) -> &FamilyMatrices {
        &self.families[family.index()]
    }
}

/// Every cross-family entry must vanish for the block storage to be exact.
fn check_decoupled(globals: &[(ElementMatrix, ElementMatrix)]) -> Result<(), ModelError> {
    for (e, (k, m)) in globals.iter().enumerate() {
        for i in 0..6 {
            for j in 0..6 {
                if i % 3 != j % 3 && (k[i][j] != 0.0 || m[i][j] != 0.0) {
                    return Err(ModelError::Numerical {
                        what: "assembly".into(),
                        detail: format!(
                            "element {e} couples DOF families ({i},{j}); the block storage needs a straight string"
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn total_mass_and_inertia_are_conserved() {
        // 1^T M 1 over the free axial family equals the physical mass of rod + bit; exact up to
        // round-off (1e-12 relative).
        let p = DrillStringParams::default();
        let s = AssembledString::new(&p).unwrap();
        let ax = s.family(Family::Axial);
        let total: f64 = (0..ax.n())
            .flat_map(|i| (0..ax.n()).map(move |j| (i, j)))
            .map(|(i, j)| ax.m[(i, j)])
            .sum();
        let expected = p.rod.density_kg_per_m3 * p.rod.area_m2 * p.rod.length_m
            + p.bit.density_kg_per_m3 * p.bit.area_m2 * p.bit.length_m;
        assert!(
            (total - expected).abs() < 1e-12 * expected,
            "mass {total} kg, expected {expected} kg"
        );
    }

    #[test]
    fn constrained_dofs_are_removed() {
        let p = DrillStringParams::default();
        let s = AssembledString::new(&p).unwrap();
        let nn = p.rod.n_elements + p.bit.n_elements + 1;
        assert_eq!(s.family(Family::Axial).n(), nn);
        assert_eq!(s.family(Family::Lateral).n(), nn - 1);
        assert_eq!(s.family(Family::Roll).n(), nn - 1);
        assert_eq!(s.family(Family::Roll).dof_of_node(0), None);
    }

    #[test]
    fn locate_finds_the_element() {
        let p = DrillStringParams::default();
        let mesh = Mesh::new(&p);
        let (i, xi) = mesh.locate(1.55);
        assert!(mesh.node_x[i] <= 1.55 && 1.55 <= mesh.node_x[i + 1]);
        assert!((mesh.node_x[i] + xi * (mesh.node_x[i + 1] - mesh.node_x[i]) - 1.55).abs() < 1e-12);
        assert_eq!(mesh.locate(p.total_length()).0, mesh.elements.len() - 1);
    }
}
