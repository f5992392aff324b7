//! The config file as typed (level one): serde mirrors of the TOML with
//! `deny_unknown_fields`, `--set` overrides on the parsed document, and the
//! per-leg override merge. Nothing here judges physical sense; `model`
//! turns a [`RawConfig`] into a validated [`crate::config::model::Model`].
//!
//! Units are in every key name; angles are degrees at this boundary.

use std::path::Path;

pub mod case;
pub mod check;
pub mod dispersion;
pub mod error;
pub mod flexible;
pub mod gear;
pub mod model;
pub mod plan;
pub mod raw;
pub mod raw_gear;
pub mod raw_ground;
pub mod slots;
pub mod soil;
pub mod study;
pub mod terrain;
pub mod validate;

pub use raw::*;

use crate::model::Model;
use error::{ConfigError, ConfigResult};

/// A parsed config document plus the name it goes by.
#[derive(Debug, Clone)]
pub struct Document {
    /// The TOML table, overrides applied.
    pub table: toml::Table,
    /// Config name: `name` key, else the file stem.
    pub stem: String,
    /// Key paths set from the command line (`--set`), in order.
    pub overridden: Vec<String>,
}

impl Document {
    /// Read and parse a TOML file, with the file it `extends` (if any)
    /// merged under it.
    pub fn load(path: &Path) -> crate::Result<Document> {
        let table = load_extended(path, &mut Vec::new())?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "config".into());
        Ok(Document {
            table,
            stem,
            overridden: Vec::new(),
        })
    }

    /// Parse from a string (tests, and configs stored resolved in a run's
    /// outputs). `extends` needs a file to be relative to: use [`load`].
    ///
    /// [`load`]: Document::load
    pub fn parse(text: &str, stem: &str) -> crate::Result<Document> {
        let table: toml::Table = text.parse()?;
        if table.contains_key("extends") {
            crate::bail!(
                ConfigFile,
                "extends: a config read from text cannot extend a file; load it from its file"
            );
        }
        Ok(Document {
            table,
            stem: stem.into(),
            overridden: Vec::new(),
        })
    }

    /// Apply `key.path=value` overrides.
    pub fn apply_sets(&mut self, sets: &[String]) -> ConfigResult<()> {
        for s in sets {
            let (key, value) = s
                .split_once('=')
                .ok_or_else(|| ConfigError::new(s.clone(), "expected --set key.path=value"))?;
            set_path(&mut self.table, key.trim(), parse_value(value.trim()))?;
            self.overridden.push(key.trim().to_owned());
        }
        Ok(())
    }

    /// The typed view of the document.
    pub fn raw(&self) -> ConfigResult<RawConfig> {
        if !self.is_lander() {
            return Err(ConfigError::new(
                "body",
                "this config is a gear analysis only (`[gear]` and `[gear_analysis]`, no \
                 `[body]`): run `envelope gear` on it; landings need a whole \
                 lander (for example configs/apollo-lm.toml)",
            ));
        }
        refuse_non_finite(&toml::Value::Table(self.table.clone()), "")?;
        from_value(toml::Value::Table(self.table.clone()), "")
    }

    /// Whether it describes a whole lander (a gear-analysis file holds
    /// only `[gear]` and `[gear_analysis]`).
    pub fn is_lander(&self) -> bool {
        self.table.contains_key("body") || !self.table.contains_key("gear_analysis")
    }

    /// The config's name.
    pub fn name(&self) -> String {
        self.table
            .get("name")
            .and_then(|v| v.as_str())
            .map(str::to_owned)
            .unwrap_or_else(|| self.stem.clone())
    }

    /// The resolved document as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.table).unwrap_or_default()
    }
}

/// Read `path` and, when it names a base file with a top-level
/// `extends = "base.toml"` (relative to its own folder), merge it over
/// that base: tables merge key by key, any other value (a number, a
/// string, an array, an array of tables such as `[[envelope]]`) replaces
/// the base's whole. A base may extend another; `chain` holds the files
/// being read, to refuse a cycle. `--set` overrides apply after the merge.
fn load_extended(path: &Path, chain: &mut Vec<std::path::PathBuf>) -> crate::Result<toml::Table> {
    if chain.len() >= MAX_EXTENDS {
        crate::bail!(
            ConfigFile,
            "{}: {TOO_DEEP} {MAX_EXTENDS} files: a config extends a base that extends \
             another, at most {MAX_EXTENDS} in a row",
            path.display()
        );
    }
    let text = read_capped(path)?;
    let mut table: toml::Table = text
        .parse()
        .map_err(|e| crate::err!(ConfigFile, "{} is not valid TOML: {e}", path.display()))?;
    let Some(base) = table.remove("extends") else {
        return Ok(table);
    };
    let at = |m: String| crate::err!(ConfigFile, "{}: extends: {m}", path.display());
    let name = base
        .as_str()
        .ok_or_else(|| at("expected a file name, e.g. extends = \"viking.toml\"".into()))?;
    let base_path = path.parent().unwrap_or(Path::new(".")).join(name);
    let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    chain.push(canonical);
    let base_canonical = std::fs::canonicalize(&base_path).unwrap_or_else(|_| base_path.clone());
    if chain.contains(&base_canonical) {
        return Err(at(format!(
            "{} is already being read (a cycle of extends): remove one of them",
            base_path.display()
        )));
    }
    let mut merged = load_extended(&base_path, chain).map_err(|e| {
        // The depth refusal is said once, by the file past the limit.
        if e.to_string().contains(TOO_DEEP) {
            return e;
        }
        at(format!(
            "cannot read the base file {}: {e}",
            base_path.display()
        ))
    })?;
    chain.pop();
    merge_into(&mut merged, table, "");
    Ok(merged)
}

