//! `envelope`: landing dynamics of legged landers and their stability
//! envelopes.
//!
//! Pipeline: config (TOML, [`config`]) ⇒ validated model ([`model`]) ⇒
//! one landing ([`landing`]) built from the laws in [`physics`] ⇒ results
//! ([`landing::outcome`]) and time histories ⇒ Parquet and plots ([`io`]).
//! Campaigns ([`campaign`]) and envelopes ([`envelope`]) build on single
//! landings, with the estimators of [`stats`], and run past one machine
//! with [`cluster`]; the static Large-Displacement Gear Analysis
//! ([`gear_analysis`]) sizes one gear.
//!
//! Floors, each importing only from those below it (held by
//! `tests/floors.rs` against the table of `ARCHITECTURE.md`): `stats` ⇒
//! `physics` ⇒ `model` ⇒ `landing`, `config` ⇒ `io` ⇒ `campaign`,
//! `gear_analysis` ⇒ `envelope` ⇒ `cluster` ⇒ the binary's `cli` (rooms
//! on one floor do not reach each other).
#![warn(missing_docs)]

pub mod campaign;
pub mod cluster;
pub mod config;
pub mod envelope;
pub mod error;
pub mod gear_analysis;
pub mod io;
pub mod landing;
pub mod model;
pub mod physics;
pub mod stats;

pub use config::error::ConfigError;
pub use config::{build_model, build_model_with, load_model};
pub use error::{Error, Result};
pub use model::Model;
