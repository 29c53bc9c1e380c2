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
//! The lateral family uses the element of `lateral.element`: the Euler-Bernoulli beam (two
//! DOF per node, `theta_i` then `w_i`, so the bit-end displacement is the last DOF) or the
//! paper's shear-spring chain (one DOF per node). The geometric stiffness takes the static
//! axial force `N` in every element: the feed force enters at the drill end and is balanced
//! by the rock at the bit, with no distributed axial load between (self-weight neglected).
//!
//! Buckling: with `K_e` the elastic lateral stiffness (boundary springs included) and `G` the
//! geometric stiffness of a unit tension (positive semi-definite), the stiffness at a
//! compression `P` is `K_e - P G`, singular at the smallest `P` of `K_e phi = P G phi`:
//!
//! ```text
//! G phi = mu K_e phi,    P_cr = 1 / mu_max
//! ```
//!
//! A static compression `-N >= P_cr` is an error naming `static_axial_force_n`.
//!
//! Boundary conditions (Fig. 4):
//! - drill end, lateral: `w_0 = 0`, and `theta_0 = 0` when clamped (`lateral.drill_end`);
//!   constrained DOF are removed;
//! - drill end, roll: driven at a constant speed. The string is modelled in the frame that
//!   rotates with the drive, where the roll DOF is the twist relative to the rigid rotation and
//!   the drill end is fixed (`phi_0 = 0`, removed);
//! - drill end, axial: free, loaded by the impact and feed force (input);
//! - bit end: spring `k` and damper `d` to ground in each family, added to the corresponding
//!   diagonal cells of `K` and `D` after Rayleigh damping is formed, so `D` stays
//!   `alpha M + beta K_structure + d e e^T` (the boundary damper is not proportional).
//!   With the beam element an optional rotational spring `k_theta` acts on the bit-end
//!   rotation (`lateral.k_bit_rotation_n_m_per_rad`, default 0), added to `K` alike.

use faer::Mat;

use super::element::{to_global, BeamElement, BendingMatrix, ElementMatrix};
use super::params::{BoundaryParams, DrillEndSupport, DrillStringParams, Family, SegmentParams};
use crate::error::ModelError;
use crate::linalg::generalized_symmetric_eigen;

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
    /// `true` for a bending-rotation DOF `theta` \[rad\] (the lateral family with the
    /// Euler-Bernoulli element); the other DOF are the family's displacement or roll angle. Per
    /// node the rotation comes first, so the bit-end displacement is the last DOF.
    pub rotation: Vec<bool>,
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
    /// Rotational spring at the bit-end bending rotation: `(dof, k_theta)` \[N m/rad\], with
    /// the Euler-Bernoulli element only.
    pub k_rotation_boundary: Option<(usize, f64)>,
}

impl FamilyMatrices {
    /// Number of DOF.
    pub fn n(&self) -> usize {
        self.node_of_dof.len()
    }

    /// Index of the bit-end DOF (the displacement of the last node, the last DOF).
    pub fn bit_dof(&self) -> usize {
        self.n() - 1
    }

    /// The displacement (or roll angle) DOF of a node, if the node's is not constrained.
    pub fn dof_of_node(&self, node: usize) -> Option<usize> {
        (0..self.n()).find(|&i| self.node_of_dof[i] == node && !self.rotation[i])
    }

    /// The bending-rotation DOF of a node, if the family has one there.
    pub fn rotation_of_node(&self, node: usize) -> Option<usize> {
        (0..self.n()).find(|&i| self.node_of_dof[i] == node && self.rotation[i])
    }