/// Most files in a chain of `extends` (a config, its base, the base's
/// base...): 14,000 overflowed the stack.
pub const MAX_EXTENDS: usize = 64;

/// The words of the depth refusal (passed up the chain unwrapped).
const TOO_DEEP: &str = "a chain of extends longer than";

/// Largest config file read, bytes: the shipped ones are under 20 kB.
pub const MAX_CONFIG_BYTES: u64 = 4 << 20;

/// A config file's text, read only from a regular file and only up to
/// [`MAX_CONFIG_BYTES`] (an endless device read 9 GB in 5 s).
fn read_capped(path: &Path) -> crate::Result<String> {
    use std::io::Read as _;
    let cannot = |e: &dyn std::fmt::Display| {
        crate::err!(ConfigFile, "cannot read config {}: {e}", path.display())
    };
    let meta = std::fs::metadata(path).map_err(|e| cannot(&e))?;
    if !meta.is_file() {
        return Err(cannot(
            &"not a regular file (a folder, a device or a pipe): give a .toml file",
        ));
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .map_err(|e| cannot(&e))?
        .take(MAX_CONFIG_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| cannot(&e))?;
    if text.len() as u64 > MAX_CONFIG_BYTES {
        return Err(cannot(&format!(
            "larger than {} MiB: a config is a page of TOML",
            MAX_CONFIG_BYTES >> 20
        )));
    }
    Ok(text)
}

/// Merge `over` into `base`: tables key by key, other values whole. A
/// dispersion (`[dispersions."key"]`) is one distribution and replaces the
/// base's whole: a uniform over a normal keeps no stray `mean`.
fn merge_into(base: &mut toml::Table, over: toml::Table, path: &str) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) if path != "dispersions" => {
                merge_into(b, o, &k)
            }
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Refuse a `nan` or `inf` anywhere in the config, naming its key path
/// (array elements by index): no key of a lander, a study or a gear
/// analysis takes a non-finite number, and one inside a vector would
/// otherwise surface as a misleading error far from its cause, or none.
fn refuse_non_finite(v: &toml::Value, path: &str) -> ConfigResult<()> {
    let at = |k: &str| {
        if path.is_empty() {
            k.to_owned()
        } else {
            format!("{path}.{k}")
        }
    };
    match v {
        toml::Value::Float(x) if !x.is_finite() => Err(ConfigError::new(
            path,
            format!("{x} is not a finite number"),
        )),
        toml::Value::Table(t) => t.iter().try_for_each(|(k, v)| refuse_non_finite(v, &at(k))),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, v)| refuse_non_finite(v, &at(&i.to_string()))),
        _ => Ok(()),
    }
}

/// Read a `--set` value as a TOML value; a bare word that is not one is a
/// string.
pub fn parse_value(text: &str) -> toml::Value {
    let wrapped = format!("v = {text}");
    match wrapped.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(text.into())),
        Err(_) => toml::Value::String(text.into()),
    }
}

/// Set `value` at dotted `key` (numeric segments index arrays). Missing
/// tables are created, so an unknown key surfaces as an unknown field when
/// the document is typed.
pub fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) -> ConfigResult<()> {
    // `dispersions.<key path>` names one dispersion whose own name is a
    // dotted key path: keep it whole.
    // (`dispersions."key.path".field` sets one field of it.)
    if let Some(rest) = key.strip_prefix("dispersions.") {
        let (name, field) = match rest.strip_prefix('"').and_then(|r| r.split_once('"')) {
            Some((name, tail)) => (name, tail.strip_prefix('.').filter(|f| !f.is_empty())),
            None => (rest, None),
        };
        let d = table
            .entry("dispersions")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let t = d
            .as_table_mut()
            .ok_or_else(|| ConfigError::new("dispersions", "is not a table"))?;
        match field {
            None => {
                t.insert(name.to_owned(), value);
            }
            Some(f) => {
                let entry = t
                    .get_mut(name)
                    .and_then(|v| v.as_table_mut())
                    .ok_or_else(|| ConfigError::new(key, format!("no dispersion \"{name}\"")))?;
                entry.insert(f.to_owned(), value);
            }
        }
        return Ok(());
    }
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(ConfigError::new(key, "empty segment in key path"));
    }
    set_in_table(table, &parts, value).map_err(|m| ConfigError::new(key, m))
}

