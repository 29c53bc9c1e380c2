//! An FMI 3.0 co-simulation FMU of the tophammer coupled drill: the drill inside Simulink,
//! OpenModelica, Dymola or any FMI master (`docs/fmu.md`).
//!
//! The crate is both the FMU's binary (a `cdylib` exporting the FMI 3.0 C functions,
//! [`ffi`]) and the packer that writes the FMU of a scenario ([`package::write_fmu`], behind
//! `tophammer fmu SCENARIO --out drill.fmu`). One binary serves every scenario: the
//! scenario is embedded in the FMU's `resources/scenario.toml`, and the variables and their
//! start values come from it ([`variables`]).
//!
//! ```text
//! master                          FMU instance (instance.rs)
//! fmi3Set* inputs, parameters --> values by value reference
//! fmi3ExitInitializationMode  --> Scenario (+ parameters as --set) -> Drill, Stepper, DrillState
//! fmi3DoStep(t, h)            --> Drill::advance over h = k H with the inputs held
//! fmi3Get* outputs            <-- outputs.rs: circuits, depth, rock, gauges, wave energies
//! fmi3Get/SetFMUState         <-> DrillState + the values (serialised: DrillState::to_bytes)
//! ```
//!
//! Why not `fmi-export`: its model description is generated at build time from a Rust
//! struct, so per-scenario variables (one strain and stress per gauge, one set of rock
//! parameters per layer) and start values would need a build per scenario; it also needs
//! `libclang` at build time (bindgen). The FMI 3.0 C API is written here from the standard's
//! headers (`fmi3FunctionTypes.h`): about sixty functions, most of them refusing what a
//! co-simulation FMU without event mode does not offer; the unsafe code is confined to
//! [`ffi`] (pointer-to-slice conversions and the logger call).

pub mod description;
pub mod ffi;
pub mod instance;
pub mod outputs;
pub mod package;
pub mod units;
pub mod variables;

pub use instance::{FmuState, Instance, Mode, Status};

/// The model identifier: the binary's name in `binaries/<platform>/`.
pub const MODEL_IDENTIFIER: &str = "tophammer_fmu";
/// The FMI 3.0 platform tuple of the binary.
pub const PLATFORM: &str = "x86_64-linux";
/// The embedded scenario's file name in `resources/`.
pub const SCENARIO_FILE: &str = "scenario.toml";

/// The instantiation token of the FMU whose embedded scenario is `text`: this crate's version
/// and the FNV-1a 64-bit hash of the text, so a binary or a saved state of another build or
/// scenario is refused.
pub fn instantiation_token(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{{tophammer-fmu-{}-{h:016x}}}", env!("CARGO_PKG_VERSION"))
}
