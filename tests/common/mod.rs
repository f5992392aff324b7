//! Helpers shared by the integration tests: configs with overrides.
#![allow(dead_code)]

use std::path::PathBuf;

use envelope::config::Document;
use envelope::Model;

/// Path of a shipped config.
pub fn config_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("configs")
        .join(format!("{name}.toml"))
}

/// A shipped config with `--set` style overrides.
pub fn model(name: &str, sets: &[&str]) -> Model {
    let mut doc = Document::load(&config_path(name)).expect("config loads");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    doc.apply_sets(&sets).expect("overrides apply");
    envelope::build_model(&doc).unwrap_or_else(|e| panic!("model builds: {e}"))
}
