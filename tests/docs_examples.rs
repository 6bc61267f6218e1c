//! The examples in README.md and docs/*.md are what the binary prints today.
//!
//! Every ```console block is read as commands and their output: a line `$ reachmap …` is a
//! command (a trailing `\` continues it on the next line), the lines up to the next `$` line
//! or the end of the block are its expected stdout. Blocks whose commands do not start with
//! `reachmap` are not run. Each command runs the built binary from the repository root with
//! `REACHMAP_DATA_DIR` = `data/` and a scratch `REACHMAP_DB`; it must exit 0, and its stdout
//! must match:
//!
//! - **JSON** (the expected text parses as JSON): objects have exactly the expected keys and
//!   values; an array item `"..."` stands for any number (≥ 0) of actual items, so the other
//!   items must appear in order, consecutively between two `"..."` (or an array end). Without a
//!   `"..."` an array matches exactly. Numbers compare as parsed f64, exactly.
//! - **Text** otherwise: line by line after trimming trailing whitespace; a line `...` stands
//!   for any number (≥ 0) of actual lines.
//!
//! Arguments are split at whitespace; '…' and "…" quote (no other shell syntax).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// One command of a console block and the output shown for it.
#[derive(Debug)]
struct Example {
    /// Where it is: "README.md:37".
    place: String,
    /// The arguments after `reachmap`.
    args: Vec<String>,
    /// The output as shown.
    expected: String,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Whitespace-separated words; single or double quotes group (and are removed).
fn split_args(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word: Option<String> = None;
    let mut quote: Option<char> = None;
    for c in line.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.get_or_insert_with(String::new).push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                word.get_or_insert_with(String::new);
            }
            (None, c) if c.is_whitespace() => out.extend(word.take()),
            (None, c) => word.get_or_insert_with(String::new).push(c),
        }
    }
    assert!(quote.is_none(), "unbalanced quote in `{line}`");
    out.extend(word);
    out
}

/// The `reachmap` examples of one Markdown file.
fn examples(name: &str, text: &str) -> Vec<Example> {
    let mut out = Vec::new();
    let lines: Vec<&str> = text.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        if lines[i].trim_start() != "```console" {
            i += 1;
            continue;
        }
        i += 1;
        // (first line number, command, output lines) of each command in the block.
        let mut commands: Vec<(usize, String, Vec<&str>)> = Vec::new();
        while i < lines.len() && lines[i].trim_start() != "```" {
            let line = lines[i];
            if let Some(cmd) = line.strip_prefix("$ ") {
                let start = i + 1;
                let mut cmd = cmd.to_string();
                while cmd.ends_with('\\') && i + 1 < lines.len() {
                    cmd.pop();
                    i += 1;
                    cmd.push(' ');
                    cmd.push_str(lines[i].trim());
                }
                commands.push((start, cmd, Vec::new()));
            } else if let Some(last) = commands.last_mut() {
                last.2.push(line);
            }
            i += 1;
        }
        i += 1;
        for (line_no, cmd, output) in commands {
            let mut words = split_args(&cmd);
            if words.first().map(String::as_str) != Some("reachmap") {
                continue;
            }
            words.remove(0);
            out.push(Example {
                place: format!("{name}:{line_no}"),
                args: words,
                expected: output.join("\n"),
            });
        }
    }
    out
}

fn is_elision(v: &Value) -> bool {
    v.as_str() == Some("...")
}

/// Whether `actual` matches `expected` (JSON rules of the module doc); on a mismatch the path
/// to it.
fn json_match(expected: &Value, actual: &Value, path: &str) -> Result<(), String> {
    match (expected, actual) {
        (Value::Object(e), Value::Object(a)) => {
            let (ek, ak): (Vec<_>, Vec<_>) = (e.keys().collect(), a.keys().collect());
            if ek != ak {
                return Err(format!("{path}: keys {ek:?} shown, {ak:?} printed"));
            }
            for (k, v) in e {
                json_match(v, &a[k], &format!("{path}.{k}"))?;
            }
            Ok(())
        }
        (Value::Array(e), Value::Array(a)) => array_match(e, a, path),
        (Value::Number(e), Value::Number(a)) if e.as_f64() == a.as_f64() => Ok(()),
        (e, a) if e == a => Ok(()),
        (e, a) => Err(format!("{path}: {e} shown, {a} printed")),
    }
}

