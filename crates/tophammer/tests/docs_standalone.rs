//! The docs stand alone: they name no file outside the repository, every relative link in
//! `README.md` and `docs/` resolves to a file of the repository, and `docs/deviations.md` has a
//! line for every row of the deviation tables it collects.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `README.md` and every Markdown file under `docs/`, with their text.
fn pages() -> Vec<(PathBuf, String)> {
    let mut files = vec![root().join("README.md")];
    let mut dirs = vec![root().join("docs")];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let s = std::fs::read_to_string(&p).unwrap();
            (p, s)
        })
        .collect()
}

/// `s` without its fenced code blocks (where `](` is code, not a link).
fn prose(s: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for l in s.lines() {
        if l.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

/// The targets of the Markdown links `[text](target)` in `s` that are not web addresses,
/// without their `#anchor`.
fn relative_links(s: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let mut rest = s;
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        let Some(j) = rest.find(')') else { break };
        let target = rest[..j].split('#').next().unwrap_or("");
        if !target.is_empty() && !target.contains("://") && !target.starts_with("mailto:") {
            out.push(target);
        }
        rest = &rest[j..];
    }
    out
}

#[test]
fn the_docs_name_no_file_outside_the_repository() {
    // what the project was built from but does not ship: its notes and the paper's copy
    let outside = [
        "model-notes",
        "model notes",
        "../shared",
        "/work/",
        "shared/paper",
    ];
    for (p, s) in pages() {
        for o in outside {
            assert!(
                !s.contains(o),
                "{} mentions `{o}`, which is not in the repository",
                p.display()
            );
        }
    }
}

#[test]
fn every_relative_link_of_the_docs_resolves_to_a_file_of_the_repository() {
    for (p, s) in pages() {
        let dir = p.parent().unwrap();
        let s = prose(&s);
        for t in relative_links(&s) {
            let target = dir.join(t);
            assert!(
                target.exists(),
                "{}: the link `{t}` leads to {}, which does not exist",
                p.display(),
                target.display()
            );
        }
    }
}

/// The number of rows of the first table after the heading `heading` in `page`.
fn table_rows(page: &Path, heading: &str) -> usize {
    let s = std::fs::read_to_string(page).unwrap();
    let mut lines = s
        .lines()
        .skip_while(|l| l.trim_start_matches('#').trim() != heading)
        .skip(1)
        .skip_while(|l| !l.starts_with('|'));
    // the header and its rule
    assert!(lines.next().is_some() && lines.next().is_some());
    lines.take_while(|l| l.starts_with('|')).count()
}

#[test]
fn the_list_of_deviations_has_a_line_for_every_row_of_their_tables() {
    let list = std::fs::read_to_string(root().join("docs/deviations.md")).unwrap();
    let dev = "Deviations from the paper, and choices where it is silent";
    for (page, heading) in [
        ("model.md", dev),
        ("model/hydraulics.md", dev),
        ("model/percussion.md", dev),
        ("model/rock.md", "Interpretation of every unclear term"),
    ] {
        let rows = table_rows(&root().join("docs").join(page), heading);
        // the list's section for `page`: from its `## ...: [page](page#...)` heading to the next
        let head = format!("]({page}#");
        let start = list
            .lines()
            .position(|l| l.starts_with("## ") && l.contains(&head))
            .unwrap_or_else(|| panic!("docs/deviations.md has no section for {page}"));
        let lines = list
            .lines()
            .skip(start + 1)
            .take_while(|l| !l.starts_with("## "))
            .filter(|l| l.starts_with("- "))
            .count();
        assert_eq!(
            lines, rows,
            "docs/deviations.md lists {lines} deviations of {page}, whose table \"{heading}\" has \
             {rows} rows"
        );
    }
}
