//! `sweep` plots its summary (issue 24): per varied key a figure of the main summary values
//! (one panel each, with its unit) against the key, one line per combination of the others.

use std::path::Path;
use std::process::Command;

#[test]
fn a_sweep_plots_each_summary_value_against_each_varied_key() {
    let out = std::env::temp_dir().join(format!("tophammer-sweep-plot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let sweep = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_tophammer"))
            .arg("sweep")
            .arg(&scenario)
            .args([
                "--set",
                "drilling.duration_s=0.02",
                "--set",
                "drilling.strain_period_s=1e-4",
                "--set",
                "output.svg=true",
                "--set",
                "output.mat=false",
                "--vary",
                "drill_string.boundary.d_axial_n_s_per_m=4e6,5e6",
                "--vary",
                "drilling.commands.rotation_valve=0.6,0.8",
                "--out",
            ])
            .arg(&out)
            .args(extra)
            .output()
            .expect("run tophammer")
    };
    let res = sweep(&[]);
    assert!(
        res.status.success(),
        "sweep failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    let keys = [
        (
            "drill_string.boundary.d_axial_n_s_per_m",
            "drilling.commands.rotation_valve=0.6",
        ),
        (
            "drilling.commands.rotation_valve",
            "drill_string.boundary.d_axial_n_s_per_m=5e6",
        ),
    ];
    for (key, a_legend) in keys {
        let png = out.join(format!("sweep_{key}.png"));
        assert!(png.exists(), "missing {}", png.display());
        let svg = std::fs::read_to_string(png.with_extension("svg")).expect("the SVG beside it");
        for text in [
            &format!("sweep: summary against {key}") as &str,
            // output.* chooses files only and is not named
            "paper (overridden: drilling.duration_s=0.02, drilling.strain_period_s=1e-4) sweep",
            &format!("{key} [") as &str,
            a_legend,
            "penetration rate [m/min]",
            "rotation speed [rpm]",
            "percussion work per blow [J]",
            "reflected at the bit, first blow [%]",
        ] {
            assert!(
                svg.contains(text),
                "sweep_{key}.svg lacks the text `{text}`"
            );
        }
    }
    // the plots are the sweep's own files: --overwrite replaces the folder
    let res = sweep(&["--overwrite"]);
    assert!(
        res.status.success(),
        "sweep --overwrite over an earlier sweep with its plots: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    std::fs::remove_dir_all(&out).ok();
}
