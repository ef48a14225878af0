//! Every design citation points inside the repository and resolves to a heading.
//!
//! Convention: code, tests and docs cite a design document as `docs/design/<file>.md §<n>`,
//! optionally continued as `, §<m>`, `–§<m>` or `–<m>` for a list or a range of sections. A
//! section number resolves when the cited file has a Markdown heading whose text starts with
//! that number, with or without a trailing dot (`## 7. Curvature…` is 7, `### 7.3 Lookup…` is
//! 7.3). Two shorter forms are allowed where the target is unambiguous: `[VP §<n>]` in
//! `vehicles/README.md` (its legend says VP is `docs/design/vehicle-physics.md`), and a bare
//! section sign inside a `docs/design/` file, which refers to that file. Any other section sign
//! followed by a digit is an error, and so is naming a design document without the
//! `docs/design/` prefix or the notes that no longer exist.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

const DESIGN_DIR: &str = "docs/design";
const PREFIX: &str = "docs/design/";
const SECTION: char = '§';

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Source and documentation files that may cite the design documents.
fn scanned_files() -> Vec<PathBuf> {
    let root = root();
    let mut files = Vec::new();
    for dir in ["src", "tests", DESIGN_DIR] {
        collect(&root.join(dir), &mut files);
    }
    for file in [
        "README.md",
        "ARCHITECTURE.md",
        "CONTRIBUTING.md",
        "vehicles/README.md",
    ] {
        files.push(root.join(file));
    }
    files
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            collect(&path, out);
        } else if matches!(path.extension().and_then(|e| e.to_str()), Some("rs" | "md")) {
            out.push(path);
        }
    }
}

/// Heading numbers of every design document, keyed by file name.
fn design_headings() -> BTreeMap<String, BTreeSet<String>> {
    let mut docs = BTreeMap::new();
    let mut files = Vec::new();
    collect(&root().join(DESIGN_DIR), &mut files);
    for path in files {
        let text = fs::read_to_string(&path).unwrap();
        let numbers = text
            .lines()
            .filter(|l| l.starts_with('#'))
            .filter_map(|l| {
                let token = l.trim_start_matches('#').split_whitespace().next()?;
                let number = token.strip_suffix('.').unwrap_or(token);
                is_section_number(number).then(|| number.to_string())
            })
            .collect();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        docs.insert(name, numbers);
    }
    docs
}

fn is_section_number(s: &str) -> bool {
    !s.is_empty()
        && s.split('.')
            .all(|part| !part.is_empty() && part.bytes().all(|b| b.is_ascii_digit()))
}

/// The section number at the start of `s` (digits and inner dots, no trailing dot).
fn number_at(s: &str) -> Option<&str> {
    let mut end = 0;
    let bytes = s.as_bytes();
    while end < bytes.len() && (bytes[end].is_ascii_digit() || bytes[end] == b'.') {
        end += 1;
    }
    let number = s[..end].trim_end_matches('.');
    is_section_number(number).then_some(number)
}

/// The section numbers of a chain starting at a section sign at `at`, and where the chain ends.
fn chain_at(text: &str, at: usize) -> (Vec<String>, usize) {
    let mut numbers = Vec::new();
    let mut pos = at + SECTION.len_utf8();
    let Some(first) = number_at(&text[pos..]) else {
        return (numbers, at);
    };
    numbers.push(first.to_string());
    pos += first.len();
    loop {
        let rest = &text[pos..];
        let skip = [", §", "–§", "–"]
            .iter()
            .find(|sep| rest.starts_with(**sep) && number_at(&rest[sep.len()..]).is_some());
        let Some(sep) = skip else { break };
        let number = number_at(&rest[sep.len()..]).unwrap();
        numbers.push(number.to_string());
        pos += sep.len() + number.len();
    }
    (numbers, pos)
}

fn line_of(text: &str, at: usize) -> usize {
    text[..at].matches('\n').count() + 1
}

/// Checks cited files and section numbers of one scanned file.
struct Resolver<'a> {
    rel: &'a str,
    text: &'a str,
    docs: &'a BTreeMap<String, BTreeSet<String>>,
}

impl Resolver<'_> {
    fn resolve(&self, doc: &str, numbers: &[String], at: usize, problems: &mut Vec<String>) {
        let (rel, line) = (self.rel, line_of(self.text, at));
        let Some(headings) = self.docs.get(doc) else {
            problems.push(format!(
                "{rel}:{line}: cites {PREFIX}{doc}, which does not exist"
            ));
            return;
        };
        for n in numbers {
            if !headings.contains(n) {
                problems.push(format!(
                    "{rel}:{line}: {PREFIX}{doc} has no heading numbered {n} (§{n})"
                ));
            }
        }
    }
}

