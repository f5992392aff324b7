//! The study plan: a config's study sections (`[campaign]` with
//! `[campaign.subset]`, `[dispersions]`, `[[envelope]]`, `[[boundary]]`,
//! `[requirements]`) read once into their types, the dispersions
//! validated, beside the resolved config text every output stores.
//!
//! Drivers (campaigns, sweeps, post-processing, replays) take a
//! [`StudyPlan`], never the TOML document. What needs the vocabulary of
//! the floors above (a criterion's failure modes, an envelope's columns)
//! is judged on the plan by `envelope::validate`, once, before any
//! landing. The plan keeps the document it came from, privately: the
//! case builder reads its lander, and [`StudyPlan::text`] is the text
//! `manifest.json` and the resume identity have always hashed
//! (`Document::to_toml`), so a folder written before plans resumes with
//! them.

use std::collections::BTreeMap;

use super::case::CaseBuilder;
use super::dispersion::Dispersion;
use super::error::{ConfigError, ConfigResult};
use super::model::Checks;
use super::study::{RawBoundary, RawCampaign, RawEnvelope, RawRequirements};
use super::{Document, RawConfig};
use crate::model::Model;

/// A config's study, typed (see the module doc).
#[derive(Debug, Clone)]
pub struct StudyPlan {
    doc: Document,
    raw: RawConfig,
    dispersions: Vec<Dispersion>,
}

impl StudyPlan {
    /// Read the study sections of `doc`, and validate its lander (the
    /// base model), its part size and its dispersions, in that order.
    pub fn new(doc: &Document) -> ConfigResult<StudyPlan> {
        let raw = doc.raw()?;
        Model::build(&raw, Checks::default())?;
        if raw.campaign.chunk_size == 0 {
            return Err(ConfigError::new(
                "campaign.chunk_size",
                "must be at least 1 landing per part (default 1024)",
            ));
        }
        StudyPlan::typed(doc, raw)
    }

    /// The plan of `doc` typed as `raw`, its dispersions validated (the
    /// lander is not built: a `[[boundary]]`'s `set` may leave its base
    /// invalid where the sweep sets the keys that make it whole).
    fn typed(doc: &Document, raw: RawConfig) -> ConfigResult<StudyPlan> {
        let dispersions = raw
            .dispersions
            .iter()
            .map(|(k, d)| Dispersion::from_raw(k, d))
            .collect::<ConfigResult<Vec<_>>>()?;
        Ok(StudyPlan {
            doc: doc.clone(),
            raw,
            dispersions,
        })
    }

    /// The plan of a config stored resolved in a run's outputs
    /// (`manifest.json`, a Parquet footer); `stem` names it when the text
    /// has no `name`.
    pub fn stored(text: &str, stem: &str) -> crate::Result<StudyPlan> {
        Ok(StudyPlan::new(&Document::parse(text, stem)?)?)
    }

    /// The config's name.
    pub fn name(&self) -> String {
        self.doc.name()
    }

    /// The resolved config as TOML text: what `manifest.json`, every
    /// Parquet footer and the resume identity hold.
    pub fn text(&self) -> String {
        self.doc.to_toml()
    }

    /// `[campaign]`, with `[campaign.subset]`.
    pub fn campaign(&self) -> &RawCampaign {
        &self.raw.campaign
    }

    /// The dispersions, validated, in key order.
    pub fn dispersions(&self) -> &[Dispersion] {
        &self.dispersions
    }

    /// The dispersed keys, in key order.
    pub fn dispersed_keys(&self) -> Vec<String> {
        self.dispersions.iter().map(|d| d.key.clone()).collect()
    }

    /// `[[envelope]]`, when the config has its own.
    pub fn envelopes(&self) -> Option<&[RawEnvelope]> {
        self.raw.envelope.as_deref()
    }

    /// `[[boundary]]`.
    pub fn boundaries(&self) -> &[RawBoundary] {
        &self.raw.boundary
    }

    /// `[requirements]`.
    pub fn requirements(&self) -> &RawRequirements {
        &self.raw.requirements
    }

    /// The typed lander (the derived geometry's legs and slope).
    pub fn lander(&self) -> &RawConfig {
        &self.raw
    }

    /// The configured number at dotted `key`, if it is one.
    pub fn number(&self, key: &str) -> Option<f64> {
        self.raw.number(key)
    }

    /// What the dispersions span, in words: `campaign.box`, or their count.
    pub fn box_description(&self) -> String {
        self.raw.campaign.box_text(self.dispersions.len())
    }

    /// The base model, validated.
    pub fn model(&self) -> ConfigResult<Model> {
        let mut model = Model::build(&self.raw, Checks::default())?;
        model.name = self.name();
        Ok(model)
    }

