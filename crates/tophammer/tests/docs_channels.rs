//! The channel tables of `docs/model/control.md` ("Channels") are the declarations'
//! (`COMMAND_CHANNELS`, `MEASUREMENT_CHANNELS`): a channel added, renamed or re-documented in
//! code and not in the docs fails here. `TOPHAMMER_BLESS=1 cargo test --test docs_channels`
//! rewrites the tables from the declarations.

use std::path::PathBuf;

use tophammer::control::{ChannelDef, COMMAND_CHANNELS, MEASUREMENT_CHANNELS};

fn doc_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/model/control.md")
}

/// The text between `<!-- begin NAME -->` and `<!-- end NAME -->` in `doc`, and its span.
fn section(doc: &str, name: &str) -> (usize, usize) {
    let (b, e) = (
        format!("<!-- begin {name} -->\n"),
        format!("<!-- end {name} -->"),
    );
    let start = doc
        .find(&b)
        .unwrap_or_else(|| panic!("docs/model/control.md has no `{}`", b.trim()))
        + b.len();
    let end = start
        + doc[start..]
            .find(&e)
            .unwrap_or_else(|| panic!("docs/model/control.md has no `{e}`"));
    (start, end)
}

#[test]
fn the_channel_tables_in_the_docs_are_the_declarations() {
    let path = doc_path();
    let mut doc = std::fs::read_to_string(&path).unwrap();
    let tables: [(&str, &[ChannelDef]); 2] = [
        ("COMMAND_CHANNELS", COMMAND_CHANNELS),
        ("MEASUREMENT_CHANNELS", MEASUREMENT_CHANNELS),
    ];
    let bless = std::env::var_os("TOPHAMMER_BLESS").is_some();
    for (name, channels) in tables {
        let want = ChannelDef::markdown_table(channels);
        let (a, b) = section(&doc, name);
        if bless {
            doc.replace_range(a..b, &want);
            continue;
        }
        assert!(
            doc[a..b] == want,
            "docs/model/control.md, table {name}, is not the declaration's; it should read:\n{want}\
             (TOPHAMMER_BLESS=1 cargo test --test docs_channels rewrites it)"
        );
        // every channel once, by name
        for c in channels {
            assert_eq!(doc[a..b].matches(&format!("| `{}` |", c.name)).count(), 1);
        }
    }
    if bless {
        std::fs::write(&path, doc).unwrap();
    }
}