/// Arrays: the items between `"..."` markers appear consecutively and in order.
fn array_match(expected: &[Value], actual: &[Value], path: &str) -> Result<(), String> {
    let segments: Vec<&[Value]> = expected.split(is_elision).collect();
    let open_start = expected.first().is_some_and(is_elision);
    let open_end = expected.last().is_some_and(is_elision);
    if segments.len() == 1 {
        if expected.len() != actual.len() {
            return Err(format!(
                "{path}: {} items shown, {} printed",
                expected.len(),
                actual.len()
            ));
        }
        for (k, (e, a)) in expected.iter().zip(actual).enumerate() {
            json_match(e, a, &format!("{path}[{k}]"))?;
        }
        return Ok(());
    }
    let fits = |seg: &[Value], at: usize| {
        at + seg.len() <= actual.len()
            && seg
                .iter()
                .zip(&actual[at..])
                .enumerate()
                .all(|(k, (e, a))| json_match(e, a, &format!("{path}[{}]", at + k)).is_ok())
    };
    let mut at = 0;
    let last = segments.len() - 1;
    for (s, seg) in segments.iter().enumerate() {
        let found = if s == 0 && !open_start {
            fits(seg, 0).then_some(0)
        } else if s == last && !open_end {
            let start = actual.len().checked_sub(seg.len()).filter(|&st| st >= at);
            start.filter(|&st| fits(seg, st))
        } else {
            (at..=actual.len()).find(|&st| fits(seg, st))
        };
        let Some(st) = found else {
            return Err(format!(
                "{path}: shown items {seg:?} not found in order in the printed array from item {at}"
            ));
        };
        at = st + seg.len();
    }
    Ok(())
}

/// Text rules of the module doc: lines equal after trimming trailing whitespace, `...` lines
/// standing for any number of lines.
fn text_match(expected: &str, actual: &str) -> Result<(), String> {
    let exp: Vec<&str> = expected.lines().map(str::trim_end).collect();
    let act: Vec<&str> = actual.lines().map(str::trim_end).collect();
    fn go(e: &[&str], a: &[&str]) -> bool {
        match e.split_first() {
            None => a.is_empty(),
            Some((&"...", rest)) => (0..=a.len()).any(|k| go(rest, &a[k..])),
            Some((line, rest)) => a.first() == Some(line) && go(rest, &a[1..]),
        }
    }
    if go(&exp, &act) {
        Ok(())
    } else {
        Err(format!("shown:\n{expected}\nprinted:\n{actual}"))
    }
}

fn run(example: &Example, scratch: &Path) -> Result<(), String> {
    let out = Command::new(env!("CARGO_BIN_EXE_reachmap"))
        .args(&example.args)
        .current_dir(root())
        .env("REACHMAP_DATA_DIR", root().join("data"))
        .env("REACHMAP_DB", scratch.join("reachmap.db"))
        .output()
        .map_err(|e| format!("cannot run reachmap: {e}"))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!(
            "exit {}: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    match serde_json::from_str::<Value>(&example.expected) {
        Ok(expected) => {
            let actual: Value = serde_json::from_str(&stdout)
                .map_err(|e| format!("the example shows JSON, the binary printed no JSON: {e}"))?;
            json_match(&expected, &actual, "$")
        }
        Err(_) => text_match(&example.expected, &stdout),
    }
}

fn documents() -> Vec<PathBuf> {
    let mut out = vec![root().join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    out.extend(docs);
    out
}

#[test]
fn console_examples_are_what_the_binary_prints() {
    let scratch = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    let mut count = 0;
    for path in documents() {
        let text = std::fs::read_to_string(&path).unwrap();
        let name = path.strip_prefix(root()).unwrap().display().to_string();
        for example in examples(&name, &text) {
            count += 1;
            if let Err(e) = run(&example, scratch.path()) {
                failures.push(format!(
                    "{} (reachmap {}): {e}",
                    example.place,
                    example.args.join(" ")
                ));
            }
        }
    }
    assert!(count >= 2, "only {count} console examples found");
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn the_matching_rules() {
    let v = |s: &str| serde_json::from_str::<Value>(s).unwrap();
    let ok = |e: &str, a: &str| json_match(&v(e), &v(a), "$").is_ok();
    assert!(ok(r#"{"s": ["...", 2, "..."]}"#, r#"{"s": [1, 2, 3]}"#));
    assert!(ok(r#"{"s": [1, "...", 3]}"#, r#"{"s": [1, 2, 2, 3]}"#));
    assert!(ok(r#"{"s": ["...", 2, 3]}"#, r#"{"s": [2, 3]}"#));
    assert!(!ok(r#"{"s": ["...", 3, 2, "..."]}"#, r#"{"s": [1, 2, 3]}"#));
    assert!(!ok(r#"{"s": [1, 2]}"#, r#"{"s": [1, 2, 3]}"#));
    assert!(!ok(r#"{"s": [1, "..."]}"#, r#"{"s": [0, 1]}"#));
    assert!(!ok(r#"{"a": 1}"#, r#"{"a": 1, "b": 2}"#));
    assert!(!ok(r#"{"a": 1.5}"#, r#"{"a": 1.50001}"#));
    assert!(text_match("a\n...\nd", "a\nb\nc\nd\n").is_ok());
    assert!(text_match("a\nd", "a\nb\nd").is_err());
    assert!(text_match("a  \n...", "a\n").is_ok());
    let ex = examples(
        "t.md",
        "```console\n$ reachmap reach --x 1 \\\n    --y 'a b'\nout\n$ ls\nz\n```\n",
    );
    assert_eq!(ex.len(), 1);
    assert_eq!(ex[0].args, ["reach", "--x", "1", "--y", "a b"]);
    assert_eq!(ex[0].expected, "out");
}
