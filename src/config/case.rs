//! Models built from numbers: a typed config whose numeric keys are
//! resolved once to slots ([`super::slots`]), so that each campaign case or
//! sweep point sets its values on a copy of the typed config and validates
//! it into a model, with no TOML edited or parsed again.

use super::error::{ConfigError, ConfigResult};
use super::model::{Checks, Model};
use super::{Document, RawConfig};

/// A typed config and the numeric keys each case sets.
#[derive(Debug, Clone)]
pub struct CaseBuilder {
    raw: RawConfig,
    name: String,
    keys: Vec<String>,
}

impl CaseBuilder {
    /// Type `doc` once and resolve every key in `keys` to its number; a key
    /// that names no number is refused with its own path.
    pub fn new(doc: &Document, keys: &[String]) -> ConfigResult<CaseBuilder> {
        CaseBuilder::typed(doc.raw()?, doc.name(), keys)
    }

    /// The same from a config already typed as `raw`, named `name`.
    pub fn typed(raw: RawConfig, name: String, keys: &[String]) -> ConfigResult<CaseBuilder> {
        let mut probe = raw.clone();
        for k in keys {
            probe
                .slot_mut(k)
                .map_err(|e| ConfigError::new(k.clone(), e.to_string()))?;
        }
        Ok(CaseBuilder {
            raw,
            name,
            keys: keys.to_vec(),
        })
    }

    /// The value the config gives key `k` (for relative dispersions).
    pub fn base(&self, k: &str) -> Option<f64> {
        self.raw.number(k)
    }

    /// The model with `values[j]` at `keys[j]`.
    pub fn model(&self, values: &[f64]) -> ConfigResult<Model> {
        let pairs: Vec<(usize, f64)> = values.iter().copied().enumerate().collect();
        self.model_with(&pairs)
    }

    /// The model with value `v` at `keys[j]` for each `(j, v)`, every other
    /// key as configured.
    pub fn model_with(&self, set: &[(usize, f64)]) -> ConfigResult<Model> {
        let mut raw = self.raw.clone();
        for &(j, v) in set {
            let k = &self.keys[j];
            // Resolved in `new`: this cannot fail.
            *raw.slot_mut(k)
                .map_err(|e| ConfigError::new(k.clone(), e.to_string()))? = v;
        }
        let mut model = Model::build(&raw, Checks::default())?;
        model.name.clone_from(&self.name);
        Ok(model)
    }
}
