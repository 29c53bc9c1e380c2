//! `tophammer fmu`: the archive it writes (the model description, the binary it was given, the
//! scenario embedded so that it reads back equal) and what it refuses, with the reason.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use tophammer::scenario::Scenario;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fmu(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tophammer"))
        .arg("fmu")
        .args(args)
        .output()
        .expect("run tophammer")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tophammer-fmu-cmd-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temporary folder");
    d
}

/// The archive holds the four entries; the binary is the library given, byte for byte; the
/// embedded scenario reads back equal to the scenario loaded with the same overrides (series of
/// its CSV files inlined: the replay scenario's percussion record).
#[test]
fn fmu_command_writes_the_description_the_binary_and_the_scenario() {
    let dir = tmp("archive");
    let lib = dir.join("libfake.so");
    std::fs::write(&lib, b"not a real binary: the packer copies it").unwrap();
    let out = dir.join("replay.fmu");
    let scenario = repo().join("scenarios/replay.toml");
    let set = "drilling.duration_s=0.5";
    let r = fmu(&[
        scenario.to_str().unwrap(),
        "--set",
        set,
        "--out",
        out.to_str().unwrap(),
        "--library",
        lib.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).expect("a zip archive");
    let mut entry = |name: &str| {
        let mut b = Vec::new();
        zip.by_name(name)
            .unwrap_or_else(|e| panic!("entry {name}: {e}"))
            .read_to_end(&mut b)
            .unwrap();
        b
    };
    let xml = String::from_utf8(entry("modelDescription.xml")).unwrap();
    assert!(
        xml.contains(r#"fmiVersion="3.0""#) && xml.contains(r#"modelIdentifier="tophammer_fmu""#)
    );
    assert!(
        xml.contains(r#"stopTime="0.5""#),
        "the default experiment is the scenario's"
    );
    assert_eq!(
        entry("binaries/x86_64-linux/tophammer_fmu.so"),
        std::fs::read(&lib).unwrap()
    );
    let text = String::from_utf8(entry("resources/scenario.toml")).unwrap();
    let embedded = Scenario::from_toml_str(&text, Path::new("scenario.toml"), &[]).unwrap();
    let loaded = Scenario::load(&scenario, &[set.to_string()]).unwrap();
    assert_eq!(
        embedded, loaded,
        "the embedded scenario reads back as the one loaded"
    );
    assert!(!text.contains("csv_file"), "the CSV series are inlined");
}

/// An existing file without --overwrite, a name not ending in .fmu and a missing binary are
/// refused, each with what to do.
#[test]
fn fmu_command_refuses_with_the_reason() {
    let dir = tmp("refused");
    let paper = repo().join("scenarios/paper.toml");
    let paper = paper.to_str().unwrap();
    let existing = dir.join("x.fmu");
    std::fs::write(&existing, b"").unwrap();
    let missing = dir.join("missing.so");
    for (args, want) in [
        (
            vec![paper, "--out", existing.to_str().unwrap()],
            "--overwrite",
        ),
        (
            vec![paper, "--out", dir.join("x.zip").to_str().unwrap()],
            "must end in .fmu",
        ),
        (
            vec![
                paper,
                "--out",
                dir.join("y.fmu").to_str().unwrap(),
                "--library",
                missing.to_str().unwrap(),
            ],
            "cargo build --release -p tophammer-fmu",
        ),
    ] {
        let r = fmu(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(
            !r.status.success() && err.contains(want),
            "{args:?}: expected `{want}` in: {err}"
        );
    }
}