/// Set `value` at `parts` below a table: missing tables are created, array
/// elements (of tables or of arrays) are addressed by index.
fn set_in_table(table: &mut toml::Table, parts: &[&str], value: toml::Value) -> Result<(), String> {
    let (head, rest) = parts.split_first().ok_or("empty key path")?;
    if rest.is_empty() {
        table.insert((*head).to_owned(), value);
        return Ok(());
    }
    let entry = table.entry((*head).to_owned()).or_insert_with(|| {
        if rest[0].parse::<usize>().is_ok() {
            toml::Value::Array(Vec::new())
        } else {
            toml::Value::Table(toml::Table::new())
        }
    });
    set_in_value(entry, head, rest, value)
}

fn set_in_value(
    cur: &mut toml::Value,
    name: &str,
    parts: &[&str],
    value: toml::Value,
) -> Result<(), String> {
    match cur {
        toml::Value::Table(t) => set_in_table(t, parts, value),
        toml::Value::Array(a) => {
            let (head, rest) = parts.split_first().ok_or("empty key path")?;
            let idx: usize = head
                .parse()
                .map_err(|_| format!("`{name}` is an array: index it by number"))?;
            let len = a.len();
            let elem = a
                .get_mut(idx)
                .ok_or_else(|| format!("index {idx} out of range (length {len})"))?;
            if rest.is_empty() {
                *elem = value;
                Ok(())
            } else {
                set_in_value(elem, head, rest, value)
            }
        }
        _ => Err(format!("`{name}` is not a table")),
    }
}

/// Deserialize with the failing key path in the error.
pub fn from_value<T: serde::de::DeserializeOwned + serde::Serialize>(
    value: toml::Value,
    prefix: &str,
) -> ConfigResult<T> {
    let typed: T = serde_path_to_error::deserialize(value.clone()).map_err(|e| {
        // `a[0].b` as the `--set` path `a.0.b`.
        let path = e.path().to_string().replace('[', ".").replace(']', "");
        let key = match (prefix.is_empty(), path == ".") {
            (true, _) => path,
            (false, true) => prefix.to_owned(),
            (false, false) => format!("{prefix}.{path}"),
        };
        // Keep the first line: the path is already in the key.
        let message = e.into_inner().to_string();
        ConfigError::new(
            key,
            message.lines().next().unwrap_or("invalid value").trim(),
        )
    })?;
    // serde reads a struct from an array by position (`campaign = [300,
    // 1]` as samples and seed, the rest silently default): a table given
    // as an array is refused where its typed value is a table.
    if let Ok(shape) = toml::Value::try_from(&typed) {
        refuse_array_for_table(&value, &shape, prefix)?;
    }
    Ok(typed)
}

/// The first place where `given` holds an array and the typed value a
/// table (a section or an inline table written as a list), as a key path.
fn refuse_array_for_table(
    given: &toml::Value,
    typed: &toml::Value,
    path: &str,
) -> ConfigResult<()> {
    let at = |k: &str| {
        if path.is_empty() {
            k.to_owned()
        } else {
            format!("{path}.{k}")
        }
    };
    match (given, typed) {
        (toml::Value::Array(_), toml::Value::Table(_)) => Err(ConfigError::new(
            path,
            "expected a table of named keys (`[section]` or `{ key = value }`), found an array: \
             its values would be read by position",
        )),
        (toml::Value::Table(g), toml::Value::Table(t)) => g.iter().try_for_each(|(k, v)| {
            t.get(k)
                .map_or(Ok(()), |tv| refuse_array_for_table(v, tv, &at(k)))
        }),
        (toml::Value::Array(g), toml::Value::Array(t)) => g
            .iter()
            .zip(t)
            .enumerate()
            .try_for_each(|(i, (v, tv))| refuse_array_for_table(v, tv, &at(&i.to_string()))),
        _ => Ok(()),
    }
}

/// Load a config file, apply `--set` overrides and build the model.
pub fn load_model(path: &Path, sets: &[String]) -> crate::Result<(Document, Model)> {
    let mut doc = Document::load(path)?;
    doc.apply_sets(sets)?;
    let model = build_model(&doc)?;
    Ok((doc, model))
}

/// Build the model from a parsed document: the explicit terrain features
/// only (a campaign's case, and its replay, add the rocks sampled for it:
/// [`Model::place_features`]).
pub fn build_model(doc: &Document) -> std::result::Result<Model, ConfigError> {
    build_model_with(doc, model::Checks::default())
}