    /// A builder of this plan's models with `keys` set per case (from the
    /// typed config the plan holds: nothing is parsed again).
    pub fn case_builder(&self, keys: &[String]) -> ConfigResult<CaseBuilder> {
        CaseBuilder::typed(self.raw.clone(), self.name(), keys)
    }

    /// The plan with every `"key.path" = value` of `set` applied (a
    /// `[[boundary]]`'s fixed values; `path` names the table in errors).
    pub fn with_set(&self, set: &BTreeMap<String, toml::Value>, path: &str) -> ConfigResult<Self> {
        let mut doc = self.doc.clone();
        for (k, v) in set {
            super::set_path(&mut doc.table, k, v.clone())
                .map_err(|e| ConfigError::new(format!("{path}.{k}"), e.message))?;
        }
        let raw = doc.raw()?;
        StudyPlan::typed(&doc, raw)
    }

    /// The plan with the dispersions of `keys` removed (an adaptive
    /// design's own inputs, which it sets itself), validated whole.
    pub fn without_dispersions(&self, keys: &[String]) -> ConfigResult<Self> {
        let mut doc = self.doc.clone();
        if let Some(t) = doc
            .table
            .get_mut("dispersions")
            .and_then(|v| v.as_table_mut())
        {
            for k in keys {
                t.remove(k);
            }
        }
        StudyPlan::new(&doc)
    }

    /// A `--set` on a dispersed key (or on a table holding one) would be
    /// overridden by the sampled value in every landing: refuse it, naming
    /// the dispersion. (Replays and sweeps fix dispersed keys on purpose,
    /// through the case builder, and never ask.)
    pub fn refuse_dispersed_sets(&self) -> ConfigResult<()> {
        for set in &self.doc.overridden {
            // A table set whole loses only the numbers it names.
            let hit = self.dispersions.iter().find(|d| {
                d.key == *set
                    || d.key
                        .strip_prefix(set.as_str())
                        .is_some_and(|rest| rest.starts_with('.') && names(&self.doc.table, &d.key))
            });
            if let Some(d) = hit {
                return Err(ConfigError::new(
                    set.clone(),
                    format!(
                        "dispersed by [dispersions.\"{}\"]: every landing of a campaign takes \
                         its sampled value, so this --set would be lost. Change the dispersion \
                         (e.g. --set 'dispersions.\"{}\".max=...'), or use `envelope simulate` \
                         for one landing at this value",
                        d.key, d.key
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Whether the document holds a value at dotted `key` (numeric segments
/// index arrays).
fn names(table: &toml::Table, key: &str) -> bool {
    let mut parts = key.split('.');
    let Some(first) = parts.next() else {
        return false;
    };
    let mut v = table.get(first);
    for part in parts {
        v = match v {
            Some(toml::Value::Table(t)) => t.get(part),
            Some(toml::Value::Array(a)) => part.parse::<usize>().ok().and_then(|i| a.get(i)),
            _ => None,
        };
    }
    v.is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mars() -> Document {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/mars.toml");
        Document::load(std::path::Path::new(path)).unwrap()
    }

    /// The plan's text is the document's resolved text, byte for byte
    /// (the manifest and the resume identity hash it), and a stored plan
    /// reads back to the same text and dispersions.
    #[test]
    fn text_is_the_resolved_document() {
        let doc = mars();
        let plan = StudyPlan::new(&doc).unwrap();
        assert_eq!(plan.text(), doc.to_toml());
        let back = StudyPlan::stored(&plan.text(), "x").unwrap();
        assert_eq!(back.text(), plan.text());
        assert_eq!(back.dispersed_keys(), plan.dispersed_keys());
        assert!(!plan.dispersed_keys().is_empty());
    }

    /// A `--set` on a dispersed key is refused, naming it; one on another
    /// key is not; removing a dispersion removes it from the plan.
    #[test]
    fn dispersed_sets_are_refused() {
        let plan = StudyPlan::new(&mars()).unwrap();
        let key = plan.dispersed_keys()[0].clone();
        let mut doc = mars();
        doc.apply_sets(&[format!("{key}=1.0")]).unwrap();
        let e = StudyPlan::new(&doc)
            .unwrap()
            .refuse_dispersed_sets()
            .unwrap_err();
        assert_eq!(e.key, key, "{e}");
        let mut doc = mars();
        doc.apply_sets(&["campaign.seed=3".into()]).unwrap();
        StudyPlan::new(&doc)
            .unwrap()
            .refuse_dispersed_sets()
            .unwrap();
        let fewer = plan
            .without_dispersions(std::slice::from_ref(&key))
            .unwrap();
        assert!(!fewer.dispersed_keys().contains(&key));
        assert_eq!(fewer.dispersions().len() + 1, plan.dispersions().len());
    }
}
