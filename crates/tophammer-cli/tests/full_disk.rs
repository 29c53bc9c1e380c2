//! A disk that fills up (issue 15): on a real, small file system (a tmpfs mounted for the test)
//! `run` and `circuits` must, wherever the disk runs out (while recording, while assembling the
//! `.npz`/`.mat`, while drawing the plots), exit 1 with a message naming the file and the
//! cause, and leave `status.json` saying `failed`: never `running` (it did) and never `complete`
//! over a cut-short file, no library print ("ZipWriter drop failed") on stderr, no half-written
//! derived file, and a folder that `--overwrite` may still replace. Mounting needs root (or
//! CAP_SYS_ADMIN); where it is not allowed the tests say so and pass without checking.

use std::path::{Path, PathBuf};
use std::process::Command;

use tophammer::record::{is_results_folder, StatusFile, StatusState};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tophammer"))
}

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.toml"))
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A tmpfs of a given size, mounted on a fresh folder and unmounted on drop.
struct SmallDisk(PathBuf);

impl SmallDisk {
    /// `None` (after saying why) where mounting is not allowed.
    fn mount(name: &str, bytes: u64) -> Option<Self> {
        let dir =
            std::env::temp_dir().join(format!("tophammer-disk-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).ok()?;
        let res = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={bytes}"), "tmpfs"])
            .arg(&dir)
            .output();
        match res {
            Ok(out) if out.status.success() => Some(Self(dir)),
            Ok(out) => {
                eprintln!(
                    "skipped: cannot mount a tmpfs here ({}); the full-disk test needs root",
                    text(&out.stderr).trim()
                );
                let _ = std::fs::remove_dir(&dir);
                None
            }
            Err(e) => {
                eprintln!("skipped: no `mount` command ({e})");
                let _ = std::fs::remove_dir(&dir);
                None
            }
        }
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Bytes a folder takes on a tmpfs (files rounded up to 4 KiB pages).
fn pages_bytes(dir: &Path) -> u64 {
    let mut total = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let m = e.metadata().unwrap();
        total += if m.is_dir() {
            pages_bytes(&e.path())
        } else {
            m.len().div_ceil(4096) * 4096
        };
    }
    total
}

/// Where a disk-full error struck, from the file its message names.
fn phase(file: &str) -> &'static str {
    match Path::new(file).extension().and_then(|e| e.to_str()) {
        Some("csv" | "f64") => "recording",
        Some("npz" | "mat") => "assembling",
        Some("png") => "plotting",
        _ => "other",
    }
}

/// Runs `args` into `<disk>/r` on tmpfs of several sizes around the complete folder's size and
/// checks each outcome; returns the phases in which the disk ran out.
fn fill_the_disk(name: &str, args: &[&str]) -> Option<Vec<&'static str>> {
    let run = |out: &Path| bin().args(args).arg("--out").arg(out).output().unwrap();
    // The complete folder on an ordinary disk gives the scale.
    let reference =
        std::env::temp_dir().join(format!("tophammer-disk-{}-{name}-ref", std::process::id()));
    let _ = std::fs::remove_dir_all(&reference);
    let res = run(&reference);
    assert!(res.status.success(), "{}", text(&res.stderr));
    let full = pages_bytes(&reference);
    std::fs::remove_dir_all(&reference).ok();
    let mut phases = Vec::new();
    // The folder's space reserve (256 KiB, docs/scenario.md) on top of a fraction of the final
    // size. Peak use exceeds the final size (the raw columns and the CSV coexist with the
    // assembled files), so fractions up to about 1.3 still fail; 3 always fits.
    for (k, fraction) in [0.2, 0.5, 0.8, 1.0, 1.2, 3.0].iter().enumerate() {
        let bytes = 256 * 1024 + (fraction * full as f64) as u64;
        let disk = SmallDisk::mount(&format!("{name}-{k}"), bytes)?;
        let out = disk.0.join("r");
        let res = run(&out);
        let (stdout, stderr) = (text(&res.stdout), text(&res.stderr));
        let what = format!("{name} on a {bytes}-byte disk:\n{stdout}\n{stderr}");
        assert!(!stderr.contains("ZipWriter"), "library print: {what}");
        assert!(!stderr.contains("(plots)"), "wrong label: {what}");
        if stderr.contains("needs at least 256 KiB free to start") {
            // Too full to start: refused before any status is written.
            assert_eq!(res.status.code(), Some(1), "{what}");
            assert!(!out.join("status.json").exists(), "{what}");
            phases.push("start");
            continue;
        }
        let status: StatusFile =
            serde_json::from_str(&std::fs::read_to_string(out.join("status.json")).unwrap())
                .unwrap_or_else(|e| panic!("status.json unreadable ({e}): {what}"));
        for temp in [".status.json.tmp", ".summary.json.tmp", ".reserve"] {
            assert!(!out.join(temp).exists(), "{temp} left behind: {what}");
        }
        if res.status.success() {
            assert_eq!(status.state, StatusState::Complete, "{what}");
            for f in &status.manifest.files {
                assert!(out.join(f).is_file(), "listed {f} is missing: {what}");
            }
            continue;
        }
        assert_eq!(res.status.code(), Some(1), "{what}");
        let StatusState::Failed { error } = &status.state else {
            panic!("status {:?} after a failed write: {what}", status.state);
        };
        assert!(error.contains("No space left on device"), "{error}");
        // The console names the file that could not be written (the first path in the folder).
        let root = out.display().to_string();
        let at = stderr
            .find(&format!("{root}/"))
            .unwrap_or_else(|| panic!("no file named: {what}"));
        let file: String = stderr[at..].chars().take_while(|c| *c != ':').collect();
        assert!(
            stderr.contains("No space left on device"),
            "no cause: {what}"
        );
        let p = phase(&file);
        if p == "assembling" || p == "plotting" {
            assert!(!Path::new(&file).exists(), "cut-short {file} left: {what}");
        }
        assert!(
            is_results_folder(&out),
            "--overwrite could not replace it: {what}"
        );
        phases.push(p);
    }
    eprintln!("{name}: the disk ran out while {phases:?}");
    Some(phases)
}

#[test]
fn a_run_that_fills_the_disk_anywhere_fails_naming_the_file_and_never_looks_running() {
    let paper = scenario("paper").display().to_string();
    let args = [
        "run",
        &paper,
        "--quiet",
        "--set",
        "drilling.duration_s=0.05",
    ];
    let Some(phases) = fill_the_disk("run", &args) else {
        return;
    };
    // The sizes must have struck while recording and after it (the files assembled at finish
    // or the plots), else the test proves nothing about the finish.
    assert!(phases.contains(&"recording"), "{phases:?}");
    assert!(
        phases.contains(&"assembling") || phases.contains(&"plotting"),
        "{phases:?}"
    );
}

#[test]
fn circuits_filling_the_disk_fails_before_writing_complete() {
    let circuits = scenario("circuits").display().to_string();
    let args = ["circuits", &circuits, "--set", "circuits.t_end_s=2"];
    let Some(phases) = fill_the_disk("circuits", &args) else {
        return;
    };
    assert!(
        phases.contains(&"assembling") || phases.contains(&"plotting"),
        "{phases:?}"
    );
}

#[test]
fn an_estimate_filling_the_disk_fails_before_writing_complete() {
    // Its input, one blow of `impact`, on the ordinary disk.
    let input = std::env::temp_dir().join(format!("tophammer-disk-{}-pulse", std::process::id()));
    let _ = std::fs::remove_dir_all(&input);
    let res = bin()
        .arg("impact")
        .arg(scenario("paper"))
        .arg("--out")
        .arg(&input)
        .output()
        .unwrap();
    assert!(res.status.success(), "{}", text(&res.stderr));
    let paper = scenario("paper").display().to_string();
    let pulse = input.display().to_string();
    let phases = fill_the_disk("estimate", &["estimate", &paper, "--input", &pulse]);
    std::fs::remove_dir_all(&input).ok();
    let Some(phases) = phases else {
        return;
    };
    assert!(
        phases.contains(&"assembling") || phases.contains(&"plotting"),
        "{phases:?}"
    );
}
