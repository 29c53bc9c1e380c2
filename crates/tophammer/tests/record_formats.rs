//! Round trip of every result format: values written through a streaming `ResultsDir` and read
//! back with independent readers (the `csv` crate with Rust's float parser, `npyz`, `matrw`)
//! are bitwise equal to what was recorded, including awkward values (subnormals, -0, extremes,
//! non-terminating decimals).

use std::path::PathBuf;
use tophammer::record::{OutputFormats, ResultsDir, RunStatus};

fn fresh_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("record_formats_{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Values that a lossy formatter would get wrong.
const AWKWARD: [f64; 10] = [
    0.0,
    -0.0,
    1.0 / 3.0,
    std::f64::consts::PI * 1e20,
    -2.2250738585072014e-308, // smallest normal
    5e-324,                   // smallest subnormal
    f64::MAX,
    f64::MIN,
    1e-7,
    123456789.12345679,
];

/// Records group `strain` (3 channels: awkward values cycled, a ramp and a sine) on a 1 ms grid
/// and group `slow` (1 channel) on a 10 ms grid, with dt = 0.3 ms. Returns the expected columns of
/// `strain` (time first).
fn expected_and_run(dir: &mut ResultsDir, n_steps: usize) -> Vec<Vec<f64>> {
    let rec = dir.recorder();
    let g = rec.add_group("strain", 1e-3).unwrap();
    rec.add_channel(g, "string.strain_gauge_0", "-").unwrap();
    rec.add_channel(g, "feed.p_a", "Pa").unwrap();
    rec.add_channel(g, "feed.v", "m/s").unwrap();
    let slow = rec.add_group("slow", 1e-2).unwrap();
    rec.add_channel(slow, "rot.omega", "rad/s").unwrap();
    let mut cols = vec![Vec::new(); 4];
    let dt = 3e-4;
    for n in 0..n_steps {
        let t = n as f64 * dt;
        let k = cols[0].len();
        let row = [AWKWARD[k % AWKWARD.len()], 1e5 * t, (1e3 * t).sin()];
        if rec.record_if_due(g, t, &row).unwrap() {
            cols[0].push(t);
            for (c, v) in cols[1..].iter_mut().zip(row) {
                c.push(v);
            }
        }
        rec.record_if_due(slow, t, &[t.cos()]).unwrap();
    }
    cols
}

const NAMES: [&str; 4] = ["t", "string.strain_gauge_0", "feed.p_a", "feed.v"];
const MAT_NAMES: [&str; 4] = ["t", "string_strain_gauge_0", "feed_p_a", "feed_v"];

fn assert_bitwise(what: &str, got: &[f64], expected: &[f64]) {
    assert_eq!(
        got.len(),
        expected.len(),
        "{what}: length measured {}, expected {}",
        got.len(),
        expected.len()
    );
    for (i, (g, e)) in got.iter().zip(expected).enumerate() {
        assert_eq!(
            g.to_bits(),
            e.to_bits(),
            "{what}[{i}]: measured {g:e}, expected {e:e} (bitwise equality)"
        );
    }
}

fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let mut cols = vec![Vec::new(); header.len()];
    for row in r.records() {
        let row = row.unwrap();
        for (c, field) in cols.iter_mut().zip(row.iter()) {
            c.push(field.parse::<f64>().unwrap());
        }
    }
    (header, cols)
}

