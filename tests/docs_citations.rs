//! Every design-note citation in the code resolves: `drone.md §4.6` (and `§4.1, §4.3`,
//! `§2.2–2.3`) in any source file names a section heading that exists in `docs/drone.md`, and a
//! bare `evaluation.md` names a file that exists under `docs/`. A dangling citation fails here.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The design notes a citation may name (docs/<name>.md).
const NOTES: [&str; 5] = [
    "architecture.md",
    "drone.md",
    "vision.md",
    "gcs.md",
    "evaluation.md",
];

/// Where citations live: the crates, the end-to-end tests, the UI, the fuzz targets, the notes.
const ROOTS: [&str; 9] = [
    "drone",
    "vision",
    "server",
    "tests",
    "web",
    "fuzz",
    "docs",
    "Makefile",
    "README.md",
];

/// File kinds that carry citations.
const EXTS: [&str; 8] = ["rs", "js", "mjs", "toml", "html", "css", "md", "json"];

/// One citation: the note, the section (None for the whole file) and where it was found.
#[derive(Debug)]
struct Citation {
    note: &'static str,
    section: Option<String>,
    at: String,
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every file under `dir` with one of `EXTS`, skipping build output and node modules.
fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    if dir.is_file() {
        out.push(dir.to_path_buf());
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            if !["target", "node_modules", ".git", "corpus", "artifacts"].contains(&name.as_str()) {
                files(&p, out);
            }
        } else if p
            .extension()
            .is_some_and(|x| EXTS.contains(&x.to_string_lossy().as_ref()))
        {
            out.push(p);
        }
    }
}

/// A section number (`4`, `4.6`, `2.2`) at the start of `s`, and its length in bytes.
fn number(s: &str) -> Option<(String, usize)> {
    let mut end = 0;
    let b = s.as_bytes();
    while end < b.len() && (b[end].is_ascii_digit() || (b[end] == b'.' && end > 0)) {
        end += 1;
    }
    let n = s[..end].trim_end_matches('.');
    (!n.is_empty() && n.as_bytes()[0].is_ascii_digit()).then(|| (n.to_string(), n.len()))
}

/// The sections cited right after a note's name: `§4.1`, `§4.1, §4.3`, `§2.2–2.3`, `§2–4`.
fn sections(rest: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut s = rest.trim_start_matches([' ', '\u{a0}']);
    while let Some(after) = s.strip_prefix('§') {
        let Some((n, len)) = number(after.trim_start()) else {
            break;
        };
        out.push(n);
        s = &after.trim_start()[len..];
        for dash in ["–", "-"] {
            if let Some((m, len)) = s.strip_prefix(dash).and_then(number) {
                out.push(m);
                s = &s[dash.len() + len..];
            }
        }
        let next = [", ", "; ", " and ", ","]
            .iter()
            .find_map(|sep| s.strip_prefix(sep).filter(|t| t.starts_with('§')));
        match next {
            Some(t) => s = t,
            None => break,
        }
    }
    out
}

/// Every citation of a note in `text` (`file` names where, for the failure message).
fn citations(file: &str, text: &str) -> Vec<Citation> {
    let mut out = Vec::new();
    for (line_no, line) in text.lines().enumerate() {
        for note in NOTES {
            let mut from = 0;
            while let Some(i) = line[from..].find(note).map(|i| i + from) {
                from = i + note.len();
                let before = line[..i].chars().next_back();
                if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '-') {
                    continue; // `mydrone.md`, `not-gcs.md`: another file
                }
                let at = format!("{file}:{}", line_no + 1);
                let secs = sections(&line[from..]);
                if secs.is_empty() {
                    out.push(Citation {
                        note,
                        section: None,
                        at,
                    });
                    continue;
                }
                for s in secs {
                    out.push(Citation {
                        note,
                        section: Some(s),
                        at: at.clone(),
                    });
                }
            }
        }
    }
    out
}

/// The section numbers of a note's headings: `## 4. Flight logic` → 4, `### 4.6 Text` → 4.6.
fn headings(text: &str) -> BTreeSet<String> {
    text.lines()
        .filter_map(|l| l.strip_prefix('#'))
        .map(|l| {
            l.trim_start_matches('#')
                .trim_start()
                .trim_start_matches('§')
        })
        .filter_map(|l| number(l).map(|(n, _)| n))
        .collect()
}

fn all_citations() -> Vec<Citation> {
    let root = repo();
    let mut paths = Vec::new();
    for r in ROOTS {
        files(&root.join(r), &mut paths);
    }
    paths
        .iter()
        .filter_map(|p| {
            let text = std::fs::read_to_string(p).ok()?;
            let name = p.strip_prefix(&root).unwrap_or(p).display().to_string();
            Some(citations(&name, &text))
        })
        .flatten()
        .collect()
}

#[test]
fn every_cited_section_exists_in_docs() {
    let cites = all_citations();
    assert!(
        cites.len() > 300,
        "only {} citations found: is the scan looking in the right place?",
        cites.len()
    );
    let mut dangling = Vec::new();
    for note in NOTES {
        let path = repo().join("docs").join(note);
        let text = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{} cited but unreadable: {e}", path.display()));
        let have = headings(&text);
        for c in cites.iter().filter(|c| c.note == note) {
            if let Some(s) = &c.section {
                if !have.contains(s) {
                    dangling.push(format!("{}: {note} §{s}", c.at));
                }
            }
        }
    }
    println!("{} citations checked", cites.len());
    assert!(
        dangling.is_empty(),
        "{} dangling citation(s):\n{}",
        dangling.len(),
        dangling.join("\n")
    );
}

#[test]
fn the_parser_reads_lists_and_ranges() {
    let c = citations(
        "x",
        "see drone.md §4.1, §4.3 and vision.md §2.2–2.3; gcs.md, mydrone.md §9",
    );
    let got: Vec<String> = c
        .iter()
        .map(|c| format!("{} {}", c.note, c.section.as_deref().unwrap_or("-")))
        .collect();
    assert_eq!(
        got,
        [
            "drone.md 4.1",
            "drone.md 4.3",
            "vision.md 2.2",
            "vision.md 2.3",
            "gcs.md -"
        ]
    );
    let h = headings("# Drone\n## 4. Flight logic\n### 4.6 Text commands\n#### no number\n");
    assert_eq!(h.into_iter().collect::<Vec<_>>(), ["4", "4.6"]);
}
