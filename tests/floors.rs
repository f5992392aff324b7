//! The house's floors, held by the code: every `crate::...` and `super::...`
//! path in `src/` (in `use` lines and inline alike, outside `#[cfg(test)]`
//! and comments) reaches only its own room or a floor below it, as the
//! floor table of `ARCHITECTURE.md` draws them. Paths to the crate root's
//! re-exports (`crate::Model`) count as paths to the room they re-export.
//! A room on the same floor as another (campaign, gear analysis) does not
//! reach it either.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::source::{code_of, rust_files};

/// The floor table of ARCHITECTURE.md: room ⇒ floor number. Rows read
/// `| N | `room/`, ... | role |`; the root files (`lib.rs`, `error.rs`) are
/// floor `root`, reachable from anywhere.
fn floors() -> BTreeMap<String, Option<u32>> {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let mut out = BTreeMap::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 4 {
            continue;
        }
        let floor = match cells[1] {
            "root" => None,
            n => match n.parse::<u32>() {
                Ok(n) => Some(n),
                Err(_) => continue,
            },
        };
        for room in cells[2].split(',') {
            let room = room.trim().trim_matches('`');
            let room = room.trim_end_matches('/').trim_end_matches(".rs");
            if !room.is_empty() {
                out.insert(room.to_owned(), floor);
            }
        }
    }
    assert!(
        out.len() >= 10,
        "ARCHITECTURE.md has no floor table (| floor | rooms | role |): {out:?}"
    );
    out
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The module path of a file under `src/`: `campaign/merge.rs` ⇒
/// `[campaign, merge]`, `campaign/mod.rs` ⇒ `[campaign]`.
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The root's re-exports (`pub use config::model::Model;` in `lib.rs`):
/// exported name ⇒ the room it comes from.
fn root_exports(rooms: &BTreeMap<String, Option<u32>>) -> BTreeMap<String, String> {
    let lib = std::fs::read_to_string(root().join("src/lib.rs")).unwrap();
    let code = code_of(&lib);
    let mut out = BTreeMap::new();
    for stmt in code.split(';') {
        let Some(at) = stmt.find("pub use ") else {
            continue;
        };
        let path = stmt[at + 8..].trim().trim_start_matches("crate::");
        let room = path.split("::").next().unwrap_or("").trim().to_owned();
        let names: Vec<String> = match (path.find('{'), path.rfind('}')) {
            (Some(a), Some(b)) => path[a + 1..b]
                .split(',')
                .map(|n| n.trim().rsplit(' ').next().unwrap_or("").to_owned())
                .collect(),
            _ => vec![path.rsplit("::").next().unwrap_or("").trim().to_owned()],
        };
        for n in names.into_iter().filter(|n| !n.is_empty() && n != "self") {
            out.insert(n, room.clone());
        }
    }
    // `#[macro_export]` macros live at the root (`crate::err!`).
    for path in rust_files(&root().join("src")) {
        let code = code_of(&std::fs::read_to_string(&path).unwrap());
        for m in code.split("#[macro_export]").skip(1) {
            if let Some(name) = m.split("macro_rules!").nth(1) {
                let name = name
                    .trim_start()
                    .split(|c: char| !(c.is_alphanumeric() || c == '_'));
                out.insert(
                    name.into_iter().next().unwrap_or("").to_owned(),
                    "lib".to_owned(),
                );
            }
        }
    }
    for r in rooms.keys() {
        out.remove(r);
    }
    out
}

/// Every path out of `src/` file `rel` (with its code): (line, the room it
/// reaches).
fn reaches(rel: &Path, code: &str, exports: &BTreeMap<String, String>) -> Vec<(usize, String)> {
    let module = module_path(rel);
    let bytes = code.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let word_start = i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        let rest = &code[i..];
        let start = if word_start && rest.starts_with("crate::") {
            Some((Vec::new(), 7))
        } else if word_start && rest.starts_with("super::") {
            let mut base = module.clone();
            let mut len = 0;
            while code[i + len..].starts_with("super::") {
                base.pop();
                len += 7;
            }
            Some((base, len))
        } else {
            None
        };
        let Some((base, len)) = start else {
            i += 1;
            continue;
        };
        let line = code[..i].matches('\n').count() + 1;
        let after = &code[i + len..];
        // The names the path goes on with: one, or each of a `{...}` group.
        let firsts: Vec<String> = if let Some(group) = after.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            group[..end]
                .split(',')
                .map(|n| n.trim().split("::").next().unwrap_or("").to_owned())
                .collect()
        } else {
            let end = after
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(after.len());
            vec![after[..end].to_owned()]
        };
        for first in firsts {
            let first = first.split_whitespace().next().unwrap_or("").to_owned();
            let room = match base.first() {
                Some(r) => r.clone(),
                None if first == "self" || first.is_empty() => continue,
                None => exports.get(&first).cloned().unwrap_or(first),
            };
            out.push((line, room));
        }
        i += len;
    }
    out
}

