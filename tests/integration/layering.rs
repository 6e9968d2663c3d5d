//! The house's layering (docs/architecture.md): a room imports only rooms below it, and no two
//! files import each other. Every `crate::<room>` reference of every file under `src/` is
//! collected (comments left out, test modules included) and checked against the order below,
//! which is the table of docs/architecture.md (the doc says this test keeps it).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::harness::root;

/// The rooms, bottom to top, as docs/architecture.md lists them; `cli` is `src/cli.rs` and
/// `src/main.rs`.
pub const ROOMS: [&str; 23] = [
    "numerics",
    "loader",
    "kinematics",
    "mechanism",
    "urdf",
    "mechanics",
    "plan",
    "identify",
    "metrology",
    "probe",
    "twin",
    "cycle",
    "simulate",
    "scenario",
    "source",
    "lab",
    "run",
    "sweep",
    "ippdme",
    "report",
    "viz",
    "command",
    "cli",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The room of a file (`src/<room>/…` or `src/<room>.rs`); `None` for `src/lib.rs`.
fn room_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).unwrap();
    let first = rel.components().next()?.as_os_str().to_str()?.to_string();
    match first.as_str() {
        "lib.rs" => None,
        "main.rs" | "cli.rs" | "cli_progress.rs" => Some("cli".into()),
        s => Some(s.trim_end_matches(".rs").to_string()),
    }
}

/// The paths (`a::b::c`) after each `crate::` of `text`, outside `//` comments.
fn crate_paths(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for line in text.lines() {
        let code = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            // `pcmm_crate::` or `my_crate::` are other names.
            let before = rest[..i].chars().next_back();
            rest = &rest[i + "crate::".len()..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            let mut path = Vec::new();
            let mut s = rest;
            loop {
                let n = s
                    .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                    .unwrap_or(s.len());
                if n == 0 {
                    break;
                }
                path.push(s[..n].to_string());
                s = &s[n..];
                match s.strip_prefix("::") {
                    Some(t) => s = t,
                    None => break,
                }
            }
            if !path.is_empty() {
                out.push(path);
            }
        }
    }
    out
}

/// The file a crate path names: the longest prefix that is a module file.
fn file_of(src: &Path, path: &[String]) -> Option<PathBuf> {
    (1..=path.len()).rev().find_map(|k| {
        let dir: PathBuf = path[..k].iter().collect();
        let flat = src.join(&dir).with_extension("rs");
        let folder = src.join(&dir).join("mod.rs");
        [flat, folder].into_iter().find(|p| p.is_file())
    })
}

/// Every upward import (file, the room it is in, the room it imports) and every pair of files
/// that import each other, of the sources under `src`.
fn violations(src: &Path) -> (Vec<String>, Vec<String>) {
    let rank = |room: &str| ROOMS.iter().position(|r| *r == room);
    let mut files = Vec::new();
    rust_files(src, &mut files);
    files.sort();
    let mut upward = Vec::new();
    let mut edges: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    for f in &files {
        let Some(room) = room_of(src, f) else {
            continue;
        };
        let here = rank(&room).unwrap_or_else(|| panic!("{}: room `{room}` is not in ROOMS", f.display()));
        let text = std::fs::read_to_string(f).unwrap();
        for path in crate_paths(&text) {
            if let Some(there) = rank(&path[0])
                && there > here
            {
                upward.push(format!(
                    "{}: room `{room}` imports `crate::{}` from the room above it",
                    f.strip_prefix(src).unwrap().display(),
                    path.join("::")
                ));
            }
            if let Some(to) = file_of(src, &path)
                && to != *f
            {
                edges.entry(f.clone()).or_default().insert(to);
            }
        }
    }
    let mut circles = Vec::new();
    for (a, tos) in &edges {
        for b in tos {
            if a < b && edges.get(b).is_some_and(|t| t.contains(a)) {
                circles.push(format!(
                    "{} and {} import each other",
                    a.strip_prefix(src).unwrap().display(),
                    b.strip_prefix(src).unwrap().display()
                ));
            }
        }
    }
    upward.dedup();
    (upward, circles)
}

#[test]
fn no_room_imports_a_room_above_it_and_no_two_files_import_each_other() {
    let (upward, circles) = violations(&root().join("src"));
    assert!(
        upward.is_empty() && circles.is_empty(),
        "{} upward import(s), {} circle(s):\n{}",
        upward.len(),
        circles.len(),
        upward
            .iter()
            .chain(&circles)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// The order is the architecture document's: every room of the test is in its table, in the
/// same order.
#[test]
fn the_order_is_the_documents() {
    let doc = std::fs::read_to_string(root().join("docs/architecture.md")).unwrap();
    let listed: Vec<&str> = doc
        .lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (cells.len() > 3 && cells[1].parse::<usize>().is_ok())
                .then(|| cells[2].trim_matches('`').trim_end_matches('/'))
        })
        .collect();
    assert_eq!(listed, ROOMS[..ROOMS.len() - 1]);
}

/// The check finds what it is for: a file of a low room importing a high one, and two files
/// importing each other (in a scratch tree).
#[test]
fn an_upward_import_and_a_circle_are_found() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path();
    for (file, text) in [
        (
            "numerics/mod.rs",
            "mod a;\nmod b;\nuse crate::report::x; // crate::viz in a comment\n",
        ),
        ("numerics/a.rs", "use crate::numerics::b::f;\n"),
        ("numerics/b.rs", "pub fn f() { crate::numerics::a::g() }\n"),
        ("report/mod.rs", "use crate::numerics::a;\n"),
    ] {
        let p = src.join(file);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    let (upward, circles) = violations(src);
    assert_eq!(
        upward,
        ["numerics/mod.rs: room `numerics` imports `crate::report::x` from the room above it"]
    );
    assert_eq!(circles, ["numerics/a.rs and numerics/b.rs import each other"]);
}
