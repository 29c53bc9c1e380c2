//! `tophammer fmu SCENARIO --out drill.fmu`: writes the FMI 3.0 co-simulation FMU of a
//! scenario (`docs/fmu.md`). The FMU's binary is the shared library of the `tophammer-fmu`
//! crate, found next to this executable (`cargo build --release -p tophammer-fmu -p
//! tophammer-cli` puts both in `target/release/`) or named with `--library`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;

use tophammer::scenario::Scenario;

/// Arguments of `tophammer fmu`.
#[derive(Args, Clone)]
pub struct FmuArgs {
    /// The scenario file (TOML) embedded in the FMU.
    scenario: PathBuf,
    /// Override a scenario key.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// The FMU file to write (`.fmu`).
    #[arg(long)]
    out: PathBuf,
    /// Replace an existing file.
    #[arg(long)]
    overwrite: bool,
    /// The FMU's binary (default: `libtophammer_fmu.so` next to this executable).
    #[arg(long)]
    library: Option<PathBuf>,
}

/// Writes the FMU.
pub fn fmu(a: &FmuArgs) -> Result<()> {
    let sc = Scenario::load(&a.scenario, &a.set)?;
    // the models are built once here, so a scenario the FMU would refuse is refused now
    sc.drill()
        .with_context(|| format!("{}: building the drill", a.scenario.display()))?;
    if a.out.exists() && !a.overwrite {
        bail!("{} exists: give --overwrite to replace it", a.out.display());
    }
    if a.out.extension().is_none_or(|e| e != "fmu") {
        bail!("{}: the FMU's file name must end in .fmu", a.out.display());
    }
    let library = match &a.library {
        Some(p) => p.clone(),
        None => std::env::current_exe()?
            .parent()
            .context("the executable's folder")?
            .join("libtophammer_fmu.so"),
    };
    let name = sc.display_name(&a.scenario);
    tophammer_fmu::package::write_fmu(&sc, &name, &library, &a.out).map_err(anyhow::Error::msg)?;
    outln!("{}: FMU of scenario `{name}`", a.out.display());
    Ok(())
}
