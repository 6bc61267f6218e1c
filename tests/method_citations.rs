//! Every citation of the method points at something that exists in `docs/method.md`.
//!
//! The citation form (see the head of docs/method.md): `method §S`, optionally followed by
//! further sections joined by `–`, `-`, `/`, `, `, ` and `, ` or ` (`method §5–§9`,
//! `method §1, §4, §9a`), and after any section its equations (`method §4, eq 12`,
//! `method §2, eqs 4–5`, `method §7, eqs 39, 42, 43`) or, after §12, its test rows
//! (`method §12 row 9`, `rows 4–6`). The prefix may also be written `docs/method.md §` or
//! `[method](docs/method.md) §`. Comment markers at line starts are ignored, so a citation may
//! wrap across comment lines.
//!
//! Checked: each cited section is a heading of docs/method.md (`## N.` or `### N.M`), each cited
//! equation a label `**(N)**` (or a range label `**(N)–(M)**`) inside the cited section (or one
//! of its subsections), each cited row a row of the §12 table. A `§` outside a citation (unless
//! it follows another document's name: "RFC 9110 §13.1.2", "Matrix Computations, §5.3"), an
//! `eq N` outside a citation and the name of the document the method replaced are errors too,
//! so no citation can go unchecked. Inside docs/method.md only the
//! sections it refers to are checked (its equation references include the paper's own).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// What docs/method.md defines.
struct Method {
    /// Section ids: "4", "9a", "14.2".
    sections: BTreeSet<String>,
    /// Equation number → the section (or subsection) its label is in.
    equations: BTreeMap<u32, String>,
    /// Row numbers of the §12 table.
    rows: BTreeSet<u32>,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Leading digits of `s` as a number and the rest.
fn number(s: &str) -> Option<(u32, &str)> {
    let end = s.find(|c: char| !c.is_ascii_digit()).unwrap_or(s.len());
    if end == 0 {
        return None;
    }
    Some((s[..end].parse().ok()?, &s[end..]))
}

/// A section id at the start of `s` ("12", "9a", "14.2") and the rest.
fn section_id(s: &str) -> Option<(String, &str)> {
    let (_, mut rest) = number(s)?;
    if let Some(after) = rest.strip_prefix('.') {
        if let Some((_, r)) = number(after) {
            rest = r;
        }
    }
    let mut chars = rest.chars();
    if let (Some(c), next) = (chars.next(), chars.next()) {
        if c.is_ascii_lowercase() && !next.is_some_and(|n| n.is_alphanumeric()) {
            rest = &rest[1..];
        }
    }
    Some((s[..s.len() - rest.len()].to_string(), rest))
}

fn parse_method(text: &str) -> Method {
    let mut sections = BTreeSet::new();
    let mut equations = BTreeMap::new();
    let mut rows = BTreeSet::new();
    let mut current = String::new();
    for line in text.lines() {
        let heading = line
            .strip_prefix("## ")
            .or_else(|| line.strip_prefix("### "));
        if let Some((id, rest)) = heading.and_then(section_id) {
            if rest.starts_with(". ") || rest.starts_with(' ') {
                current = id.clone();
                sections.insert(id);
                continue;
            }
        }
        if current == "12" {
            if let Some((n, rest)) = line.strip_prefix("| ").and_then(number) {
                if rest.starts_with(" |") {
                    rows.insert(n);
                }
            }
        }
        let mut s = line;
        while let Some(i) = s.find("**(") {
            s = &s[i + 3..];
            let Some((first, rest)) = number(s) else {
                continue;
            };
            let last = rest
                .strip_prefix(")–(")
                .and_then(number)
                .filter(|(_, r)| r.starts_with(")**"))
                .map(|(n, _)| n);
            if !(rest.starts_with(")**") || last.is_some()) {
                continue;
            }
            for n in first..=last.unwrap_or(first) {
                let before = equations.insert(n, current.clone());
                assert!(before.is_none(), "docs/method.md labels eq {n} twice");
            }
        }
    }
    Method {
        sections,
        equations,
        rows,
    }
}

/// The text with comment markers at line starts removed and each line break (with the
/// indentation around it) turned into one space, so wrapped citations read as one line.
fn joined(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for (i, line) in text.lines().enumerate() {
        let mut l = line.trim();
        for marker in ["//!", "///", "//", "#"] {
            if let Some(rest) = l.strip_prefix(marker) {
                l = rest.trim_start();
                break;
            }
        }
        if i > 0 {
            out.push(' ');
        }
        out.push_str(l);
    }
    out
}

const PREFIXES: [&str; 3] = ["method ", "method.md ", "method.md) "];
const SECTION_SEPS: [&str; 7] = ["–", "-", " / ", "/", ", ", " and ", " or "];
const NUMBER_SEPS: [&str; 4] = ["–", "-", ", ", " and "];

/// Numbers after an `eq`/`row` keyword: a list with ranges ("39, 42, 43", "4–5"), each
/// expanded, and the rest of the text.
fn number_list(mut s: &str) -> (Vec<u32>, &str) {
    let mut out = Vec::new();
    let Some((first, rest)) = number(s) else {
        return (out, s);
    };
    out.push(first);
    s = rest;
    loop {
        let next = NUMBER_SEPS.iter().find_map(|sep| {
            let after = s.strip_prefix(sep)?;
            number(after).map(|(n, r)| (*sep, n, r))
        });
        let Some((sep, n, rest)) = next else { break };
        let prev = *out.last().unwrap_or(&n);
        if matches!(sep, "–" | "-") && n > prev {
            out.extend(prev + 1..=n);
        } else {
            out.push(n);
        }
        s = rest;
    }
    (out, s)
}

/// Whether the text before a `§` names another document: it ends in a capitalised word,
/// optionally followed by a number and a comma ("RFC 9110 §13.1.2", "Matrix Computations, §5.3").
fn names_another_document(before: &str) -> bool {
    let b = before.trim_end();
    let b = b.strip_suffix(',').unwrap_or(b);
    let mut words = b.rsplit(|c: char| c.is_whitespace() || c == '(');
    let mut word = words.next().unwrap_or("");
    if !word.is_empty() && word.chars().all(|c| c.is_ascii_digit()) {
        word = words.next().unwrap_or("");
    }
    word.chars().next().is_some_and(char::is_uppercase) && word != "SPEC_MATH"
}

/// Check one file's text; problems are pushed as "file: message (context)".
fn check_text(name: &str, text: &str, method: &Method, is_method: bool, errors: &mut Vec<String>) {
    let t = joined(text);
    let context = |i: usize| -> String {
        let mut lo = i.saturating_sub(40);
        while !t.is_char_boundary(lo) {
            lo -= 1;
        }
        let mut hi = (i + 40).min(t.len());
        while !t.is_char_boundary(hi) {
            hi += 1;
        }
        t[lo..hi].to_string()
    };
    if !is_method {
        for needle in ["SPEC_MATH", "SPEC MATH"] {
            if let Some(i) = t.find(needle) {
                errors.push(format!(
                    "{name}: cites {needle}; cite docs/method.md as `method §N` ({})",
                    context(i)
                ));
            }
        }
    }
    // Byte offsets of eq references that belong to a citation.
    let mut cited_eqs: BTreeSet<usize> = BTreeSet::new();
    let mut chain_end: Option<usize> = None;
    for (i, _) in t.match_indices('§') {
        let after = &t[i + '§'.len_utf8()..];
        let Some((id, rest)) = section_id(after) else {
            continue;
        };
        let before = &t[..i];
        let in_chain = chain_end
            .is_some_and(|end| end <= i && SECTION_SEPS.iter().any(|sep| &t[end..i] == *sep));
        let prefixed = PREFIXES.iter().any(|p| before.ends_with(p));
        if names_another_document(before) {
            continue;
        }
        if !(prefixed || in_chain || is_method) {
            errors.push(format!(
                "{name}: bare §{id}: cite as `method §{id}` ({})",
                context(i)
            ));
        }
        if !method.sections.contains(&id) {
            errors.push(format!(
                "{name}: §{id} is not a section of docs/method.md ({})",
                context(i)
            ));
        }
        let mut end = t.len() - rest.len();
        if !is_method {
            // Equations or rows of this section.
            let tail = rest.strip_prefix(',').unwrap_or(rest);
            let eq = ["eqs ", "eq "]
                .iter()
                .find_map(|k| tail.strip_prefix(' ')?.strip_prefix(k));
            let row = ["rows ", "row "]
                .iter()
                .find_map(|k| tail.strip_prefix(' ')?.strip_prefix(k));
            if let Some(list) = eq {
                let (numbers, r) = number_list(list);
                cited_eqs.insert(t.len() - list.len());
                for n in numbers {
                    match method.equations.get(&n) {
                        None => errors.push(format!(
                            "{name}: eq {n} is not labelled in docs/method.md ({})",
                            context(i)
                        )),
                        Some(s) if !(s == &id || s.starts_with(&format!("{id}."))) => errors.push(
                            format!("{name}: eq {n} is in §{s}, not §{id} ({})", context(i)),
                        ),
                        Some(_) => {}
                    }
                }
                end = t.len() - r.len();
            } else if let Some(list) = row {
                let (numbers, r) = number_list(list);
                for n in numbers {
                    if id != "12" || !method.rows.contains(&n) {
                        errors.push(format!(
                            "{name}: row {n} of §{id} is not in docs/method.md's §12 table ({})",
                            context(i)
                        ));
                    }
                }
                end = t.len() - r.len();
            }
        }
        chain_end = Some(end);
    }
    if !is_method {
        // An equation reference outside a citation.
        for kw in ["eq ", "eqs ", "Eq ", "Eqs "] {
            for (i, _) in t.match_indices(kw) {
                let word_start =
                    i == 0 || !t[..i].ends_with(|c: char| c.is_alphanumeric() || c == '-');
                let list = i + kw.len();
                if word_start && number(&t[list..]).is_some() && !cited_eqs.contains(&list) {
                    errors.push(format!(
                        "{name}: `{}` outside a citation: write `method §N, eq M` ({})",
                        kw.trim(),
                        context(i)
                    ));
                }
            }
        }
    }
}

/// The files whose citations are checked: sources, tests, benches, documents and data notes.
fn scanned_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p.is_dir() {
                if !matches!(
                    name.as_str(),
                    "golden" | "vendor" | "target" | "__pycache__" | "node_modules"
                ) && !name.starts_with('.')
                {
                    walk(&p, out);
                }
            } else if ["rs", "md", "py", "sh", "toml"]
                .iter()
                .any(|ext| p.extension().is_some_and(|x| x == *ext))
            {
                out.push(p);
            }
        }
    }
    let root = root();
    let mut out = vec![root.join("README.md")];
    for dir in [
        "src", "crates", "tests", "benches", "docs", "data", "scripts",
    ] {
        walk(&root.join(dir), &mut out);
    }
    out.sort();
    out
}

