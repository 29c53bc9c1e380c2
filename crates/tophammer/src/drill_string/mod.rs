//! The finite-element drill string of paper section III: rod plus bit, axial, lateral and roll
//! DOF per node (the lateral family an Euler-Bernoulli beam with a bending rotation per node,
//! or the paper's shear-spring chain), Rayleigh damping, the spring-damper bit-rock boundary,
//! modal reduction and exact discretisation.
//!
//! Build a model with [`DrillStringModel::new`]; step its [`ReducedString`] with a
//! [`StringState`] you own:
//!
//! ```
//! use tophammer::drill_string::{DrillStringModel, DrillStringParams, StringInputs};
//! let model = DrillStringModel::new(&DrillStringParams::default()).unwrap();
//! let string = &model.reduced;
//! let mut state = string.zero_state();
//! let push = StringInputs { drill_axial_force_n: 1e5, ..Default::default() };
//! for _ in 0..200 {
//!     string.step(&mut state, &push);
//! }
//! let strain = string.output(&state, &push, string.output_index("string.gauge_0.strain").unwrap());
//! assert!(strain < 0.0, "a push at the drill end compresses the rod");
//! ```
//!
//! The modules, in data-flow order: [`element`] (eqs. 14-18), [`assembly`] (eqs. 19-21 and
//! Fig. 4), [`modal`] (eq. 27), [`reduced`] (eqs. 22-26, 28 and III.C).

pub mod assembly;
pub mod dense;
pub mod element;
mod lanes;
pub mod modal;
pub mod model;
pub mod params;
pub mod reduced;
pub mod wave;
mod wave_line;
pub mod wave_loss;

pub use assembly::{AssembledString, FamilyMatrices, Mesh};
pub use dense::{DenseReducedString, DenseState};
pub use modal::{ModeInfo, StringModes};
pub use model::{SpanVisitor, StringModel};
pub use params::{
    BoundaryParams, DrillEndSupport, DrillStringParams, Family, LateralElement, LateralParams,
    ModeSelection, ModesParams, RayleighParams, SegmentParams, StringModelKind,
};
pub use reduced::{EnergyTerms, HeldSteps, OutputDef, ReducedString, StringInputs, StringState};
pub use wave::{WaveSegment, WaveState, WaveString};
pub use wave_line::{EndState, WaveFamily};

use crate::error::ModelError;

/// The whole drill-string model: the assembled FE matrices, their modes and the reduced,
/// discretised model built from them.
#[derive(Debug, Clone)]
pub struct DrillStringModel {
    /// The parameters it was built from.
    pub params: DrillStringParams,
    /// Mesh and family matrices, eqs. (14)-(21).
    pub assembled: AssembledString,
    /// All natural modes, eq. (27).
    pub modes: StringModes,
    /// The reduced model, eq. (28), stepped exactly.
    pub reduced: ReducedString,
}

impl DrillStringModel {
    /// Validates the parameters, assembles, solves the modes and builds the reduced model.
    pub fn new(params: &DrillStringParams) -> Result<Self, ModelError> {
        let assembled = AssembledString::new(params)?;
        let modes = StringModes::new(&assembled)?;
        let counts = modes.kept_counts(&params.modes)?;
        let reduced = ReducedString::new(params, &assembled, &modes, counts)?;
        Ok(Self {
            params: params.clone(),
            assembled,
            modes,
            reduced,
        })
    }
}
