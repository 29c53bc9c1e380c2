//! Issue 7: bad time-series CSV files (header, units, repeated or unsorted times, NaN and inf,
//! no rows) are refused with the file, the line and the reason; gaps follow the documented
//! behaviour (linear across, held after the end).

use std::path::PathBuf;

use tophammer::signal::Signal;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("tophammer_valid_csv_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Loads `body` as the CSV file of the signal `key`.
fn load(name: &str, body: &str, key: &str) -> Result<Signal, String> {
    let d = dir();
    std::fs::write(d.join(name), body).unwrap();
    let mut s = Signal::CsvFile(name.into());
    s.resolve_file(&d, key)
        .map(|_| s)
        .map_err(|e| e.to_string())
}

fn refused(name: &str, body: &str, key: &str, parts: &[&str]) {
    let msg = match load(name, body, key) {
        Ok(s) => panic!("{name} should be refused, loaded {s:?}"),
        Err(m) => m,
    };
    for p in parts {
        assert!(msg.contains(p), "message for {name} lacks `{p}`:\n{msg}");
    }
}

#[test]
fn bad_headers_and_units_are_refused() {
    refused(
        "h1.csv",
        "time,value\n0,1\n",
        "feed_valve",
        &["h1.csv", "line 1", "t [s]"],
    );
    refused(
        "h2.csv",
        "t [s],p [bar]\n0,160\n",
        "feed_supply_pressure_pa",
        &["line 1", "[Pa]", "p [bar]"],
    );
    refused(
        "h3.csv",
        "t [s],q [l/min]\n0,80\n",
        "percussion_flow_m3_per_s",
        &["[m^3/s]", "q [l/min]"],
    );
    refused(
        "h4.csv",
        "t [s],a [-],b [-]\n0,1,2\n",
        "feed_valve",
        &["two columns"],
    );
    // A data row with a third value is refused too (issue 15: nothing is silently dropped).
    refused(
        "h6.csv",
        "t [s],v [-]\n0,1\n0.1,1,9\n",
        "feed_valve",
        &["h6.csv", "line: 3", "3 fields"],
    );
    let s = load("h5.csv", "t [s],p [Pa]\n0,1e7\n", "feed_supply_pressure_pa").unwrap();
    assert_eq!(
        s,
        Signal::Series(vec![[0.0, 1e7]]),
        "a [Pa] column for a _pa key"
    );
}

#[test]
fn repeated_unsorted_and_non_finite_rows_name_the_line() {
    refused(
        "r1.csv",
        "t [s],v [-]\n0,0\n0.1,1\n0.1,0.5\n",
        "feed_valve",
        &["r1.csv", "line 4", "t = 0.1 s", "strictly increase"],
    );
    refused(
        "r2.csv",
        "t [s],v [-]\n0,0\n0.2,1\n0.1,0.5\n",
        "feed_valve",
        &["line 4", "t = 0.1 s", "0.2 s"],
    );
    refused(
        "r3.csv",
        "t [s],v [-]\n0,0\n0.1,NaN\n",
        "feed_valve",
        &["line 3", "column 2", "NaN", "not finite"],
    );
    refused(
        "r4.csv",
        "t [s],v [-]\ninf,0\n",
        "feed_valve",
        &["line 2", "column 1", "inf", "not finite"],
    );
    refused(
        "r5.csv",
        "t [s],v [-]\n0,abc\n",
        "feed_valve",
        &["line 2", "`abc`"],
    );
    refused("r6.csv", "t [s],v [-]\n", "feed_valve", &["no data rows"]);
}

#[test]
fn gaps_are_interpolated_linearly_and_the_end_is_held() {
    let s = load(
        "g.csv",
        "# a comment\nt [s],v [-]\n0,0\n10,1\n",
        "feed_valve",
    )
    .unwrap();
    // 2.5/10 = 0.25 exactly in binary floating point.
    assert_eq!(s.value_at(2.5), 0.25, "value inside the 10 s gap");
    assert_eq!(s.value_at(100.0), 1.0, "value held after the last row");
    assert_eq!(s.value_at(-1.0), 0.0, "value held before the first row");
}
