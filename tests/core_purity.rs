//! Architectural guard: the flight core (the `reachmap-flight` crate, `crates/flight/`) stays pure —
//! no I/O, no threads, no async, no serde, no other part of reachmap and no crate but `thiserror`,
//! `nalgebra` (and `proptest` in its tests), so an onboard autopilot can embed it
//! (docs/architecture.md).
//! Cargo already stops the core from naming a crate its manifest does not list; this guard checks
//! that manifest and the standard-library paths Cargo cannot see.

use std::fs;
use std::path::{Path, PathBuf};

/// Crates the core may name: its error derive; nalgebra, pure linear algebra (no I/O) for the
/// QR least-squares fits of measured polars; and the property-test runner of its unit tests.
const ALLOWED_CRATES: [&str; 3] = ["thiserror", "nalgebra", "proptest"];

/// Paths and keywords that mean I/O, concurrency, async or the rest of the service.
const FORBIDDEN: [&str; 14] = [
    "std::fs",
    "std::io",
    "std::net",
    "std::env",
    "std::thread",
    "std::sync",
    "std::process",
    "std::time",
    "async ",
    ".await",
    "serde",
    "reachmap::",
    "println!",
    "eprintln!",
];

/// The dependency names (as Rust paths) from every `*dependencies` table of a manifest.
fn dependency_names_of(manifest: &Path) -> Vec<String> {
    let toml = fs::read_to_string(manifest).expect("the manifest is readable");
    let mut in_deps = false;
    let mut names = Vec::new();
    for line in toml.lines().map(str::trim) {
        if line.starts_with('[') {
            in_deps = line.trim_end_matches(']').ends_with("dependencies");
        } else if in_deps {
            if let Some((name, _)) = line.split_once('=') {
                names.push(name.trim().replace('-', "_"));
            }
        }
    }
    names
}

/// The service crate's dependency names: every crate the core must not name.
fn dependency_names() -> Vec<String> {
    dependency_names_of(&Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml"))
}

/// The flight core's folder.
fn core_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/flight")
}

/// Every `.rs` file under `dir`, sub-folders included, sorted.
fn rust_files_under(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(d) = pending.pop() {
        for entry in fs::read_dir(&d).expect("the folder is readable") {
            let path = entry.expect("directory entry").path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|x| x == "rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

/// The `.rs` files of the flight core, in every sub-folder.
fn core_sources() -> Vec<PathBuf> {
    rust_files_under(&core_dir().join("src"))
}

/// Every impurity in `source` as `line: text (reason)`; comment lines are skipped.
fn impurities(source: &str, crates: &[String]) -> Vec<String> {
    let mut found = Vec::new();
    for (i, line) in source.lines().enumerate() {
        let code = line.trim();
        if code.starts_with("//") {
            continue;
        }
        let mut flag = |why: &str| found.push(format!("{}: {code} ({why})", i + 1));
        for bad in FORBIDDEN {
            if code.contains(bad) {
                flag(bad);
            }
        }
        for name in crates
            .iter()
            .filter(|c| !ALLOWED_CRATES.contains(&c.as_str()))
        {
            let path = format!("{name}::");
            let starts_path = code.match_indices(&path).any(|(at, _)| {
                code[..at]
                    .chars()
                    .next_back()
                    .is_none_or(|c| !(c.is_alphanumeric() || c == '_'))
            });
            if starts_path || code.starts_with(&format!("use {name};")) {
                flag(name);
            }
        }
    }
    found
}

#[test]
fn the_flight_core_uses_no_io_threads_async_serde_or_other_crates() {
    let crates = dependency_names();
    assert!(crates.iter().any(|c| c == "serde_json"), "{crates:?}");
    let files = core_sources();
    assert!(files.len() >= 25, "{files:?}");
    let mut report = Vec::new();
    for file in files {
        let source = fs::read_to_string(&file).expect("source is readable");
        for hit in impurities(&source, &crates) {
            report.push(format!("{}:{hit}", file.display()));
        }
    }
    assert!(
        report.is_empty(),
        "impure flight core:\n{}",
        report.join("\n")
    );
}

#[test]
fn the_flight_crate_depends_on_thiserror_and_nalgebra_alone_and_proptest_in_tests() {
    let names = dependency_names_of(&core_dir().join("Cargo.toml"));
    assert!(names.iter().any(|c| c == "thiserror"), "{names:?}");
    for name in &names {
        assert!(
            ALLOWED_CRATES.contains(&name.as_str()),
            "crates/flight/Cargo.toml names `{name}`: the core may depend on {ALLOWED_CRATES:?} only"
        );
    }
}

#[test]
fn the_scan_recurses_into_sub_folders() {
    let files = core_sources();
    for inner in [
        "numeric/vec2.rs",
        "aero/polar.rs",
        "reach/exact.rs",
        "table/inverse.rs",
    ] {
        assert!(
            files.iter().any(|f| f.ends_with(inner)),
            "{inner} not scanned: {files:?}"
        );
    }
}

#[test]
fn the_guard_catches_each_kind_of_impurity() {
    let crates = dependency_names();
    for bad in [
        "use std::fs;",
        "use std::io::Write;",
        "let v = std::env::var(\"X\");",
        "std::thread::spawn(|| ());",
        "use std::sync::Arc;",
        "pub async fn f() {}",
        "x.await;",
        "#[derive(serde::Serialize)]",
        "use tokio::runtime;",
        "let r = rayon_free::f(); let g = gdal::Dataset::open(p);",
        "use reachmap::terrain::Dem;",
        "use anyhow;",
    ] {
        assert!(
            !impurities(bad, &crates).is_empty(),
            "{bad} passed the guard"
        );
    }
    for good in [
        "use std::f64::consts::TAU;",
        "use super::polar::Polar;",
        "use crate::aero::wind::Wind;",
        "use thiserror::Error;",
        "use nalgebra::{DMatrix, DVector};",
        "proptest::proptest! {",
        "// std::fs in a comment",
        "let d = my_gdal::x();",
    ] {
        assert!(impurities(good, &crates).is_empty(), "{good} was flagged");
    }
}
