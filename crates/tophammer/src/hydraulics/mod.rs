//! The hydraulic feed and rotation circuits (paper section II, Fig. 1).
//!
//! One component per module, each with `new(params) -> Result<Self, ModelError>` and
//! allocation-free rate functions; [`circuits`] only composes them; [`integrator`] is the
//! TR-BDF2 solver that advances them; [`runner`] runs them alone from command signals.
//!
//! | module | model | paper |
//! |---|---|---|
//! | [`orifice`] | laminar/turbulent orifice | eqs. (5), (7), corrected |
//! | [`pressure_valve`] | PRV and relief valve (opening lookup) | section II.B, eq. (3) `Q_H` |
//! | [`pump`] | constant-pressure axial piston pump, supply line | eqs. (1)-(3) |
//! | [`compensator`] | pressure compensator | eqs. (4)-(6) |
//! | [`valve`] | 4/3 proportional valve, spool delay + rate limit, lap | eqs. (7)-(8) |
//! | [`motor`] | rotation motor with port volumes and inertia | eqs. (9)-(11) |
//! | [`friction`] | LuGre friction, steady state eq. (13) | eq. (13) |
//! | [`cylinder`] | feed cylinder 70/50-2700 with end stops | eq. (12) |
//! | [`fluid`] | entrained air, vapour-pressure floor: `B_eff(p)` of every chamber | not in the paper |
//! | [`circuits`] | [`FeedCircuit`], [`RotationCircuit`] | Fig. 1 |
//!
//! ## Sign conventions
//!
//! A hydraulic port's flow is positive **into** the component (OpenHydraulics' `FluidPort`):
//! a valve's `Q_A > 0` flows from the valve into line A, which is the same flow entering the
//! actuator's port A. An orifice's flow is positive from its side 1 to its side 2. The feed
//! cylinder's `x` is positive in extension (toward the rock); the external force is positive
//! resisting extension. The motor's speed is positive when fed through A; the load torque is
//! positive resisting that rotation. Pressures are gauge pressures \[Pa\].
//!
//! ## Fluid
//!
//! Each chamber obeys `ṗ = B_eff(p)/V (ΣQ_in − V̇)` with the pressure-dependent bulk modulus of
//! oil with entrained air ([`fluid`]); this conserves the chamber's fluid mass for the mixture's
//! density law `ρ(p)` with volumetric flows `Q` measured at the chamber's own density, and
//! keeps every pressure above the vapour pressure.

pub mod circuits;
pub mod compensator;
pub mod cylinder;
pub mod fluid;
pub mod friction;
pub mod integrator;
pub mod motor;
pub mod orifice;
pub mod pressure_valve;
pub mod pump;
pub mod runner;
pub mod valve;

pub use circuits::{
    FeedCircuit, FeedCircuitParams, FeedInputs, FeedOutputs, FeedState, RotationCircuit,
    RotationCircuitParams, RotationInputs, RotationOutputs, RotationState,
};
pub use runner::{
    run_circuits, write_csv, write_csv_to, CircuitCommands, CircuitRun, CircuitScenario, Signal,
};