/// Problems in one file: unresolved citations, bare section signs, names outside docs/design.
fn check_file(
    rel: &str,
    text: &str,
    docs: &BTreeMap<String, BTreeSet<String>>,
    problems: &mut Vec<String>,
) -> usize {
    let cite = Resolver { rel, text, docs };
    let own_doc = rel
        .strip_prefix(PREFIX)
        .filter(|name| !name.contains('/'))
        .map(str::to_string);
    // Section signs that belong to a resolved citation form.
    let mut covered = BTreeSet::new();
    let mut citations = 0;

    for (at, _) in text.match_indices(PREFIX) {
        let rest = &text[at + PREFIX.len()..];
        let name_len = rest
            .bytes()
            .take_while(|b| b.is_ascii_alphanumeric() || *b == b'-' || *b == b'_')
            .count();
        if !rest[name_len..].starts_with(".md") {
            continue; // the directory itself, e.g. "docs/design/".
        }
        let doc = format!("{}.md", &rest[..name_len]);
        let after = at + PREFIX.len() + doc.len();
        if text[after..].starts_with(" §") {
            let (numbers, end) = chain_at(text, after + 1);
            if numbers.is_empty() {
                cite.resolve(&doc, &[], at, problems);
            } else {
                citations += 1;
                cite.resolve(&doc, &numbers, at, problems);
                covered.extend(section_signs(text, after, end));
            }
        } else {
            cite.resolve(&doc, &[], at, problems);
        }
    }
    if rel == "vehicles/README.md" {
        for (at, _) in text.match_indices("[VP §") {
            let (numbers, end) = chain_at(text, at + "[VP ".len());
            citations += 1;
            cite.resolve(concat!("vehicle-physics", ".md"), &numbers, at, problems);
            covered.extend(section_signs(text, at, end));
        }
    }
    for (at, _) in text.match_indices(SECTION) {
        if covered.contains(&at) || number_at(&text[at + SECTION.len_utf8()..]).is_none() {
            continue;
        }
        match &own_doc {
            Some(doc) => {
                let (numbers, end) = chain_at(text, at);
                cite.resolve(doc, &numbers, at, problems);
                covered.extend(section_signs(text, at, end));
            }
            None => problems.push(format!(
                "{rel}:{}: bare section reference; name the document ({PREFIX}<file>.md §<n>)",
                line_of(text, at)
            )),
        }
    }

    let lower = text.to_lowercase();
    let forbidden = [
        concat!("shared", "/design"),
        concat!("contracts", ".md"),
        concat!("design", " note"),
    ];
    for word in forbidden {
        for (at, _) in lower.match_indices(word) {
            problems.push(format!(
                "{rel}:{}: names `{word}`, which is not in this repository",
                line_of(&lower, at)
            ));
        }
    }
    for doc in docs.keys() {
        let stem = doc.trim_end_matches(".md");
        for needle in [doc.clone(), format!("{stem} §")] {
            for (at, _) in text.match_indices(needle.as_str()) {
                let prefixed = text[..at].ends_with(PREFIX);
                let part_of_longer_name = text[..at]
                    .chars()
                    .next_back()
                    .is_some_and(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
                if !prefixed && !part_of_longer_name {
                    problems.push(format!(
                        "{rel}:{}: `{needle}` without the {PREFIX} prefix",
                        line_of(text, at)
                    ));
                }
            }
        }
    }
    citations
}

/// Byte offsets of the section signs in `text[from..to]`.
fn section_signs(text: &str, from: usize, to: usize) -> Vec<usize> {
    text[from..to]
        .match_indices(SECTION)
        .map(|(i, _)| from + i)
        .collect()
}

#[test]
fn every_design_citation_resolves_to_a_file_and_heading_inside_the_repository() {
    let docs = design_headings();
    for stem in [
        "controller",
        "vehicle-physics",
        "roads",
        "published-results",
    ] {
        let expected = format!("{stem}.md");
        assert!(
            docs.contains_key(&expected),
            "{DESIGN_DIR}/{expected} missing"
        );
    }
    let root = root();
    let mut problems = Vec::new();
    let mut citations = 0;
    for path in scanned_files() {
        let rel = path
            .strip_prefix(&root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let text = fs::read_to_string(&path).unwrap_or_else(|e| panic!("{rel}: {e}"));
        citations += check_file(&rel, &text, &docs, &mut problems);
    }
    assert!(
        problems.is_empty(),
        "{} citation problem(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
    // The code cites the design documents in about two hundred places; a scan that finds
    // almost none has stopped reading them.
    assert!(citations > 150, "only {citations} citations found");
}

#[test]
fn the_checker_rejects_a_missing_heading_a_bare_section_sign_and_an_outside_note() {
    let docs = design_headings();
    let mut problems = Vec::new();
    // Built from pieces so that this file does not itself hold the forms it rejects.
    let controller = ["controller", ".md"].concat();
    let outside = concat!("shared", "/design");
    let text = format!(
        "// {PREFIX}{controller} {SECTION}99 and {PREFIX}nothing.md {SECTION}1\n\
         // see {SECTION}7.3\n// per {controller} and {outside}\n"
    );
    check_file("src/example.rs", &text, &docs, &mut problems);
    let joined = problems.join("\n");
    assert!(joined.contains("no heading numbered 99"), "{joined}");
    assert!(
        joined.contains("nothing.md, which does not exist"),
        "{joined}"
    );
    assert!(
        joined.contains("src/example.rs:2: bare section reference"),
        "{joined}"
    );
    assert!(
        joined.contains(&format!("`{controller}` without")),
        "{joined}"
    );
    assert!(
        joined.contains(&format!("src/example.rs:3: names `{outside}`")),
        "{joined}"
    );
}