#[test]
fn csv_npz_and_mat_read_back_bitwise_equal() {
    let path = fresh_dir("all");
    let mut dir = ResultsDir::create(&path, false).unwrap();
    let expected = expected_and_run(&mut dir, 400);
    assert_eq!(expected[0].len(), 120, "samples in 0.12 s at 1 kHz");
    dir.finish(RunStatus::Complete).unwrap();

    // CSV: header with units, full-precision values.
    let (header, cols) = read_csv(&path.join("strain.csv"));
    assert_eq!(
        header,
        [
            "t [s]",
            "string.strain_gauge_0 [-]",
            "feed.p_a [Pa]",
            "feed.v [m/s]"
        ]
    );
    for (k, name) in NAMES.iter().enumerate() {
        assert_bitwise(&format!("csv {name}"), &cols[k], &expected[k]);
    }

    // NPZ: one 1-D f64 array per column, keyed by channel name.
    let mut npz = npyz::npz::NpzArchive::open(path.join("strain.npz")).unwrap();
    let mut names: Vec<String> = npz.array_names().map(String::from).collect();
    names.sort();
    let mut want: Vec<String> = NAMES.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(names, want, "npz array names");
    for (k, name) in NAMES.iter().enumerate() {
        let arr = npz.by_name(name).unwrap().unwrap();
        assert_eq!(arr.shape(), &[expected[k].len() as u64], "npz {name} shape");
        let v: Vec<f64> = arr.into_vec().unwrap();
        assert_bitwise(&format!("npz {name}"), &v, &expected[k]);
    }

    // MAT: n×1 double columns under the MATLAB names.
    let mat = matrw::load_matfile(path.join("strain.mat").to_str().unwrap()).unwrap();
    for (k, name) in MAT_NAMES.iter().enumerate() {
        let var = &mat[*name];
        assert_eq!(var.dim(), vec![expected[k].len(), 1], "mat {name} dims");
        let v = var.to_vec_f64().unwrap();
        assert_bitwise(&format!("mat {name}"), &v, &expected[k]);
    }

    // The raw temporary columns are gone.
    assert!(
        !path.join(".raw").exists(),
        "temporary .raw folder removed at finish"
    );
}

#[test]
fn formats_can_be_switched_off() {
    let path = fresh_dir("csv_only");
    let formats = OutputFormats {
        npz: false,
        mat: false,
        svg: false,
        ..OutputFormats::default()
    };
    let mut dir = ResultsDir::create_with(&path, false, formats).unwrap();
    let expected = expected_and_run(&mut dir, 50);
    let status = dir.finish(RunStatus::Complete).unwrap();
    let mut files: Vec<String> = std::fs::read_dir(&path)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    assert_eq!(files, ["slow.csv", "status.json", "strain.csv"]);
    assert_eq!(
        status.manifest.files, files,
        "manifest lists exactly the files present"
    );
    let (_, cols) = read_csv(&path.join("strain.csv"));
    assert_bitwise("csv t", &cols[0], &expected[0]);

    let path = fresh_dir("npz_only");
    let formats = OutputFormats {
        csv: false,
        mat: false,
        svg: false,
        ..OutputFormats::default()
    };
    let mut dir = ResultsDir::create_with(&path, false, formats).unwrap();
    expected_and_run(&mut dir, 50);
    dir.finish(RunStatus::Complete).unwrap();
    assert!(path.join("strain.npz").is_file() && !path.join("strain.csv").exists());

    let none = OutputFormats {
        csv: false,
        npz: false,
        mat: false,
        svg: false,
    };
    let err = ResultsDir::create_with(fresh_dir("none"), false, none).unwrap_err();
    assert!(err.to_string().contains("no output format"), "error: {err}");
}

#[test]
fn mat_reads_back_with_many_channels_and_every_name_length() {
    // Names of 1 to 63 characters cover every padding of the name element (short names fit a
    // tag's 4 bytes in some writers; this writer always uses the long form, which readers take).
    let path = fresh_dir("mat_many");
    let mut dir = ResultsDir::create_with(
        &path,
        false,
        OutputFormats {
            csv: false,
            npz: false,
            ..OutputFormats::default()
        },
    )
    .unwrap();
    let rec = dir.recorder();
    let g = rec.add_group("wide", 1e-3).unwrap();
    // `c`, `cx`, `cxx`, ... up to 63 characters, and one name with a `.` (MATLAB name `b_c`).
    let names: Vec<String> = (0..63)
        .map(|len| format!("c{}", "x".repeat(len)))
        .chain(["b.c".to_string()])
        .collect();
    for n in &names {
        rec.add_channel(g, n, "-").unwrap();
    }
    let n_rows = 37;
    let value = |row: usize, col: usize| AWKWARD[(row + col) % AWKWARD.len()] + col as f64;
    for row in 0..n_rows {
        let values: Vec<f64> = (0..names.len()).map(|c| value(row, c)).collect();
        rec.record(g, row as f64 * 1e-3, &values).unwrap();
    }
    dir.finish(RunStatus::Complete).unwrap();
    let mat = matrw::load_matfile(path.join("wide.mat").to_str().unwrap()).unwrap();
    let t: Vec<f64> = (0..n_rows).map(|r| r as f64 * 1e-3).collect();
    assert_bitwise("mat t", &mat["t"].to_vec_f64().unwrap(), &t);
    for (c, name) in names.iter().enumerate() {
        let mat_name = name.replace('.', "_");
        let var = &mat[mat_name.as_str()];
        assert_eq!(var.dim(), vec![n_rows, 1], "mat {mat_name} dims");
        let want: Vec<f64> = (0..n_rows).map(|r| value(r, c)).collect();
        assert_bitwise(
            &format!("mat {mat_name}"),
            &var.to_vec_f64().unwrap(),
            &want,
        );
    }
}