#[test]
fn no_room_reaches_a_floor_above_its_own() {
    let rooms = floors();
    let exports = root_exports(&rooms);
    let src = root().join("src");
    let mut wrong = Vec::new();
    let mut unplaced = Vec::new();
    for path in rust_files(&src) {
        let rel = path.strip_prefix(&src).unwrap().to_path_buf();
        let own = module_path(&rel).first().cloned().unwrap_or("lib".into());
        // The binary's own crate (`main.rs`, `cli/`) sits on the top floor.
        let Some(&own_floor) = rooms.get(&own) else {
            unplaced.push(rel.display().to_string());
            continue;
        };
        let code = code_of(&std::fs::read_to_string(&path).unwrap());
        for (line, to) in reaches(&rel, &code, &exports) {
            if to == own {
                continue;
            }
            let Some(&to_floor) = rooms.get(&to) else {
                wrong.push(format!(
                    "src/{}:{line}: reaches `{to}`, a room with no floor",
                    rel.display()
                ));
                continue;
            };
            let (Some(from), Some(to_n)) = (own_floor, to_floor) else {
                continue; // the root is reachable from anywhere
            };
            if to_n >= from {
                wrong.push(format!(
                    "src/{}:{line}: `{own}` (floor {from}) reaches `{to}` (floor {to_n})",
                    rel.display()
                ));
            }
        }
    }
    assert!(
        unplaced.is_empty(),
        "files in a room the floor table of ARCHITECTURE.md does not place: {unplaced:?}"
    );
    assert!(
        wrong.is_empty(),
        "paths to a floor not below their own:\n{}",
        wrong.join("\n")
    );
}

/// The scan itself: it finds an upward path written either way, in a
/// group, through `super::` and through a root re-export, and ignores
/// comments, strings and test modules.
#[test]
fn the_scan_sees_paths_in_every_form() {
    let exports: BTreeMap<String, String> = [("Model".to_owned(), "model".to_owned())].into();
    let code = code_of(
        "use crate::config::Document;\n\
         // crate::envelope::report in a comment\n\
         let s = \"crate::cli\";\n\
         fn f() { crate::campaign::run(); let m: crate::Model; }\n\
         use crate::{io::fs, stats::normal};\n\
         #[cfg(test)]\nmod tests { use crate::envelope::x; }\n",
    );
    let got: Vec<(usize, String)> = reaches(Path::new("landing/stages.rs"), &code, &exports);
    let want: Vec<(usize, String)> = vec![
        (1, "config".into()),
        (4, "campaign".into()),
        (4, "model".into()),
        (5, "io".into()),
        (5, "stats".into()),
    ];
    assert_eq!(got, want);
    let up = reaches(
        Path::new("landing/mod.rs"),
        &code_of("use super::config::X;"),
        &exports,
    );
    assert_eq!(up, vec![(1, "config".to_owned())]);
    let own = reaches(
        Path::new("landing/stages.rs"),
        &code_of("use super::state::X;"),
        &exports,
    );
    assert_eq!(own, vec![(1, "landing".to_owned())]);
}

/// Most lines of one library function (from its `fn` to its closing brace)
/// and of one source file, outside `#[cfg(test)]` items: a function longer
/// is split where its comments put headings, a file longer holds more than
/// one idea.
const MAX_FUNCTION_LINES: usize = 100;
const MAX_FILE_LINES: usize = 700;

