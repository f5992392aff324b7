//! Monte Carlo campaigns: (model, dispersions, seed) ⇒ cases ⇒ landings in
//! parallel (rayon work-stealing within chunks) ⇒ `runs.parquet` streamed
//! one row group per chunk, plus `manifest.json`.
//!
//! Case `i` is the base config with every dispersed key set to its sampled
//! value; the sample depends only on (seed, `i`) (see [`sampler`]), and rows
//! are collected in index order, so the file is identical for any thread
//! count.

pub use crate::config::dispersion;

pub mod merge;
pub mod reliability;
pub mod replay;
pub mod rows;
pub mod sampler;

pub use merge::{merge, MergeError};

mod runner;

use runner::{count_outcomes, read_parquet, write_json};
pub use runner::{run, shard_range, RunOptions, Summary, RUNS_ROW_GROUP_ROWS};

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use arrow::record_batch::RecordBatch;
use rayon::prelude::*;

use crate::config::case::CaseBuilder;
use crate::config::error::{ConfigError, ConfigResult};
use crate::config::plan::StudyPlan;
use crate::io::folder::{self, Digest, Expected, FolderLock, Phase, Progress};
use crate::io::fs;
use crate::landing::outcome::{FailureStage, LandingResult};
use crate::landing::{simulate_in, Workspace};
use dispersion::Dispersion;
use sampler::Sampler;

/// Campaign settings after validation.
#[derive(Debug, Clone)]
pub struct Spec {
    /// Number of cases.
    pub samples: u64,
    /// Master seed.
    pub seed: u64,
    /// Sampler name.
    pub sampler_name: String,
    /// Dispersed keys, in key order.
    pub dims: Vec<Dispersion>,
    /// Configured value of each dispersed key (for `relative`), if any.
    pub base: Vec<Option<f64>>,
    /// Cases per chunk (one Parquet row group each).
    pub chunk: u64,
}

/// Command-line overrides of `[campaign]`.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--samples`.
    pub samples: Option<u64>,
    /// `--seed`.
    pub seed: Option<u64>,
    /// The command fixes keys on purpose (boundary sweeps): a `--set` on a
    /// dispersed key is allowed, since nothing is sampled.
    pub fixed_sets: bool,
}

/// A validated campaign ready to run.
pub struct Campaign {
    plan: StudyPlan,
    builder: CaseBuilder,
    /// Settings.
    pub spec: Spec,
    sampler: Sampler,
    /// Number of cases (the grid sets its own; a subset simulation's
    /// level 0).
    pub cases: u64,
    /// `method = "subset"`: its validated settings.
    pub subset: Option<reliability::Plan>,
}

/// One landing's row.
#[derive(Debug, Clone)]
pub struct Row {
    /// Case index.
    pub sample_id: u64,
    /// Dispersed input values (after `relative` scaling).
    pub inputs: Vec<f64>,
    /// The landing, or why there is none.
    pub result: Result<LandingResult, CaseError>,
}

impl Row {
    /// Its landing was stopped by the process's interrupt: no row to
    /// write (the case is landed again on `--resume`).
    pub fn interrupted(&self) -> bool {
        matches!(&self.result, Ok(l) if l.interrupted)
    }
}

/// Why a case has no landing (its row is a `numerical_failure` whose
/// `failure_stage` names the kind).
#[derive(Debug, Clone, thiserror::Error)]
pub enum CaseError {
    /// The sampled values do not make a valid model.
    #[error("model: {0}")]
    Model(ConfigError),
    /// The landing panicked (a bug; the campaign goes on).
    #[error("panic: {0}")]
    Panic(String),
}

impl CaseError {
    /// The `failure_stage` of the row.
    pub fn stage(&self) -> FailureStage {
        match self {
            CaseError::Model(_) => FailureStage::Model,
            CaseError::Panic(_) => FailureStage::Panic,
        }
    }
}

impl Campaign {
    /// Check the plan's `[campaign]` against the command line's
    /// overrides, resolve every dispersed key to its number in the typed
    /// config, and try every dispersion at the ends and middle of its range
    /// against the model, before any landing runs.
    pub fn new(plan: StudyPlan, ov: &Overrides) -> ConfigResult<Campaign> {
        let c = plan.campaign();
        let samples = ov.samples.unwrap_or(c.samples);
        if samples > MAX_SAMPLES {
            return Err(ConfigError::new(
                "campaign.samples",
                format!("{samples} landings: at most {MAX_SAMPLES} in one campaign (split a bigger study into campaigns of other seeds)"),
            ));
        }
        let seed = ov.seed.unwrap_or(c.seed);
        // A subset simulation's sampler draws its level 0; `--samples` sets
        // the landings per level.
        let subset_n = ov.samples.unwrap_or(c.subset.samples_per_level);
        let samples = match c.method {
            crate::config::study::CampaignMethod::Subset => subset_n,
            crate::config::study::CampaignMethod::MonteCarlo => samples,
        };
        let dims = plan.dispersions().to_vec();
        let keys = plan.dispersed_keys();
        if !ov.fixed_sets {
            plan.refuse_dispersed_sets()?;
        }
        let builder = plan.case_builder(&keys).map_err(|e| {
            ConfigError::new(
                format!("dispersions.\"{}\"", e.key),
                format!("{}: only numeric model keys can be dispersed", e.message),
            )
        })?;
        let base: Vec<Option<f64>> = keys.iter().map(|k| builder.base(k)).collect();
        for (d, b) in dims.iter().zip(&base) {
            if d.relative && b.is_none() {
                return Err(ConfigError::new(
                    format!("dispersions.\"{}\".relative", d.key),
                    format!(
                        "relative = true needs `{}` set to a number in the config",
                        d.key
                    ),
                ));
            }
        }
        let sampler_name = c.sampler.name().to_owned();
        let subset = match c.method {
            crate::config::study::CampaignMethod::MonteCarlo => None,
            crate::config::study::CampaignMethod::Subset => {
                let mut raw = c.subset.clone();
                raw.samples_per_level = subset_n;
                Some(reliability::plan(&raw, &sampler_name, dims.len())?)
            }
        };
        let (sampler, cases) = Sampler::new(&sampler_name, samples, seed, &dims)?;
        if cases == 0 {
            return Err(ConfigError::new(
                "campaign.samples",
                "a campaign needs at least one sample",
            ));
        }
        let spec = Spec {
            samples: cases,
            seed,
            sampler_name,
            dims,
            base,
            chunk: c.chunk_size,
        };
        let campaign = Campaign {
            plan,
            builder,
            spec,
            sampler,
            cases,
            subset,
        };
        campaign.probe()?;
        Ok(campaign)
    }

