//! `envelope`: landing dynamics of legged landers and their stability
//! envelopes.
//!
//! Pipeline: config (TOML, [`config`]) ⇒ validated model ([`model`]) ⇒ one
//! landing ([`landing`]) built from the laws in [`strut`], [`soil`],
//! [`gear`], [`body`] and [`stability`] ⇒ results ([`outcome`]) and time
//! histories ([`timeseries`]) ⇒ Parquet and plots. Campaigns ([`campaign`])
//! and envelopes ([`envelope`]) build on single landings; the static
//! Large-Displacement Gear Analysis ([`gear_analysis`]) sizes one gear.
#![warn(missing_docs)]

pub mod body;
pub mod campaign;
pub mod check;
pub mod config;
pub mod envelope;
pub mod error;
pub mod filter;
pub mod flexible;
pub mod gear;
pub mod gear_analysis;
pub mod landing;
pub mod model;
pub mod outcome;
pub mod parquet_io;
pub mod plot;
pub mod slurm;
pub mod soil;
pub mod stability;
pub mod step_limit;
pub mod strut;
pub mod timeseries;

use std::path::Path;

pub use error::ConfigError;
pub use model::Model;

/// Load a config file, apply `--set` overrides and build the model.
pub fn load_model(path: &Path, sets: &[String]) -> anyhow::Result<(config::Document, Model)> {
    let mut doc = config::Document::load(path)?;
    doc.apply_sets(sets)?;
    let model = build_model(&doc)?;
    Ok((doc, model))
}

/// Build the model from a parsed document.
pub fn build_model(doc: &config::Document) -> Result<Model, ConfigError> {
    build_model_with(doc, model::Checks::default())
}

/// Build the model with a chosen set of input checks (tests of the
/// integrator switch some off; every command uses [`build_model`]).
pub fn build_model_with(
    doc: &config::Document,
    checks: model::Checks,
) -> Result<Model, ConfigError> {
    let raw = doc.raw()?;
    let mut model = Model::build(&raw, checks)?;
    model.name = doc.name();
    Ok(model)
}
