//! # tophammer — a simulator of hydraulic top-hammer rock drills
//!
//! This crate implements the model of *Top Hammer Drill Simulation in Varying Rock Conditions*
//! (the "paper"): hydraulic feed and rotation circuits (section II), a finite-element drill string
//! reduced to its modes and stepped exactly (section III), percussion, and a rock model
//! (section IV). Where the paper is wrong or silent the choice made is documented in
//! `docs/model.md` (drill string) and `docs/model/*.md` (hydraulics, percussion, rock, mesh
//! dispersion); equation numbers in the docs, "eq. (n)", are the paper's. Scenario keys are
//! listed in `docs/scenario.md`.
//!
//! ## Principal types
//!
//! | type | role |
//! |---|---|
//! | [`drill_string::DrillStringParams`] | plain serde data: rod, bit, boundary, damping, modes |
//! | [`drill_string::DrillStringModel`] | assembled FE matrices (eqs. 14-21) and their modes (eq. 27) |
//! | [`drill_string::ReducedString`] | the reduced, exactly discretised model in complex-diagonal modal form (eqs. 22-28) |
//! | [`drill_string::StringState`] | the modal state; `Clone`, owned by the caller |
//! | [`percussion::Percussion`] | the impact force of section III.E from the percussion flow and pressure |
//! | [`rock::RockModel`], [`rock::RockProfile`] | eqs. (29)-(30) and the rock along the hole |
//! | [`hydraulics::circuits::FeedCircuit`], [`hydraulics::circuits::RotationCircuit`] | section II circuits, advanced by `advance(&mut state, t_end, &inputs)` |
//! | [`drill_string::StringModel`] | the string-model seam: the modal [`drill_string::ReducedString`] or the dense [`drill_string::DenseReducedString`] |
//! | [`simulator::Drill`] | the coupled drill of `tophammer run`, as built: circuits, percussion, rock, string, sensors (immutable) |
//! | [`simulator::DrillState`] | everything of a coupled run that changes; `Clone`, serialisable (`to_bytes`) |
//! | [`simulator::Stepper`] | scratch of the coupled step; [`simulator::Drill::advance`] is the step API |
//! | [`simulator::Observer`], [`simulator::Recording`] | what a run reports: recording of the `strain`, `drill` and `blows` groups |
//! | [`control::Controller`], [`control::CommandValues`], [`control::Measurements`] | controllers in the loop, the command and measurement channels (declared once) |
//! | [`scenario::Scenario`] | a whole scenario file (TOML) with `--set` overrides and validation; `Scenario::drill` and `Scenario::run` build and run its drill |
//! | [`record::Recorder`], [`record::ResultsDir`] | recording groups at their own periods; results folders (CSV, NPZ, MAT, status) |
//! | [`run_folder`], [`sweep`] | what `tophammer run` and `sweep` write (results folder with plots, `sweep.csv`), shared by the CLI and the Python bindings |
//!
//! ## Data flow of the drill string
//!
//! ```text
//! DrillStringParams --assemble--> M, K, D (full FE, per DOF family)
//!        |                            |
//!        |                    K phi = w^2 M phi  (eq. 27, per family)
//!        v                            v
//!   outputs (gauges) <-- ReducedString: z[k+1] = e^(lambda dt) z[k] + g u[k]
//!                                      (exact ZOH of eqs. 23-26 in modal form)
//! ```
//!
//! ## Data flow of a coupled run
//!
//! ```text
//! Scenario --drill()--> Drill (models, immutable)     Drill::initial_state() --> DrillState
//!   repeat: Drill::advance(&mut Stepper, &mut DrillState, &CommandValues, until, &mut Observer)
//!             -> StepReport { reason, t, readings: Measurements }
//!   (Drill::run / Scenario::run: the same loop with the schedules or a Controller, recording)
//! ```
//!
//! ## Units and signs
//!
//! SI everywhere inside (m, kg, s, N, Pa, rad, m^3/s); conversions live in [`units`]. The
//! string's x axis points from the drill (shank) end toward the bit, so a positive axial force at
//! the drill end pushes toward the rock. Strain and stress are positive in tension: a compressive
//! impact gives a negative strain at the gauge.

pub mod control;
pub mod drill_string;
pub mod error;
pub mod estimator;
pub mod files;
pub mod hammer;
pub mod hydraulics;
pub mod impact;
pub mod linalg;
pub mod noise;
pub mod percussion;
pub mod plot;
pub mod record;
pub mod rock;
pub mod run_folder;
pub mod scenario;
pub mod scenario_use;
pub mod signal;
pub mod simulator;
pub mod stress_wave;
pub mod sweep;
pub mod units;

pub use error::{ConfigError, ModelError, SimError};