    /// K with the boundary springs.
    pub fn k(&self) -> Mat<f64> {
        let mut k = self.k_structure.clone();
        let b = self.bit_dof();
        k[(b, b)] += self.k_boundary;
        if let Some((r, kr)) = self.k_rotation_boundary {
            k[(r, r)] += kr;
        }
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
    /// P_cr: the compression \[N\] at which the lateral stiffness `K_e - P G` (boundary springs
    /// included) turns singular, the buckling load; `None` if it cannot be computed (`K_e`
    /// singular: a mechanism).
    pub buckling_load_n: Option<f64>,
}

/// The global (displacement, rotation) DOF of every node, `None` where constrained or absent.
type DofMap = Vec<[Option<usize>; 2]>;

/// The DOF of one family: per node the rotation (if `rotations`, except a clamped drill end)
/// then the displacement (from node `first_free` on).
fn dof_map(
    n_nodes: usize,
    first_free: usize,
    rotations: Option<DrillEndSupport>,
) -> (DofMap, Vec<usize>, Vec<bool>) {
    let (mut map, mut nodes, mut rot) = (Vec::new(), Vec::new(), Vec::new());
    for node in 0..n_nodes {
        let mut entry = [None, None];
        let has_rotation = match rotations {
            Some(DrillEndSupport::Clamped) => node > 0,
            Some(DrillEndSupport::Pinned) => true,
            None => false,
        };
        for (kind, present) in [(1, has_rotation), (0, node >= first_free)] {
            if present {
                entry[kind] = Some(nodes.len());
                nodes.push(node);
                rot.push(kind == 1);
            }
        }
        map.push(entry);
    }
    (map, nodes, rot)
}

/// Sums element matrices into an `n x n` global matrix; each element gives its local DOF's
/// global indices (`None`: constrained) and its local matrix.
fn scatter<const L: usize>(
    n: usize,
    elements: impl Iterator<Item = ([Option<usize>; L], [[f64; L]; L])>,
) -> Mat<f64> {
    let mut g = Mat::<f64>::zeros(n, n);
    for (dofs, local) in elements {
        for (a, ia) in dofs.iter().enumerate() {
            for (b, ib) in dofs.iter().enumerate() {
                if let (Some(ia), Some(ib)) = (ia, ib) {
                    g[(*ia, *ib)] += local[a][b];
                }
            }
        }
    }
    g
}

/// The 2 x 2 block of family `f` of a 6 x 6 element matrix.
fn bar_block(m: &ElementMatrix, f: usize) -> [[f64; 2]; 2] {
    [[m[f][f], m[f][f + 3]], [m[f + 3][f], m[f + 3][f + 3]]]
}

/// The 4 local DOF `[w1, theta1, w2, theta2]` of bending element `e`.
fn bending_dofs(map: &DofMap, e: usize) -> [Option<usize>; 4] {
    [map[e][0], map[e][1], map[e + 1][0], map[e + 1][1]]
}

/// The element matrices of one family before assembly: elastic plus geometric stiffness at
/// the static force, mass, and the geometric stiffness of a unit tension (for P_cr).
struct FamilyParts {
    k: Mat<f64>,
    m: Mat<f64>,
    g_unit: Mat<f64>,
    dofs: (Vec<usize>, Vec<bool>),
}

impl FamilyParts {
    /// A bar-type family (axial, roll, or the paper's lateral chain) from the global 6 x 6
    /// element matrices `(k + k_g, m)`.
    fn bar(mesh: &Mesh, family: Family, globals: &[(ElementMatrix, ElementMatrix)]) -> FamilyParts {
        let f = family.index();
        // Lateral and roll are fixed at the drill end (Fig. 4); axial is free there.
        let first = if family == Family::Axial { 0 } else { 1 };
        let (map, nodes, rot) = dof_map(mesh.n_nodes(), first, None);
        let n = nodes.len();
        let dofs = |e: usize| [map[e][0], map[e + 1][0]];
        let k = scatter(
            n,
            globals
                .iter()
                .enumerate()
                .map(|(e, g)| (dofs(e), bar_block(&g.0, f))),
        );
        let m = scatter(
            n,
            globals
                .iter()
                .enumerate()
                .map(|(e, g)| (dofs(e), bar_block(&g.1, f))),
        );
        let g_unit = scatter(
            n,
            mesh.elements.iter().enumerate().map(|(e, el)| {
                let g = to_global(&el.geometric_stiffness_local(1.0), 0.0);
                (dofs(e), bar_block(&g, f))
            }),
        );
        FamilyParts {
            k,
            m,
            g_unit,
            dofs: (nodes, rot),
        }
    }

    /// The lateral family with the Euler-Bernoulli element at the static axial force `n_axial`.
    fn bending(mesh: &Mesh, support: DrillEndSupport, n_axial: f64) -> FamilyParts {
        let (map, nodes, rot) = dof_map(mesh.n_nodes(), 1, Some(support));
        let n = nodes.len();
        let each = |f: &dyn Fn(&BeamElement) -> BendingMatrix| {
            let blocks = mesh.elements.iter().enumerate();
            scatter(n, blocks.map(|(e, el)| (bending_dofs(&map, e), f(el))))
        };
        let k = each(&|el| {
            let (ke, kg) = (
                el.bending_stiffness(),
                el.bending_geometric_stiffness(n_axial),
            );
            std::array::from_fn(|i| std::array::from_fn(|j| ke[i][j] + kg[i][j]))
        });
        FamilyParts {
            k,
            m: each(&|el| el.bending_mass()),
            g_unit: each(&|el| el.bending_geometric_stiffness(1.0)),
            dofs: (nodes, rot),
        }
    }