#[test]
fn an_empty_group_gives_empty_readable_files() {
    let path = fresh_dir("empty");
    let mut dir = ResultsDir::create(&path, false).unwrap();
    let g = dir.recorder().add_group("quiet", 1.0).unwrap();
    dir.recorder().add_channel(g, "x", "m").unwrap();
    dir.finish(RunStatus::Complete).unwrap();
    let (header, cols) = read_csv(&path.join("quiet.csv"));
    assert_eq!(header, ["t [s]", "x [m]"]);
    assert!(cols.iter().all(|c| c.is_empty()));
    let mut npz = npyz::npz::NpzArchive::open(path.join("quiet.npz")).unwrap();
    let v: Vec<f64> = npz.by_name("x").unwrap().unwrap().into_vec().unwrap();
    assert!(v.is_empty());
    let mat = matrw::load_matfile(path.join("quiet.mat").to_str().unwrap()).unwrap();
    assert_eq!(mat["x"].dim(), vec![0, 1], "mat x has no rows");
    assert_eq!(mat["t"].dim(), vec![0, 1], "mat t has no rows");
}

#[test]
fn the_same_run_gives_the_same_bytes() {
    // Determinism: two identical runs give identical CSV, NPZ and MAT files (status.json differs
    // only by its wall-clock times).
    let mut bytes = Vec::new();
    for run in 0..2 {
        let path = fresh_dir(&format!("determinism_{run}"));
        let mut dir = ResultsDir::create(&path, false).unwrap();
        expected_and_run(&mut dir, 100);
        dir.finish(RunStatus::Complete).unwrap();
        let files: Vec<Vec<u8>> = ["strain.csv", "strain.npz", "strain.mat"]
            .iter()
            .map(|f| std::fs::read(path.join(f)).unwrap())
            .collect();
        bytes.push(files);
    }
    for (k, f) in ["strain.csv", "strain.npz", "strain.mat"]
        .iter()
        .enumerate()
    {
        assert!(
            bytes[0][k] == bytes[1][k],
            "{f} differs between two identical runs"
        );
    }
}

#[test]
fn finish_with_reads_the_recorded_columns_before_the_raw_files_go() {
    // With CSV off, as plots need: the columns come from the raw files, bit for bit.
    let path = fresh_dir("finish_with");
    let formats = OutputFormats {
        csv: false,
        mat: false,
        svg: false,
        ..OutputFormats::default()
    };
    let mut dir = ResultsDir::create_with(&path, false, formats).unwrap();
    let expected = expected_and_run(&mut dir, 400);
    let mut got = vec![Vec::new(); 2];
    dir.finish_with(RunStatus::Complete, |c| {
        assert_eq!(c.sample_count("strain"), Some(expected[0].len() as u64));
        assert!(c.has("strain", "t") && c.has("strain", "feed.v") && !c.has("strain", "x"));
        let err = c
            .for_each_row("strain", &["t", "x"], |_| Ok(()))
            .unwrap_err();
        assert!(err.to_string().contains("`x`"), "{err}");
        c.for_each_row("strain", &["feed.v", "t"], |r| {
            got[0].push(r[1]);
            got[1].push(r[0]);
            Ok(())
        })
    })
    .unwrap();
    assert_bitwise("t", &got[0], &expected[0]);
    assert_bitwise("feed.v", &got[1], &expected[3]);
    assert!(!path.join(".raw").exists(), "raw columns removed after");

    // An error of the hook fails the folder: it never says complete without its plots.
    let path = fresh_dir("finish_with_error");
    let mut dir = ResultsDir::create(&path, false).unwrap();
    expected_and_run(&mut dir, 10);
    let err = dir
        .finish_with(RunStatus::Complete, |c| {
            c.for_each_row("nope", &["t"], |_| Ok(()))
        })
        .unwrap_err();
    let status = std::fs::read_to_string(path.join("status.json")).unwrap();
    assert!(status.contains("\"failed\""), "{status}");
    assert!(status.contains("nope"), "{err}: {status}");
}
