//! Lifecycle of a results folder: `status.json` says `running` from creation until `finish`
//! rewrites it last; a folder dropped without `finish` (a killed run) stays `running`; existing
//! folders are protected; the stop flag is shared between clones.

use std::path::{Path, PathBuf};
use tophammer::record::{ResultsDir, RunStatus, StatusFile, StatusState, StopFlag};

fn fresh_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("record_status_{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn read_status(dir: &Path) -> StatusFile {
    let text = std::fs::read_to_string(dir.join("status.json")).unwrap();
    serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("status.json does not parse: {e}\n{text}"))
}

fn record_some(dir: &mut ResultsDir, n: usize) {
    let rec = dir.recorder();
    let g = rec.add_group("feed", 1e-3).unwrap();
    rec.add_channel(g, "feed.x", "m").unwrap();
    for k in 0..n {
        let t = k as f64 * 1e-3;
        rec.record_if_due(g, t, &[2.0 * t]).unwrap();
    }
}

#[test]
fn running_then_complete_with_manifest() {
    let path = fresh_dir("complete");
    let mut dir = ResultsDir::create(&path, false).unwrap();
    assert_eq!(
        read_status(&path).state,
        StatusState::Running,
        "status right after create"
    );
    record_some(&mut dir, 10);
    let running = read_status(&path);
    assert_eq!(
        running.state,
        StatusState::Running,
        "status while recording"
    );
    assert_eq!(
        running.manifest.groups.len(),
        1,
        "layout written once frozen"
    );
    assert_eq!(running.finished_unix_s, None);
    #[derive(serde::Serialize)]
    struct Summary {
        impacts: u32,
        mean_penetration_rate_m_per_s: f64,
    }
    dir.write_summary(&Summary {
        impacts: 7,
        mean_penetration_rate_m_per_s: 0.01,
    })
    .unwrap();
    dir.finish(RunStatus::Complete).unwrap();

    let s = read_status(&path);
    assert_eq!(s.state, StatusState::Complete);
    assert!(s.finished_unix_s.is_some());
    let g = &s.manifest.groups[0];
    assert_eq!(
        (g.name.as_str(), g.period_s, g.n_samples),
        ("feed", 1e-3, 10)
    );
    // The last row is at t = 9 · 1e-3 as the loop computes it (exact, the same f64 operation).
    assert_eq!((g.t_first_s, g.t_last_s), (Some(0.0), Some(9.0 * 1e-3)));
    assert_eq!(g.channels[0].name, "feed.x");
    assert_eq!(g.channels[0].unit, "m");
    assert_eq!(g.channels[0].mat_name, "feed_x");
    assert_eq!(
        s.manifest.files,
        [
            "feed.csv",
            "feed.mat",
            "feed.npz",
            "status.json",
            "summary.json"
        ]
    );
    for f in &s.manifest.files {
        assert!(path.join(f).is_file(), "manifest file {f} exists");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["impacts"], 7);
    let leftovers: Vec<_> = std::fs::read_dir(&path)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(
        leftovers.is_empty(),
        "no temporary file left: {leftovers:?}"
    );
}

#[test]
fn dropped_without_finish_stays_running_and_keeps_the_csv_rows() {
    let path = fresh_dir("killed");
    {
        let mut dir = ResultsDir::create(&path, false).unwrap();
        record_some(&mut dir, 25);
        // Dropped here, as when a run panics or returns early without finish().
    }
    let s = read_status(&path);
    assert_eq!(
        s.state,
        StatusState::Running,
        "an unfinished folder must not look complete"
    );
    let csv = std::fs::read_to_string(path.join("feed.csv")).unwrap();
    assert_eq!(csv.lines().count(), 26, "header + 25 rows flushed on drop");
    assert!(
        !path.join("feed.npz").exists(),
        "no binary file pretends completeness"
    );
}

#[test]
fn partial_and_failed_carry_their_reason() {
    let path = fresh_dir("partial");
    let mut dir = ResultsDir::create(&path, false).unwrap();
    record_some(&mut dir, 3);
    dir.finish(RunStatus::Partial {
        reason: "interrupted by Ctrl-C".into(),
    })
    .unwrap();
    let text = std::fs::read_to_string(path.join("status.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["status"], "partial", "flat status field");
    assert_eq!(json["reason"], "interrupted by Ctrl-C");

    let path = fresh_dir("failed");
    let mut dir = ResultsDir::create(&path, false).unwrap();
    record_some(&mut dir, 3);
    dir.finish(RunStatus::Failed {
        error: "drill_string: `u` is not finite".into(),
    })
    .unwrap();
    let s = read_status(&path);
    assert_eq!(
        s.state,
        StatusState::Failed {
            error: "drill_string: `u` is not finite".into()
        }
    );
    assert_eq!(
        s.manifest.groups[0].n_samples, 3,
        "data up to the failure is kept"
    );
    assert!(path.join("feed.npz").is_file());
}

#[test]
fn existing_folders_are_protected() {
    let path = fresh_dir("overwrite");
    let mut dir = ResultsDir::create(&path, false).unwrap();
    record_some(&mut dir, 5);
    dir.finish(RunStatus::Complete).unwrap();

    let err = ResultsDir::create(&path, false).unwrap_err().to_string();
    assert!(
        err.contains("not empty") && err.contains("overwrite"),
        "refusal says why and how to allow it: {err}"
    );
    assert!(path.join("feed.csv").is_file(), "refusal deletes nothing");

    let dir = ResultsDir::create(&path, true).unwrap();
    assert!(
        !path.join("feed.csv").exists(),
        "overwrite empties the old results"
    );
    assert_eq!(read_status(&path).state, StatusState::Running);
    drop(dir);

    // A folder of other files is never deleted, even with overwrite.
    let other = fresh_dir("not_results");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("thesis.tex"), "precious").unwrap();
    let err = ResultsDir::create(&other, true).unwrap_err().to_string();
    assert!(
        err.contains("not provably a tophammer results folder"),
        "error: {err}"
    );
    assert!(other.join("thesis.tex").is_file(), "nothing deleted");

    // An existing empty folder is fine without overwrite.
    let empty = fresh_dir("empty_ok");
    std::fs::create_dir_all(&empty).unwrap();
    ResultsDir::create(&empty, false).unwrap();
}

#[test]
fn stop_flag_is_shared_between_clones() {
    let flag = StopFlag::new();
    let handler = flag.clone();
    assert!(!flag.is_stop_requested());
    std::thread::spawn(move || handler.request_stop())
        .join()
        .unwrap();
    assert!(
        flag.is_stop_requested(),
        "a stop raised on another thread is seen"
    );
    flag.reset();
    assert!(!flag.is_stop_requested());
}