    /// The family's matrices with Rayleigh damping and the bit-end boundary.
    fn finish(self, params: &DrillStringParams, family: Family) -> FamilyMatrices {
        let FamilyParts {
            k,
            m,
            dofs: (node_of_dof, rotation),
            ..
        } = self;
        let n = node_of_dof.len();
        let d = Mat::<f64>::from_fn(n, n, |i, j| {
            params.rayleigh.alpha_per_s * m[(i, j)] + params.rayleigh.beta_s * k[(i, j)]
        });
        let (kb, db) = params.boundary.of(family);
        let bit_rotation = (n >= 2 && rotation[n - 2]).then_some(n - 2);
        FamilyMatrices {
            family,
            node_of_dof,
            rotation,
            m,
            k_structure: k,
            d_rayleigh: d,
            k_boundary: kb,
            d_boundary: db,
            k_rotation_boundary: bit_rotation
                .map(|r| (r, params.lateral.k_bit_rotation_n_m_per_rad)),
        }
    }
}

impl AssembledString {
    /// The same matrices with the bit-rock springs and dampers of `boundary` (Fig. 4) in place
    /// of the built ones: only the boundary terms change, not the elements.
    pub fn with_boundary(&self, boundary: &BoundaryParams) -> Self {
        let mut out = self.clone();
        for fm in out.families.iter_mut() {
            let (k, d) = boundary.of(fm.family);
            fm.k_boundary = k;
            fm.d_boundary = d;
        }
        out
    }

    /// Assembles eqs. (14)-(21) with the boundary conditions of Fig. 4, the lateral family
    /// with the element of `params.lateral`; checks the static compression against the
    /// lateral buckling load.
    pub fn new(params: &DrillStringParams) -> Result<Self, ModelError> {
        params.validate()?;
        let mesh = Mesh::new(params);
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

        let mut g_lateral = None;
        let families = Family::ALL.map(|family| {
            let parts = if family == Family::Lateral && params.lateral.has_rotations() {
                FamilyParts::bending(&mesh, params.lateral.drill_end, n_axial)
            } else {
                FamilyParts::bar(&mesh, family, &globals)
            };
            if family == Family::Lateral {
                g_lateral = Some(parts.g_unit.clone());
            }
            parts.finish(params, family)
        });
        let g = g_lateral.expect("the lateral family is assembled");
        let buckling_load_n = buckling_load(&families[Family::Lateral.index()], &g, n_axial);
        check_buckling(n_axial, buckling_load_n)?;
        Ok(Self {
            mesh,
            families,
            buckling_load_n,
        })
    }

    /// The block of one family.
    pub fn family(&self, family: Family) -> &FamilyMatrices {
        &self.families[family.index()]
    }
}

/// P_cr of the lateral family: with `K(N) = K_e + N G` (`G` the geometric stiffness of a unit
/// tension, positive semi-definite), `K_e - P G` is singular at `G phi = (1/P) K_e phi`, so
/// `P_cr = 1 / mu_max` of that generalized problem (`K_e` with the boundary springs must be
/// positive definite). `None` if it is not, or if `G` vanishes.
fn buckling_load(lateral: &FamilyMatrices, g_unit: &Mat<f64>, n_axial: f64) -> Option<f64> {
    let k = lateral.k();
    let k_elastic = Mat::<f64>::from_fn(k.nrows(), k.ncols(), |i, j| {
        k[(i, j)] - n_axial * g_unit[(i, j)]
    });
    let eig = generalized_symmetric_eigen(g_unit.as_ref(), k_elastic.as_ref()).ok()?;
    let mu_max = eig.eigenvalues.last().copied()?;
    (mu_max > 0.0).then(|| 1.0 / mu_max)
}

/// A static compression at or above the buckling load is an error: the straight string is
/// unstable and the lateral stiffness indefinite.
fn check_buckling(n_axial: f64, p_cr: Option<f64>) -> Result<(), ModelError> {
    match p_cr {
        Some(p) if -n_axial >= p => Err(ModelError::ParamOutOfRange {
            name: "static_axial_force_n".into(),
            value: n_axial,
            allowed: format!(
                "the compression must stay below the lateral buckling load P_cr = {p:.6e} N of \
                 this string and its supports (> {:.6e} N)",
                -p
            ),
        }),
        _ => Ok(()),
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
        // Euler-Bernoulli, clamped drill end: w and theta at every node but the first.
        assert_eq!(s.family(Family::Lateral).n(), 2 * (nn - 1));
        assert_eq!(s.family(Family::Lateral).rotation_of_node(0), None);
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
