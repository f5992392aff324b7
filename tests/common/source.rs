//! Reading the crate's own source for the house tests (floors, sizes): the
//! code of a file with its comments, string and char literals blanked and
//! its `#[cfg(test)]` items removed, lines kept where they were.

use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir`, sorted.
pub fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// `text` with every comment, string and char literal's content replaced by
/// spaces (newlines kept), so that braces and paths are code alone.
fn blank_literals(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let blank = |c: char| if c == '\n' { '\n' } else { ' ' };
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied().unwrap_or('\0');
        if c == '/' && next == '/' {
            while i < b.len() && b[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c == '/' && next == '*' {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(b[i]));
                    i += 1;
                }
            }
        } else if c == 'r' && (next == '"' || next == '#') && !ident_before(&b, i) {
            // A raw string r#"..."#: ends at a quote and as many hashes.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            out.push('"');
            j += 1;
            while j < b.len() {
                if b[j] == '"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                out.push(blank(b[j]));
                j += 1;
            }
            out.push('"');
            i = j;
        } else if c == '"' {
            out.push('"');
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < b.len() {
                    out.push(blank(b[i]));
                    i += 1;
                }
            }
            out.push('"');
            i += 1;
        } else if c == '\'' && is_char_literal(&b, i) {
            let end = if b[i + 1] == '\\' {
                (i + 3..b.len())
                    .find(|&j| b[j] == '\'')
                    .unwrap_or(b.len() - 1)
            } else {
                i + 2
            };
            out.push('\'');
            for _ in i + 1..end {
                out.push(' ');
            }
            out.push('\'');
            i = end + 1;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn ident_before(b: &[char], i: usize) -> bool {
    i > 0 && (b[i - 1].is_alphanumeric() || b[i - 1] == '_')
}

/// A char literal (`'x'`, `'\n'`, `'\u{..}'`) rather than a lifetime.
fn is_char_literal(b: &[char], i: usize) -> bool {
    matches!(
        (b.get(i + 1), b.get(i + 2)),
        (Some('\\'), _) | (Some(_), Some('\''))
    )
}

/// The code of a Rust file: literals blanked ([`blank_literals`]) and every
/// `#[cfg(test)]` item (a `mod tests { ... }`, a `use`) blanked too.
pub fn code_of(text: &str) -> String {
    code_and_test_lines(text).0
}

/// The lines of a Rust file outside its `#[cfg(test)]` items.
pub fn lines_outside_tests(text: &str) -> usize {
    text.lines().count() - code_and_test_lines(text).1
}

/// [`code_of`], and how many lines its `#[cfg(test)]` items span.
fn code_and_test_lines(text: &str) -> (String, usize) {
    let code = blank_literals(text);
    let mut test_lines = 0;
    let mut out = String::with_capacity(code.len());
    let mut rest = code.as_str();
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let item = &rest[at..];
        // The item ends at its first `;` before any brace, or at the brace
        // that closes its first.
        let mut depth = 0usize;
        let mut end = item.len();
        for (j, ch) in item.char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = j + 1;
                        break;
                    }
                }
                ';' if depth == 0 => {
                    end = j + 1;
                    break;
                }
                _ => {}
            }
        }
        out.extend(
            item[..end]
                .chars()
                .map(|c| if c == '\n' { '\n' } else { ' ' }),
        );
        // The item's lines, from its attribute's to its closing one.
        test_lines += item[..end].matches('\n').count() + 1;
        rest = &item[end..];
    }
    out.push_str(rest);
    (out, test_lines)
}

/// Every function with a body in `code` (from [`code_of`]): its name, the
/// line of its `fn` and how many lines it spans to its closing brace.
pub fn functions(code: &str) -> Vec<(String, usize, usize)> {
    let b = code.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(at) = code[i..].find("fn ") {
        let start = i + at;
        i = start + 3;
        if start > 0 && (b[start - 1].is_ascii_alphanumeric() || b[start - 1] == b'_') {
            continue;
        }
        let name: String = code[i..]
            .trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if name.is_empty() {
            continue;
        }
        // The body opens at the first `{` outside parentheses and brackets;
        // a `;` there first is a declaration without one.
        let (mut depth, mut open) = (0i32, None);
        for (k, c) in code[i..].char_indices() {
            match c {
                '(' | '[' => depth += 1,
                ')' | ']' => depth -= 1,
                ';' if depth == 0 => break,
                '{' if depth == 0 => {
                    open = Some(i + k);
                    break;
                }
                _ => {}
            }
        }
        let Some(open) = open else {
            continue;
        };
        let mut braces = 0;
        let mut close = code.len();
        for (k, c) in code[open..].char_indices() {
            match c {
                '{' => braces += 1,
                '}' => {
                    braces -= 1;
                    if braces == 0 {
                        close = open + k;
                        break;
                    }
                }
                _ => {}
            }
        }
        let line = code[..start].matches('\n').count() + 1;
        let lines = code[start..close].matches('\n').count() + 1;
        out.push((name, line, lines));
    }
    out
}

#[test]
fn literals_and_tests_are_blanked_lines_kept() {
    let code = code_of(
        "let a = \"{ crate::x\"; // crate::y {\nlet c = '{';\nlet r = r#\"}\"#;\n#[cfg(test)]\nmod tests {\n fn f() { }\n}\nfn g<'a>() {}\n",
    );
    assert_eq!(code.lines().count(), 8);
    assert!(!code.contains("crate::"), "{code}");
    assert_eq!(code.matches('{').count(), 1, "{code}");
    assert!(code.contains("fn g<'a>() {}"), "{code}");
    assert_eq!(lines_outside_tests("a\n#[cfg(test)]\nmod t {\n}\nb\n"), 2);
    let fns = functions(
        "fn a(x: [u8; 2]) {\n\n}\ntype F = fn(u8);\nfn b();\nfn c<T>() where T: Copy { }\n",
    );
    assert_eq!(fns, vec![("a".to_owned(), 1, 3), ("c".to_owned(), 6, 1)]);
}
