//! Packs the FMU of a scenario: a zip archive of
//!
//! ```text
//! modelDescription.xml
//! binaries/x86_64-linux/tophammer_fmu.so     this crate's cdylib
//! resources/scenario.toml                     the scenario, every key resolved (CSV series
//!                                             inlined): the FMU needs no other file
//! documentation/index.html                    where to read about its variables
//! ```

use std::io::Write;
use std::path::Path;

use tophammer::scenario::Scenario;
use zip::write::FileOptions;

use crate::description::model_description;
use crate::variables::variables;
use crate::{instantiation_token, MODEL_IDENTIFIER, PLATFORM, SCENARIO_FILE};

/// The embedded scenario's text: every key of `sc`, series read from files inlined
/// ([`Scenario::resolved_toml`]).
pub fn scenario_text(sc: &Scenario) -> Result<String, String> {
    Ok(sc.resolved_toml())
}

/// Writes the FMU of `sc` (named `name`) to `out`, its binary the shared library at
/// `library` (`libtophammer_fmu.so` of a build of this crate).
pub fn write_fmu(sc: &Scenario, name: &str, library: &Path, out: &Path) -> Result<(), String> {
    let binary = std::fs::read(library).map_err(|e| {
        format!(
            "cannot read the FMU's binary {}: {e} (build it with `cargo build --release -p \
             tophammer-fmu`, or name it with --library)",
            library.display()
        )
    })?;
    let text = scenario_text(sc)?;
    // the embedded scenario is what the FMU reads: its variables and start values come from it
    let embedded = Scenario::from_toml_str(&text, Path::new(SCENARIO_FILE), &[])
        .map_err(|e| format!("the embedded scenario does not read back: {e}"))?;
    let token = instantiation_token(&text);
    let vars = variables(&embedded)?;
    let xml = model_description(&embedded, name, &token, &vars);
    let file =
        std::fs::File::create(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = FileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let doc = format!(
        "<html><body><p>tophammer drill FMU of scenario <code>{name}</code>: see docs/fmu.md of \
         tophammer for its variables and units; the scenario is resources/{SCENARIO_FILE}.</p>\
         </body></html>\n"
    );
    let entries: [(String, &[u8]); 4] = [
        ("modelDescription.xml".into(), xml.as_bytes()),
        (
            format!("binaries/{PLATFORM}/{MODEL_IDENTIFIER}.so"),
            &binary,
        ),
        (format!("resources/{SCENARIO_FILE}"), text.as_bytes()),
        ("documentation/index.html".into(), doc.as_bytes()),
    ];
    let io = |e: std::io::Error| format!("cannot write {}: {e}", out.display());
    for (path, bytes) in entries {
        zip.start_file(path, opts)
            .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
        zip.write_all(bytes).map_err(io)?;
    }
    zip.finish()
        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    Ok(())
}
