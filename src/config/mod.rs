//! The config file as typed (level one): serde mirrors of the TOML with
//! `deny_unknown_fields`, `--set` overrides on the parsed document, and the
//! per-leg override merge. Nothing here judges physical sense; `model`
//! turns a [`RawConfig`] into a validated [`crate::config::model::Model`].
//!
//! Units are in every key name; angles are degrees at this boundary.

use std::path::Path;

pub mod case;
pub mod check;
pub mod error;
pub mod flexible;
pub mod model;
pub mod raw;
pub mod slots;

pub use raw::*;

use error::{ConfigError, ConfigResult};

/// A parsed config document plus the name it goes by.
#[derive(Debug, Clone)]
pub struct Document {
    /// The TOML table, overrides applied.
    pub table: toml::Table,
    /// Config name: `name` key, else the file stem.
    pub stem: String,
}

impl Document {
    /// Read and parse a TOML file.
    pub fn load(path: &Path) -> anyhow::Result<Document> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("cannot read config {}: {e}", path.display()))?;
        let table: toml::Table = text
            .parse()
            .map_err(|e| anyhow::anyhow!("{} is not valid TOML: {e}", path.display()))?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "config".into());
        Ok(Document { table, stem })
    }

    /// Parse from a string (tests).
    pub fn parse(text: &str, stem: &str) -> anyhow::Result<Document> {
        let table: toml::Table = text.parse()?;
        Ok(Document {
            table,
            stem: stem.into(),
        })
    }

    /// Apply `key.path=value` overrides.
    pub fn apply_sets(&mut self, sets: &[String]) -> ConfigResult<()> {
        for s in sets {
            let (key, value) = s
                .split_once('=')
                .ok_or_else(|| ConfigError::new(s.clone(), "expected --set key.path=value"))?;
            set_path(&mut self.table, key.trim(), parse_value(value.trim()))?;
        }
        Ok(())
    }

    /// The typed view of the document.
    pub fn raw(&self) -> ConfigResult<RawConfig> {
        from_value(toml::Value::Table(self.table.clone()), "")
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
    if let Some(rest) = key.strip_prefix("dispersions.") {
        let rest = rest.trim_matches('"');
        let d = table
            .entry("dispersions")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let t = d
            .as_table_mut()
            .ok_or_else(|| ConfigError::new("dispersions", "is not a table"))?;
        t.insert(rest.to_owned(), value);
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

/// Read the value at a dotted key path, if present.
pub fn get_path<'a>(table: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let mut parts = key.split('.');
    let mut cur = table.get(parts.next()?)?;
    for part in parts {
        cur = match cur {
            toml::Value::Table(t) => t.get(part)?,
            toml::Value::Array(a) => a.get(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// Deserialize with the failing key path in the error.
pub fn from_value<T: serde::de::DeserializeOwned>(
    value: toml::Value,
    prefix: &str,
) -> ConfigResult<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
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
    })
}

/// The `[[key]]` tables of `table` with their key paths (`key.0`, ...);
/// `None` when there are none.
pub fn table_array<'a>(
    table: &'a toml::Table,
    key: &str,
) -> ConfigResult<Option<Vec<(String, &'a toml::Table)>>> {
    let Some(list) = table.get(key) else {
        return Ok(None);
    };
    let list = list
        .as_array()
        .ok_or_else(|| ConfigError::new(key, format!("expected [[{key}]] tables")))?;
    list.iter()
        .enumerate()
        .map(|(i, v)| {
            let path = format!("{key}.{i}");
            match v.as_table() {
                Some(t) => Ok((path, t)),
                None => Err(ConfigError::new(path, "expected a table")),
            }
        })
        .collect::<ConfigResult<Vec<_>>>()
        .map(Some)
}

/// Refuse a key of the hand-read table `t` (at `path`) that is not in
/// `known`, naming it and listing the expected ones.
pub fn check_keys(t: &toml::Table, path: &str, known: &[&str]) -> ConfigResult<()> {
    match t.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => Err(ConfigError::new(
            format!("{path}.{k}"),
            format!("unknown field; expected one of {}", known.join(", ")),
        )),
        None => Ok(()),
    }
}

/// Deep-merge `over` into `base` (tables merge, everything else replaces).
pub fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(get_path(&t, "c.d").unwrap().as_integer(), Some(5));
        assert_eq!(get_path(&t, "a.0.b").unwrap().as_integer(), Some(7));
        assert_eq!(get_path(&t, "e.f").unwrap().as_integer(), Some(1));
        assert!(set_path(&mut t, "a.3.b", toml::Value::Integer(1)).is_err());
    }
}
