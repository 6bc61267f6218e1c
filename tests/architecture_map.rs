//! docs/architecture.md's module map matches the tree: every source folder of the service
//! (`src/**`) and of the flight core (`crates/flight/src/**`) has exactly one line in the map,
//! and every folder the map names exists.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every folder holding Rust sources under `dir`, as a path relative to the repository root with
/// a trailing `/`.
fn source_folders(dir: &Path, out: &mut BTreeSet<String>) {
    let mut has_rs = false;
    for entry in fs::read_dir(dir).expect("the folder is readable") {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            source_folders(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            has_rs = true;
        }
    }
    if has_rs {
        let rel = dir.strip_prefix(root()).expect("under the root");
        out.insert(format!("{}/", rel.display()));
    }
}

/// The folders the map names: the first backticked path of each `- ` line under
/// `## Module map` (until the next `## ` heading).
fn mapped_folders(doc: &str) -> Vec<String> {
    let mut in_map = false;
    let mut found = Vec::new();
    for line in doc.lines() {
        if let Some(heading) = line.strip_prefix("## ") {
            in_map = heading.trim() == "Module map";
            continue;
        }
        if !in_map {
            continue;
        }
        if let Some(item) = line.strip_prefix("- `") {
            if let Some((path, _)) = item.split_once('`') {
                found.push(path.to_string());
            }
        }
    }
    found
}

#[test]
fn every_source_folder_has_one_line_in_the_module_map_and_every_line_a_folder() {
    let doc = fs::read_to_string(root().join("docs/architecture.md")).expect("the doc is readable");
    let mapped = mapped_folders(&doc);
    assert!(
        !mapped.is_empty(),
        "docs/architecture.md has no `## Module map` list"
    );
    let mut tree = BTreeSet::new();
    source_folders(&root().join("src"), &mut tree);
    source_folders(&root().join("crates/flight/src"), &mut tree);
    let listed: BTreeSet<String> = mapped.iter().cloned().collect();
    assert_eq!(
        listed.len(),
        mapped.len(),
        "a folder is listed twice: {mapped:?}"
    );
    let missing: Vec<_> = tree.difference(&listed).collect();
    let extra: Vec<_> = listed.difference(&tree).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "module map out of date: folders without a line {missing:?}; lines without a folder {extra:?}"
    );
}

#[test]
fn the_map_parser_reads_only_the_module_map_section() {
    let doc =
        "# t\n- `a/` no\n## Module map\n- `src/` yes\n- `src/x/` also\ntext\n## Next\n- `b/` no\n";
    assert_eq!(mapped_folders(doc), ["src/", "src/x/"]);
}
