//! Claiming a results folder: the lock that keeps two processes apart while one creates it, the
//! space reserve that lets a run on a full disk still say `failed`, and the removal of an
//! earlier run's files (`overwrite`), which touches nothing it cannot prove a run of tophammer
//! wrote.
//!
//! ```text
//! replaceable  <=>  status.json parses as a tophammer status file (format_version known)
//!                   and every entry of the folder is one of
//!                     status.json, summary.json, .status.json.tmp, .summary.json.tmp, .raw/,
//!                     .reserve, a file the manifest lists,
//!                     <group>.csv / .npz / .mat of a listed group
//! removal       =   exactly those entries; the folder itself stays
//! ```

use super::results_dir::{StatusFile, FORMAT_VERSION, SCENARIO_FILE, STATUS_FILE, SUMMARY_FILE};
use super::stream::{io_err, RAW_DIR};
use crate::error::SimError;
use crate::noise::SplitMix64;
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How long a second process waits for the lock of a folder being created: creating a folder
/// and its first `status.json` takes milliseconds, so a lock older than this is stale.
const LOCK_WAIT: Duration = Duration::from_secs(5);

fn refuse(path: &Path, kind: ErrorKind, message: String) -> SimError {
    io_err(path, std::io::Error::new(kind, message))
}

/// The space reserve inside a results folder (see [`make_reserve`]).
pub(crate) const RESERVE_FILE: &str = ".reserve";

/// Size of the reserve \[bytes\]: the last `status.json` and its temporary copy. A manifest
/// takes about 100 bytes a channel (6.7 kB for the paper's run with its 3 groups), so 256 KiB
/// hold the status of a run of over 1000 channels with its error message.
const RESERVE_BYTES: usize = 256 * 1024;

/// Writes the reserve `dir/.reserve`: space taken while the disk still has it and given back
/// ([`release_reserve`]) just before the last `status.json` is written, so that a run that
/// fills the disk can still write `failed`. Its bytes are a pseudo-random stream, so that a
/// compressing or deduplicating file system allocates them too. On failure (the disk already
/// full) the partial reserve is removed and the error names it.
pub(crate) fn make_reserve(dir: &Path) -> Result<(), SimError> {
    let path = dir.join(RESERVE_FILE);
    let mut bytes = Vec::with_capacity(RESERVE_BYTES);
    let mut random = SplitMix64(RESERVE_BYTES as u64);
    while bytes.len() < RESERVE_BYTES {
        bytes.extend_from_slice(&random.next_u64().to_le_bytes());
    }
    let written = std::fs::File::create(&path).and_then(|mut f| f.write_all(&bytes));
    written.map_err(|e| {
        release_reserve(dir);
        refuse(
            &path,
            e.kind(),
            format!(
                "{e}: a results folder needs at least {} KiB free to start (the space kept to write its last status.json)",
                RESERVE_BYTES / 1024
            ),
        )
    })
}

/// Removes the reserve of `dir` (best effort: a reserve already gone is fine).
pub(crate) fn release_reserve(dir: &Path) {
    let _ = std::fs::remove_file(dir.join(RESERVE_FILE));
}

/// A lock file `.<name>.tophammer-lock` beside the results folder `<name>`, created exclusively
/// (one process wins) and removed on drop. It is held from the existence check until the
/// folder's first `status.json` is written, so two runs into one empty folder never both pass
/// the check: the second one finds the folder taken and says so.
#[derive(Debug)]
pub(crate) struct FolderLock(PathBuf);

