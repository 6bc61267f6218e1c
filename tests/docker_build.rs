//! The Dockerfile's build stage can work: its `COPY` lines are replayed (the same sources into an
//! empty folder, nothing else), then cargo runs there with `--locked --offline`.
//!
//! What this proves: the copied tree is a complete workspace (every member, every declared target,
//! the lockfile current) and every crate of `--bin reachmap` type-checks from it (`cargo check`,
//! so `include_str!`/`embed_migrations!` inputs are there too). What it does not: code generation
//! and linking in release mode, the image's system packages, the runtime stage. The check shares
//! the project's `target/` (cargo does not hold its lock while tests run): the dependencies' check
//! artifacts (from `cargo clippy`) are reused and only the two workspace crates are checked again,
//! under the copied tree's own path.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Whether the words of a `FROM` line start stage `stage` (`FROM image AS stage`).
fn starts_stage(words: &[&str], stage: &str) -> bool {
    words.len() == 4 && words[2].eq_ignore_ascii_case("as") && words[3] == stage
}

/// The `(sources, destination)` of each `COPY` of the stage named `stage` (`FROM … AS stage`),
/// skipping copies from other stages (`--from=`).
fn stage_copies(dockerfile: &str, stage: &str) -> Vec<(Vec<String>, String)> {
    let mut in_stage = false;
    let mut copies = Vec::new();
    for line in dockerfile.lines().map(str::trim) {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.first().map(|w| w.to_ascii_uppercase()).as_deref() {
            Some("FROM") => in_stage = starts_stage(&words, stage),
            Some("COPY") if in_stage => {
                let args: Vec<&str> = words[1..]
                    .iter()
                    .copied()
                    .filter(|w| !w.starts_with("--"))
                    .collect();
                assert!(
                    !words.iter().any(|w| w.starts_with("--from")),
                    "the build stage copies from another stage: {line}"
                );
                let (dest, sources) = args.split_last().expect("COPY has a destination");
                copies.push((
                    sources.iter().map(|s| s.to_string()).collect(),
                    dest.to_string(),
                ));
            }
            _ => {}
        }
    }
    copies
}

/// The `cargo …` command of the stage's `RUN` lines.
fn stage_cargo_run(dockerfile: &str, stage: &str) -> Vec<String> {
    let mut in_stage = false;
    for line in dockerfile.lines().map(str::trim) {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.first().map(|w| w.to_ascii_uppercase()).as_deref() {
            Some("FROM") => in_stage = starts_stage(&words, stage),
            Some("RUN") if in_stage && words.get(1) == Some(&"cargo") => {
                return words[1..].iter().map(|w| w.to_string()).collect()
            }
            _ => {}
        }
    }
    panic!("no `RUN cargo …` in stage {stage}")
}

fn copy_tree(from: &Path, to: &Path) {
    if from.is_dir() {
        fs::create_dir_all(to).unwrap();
        for entry in fs::read_dir(from).unwrap() {
            let entry = entry.unwrap();
            copy_tree(&entry.path(), &to.join(entry.file_name()));
        }
    } else {
        fs::create_dir_all(to.parent().unwrap()).unwrap();
        fs::copy(from, to).unwrap_or_else(|e| panic!("copy {}: {e}", from.display()));
    }
}

/// Replay `COPY src… dest` relative to the build context (the repository root) and the stage's
/// `WORKDIR` (`work`): a destination ending in `/` receives each source by name, otherwise the
/// single source becomes it (Docker's rules for these two forms).
fn replay_copies(copies: &[(Vec<String>, String)], work: &Path) {
    for (sources, dest) in copies {
        let dest_path = work.join(dest.trim_start_matches("./"));
        for src in sources {
            let from = root().join(src);
            assert!(from.exists(), "COPY {src}: not in the build context");
            let to = if dest.ends_with('/') {
                dest_path.join(Path::new(src).file_name().unwrap())
            } else {
                dest_path.clone()
            };
            copy_tree(&from, &to);
        }
    }
}

fn cargo(work: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO"))
        .args(args)
        .current_dir(work)
        .env("CARGO_TARGET_DIR", root().join("target"))
        .output()
        .expect("cargo runs")
}

#[test]
fn the_build_stage_reads_its_copy_and_run_lines() {
    let text = "FROM rust:1 AS build\nWORKDIR /src\nCOPY a b ./\nCOPY c ./c\n\
                RUN cargo build --release --bin x\nFROM debian AS runtime\nCOPY --from=build /x /y\n";
    assert_eq!(
        stage_copies(text, "build"),
        vec![
            (vec!["a".to_string(), "b".to_string()], "./".to_string()),
            (vec!["c".to_string()], "./c".to_string()),
        ]
    );
    assert_eq!(
        stage_cargo_run(text, "build"),
        ["cargo", "build", "--release", "--bin", "x"]
    );
}

#[test]
fn the_dockerfile_build_stage_type_checks_from_exactly_what_it_copies() {
    let dockerfile = fs::read_to_string(root().join("docker/Dockerfile")).unwrap();
    let copies = stage_copies(&dockerfile, "build");
    assert!(!copies.is_empty(), "the build stage copies nothing");
    let run = stage_cargo_run(&dockerfile, "build");
    assert!(
        run.iter().any(|w| w == "--locked"),
        "the image build must use the lockfile: {run:?}"
    );
    let bin = run
        .iter()
        .position(|w| w == "--bin")
        .map(|i| run[i + 1].clone())
        .expect("the build names its binary");
    let dir = tempfile::tempdir().unwrap();
    replay_copies(&copies, dir.path());

    let meta = cargo(
        dir.path(),
        &["metadata", "--locked", "--offline", "--format-version", "1"],
    );
    assert!(
        meta.status.success(),
        "cargo metadata in the replayed build stage: {}",
        String::from_utf8_lossy(&meta.stderr)
    );
    // `check` in place of the stage's `build --release`: the same manifest, targets and sources.
    let check = cargo(
        dir.path(),
        &["check", "--locked", "--offline", "--bin", &bin],
    );
    assert!(
        check.status.success(),
        "`cargo check --locked --bin {bin}` in the replayed build stage: {}",
        String::from_utf8_lossy(&check.stderr)
    );
}