/// No library function over [`MAX_FUNCTION_LINES`], no file over
/// [`MAX_FILE_LINES`] (outside tests), and no "(Long: ...)" apology for
/// one: each named with its file and line.
#[test]
fn no_function_or_file_is_too_long() {
    let src = root().join("src");
    let mut long = Vec::new();
    for path in rust_files(&src) {
        let rel = path.strip_prefix(root()).unwrap().display().to_string();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines = common::source::lines_outside_tests(&text);
        if lines > MAX_FILE_LINES {
            long.push(format!(
                "{rel}:1: {lines} lines outside tests (at most {MAX_FILE_LINES})"
            ));
        }
        let code = code_of(&text);
        for (name, line, n) in common::source::functions(&code) {
            if n > MAX_FUNCTION_LINES {
                long.push(format!(
                    "{rel}:{line}: fn {name} is {n} lines (at most {MAX_FUNCTION_LINES})"
                ));
            }
        }
        for (k, l) in text.lines().enumerate() {
            if l.contains("(Long:") {
                long.push(format!(
                    "{rel}:{}: a \"(Long: ...)\" note: split the function",
                    k + 1
                ));
            }
        }
    }
    assert!(long.is_empty(), "too long:\n{}", long.join("\n"));
}

/// ARCHITECTURE.md's floor table names every source file in its room's
/// row (`stages.rs` in `landing/`'s, `boundary/plan.rs` in `envelope/`'s).
#[test]
fn the_floor_table_names_every_source_file() {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    let mut rows: BTreeMap<String, String> = BTreeMap::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 4 || !(cells[1] == "root" || cells[1].parse::<u32>().is_ok()) {
            continue;
        }
        for room in cells[2].split(',') {
            let room = room.trim().trim_matches('`').trim_end_matches('/');
            rows.insert(room.trim_end_matches(".rs").to_owned(), cells[3].to_owned());
        }
    }
    let src = root().join("src");
    let mut missing = Vec::new();
    for path in rust_files(&src) {
        let rel = path.strip_prefix(&src).unwrap();
        let mut parts = rel.iter().map(|p| p.to_string_lossy().to_string());
        let first = parts.next().unwrap();
        let inner: Vec<String> = parts.collect();
        if inner.is_empty() {
            continue; // a root file is a room of its own
        }
        let room = first;
        let file = inner.join("/");
        let named = rows
            .get(&room)
            .is_some_and(|r| r.contains(&format!("`{file}`")));
        if !named {
            missing.push(format!("src/{}", rel.display()));
        }
    }
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md's floor table does not name: {missing:?}"
    );
}

/// Library code names its tolerances: a bare `1e-12` or `1e-9` outside a
/// `const` item and `#[cfg(test)]` fails, naming file:line (give it a
/// name, its unit and a one-line reason in the module that owns it).
#[test]
fn no_bare_tolerance_in_library_code() {
    let mut bare = Vec::new();
    for path in rust_files(&root().join("src")) {
        let rel = path.strip_prefix(root()).unwrap().display().to_string();
        let code = code_of(&std::fs::read_to_string(&path).unwrap());
        for (k, line) in code.lines().enumerate() {
            let named = line.split_whitespace().any(|w| w == "const");
            let tolerance = ["1e-12", "1e-9", "1.0e-12", "1.0e-9"].iter().any(|t| {
                line.match_indices(t).any(|(i, _)| {
                    let after = line[i + t.len()..].chars().next();
                    !after.is_some_and(|c| c.is_ascii_digit())
                })
            });
            if tolerance && !named {
                bare.push(format!("{rel}:{}: {}", k + 1, line.trim()));
            }
        }
    }
    assert!(bare.is_empty(), "bare tolerances:\n{}", bare.join("\n"));
}

/// Drivers take the typed study plan: the TOML document (`Document`,
/// `.raw()`) is read only by `config/`, the command line that loads it,
/// the validator that turns it into plans (`envelope/validate.rs`) and the
/// gear analysis's own reader (`gear_analysis/settings.rs`).
#[test]
fn only_config_reads_the_document() {
    let allowed = |rel: &str| {
        rel.starts_with("src/config/")
            || rel.starts_with("src/cli/")
            || rel == "src/main.rs"
            || rel == "src/lib.rs"
            || rel == "src/envelope/validate.rs"
            || rel == "src/gear_analysis/settings.rs"
    };
    let mut found = Vec::new();
    for path in rust_files(&root().join("src")) {
        let rel = path.strip_prefix(root()).unwrap().display().to_string();
        if allowed(&rel) {
            continue;
        }
        let code = code_of(&std::fs::read_to_string(&path).unwrap());
        for (k, line) in code.lines().enumerate() {
            if line.contains(".raw()") || line.contains("Document") {
                found.push(format!("{rel}:{}: {}", k + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "the document read outside config/ (take a config::plan::StudyPlan):\n{}",
        found.join("\n")
    );
}
