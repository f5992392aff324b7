//! The reference in `docs/` says what the code does: each page's facts
//! that the code knows are read back from the code here.
//!
//! * `docs/outputs.md`'s `runs.parquet` columns, in order, with their
//!   units, against the writer's schema;
//! * `docs/outcomes.md`'s outcome table against the outcome table of
//!   `landing::outcome`, and its failure stages with their advice;
//! * `docs/config.md`'s keys and defaults against the typed config (every
//!   key of each section, the value serde gives a key left out);
//! * `docs/commands.md`'s usage lines against each command's `--help`.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use envelope::campaign::{rows, Campaign, Overrides};
use envelope::config::Document;
use envelope::landing::outcome::{Outcome, FAILURE_STAGES};

fn page(name: &str) -> String {
    let path = format!("{}/docs/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The rows of the first Markdown table after `heading` whose header's
/// first cell is `first`: cells trimmed, backticks dropped.
fn table(text: &str, heading: &str, first: &str) -> Vec<Vec<String>> {
    let at = text
        .find(heading)
        .unwrap_or_else(|| panic!("no `{heading}`"));
    let mut rows = Vec::new();
    let mut inside = false;
    for line in text[at..].lines() {
        let cells: Vec<String> = line
            .trim()
            .trim_matches('|')
            .split('|')
            .map(|c| c.trim().replace('`', ""))
            .collect();
        if !inside {
            inside = line.starts_with('|') && cells[0] == first;
            continue;
        }
        if !line.starts_with('|') {
            break;
        }
        if !cells[0].starts_with("---") {
            rows.push(cells);
        }
    }
    assert!(!rows.is_empty(), "no table `{first}` after `{heading}`");
    rows
}

/// `runs.parquet`'s columns as the page names them: dispersed keys as
/// `<key>`, per-leg and per-pad columns as `leg{i}_`, `pad{i}_`, output
/// points as `<point>_`; each pattern once, where it first appears.
fn column_patterns(config: &str) -> Vec<(String, String)> {
    let doc = Document::load(&common::config_path(config)).unwrap();
    let c = Campaign::new(
        envelope::config::plan::StudyPlan::new(&doc).unwrap(),
        &Overrides::default(),
    )
    .unwrap();
    let layout = c.layout();
    let schema = rows::schema(&c.spec.dims, &layout);
    let keys: BTreeSet<&str> = c.spec.dims.iter().map(|d| d.key.as_str()).collect();
    let mut out: Vec<(String, String)> = Vec::new();
    for f in schema.fields() {
        let name = f.name().as_str();
        let unit = f.metadata().get("unit").cloned().unwrap_or_default();
        let (pattern, unit) = if keys.contains(name) {
            ("<key>".to_owned(), "the key's".to_owned())
        } else if let Some(p) = layout
            .points
            .iter()
            .find(|p| name.starts_with(&format!("{p}_")))
        {
            (format!("<point>{}", &name[p.len()..]), unit)
        } else {
            let per = |prefix: &str| {
                let rest = name.strip_prefix(prefix)?;
                let digits = rest.chars().take_while(char::is_ascii_digit).count();
                (digits > 0).then(|| format!("{prefix}{{i}}{}", &rest[digits..]))
            };
            (
                per("leg").or_else(|| per("pad")).unwrap_or(name.to_owned()),
                unit,
            )
        };
        if !out.iter().any(|(p, _)| *p == pattern) {
            out.push((pattern, unit));
        }
    }
    out
}

#[test]
fn the_runs_columns_page_is_the_writers_schema() {
    let documented: Vec<(String, String)> =
        table(&page("outputs.md"), "## `runs.parquet`", "column")
            .into_iter()
            .map(|r| (r[0].clone(), r[1].clone()))
            .collect();
    // mars-flexible has an output point and writes every documented
    // column; mars, with no output point, every one but the `<point>_`.
    for (config, points) in [("mars-flexible", true), ("mars", false)] {
        let written = column_patterns(config);
        let documented: Vec<(String, String)> = documented
            .iter()
            .filter(|(c, _)| points || !c.starts_with("<point>"))
            .cloned()
            .collect();
        let show = |v: &[(String, String)]| {
            v.iter()
                .map(|(c, u)| format!("| `{c}` | {u} |"))
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert!(
            written == documented,
            "{config}: docs/outputs.md's runs.parquet table is not the writer's schema; \
             the writer's columns and units:\n{}",
            show(&written)
        );
    }
}

#[test]
fn the_outcomes_page_is_the_outcome_table() {
    let text = page("outcomes.md");
    let rows = table(&text, "# Outcomes", "outcome");
    let names: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    let code: Vec<&str> = std::iter::once(Outcome::Stable)
        .chain(Outcome::FAILURES)
        .map(Outcome::name)
        .collect();
    assert_eq!(names, code);
    for (row, outcome) in rows
        .iter()
        .zip(std::iter::once(Outcome::Stable).chain(Outcome::FAILURES))
    {
        let no_margin = row[2] == "—" || row[2].starts_with("none");
        assert_eq!(
            no_margin,
            outcome.margin_column().is_none(),
            "{}: the page's margin cell `{}`",
            outcome.name(),
            row[2]
        );
    }
    let stages = table(&text, "## Numerical failures", "stage");
    let documented: Vec<(&str, &str)> = stages
        .iter()
        .map(|r| (r[0].as_str(), r[1].as_str()))
        .collect();
    assert_eq!(documented, FAILURE_STAGES.to_vec());
}

/// The fields of a config section, as serde lists them for an unknown key.
fn fields_of(doc: &Document, section: &str) -> Vec<String> {
    let mut probe = doc.clone();
    let _ = probe.apply_sets(&[format!("{section}.no_such_key=1")]);
    let err = probe
        .raw()
        .expect_err("an unknown key is refused")
        .to_string();
    let list = err
        .split("expected one of ")
        .nth(1)
        .or_else(|| err.split("expected ").nth(1))
        .unwrap_or_else(|| panic!("{section}: {err}"));
    list.split(", ")
        .map(|f| f.trim().trim_matches('`').to_owned())
        .collect()
}

/// The value serde gives `section.field` when the config leaves it out
/// (`required` when it must be given).
fn default_of(base: &toml::Table, section: &str, field: &str) -> String {
    let mut t = base.clone();
    if let Some(toml::Value::Table(s)) = t.get_mut(section) {
        s.remove(field);
    }
    let doc = Document::parse(&toml::to_string(&t).unwrap(), "defaults").unwrap();
    let raw = match doc.raw() {
        Ok(raw) => raw,
        Err(e) if e.to_string().contains("missing field") => return "required".into(),
        Err(e) => panic!("{section}.{field}: {e}"),
    };
    let value = toml::Value::try_from(&raw).unwrap();
    match value.get(section).and_then(|s| s.get(field)) {
        None => "none".into(),
        Some(toml::Value::Table(_)) => "table".into(),
        Some(toml::Value::Array(a)) if a.is_empty() => "[]".into(),
        Some(toml::Value::Array(_)) => "list".into(),
        Some(v) => v.to_string(),
    }
}

/// The sections whose keys and defaults `docs/config.md` tables.
const SECTIONS: [&str; 8] = [
    "environment",
    "touchdown",
    "thrust",
    "limits",
    "simulation",
    "footpad",
    "soil",
    "terrain",
];

#[test]
fn the_config_page_lists_every_key_with_its_default() {
    let doc = Document::load(&common::config_path("mars")).unwrap();
    let base: toml::Table = doc.to_toml().parse().unwrap();
    let mut written = BTreeMap::new();
    for section in SECTIONS {
        for field in fields_of(&doc, section) {
            let d = default_of(&base, section, &field);
            written.insert(format!("{section}.{field}"), d);
        }
    }
    let documented: BTreeMap<String, String> =
        table(&page("config.md"), "## Keys and defaults", "key")
            .into_iter()
            .map(|r| (r[0].clone(), r[1].clone()))
            .collect();
    let show = written
        .iter()
        .map(|(k, v)| format!("| `{k}` | `{v}` |"))
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        written == documented,
        "docs/config.md's keys and defaults are not the typed config's:\n{show}"
    );
}

/// The flags of `envelope <command> --help` (all but `--help`).
fn help_flags(command: &str) -> BTreeSet<String> {
    let out = common::envelope_bin()
        .args([command, "--help"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    text.lines()
        .filter_map(|l| l.split_whitespace().find(|w| w.starts_with("--")))
        .map(|w| w.trim_end_matches(',').to_owned())
        .filter(|w| w != "--help" && w != "--version")
        .collect()
}

/// The flags in the usage lines of a command's section of
/// `docs/commands.md`.
fn documented_flags(text: &str, command: &str) -> BTreeSet<String> {
    let heading = format!("## envelope {command}\n");
    let at = text
        .find(&heading)
        .unwrap_or_else(|| panic!("no `{heading}`"));
    let section = &text[at + heading.len()..];
    let section = &section[..section.find("\n## ").unwrap_or(section.len())];
    let usage = section.split("```").nth(1).unwrap_or("");
    usage
        .split(|c: char| c.is_whitespace() || "[]|".contains(c))
        .filter(|w| w.starts_with("--"))
        .map(str::to_owned)
        .collect()
}

#[test]
fn the_commands_page_names_every_flag_of_every_command() {
    let text = page("commands.md");
    for command in [
        "run",
        "check",
        "simulate",
        "boundary",
        "aggregate",
        "gear",
        "slurm",
        "merge",
    ] {
        assert_eq!(
            documented_flags(&text, command),
            help_flags(command),
            "docs/commands.md's usage lines of `envelope {command}` against its --help"
        );
    }
}

/// Every repository path the docs and the module docs name (`src/...rs`,
/// `docs/...md`, `tests/...rs`, `configs/...toml`) exists: a page moved or
/// a module split updates the pages that point at it.
#[test]
fn named_paths_exist() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut texts: Vec<(String, String)> = Vec::new();
    let mut pages = vec![root.join("README.md"), root.join("ARCHITECTURE.md")];
    for dir in ["docs", "docs/physics"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "md") {
                pages.push(p);
            }
        }
    }
    for p in pages {
        texts.push((
            p.display().to_string(),
            std::fs::read_to_string(&p).unwrap(),
        ));
    }
    for p in common::source::rust_files(&root.join("src")) {
        let docs: String = std::fs::read_to_string(&p)
            .unwrap()
            .lines()
            .filter(|l| l.trim_start().starts_with("//!") || l.trim_start().starts_with("///"))
            .collect::<Vec<_>>()
            .join("\n");
        texts.push((p.display().to_string(), docs));
    }
    let mut missing = BTreeSet::new();
    for (from, text) in &texts {
        for word in text.split(|c: char| c.is_whitespace() || "`()[],;:'\"".contains(c)) {
            let word = word.trim_end_matches('.');
            let named = [
                ("src/", ".rs"),
                ("docs/", ".md"),
                ("tests/", ".rs"),
                ("configs/", ".toml"),
            ]
            .iter()
            .any(|(head, tail)| word.starts_with(head) && word.ends_with(tail));
            if named && !word.contains('*') && !root.join(word).exists() {
                missing.insert(format!("{from}: {word}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "named but missing:\n{}",
        missing.iter().cloned().collect::<Vec<_>>().join("\n")
    );
}

/// The bounds table of config.md states the code's limits.
#[test]
fn the_config_page_states_the_bounds() {
    let rows = table(&page("config.md"), "## Bounds", "what");
    let limit = |what: &str| -> String {
        rows.iter()
            .find(|r| r[0].contains(what))
            .unwrap_or_else(|| panic!("no bound row for {what}"))[1]
            .clone()
    };
    let number = |s: String| -> f64 {
        s.split_whitespace()
            .find_map(|w| w.parse::<f64>().ok())
            .unwrap_or_else(|| panic!("no number in {s}"))
    };
    use envelope::config::model::{MAX_RECORDED_ROWS, MAX_SETTLE_HOLD_S, MAX_STEPS};
    assert_eq!(number(limit("settle_hold_s")), MAX_SETTLE_HOLD_S);
    assert_eq!(number(limit("steps of one landing")), MAX_STEPS);
    assert_eq!(number(limit("recorded rows")), MAX_RECORDED_ROWS);
    let cells = envelope::envelope::definition::MAX_CELLS as f64;
    assert_eq!(number(limit("cells of one envelope")), cells);
    let total = envelope::envelope::definition::MAX_TOTAL_CELLS as f64;
    assert_eq!(number(limit("cells of all envelopes")), total);
    let tolerance = envelope::envelope::boundary::plan::MIN_TOLERANCE;
    assert_eq!(number(limit("tolerance")), tolerance);
    let gear = envelope::gear_analysis::settings::MAX_STEPS;
    assert_eq!(number(limit("gear-analysis case")), gear);
    let extends = envelope::config::MAX_EXTENDS as f64;
    assert_eq!(number(limit("files in a chain of")), extends);
    let mib = (envelope::config::MAX_CONFIG_BYTES >> 20) as f64;
    assert_eq!(number(limit("config file's size")), mib);
}