/// Build the model with a chosen set of input checks (tests of the
/// integrator switch some off; every command uses [`build_model`]).
pub fn build_model_with(
    doc: &Document,
    checks: model::Checks,
) -> std::result::Result<Model, ConfigError> {
    let raw = doc.raw()?;
    let mut model = Model::build(&raw, checks)?;
    model.name = doc.name();
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `extends` merges the base under the file: tables key by key, other
    /// values (arrays of tables too) whole; chains of bases work, a cycle
    /// and a missing base are refused naming the file.
    #[test]
    fn extends_merges_the_base_under_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, text: &str| std::fs::write(dir.path().join(name), text).unwrap();
        write(
            "base.toml",
            "name = \"base\"\n[body]\nmass_kg = 1.0\ncg_m = [0, 0, 1]\n\
             [[envelope]]\nname = \"a\"\n[[envelope]]\nname = \"b\"\n\
             [dispersions.\"a.b\"]\ndistribution = \"normal\"\nmean = 0\nstd = 1\n\
             [dispersions.\"c.d\"]\ndistribution = \"normal\"\nmean = 0\nstd = 1\n",
        );
        write(
            "mid.toml",
            "extends = \"base.toml\"\n[body]\nmass_kg = 2.0\n[campaign]\nsamples = 5\n\
             [dispersions.\"a.b\"]\ndistribution = \"uniform\"\nmin = 0\nmax = 1\n",
        );
        write(
            "top.toml",
            "extends = \"mid.toml\"\nname = \"top\"\n[[envelope]]\nname = \"c\"\n",
        );
        let doc = Document::load(&dir.path().join("top.toml")).unwrap();
        let t = &doc.table;
        assert_eq!(doc.name(), "top");
        assert!(!t.contains_key("extends"));
        assert_eq!(t["body"]["mass_kg"].as_float(), Some(2.0));
        assert_eq!(t["body"]["cg_m"].as_array().map(|a| a.len()), Some(3));
        assert_eq!(t["campaign"]["samples"].as_integer(), Some(5));
        let envelopes = t["envelope"].as_array().unwrap();
        assert_eq!(envelopes.len(), 1, "an array of tables replaces the base's");
        let d = t["dispersions"].as_table().unwrap();
        assert_eq!(d.len(), 2, "dispersions merge key by key");
        assert!(
            !d["a.b"].as_table().unwrap().contains_key("mean"),
            "a dispersion replaces the base's whole"
        );
        write("a.toml", "extends = \"b.toml\"\n");
        write("b.toml", "extends = \"a.toml\"\n");
        let cycle = Document::load(&dir.path().join("a.toml"))
            .unwrap_err()
            .to_string();
        assert!(cycle.contains("cycle"), "{cycle}");
        write("lost.toml", "extends = \"nowhere.toml\"\n");
        let lost = Document::load(&dir.path().join("lost.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            lost.contains("extends") && lost.contains("nowhere.toml"),
            "{lost}"
        );
        write("bad.toml", "extends = 3\n");
        let bad = Document::load(&dir.path().join("bad.toml"))
            .unwrap_err()
            .to_string();
        assert!(bad.contains("expected a file name"), "{bad}");
    }

    #[test]
    fn set_values_read_as_toml_or_bare_strings() {
        assert_eq!(parse_value("2.5"), toml::Value::Float(2.5));
        assert_eq!(parse_value("3"), toml::Value::Integer(3));
        assert_eq!(parse_value("rigid"), toml::Value::String("rigid".into()));
        assert_eq!(parse_value("\"a b\""), toml::Value::String("a b".into()));
    }

    #[test]
    fn set_path_creates_and_indexes() {
        let mut t: toml::Table = "a = [ { b = 1 } ]\n[c]\nd = 2".parse().unwrap();
        set_path(&mut t, "c.d", toml::Value::Integer(5)).unwrap();
        set_path(&mut t, "a.0.b", toml::Value::Integer(7)).unwrap();
        set_path(&mut t, "e.f", toml::Value::Integer(1)).unwrap();
        assert_eq!(t["c"]["d"].as_integer(), Some(5));
        assert_eq!(t["a"][0]["b"].as_integer(), Some(7));
        assert_eq!(t["e"]["f"].as_integer(), Some(1));
        let mut n: toml::Table = "p = [[1.0, 2.0], [3.0, 4.0]]".parse().unwrap();
        set_path(&mut n, "p.1.0", toml::Value::Float(9.0)).unwrap();
        assert_eq!(n["p"][1][0].as_float(), Some(9.0));
        assert!(set_path(&mut t, "a.3.b", toml::Value::Integer(1)).is_err());
    }
}
