//! Cost of recording one row of the fast group (gauge strain: time and 5 channels, written up to
//! every 1 us step) through a streaming results folder: `Recorder::record` with its checks and
//! the group's writers.
//!
//! Run: `cargo bench -p tophammer --bench record`. Each sample records `ROWS` rows into a fresh
//! folder (removed after the sample, outside the timing), so the time divided by `ROWS` is the
//! cost per row. Formats: `binary` (raw columns for `.npz` alone, `output.csv = false`), `csv`
//! (CSV without `.npz`/`.mat`; the raw columns are written anyway, plots read them) and
//! `csv_and_binary` (the default output). Finishing (the `.npz`/`.mat` assembly)
//! is not timed.

use divan::{black_box, Bencher};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use tophammer::record::{OutputFormats, ResultsDir};

fn main() {
    divan::main();
}

/// Rows per sample.
const ROWS: usize = 100_000;
/// Channels of the group (besides time), as the strain group of the paper model.
const CHANNELS: usize = 5;

const FORMATS: [&str; 3] = ["binary", "csv", "csv_and_binary"];

fn formats(name: &str) -> OutputFormats {
    OutputFormats {
        csv: name != "binary",
        npz: name != "csv",
        mat: false,
        svg: false,
    }
}

/// A results folder deleted when dropped (after the timed part).
struct Scratch {
    dir: Option<ResultsDir>,
    path: PathBuf,
}

impl Drop for Scratch {
    fn drop(&mut self) {
        drop(self.dir.take());
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

fn scratch(format: &str) -> Scratch {
    static N: AtomicUsize = AtomicUsize::new(0);
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "bench_record_{}",
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&path);
    let mut dir = ResultsDir::create_with(&path, false, formats(format)).expect("results folder");
    let rec = dir.recorder();
    let g = rec.add_group("strain", 1e-6).expect("group");
    for i in 0..CHANNELS {
        rec.add_channel(g, &format!("string.gauge_{i}.strain"), "-")
            .expect("channel");
    }
    Scratch {
        dir: Some(dir),
        path,
    }
}

/// Full-precision values of strain-like magnitudes (no short decimal forms), cycled through.
fn values() -> Vec<[f64; CHANNELS]> {
    (0..1024)
        .map(|i| {
            let x = i as f64 * 0.0123;
            std::array::from_fn(|c| 1e-4 * (x + c as f64).sin() * (1.0 + 1e-3 * c as f64))
        })
        .collect()
}

#[divan::bench(args = FORMATS, sample_count = 30, sample_size = 1)]
fn record_rows(bencher: Bencher, format: &str) {
    let table = values();
    bencher
        .counter(divan::counter::ItemsCount::new(ROWS))
        .with_inputs(|| scratch(format))
        .bench_local_values(|mut s| {
            let rec = s.dir.as_mut().expect("open").recorder();
            let g = rec.group_id("strain").expect("group");
            for k in 0..ROWS {
                let t = k as f64 * 1e-6;
                rec.record(g, t, black_box(&table[k % table.len()]))
                    .expect("record");
            }
            s
        });
}