impl FolderLock {
    /// Takes the lock of folder `path` (creating its parent), waiting up to [`LOCK_WAIT`].
    pub(crate) fn take(path: &Path) -> Result<Self, SimError> {
        let name = path
            .file_name()
            .ok_or_else(|| {
                refuse(
                    path,
                    ErrorKind::InvalidInput,
                    "a results folder needs a name (not `..` or `/`)".to_string(),
                )
            })?
            .to_string_lossy();
        let parent = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(|e| io_err(&parent, e))?;
        let lock = parent.join(format!(".{name}.tophammer-lock"));
        let t0 = Instant::now();
        loop {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&lock)
            {
                Ok(_) => return Ok(Self(lock)),
                Err(e) if e.kind() == ErrorKind::AlreadyExists && t0.elapsed() < LOCK_WAIT => {
                    std::thread::sleep(Duration::from_millis(10));
                }
                Err(e) if e.kind() == ErrorKind::AlreadyExists => {
                    return Err(refuse(
                        &lock,
                        ErrorKind::WouldBlock,
                        format!(
                            "another tophammer process is creating the results folder {} (this lock file has existed for {} s); if none is running, delete the lock file",
                            path.display(),
                            LOCK_WAIT.as_secs()
                        ),
                    ))
                }
                Err(e) => return Err(io_err(&lock, e)),
            }
        }
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Best effort: a lock left behind is reported with its path by the next `take`.
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The entries of `path` that an earlier tophammer run wrote, or why the folder is not provably
/// a results folder (see the module doc).
fn run_entries(path: &Path) -> Result<Vec<PathBuf>, String> {
    let text = std::fs::read_to_string(path.join(STATUS_FILE))
        .map_err(|e| format!("no readable {STATUS_FILE} ({e})"))?;
    let status: StatusFile = serde_json::from_str(&text)
        .map_err(|e| format!("its {STATUS_FILE} is not a tophammer status file ({e})"))?;
    if status.format_version != FORMAT_VERSION {
        return Err(format!(
            "its {STATUS_FILE} has format_version {}, this tophammer writes {FORMAT_VERSION}",
            status.format_version
        ));
    }
    let mut known: Vec<String> = [
        STATUS_FILE,
        SUMMARY_FILE,
        SCENARIO_FILE,
        RAW_DIR,
        RESERVE_FILE,
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([STATUS_FILE, SUMMARY_FILE, SCENARIO_FILE].map(|n| format!(".{n}.tmp")))
    .chain(status.manifest.files.iter().cloned())
    .collect();
    for g in &status.manifest.groups {
        known.extend(["csv", "npz", "mat"].map(|ext| format!("{}.{ext}", g.name)));
    }
    let entries = std::fs::read_dir(path).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    let mut foreign = Vec::new();
    for entry in entries {
        let name = entry.map_err(|e| e.to_string())?.file_name();
        let name = name.to_string_lossy();
        // A listed name may not escape the folder (a crafted manifest `../x`).
        if known.iter().any(|k| *k == name) && !name.contains(['/', '\\']) {
            out.push(path.join(name.as_ref()));
        } else {
            foreign.push(name.into_owned());
        }
    }
    if !foreign.is_empty() {
        foreign.sort();
        return Err(format!(
            "it holds files that no tophammer run wrote there: {}",
            foreign.join(", ")
        ));
    }
    Ok(out)
}

/// Removes the files of an earlier run from the results folder `path`, or refuses (and touches
/// nothing) when the folder is not provably a results folder: the error says why.
pub fn remove_results(path: &Path) -> Result<(), SimError> {
    let entries = run_entries(path).map_err(|why| {
        refuse(
            path,
            ErrorKind::AlreadyExists,
            format!("not replaced even with overwrite: the folder is not provably a tophammer results folder: {why}; choose another folder"),
        )
    })?;
    for e in entries {
        let r = if e.is_dir() {
            std::fs::remove_dir_all(&e)
        } else {
            std::fs::remove_file(&e)
        };
        match r {
            Err(err) if err.kind() != ErrorKind::NotFound => return Err(io_err(&e, err)),
            _ => {}
        }
    }
    Ok(())
}

/// True when `path` is provably a results folder that [`remove_results`] would replace.
pub fn is_results_folder(path: &Path) -> bool {
    run_entries(path).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::{ResultsDir, RunStatus};

    fn tmp(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("tophammer-folder-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    /// A finished results folder with one group and a plot written at finish.
    fn results_folder(name: &str) -> PathBuf {
        let path = tmp(name);
        let mut dir = ResultsDir::create(&path, false).unwrap();
        let rec = dir.recorder();
        let g = rec.add_group("g", 1.0).unwrap();
        rec.add_channel(g, "x", "m").unwrap();
        rec.record(g, 0.0, &[1.0]).unwrap();
        dir.finish_with(RunStatus::Complete, |_| {
            std::fs::write(path.join("plot.png"), b"png").map_err(|e| io_err(&path, e))
        })
        .unwrap();
        path
    }

    #[test]
    fn a_folder_with_a_foreign_status_json_is_never_touched() {
        let path = tmp("foreign");
        std::fs::create_dir_all(&path).unwrap();
        std::fs::write(path.join(STATUS_FILE), r#"{"build":"ok"}"#).unwrap();
        std::fs::write(path.join("thesis.tex"), "chapter 1").unwrap();
        let e = ResultsDir::create(&path, true).unwrap_err().to_string();
        assert!(
            e.contains("not provably a tophammer results folder")
                && e.contains("not a tophammer status file"),
            "{e}"
        );
        assert!(path.join("thesis.tex").exists() && path.join(STATUS_FILE).exists());
        std::fs::remove_dir_all(&path).ok();
    }

    #[test]
    fn a_results_folder_with_a_file_no_run_wrote_is_not_replaced() {
        let path = results_folder("extra");
        std::fs::write(path.join("notes.txt"), "mine").unwrap();
        let e = ResultsDir::create(&path, true).unwrap_err().to_string();
        assert!(e.contains("notes.txt"), "the message names the file: {e}");
        assert!(path.join("notes.txt").exists() && path.join("g.csv").exists());
        std::fs::remove_dir_all(&path).ok();
    }

    #[test]
    fn a_results_folder_is_replaced_file_by_file_including_its_plots() {
        let path = results_folder("replace");
        let status = std::fs::read_to_string(path.join(STATUS_FILE)).unwrap();
        assert!(
            status.contains("plot.png"),
            "the plot is in the manifest: {status}"
        );
        assert!(is_results_folder(&path));
        ResultsDir::create(&path, true).unwrap();
        let mut left: Vec<_> = std::fs::read_dir(&path)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            [RESERVE_FILE, STATUS_FILE],
            "only the new run's status.json and space reserve are left"
        );
        std::fs::remove_dir_all(&path).ok();
    }

    #[test]
    fn two_processes_creating_one_folder_at_once_give_one_folder_and_one_clear_refusal() {
        // Threads stand in for processes: the lock is a file, shared across both.
        for round in 0..5 {
            let path = tmp(&format!("race-{round}"));
            let results: Vec<Result<ResultsDir, SimError>> = std::thread::scope(|s| {
                let a = s.spawn(|| ResultsDir::create(&path, false));
                let b = s.spawn(|| ResultsDir::create(&path, false));
                vec![a.join().unwrap(), b.join().unwrap()]
            });
            let ok = results.iter().filter(|r| r.is_ok()).count();
            assert_eq!(ok, 1, "round {round}: exactly one run gets the folder");
            for r in &results {
                if let Err(e) = r {
                    assert!(e.to_string().contains("exists and is not empty"), "{e}");
                }
            }
            std::fs::remove_dir_all(&path).ok();
        }
    }
}