    /// Each dispersion alone at its probe values (every other key at its
    /// configured value) must give a valid model.
    fn probe(&self) -> ConfigResult<()> {
        for (j, d) in self.spec.dims.iter().enumerate() {
            for v in d.probe_values() {
                let value = self.scaled(j, v);
                self.builder.model_with(&[(j, value)]).map_err(|e| {
                    ConfigError::new(
                        format!("dispersions.\"{}\"", d.key),
                        format!(
                            "the model rejects the sampled value {value}: `{}`: {}",
                            e.key, e.message
                        ),
                    )
                })?;
            }
        }
        Ok(())
    }

    fn scaled(&self, j: usize, v: f64) -> f64 {
        match (self.spec.dims[j].relative, self.spec.base[j]) {
            (true, Some(b)) => b * v,
            _ => v,
        }
    }

    /// The dispersed values of case `i` (after `relative` scaling).
    pub fn case_inputs(&self, i: u64) -> Vec<f64> {
        let mut raw = vec![0.0; self.spec.dims.len()];
        self.sampler
            .case(i, self.cases, self.spec.seed, &self.spec.dims, &mut raw);
        raw.iter()
            .enumerate()
            .map(|(j, v)| self.scaled(j, *v))
            .collect()
    }

    /// The model of case `i` and its dispersed values.
    pub fn case_model(&self, i: u64) -> (ConfigResult<crate::Model>, Vec<f64>) {
        let inputs = self.case_inputs(i);
        let model = self.builder.model(&inputs).map(|mut m| {
            m.place_features(self.spec.seed, i);
            m
        });
        (model, inputs)
    }

    /// Run case `i`. A model the case cannot build, or a landing that
    /// panics, becomes a `numerical_failure` row; the campaign goes on.
    pub fn run_case(&self, i: u64, ws: &mut Workspace) -> Row {
        let (model, inputs) = self.case_model(i);
        self.land(i, model, inputs, ws)
    }

    /// Run the landing with dispersed values `inputs` (after `relative`
    /// scaling) as row `id`, its rocks and craters placed from (seed, id).
    pub fn run_inputs(&self, id: u64, inputs: Vec<f64>, ws: &mut Workspace) -> Row {
        let model = self.builder.model(&inputs).map(|mut m| {
            m.place_features(self.spec.seed, id);
            m
        });
        self.land(id, model, inputs, ws)
    }

    fn land(
        &self,
        i: u64,
        model: ConfigResult<crate::Model>,
        inputs: Vec<f64>,
        ws: &mut Workspace,
    ) -> Row {
        let result = match model {
            Err(e) => Err(CaseError::Model(e)),
            Ok(model) => {
                catch_unwind(AssertUnwindSafe(|| simulate_in(&model, ws))).map_err(|p| {
                    let msg = p
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| p.downcast_ref::<String>().cloned())
                        .unwrap_or_default();
                    // The workspace may be half-written: start the next case
                    // from a fresh one.
                    *ws = Workspace::default();
                    CaseError::Panic(msg)
                })
            }
        };
        Row {
            sample_id: i,
            inputs,
            result,
        }
    }

    /// The config name.
    pub fn name(&self) -> String {
        self.plan.name()
    }

    /// The study it runs.
    pub fn plan(&self) -> &StudyPlan {
        &self.plan
    }

    /// What the dispersions span: `campaign.box`, or their count.
    pub fn box_description(&self) -> String {
        self.plan.box_description()
    }

    /// Legs and output points of the base model (per-leg and per-point
    /// columns).
    pub fn layout(&self) -> rows::Layout {
        self.builder
            .model_with(&[])
            .map(|m| rows::Layout::of(&m))
            .unwrap_or_default()
    }
}

/// Most landings of one campaign: a billion rows of `runs.parquet` is
/// about a terabyte, and weeks of a cluster.
pub const MAX_SAMPLES: u64 = 1_000_000_000;