#[test]
fn every_method_citation_exists() {
    let method_path = root().join("docs/method.md");
    let method_text = std::fs::read_to_string(&method_path).expect("docs/method.md");
    let method = parse_method(&method_text);
    assert!(method.sections.contains("0") && method.sections.contains("14.2"));
    let mut errors = Vec::new();
    let mut citations = 0;
    for path in scanned_files() {
        if path.ends_with("tests/method_citations.rs") {
            continue; // its examples of bad citations
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let name = path.strip_prefix(root()).unwrap().display().to_string();
        citations += text.matches("method §").count();
        check_text(&name, &text, &method, path == method_path, &mut errors);
    }
    assert!(
        citations > 150,
        "only {citations} citations found: is the scan broken?"
    );
    assert!(
        errors.is_empty(),
        "{} bad citations:\n{}",
        errors.len(),
        errors.join("\n")
    );
}

#[test]
fn the_checker_catches_what_it_should() {
    let method = parse_method(
        "## 4. Speed\n**(12)** p = 0\n## 9a. Energy\n**(74)** Δh\n## 12. Rows\n| 9 | x |\n\
         ## 14. More\n### 14.2 Crosswind\n**(83)** G\n**(51)–(53)** table\n",
    );
    assert_eq!(method.equations.get(&52).map(String::as_str), Some("14.2"));
    let errs = |text: &str| {
        let mut e = Vec::new();
        check_text("t.rs", text, &method, false, &mut e);
        e
    };
    // Good: prefixes, chains, wrapped comment lines, equations in a subsection, rows.
    assert!(errs("(method §4, eq 12) and (method §4–§9a)").is_empty());
    assert!(errs("/// speed (method\n/// §14.2, eqs 83, 51–53); method §12 row 9").is_empty());
    assert!(errs("(method §14, eq 83) [method](docs/method.md) §9a RFC 9110 §13.1.2").is_empty());
    assert!(errs("(Golub & Van Loan, Matrix Computations, §5.3)").is_empty());
    // Bad: missing section, misplaced or missing equation, bare §, stale name, bare eq, row.
    assert_eq!(errs("method §5").len(), 1);
    assert_eq!(errs("method §9a, eq 12").len(), 1);
    assert_eq!(errs("method §4, eq 13").len(), 1);
    assert_eq!(errs("the §4 quintic").len(), 1);
    assert_eq!(errs("(§4)").len(), 1);
    assert_eq!(errs("SPEC_MATH ...").len(), 1);
    assert_eq!(errs("(eq 12)").len(), 1);
    assert_eq!(errs("method §12 row 10").len(), 1);
}
