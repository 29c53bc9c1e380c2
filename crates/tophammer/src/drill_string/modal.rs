//! Normal modes of the undamped string and the choice of kept modes, eqs. (27)-(28).
//!
//! # Theory
//!
//! For each DOF family the generalized eigenproblem of the conservative system (boundary spring
//! included, dampers excluded) is solved, eq. (27):
//!
//! ```text
//! K phi = w^2 M phi,     Phi^T M Phi = I,     Phi^T K Phi = diag(w^2)
//! ```
//!
//! The kept mode shapes form `P`. Because the families decouple, "the `r` lowest modes" of the
//! paper can be taken over all families together ([`ModeSelection::Lowest`]) or counted per
//! family ([`ModeSelection::PerFamily`]).
//!
//! # Numerical form
//!
//! Each family's problem is solved densely by [`crate::linalg::generalized_symmetric_eigen`]
//! (Cholesky of `M`, then the QR-path symmetric eigensolver, with residual and M-orthogonality
//! checked after every decomposition).

use faer::Mat;

use super::assembly::AssembledString;
use super::params::{Family, ModeSelection, ModesParams};
use crate::error::ModelError;
use crate::linalg::generalized_symmetric_eigen;

/// All modes of one family, ascending.
#[derive(Debug, Clone)]
pub struct FamilyModes {
    /// Which family.
    pub family: Family,
    /// w^2 of every mode \[rad^2/s^2\], ascending.
    pub omega2: Vec<f64>,
    /// Mass-normalised mode shapes, one per column, in the family's DOF order.
    pub shapes: Mat<f64>,
    /// Bending-mode number of every lateral mode (empty for the other families): one more
    /// than the sign changes of its displacement along the string, so the `n`-th bending mode
    /// of a beam (with `n - 1` interior nodes) is number `n`.
    pub bending_number: Vec<usize>,
}

impl FamilyModes {
    /// Natural frequency of mode `i` \[Hz\].
    pub fn frequency_hz(&self, i: usize) -> f64 {
        self.omega2[i].max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
    }
}

/// One natural mode in a listing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeInfo {
    /// Family of the mode.
    pub family: Family,
    /// Index within the family (0 = lowest).
    pub index: usize,
    /// Natural frequency \[Hz\].
    pub frequency_hz: f64,
    /// Bending-mode number of a lateral mode ([`FamilyModes::bending_number`]).
    pub bending_number: Option<usize>,
}

/// One more than the sign changes of the displacement DOF (`rotation` false) of a mode shape
/// in node order; entries below 1e-6 of the largest displacement are nodes of the shape, not
/// signs.
pub fn bending_number(shape: &[f64], rotation: &[bool]) -> usize {
    let w: Vec<f64> = shape
        .iter()
        .zip(rotation)
        .filter(|p| !*p.1)
        .map(|(&v, _)| v)
        .collect();
    let scale = w.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let signs = w
        .iter()
        .filter(|v| v.abs() > 1e-6 * scale)
        .map(|v| v.is_sign_positive());
    let mut changes = 0;
    let mut last = None;
    for sign in signs {
        if last.is_some_and(|l| l != sign) {
            changes += 1;
        }
        last = Some(sign);
    }
    changes + 1
}

/// The modes of all three families.
#[derive(Debug, Clone)]
pub struct StringModes {
    /// Axial, lateral and roll modes.
    pub families: [FamilyModes; 3],
}

impl StringModes {
    /// Solves eq. (27) for every family.
    pub fn new(s: &AssembledString) -> Result<Self, ModelError> {
        let solve = |f: Family| -> Result<FamilyModes, ModelError> {
            let fm = s.family(f);
            let eig = generalized_symmetric_eigen(fm.k().as_ref(), fm.m.as_ref()).map_err(|e| {
                ModelError::Numerical {
                    what: format!("eigenmodes of the {} family", f.name()),
                    detail: e.to_string(),
                }
            })?;
            let bending_number = match f {
                Family::Lateral => (0..eig.vectors.ncols())
                    .map(|j| {
                        let col: Vec<f64> = (0..fm.n()).map(|i| eig.vectors[(i, j)]).collect();
                        bending_number(&col, &fm.rotation)
                    })
                    .collect(),
                _ => Vec::new(),
            };
            Ok(FamilyModes {
                family: f,
                omega2: eig.eigenvalues,
                shapes: eig.vectors,
                bending_number,
            })
        };
        Ok(Self {
            families: [
                solve(Family::Axial)?,
                solve(Family::Lateral)?,
                solve(Family::Roll)?,
            ],
        })
    }

    /// The modes of one family.
    pub fn family(&self, f: Family) -> &FamilyModes {
        &self.families[f.index()]
    }

    /// Every mode, sorted by frequency (ties by family order).
    pub fn all_sorted(&self) -> Vec<ModeInfo> {
        let mut v: Vec<ModeInfo> = self
            .families
            .iter()
            .flat_map(|fm| {
                (0..fm.omega2.len()).map(move |i| ModeInfo {
                    family: fm.family,
                    index: i,
                    frequency_hz: fm.frequency_hz(i),
                    bending_number: fm.bending_number.get(i).copied(),
                })
            })
            .collect();
        v.sort_by(|a, b| {
            a.frequency_hz
                .total_cmp(&b.frequency_hz)
                .then(a.family.index().cmp(&b.family.index()))
        });
        v
    }

    /// How many modes of each family (axial, lateral, roll) the settings keep.
    pub fn kept_counts(&self, p: &ModesParams) -> Result<[usize; 3], ModelError> {
        let avail = self.families.each_ref().map(|f| f.omega2.len());
        match p.selection {
            ModeSelection::Lowest => {
                let total: usize = avail.iter().sum();
                if p.count == 0 || p.count > total {
                    return Err(ModelError::ParamOutOfRange {
                        name: "modes.count".into(),
                        value: p.count as f64,
                        allowed: format!("must be in 1..={total} (the degrees of freedom)"),
                    });
                }
                let mut counts = [0; 3];
                for m in self.all_sorted().into_iter().take(p.count) {
                    counts[m.family.index()] += 1;
                }
                Ok(counts)
            }
            ModeSelection::PerFamily => {
                let want = [p.axial, p.lateral, p.roll];
                for (i, f) in Family::ALL.iter().enumerate() {
                    if want[i] > avail[i] {
                        return Err(ModelError::ParamOutOfRange {
                            name: format!("modes.{}", f.name()),
                            value: want[i] as f64,
                            allowed: format!(
                                "must be in 0..={} (the {} degrees of freedom)",
                                avail[i],
                                f.name()
                            ),
                        });
                    }
                }
                if want.iter().sum::<usize>() == 0 {
                    return Err(ModelError::ParamOutOfRange {
                        name: "modes.axial".into(),
                        value: 0.0,
                        allowed: "at least one mode must be kept".into(),
                    });
                }
                Ok(want)
            }
        }
    }
}
