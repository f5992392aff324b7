//! Monte Carlo campaigns: (model, dispersions, seed) ⇒ cases ⇒ landings in
//! parallel (rayon work-stealing within chunks) ⇒ `runs.parquet` streamed
//! one row group per chunk, plus `manifest.json`.
//!
//! Case `i` is the base config with every dispersed key set to its sampled
//! value; the sample depends only on (seed, `i`) (see [`sampler`]), and rows
//! are collected in index order, so the file is identical for any thread
//! count.

pub mod dispersion;
pub mod rows;
pub mod sampler;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;

use crate::config::{self, Document};
use crate::error::{ConfigError, ConfigResult};
use crate::landing::simulate;
use crate::outcome::LandingResult;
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
}

fn int(t: &toml::Table, key: &str, default: u64) -> ConfigResult<u64> {
    match t.get(key) {
        None => Ok(default),
        Some(v) => v
            .as_integer()
            .filter(|i| *i >= 0)
            .map(|i| i as u64)
            .ok_or_else(|| {
                ConfigError::new(format!("campaign.{key}"), "expected a non-negative integer")
            }),
    }
}

/// A validated campaign ready to run.
pub struct Campaign {
    doc: Document,
    /// Settings.
    pub spec: Spec,
    sampler: Sampler,
    /// Number of cases (the grid sets its own).
    pub cases: u64,
}

/// One landing's row.
#[derive(Debug, Clone)]
pub struct Row {
    /// Case index.
    pub sample_id: u64,
    /// Dispersed input values (after `relative` scaling).
    pub inputs: Vec<f64>,
    /// The landing, or why there is none.
    pub result: Result<LandingResult, String>,
}

impl Campaign {
    /// Validate `[campaign]` and `[dispersions]`, and try every dispersion
    /// at the ends and middle of its range against the model, before any
    /// landing runs.
    pub fn new(doc: Document, ov: &Overrides) -> ConfigResult<Campaign> {
        crate::build_model(&doc)?;
        let empty = toml::Table::new();
        let c = match doc.table.get("campaign") {
            Some(toml::Value::Table(t)) => t,
            Some(_) => return Err(ConfigError::new("campaign", "expected a table")),
            None => &empty,
        };
        const KNOWN: [&str; 4] = ["samples", "seed", "sampler", "chunk_size"];
        if let Some(k) = c.keys().find(|k| !KNOWN.contains(&k.as_str())) {
            return Err(ConfigError::new(
                format!("campaign.{k}"),
                format!("unknown field; expected one of {}", KNOWN.join(", ")),
            ));
        }
        let samples = ov.samples.map_or_else(|| int(c, "samples", 1000), Ok)?;
        let seed = ov.seed.map_or_else(|| int(c, "seed", 0), Ok)?;
        let chunk = int(c, "chunk_size", 1024)?.max(1);
        let sampler_name = match c.get("sampler") {
            None => "random".to_owned(),
            Some(v) => v
                .as_str()
                .map(str::to_owned)
                .ok_or_else(|| ConfigError::new("campaign.sampler", "expected a string"))?,
        };
        let mut dims = Vec::new();
        if let Some(d) = doc.table.get("dispersions") {
            let t = d.as_table().ok_or_else(|| {
                ConfigError::new(
                    "dispersions",
                    "expected a table of key = { distribution = ... }",
                )
            })?;
            for (k, v) in t {
                dims.push(Dispersion::parse(k, v)?);
            }
        }
        let base: Vec<Option<f64>> = dims
            .iter()
            .map(|d| {
                config::get_path(&doc.table, &d.key)
                    .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
            })
            .collect();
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
            chunk,
        };
        let campaign = Campaign {
            doc,
            spec,
            sampler,
            cases,
        };
        campaign.probe()?;
        Ok(campaign)
    }

    /// Each dispersion alone at its probe values must give a valid model.
    fn probe(&self) -> ConfigResult<()> {
        for (j, d) in self.spec.dims.iter().enumerate() {
            for v in d.probe_values() {
                let value = self.scaled(j, v);
                let mut doc = self.doc.clone();
                config::set_path(&mut doc.table, &d.key, toml::Value::Float(value)).map_err(
                    |e| ConfigError::new(format!("dispersions.\"{}\"", d.key), e.message),
                )?;
                crate::build_model(&doc).map_err(|e| {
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

    /// The document with the dispersed values of case `i` applied.
    pub fn case_document(&self, i: u64) -> (Document, Vec<f64>) {
        let mut raw = vec![0.0; self.spec.dims.len()];
        self.sampler
            .case(i, self.cases, self.spec.seed, &self.spec.dims, &mut raw);
        let inputs: Vec<f64> = raw
            .iter()
            .enumerate()
            .map(|(j, v)| self.scaled(j, *v))
            .collect();
        let mut doc = self.doc.clone();
        for (d, v) in self.spec.dims.iter().zip(&inputs) {
            // The key path was checked by the probe; a failure here only
            // makes the case a failed row.
            let _ = config::set_path(&mut doc.table, &d.key, toml::Value::Float(*v));
        }
        (doc, inputs)
    }

    /// Run case `i`. A model the case cannot build, or a landing that
    /// panics, becomes a `numerical_failure` row; the campaign goes on.
    pub fn run_case(&self, i: u64) -> Row {
        let (doc, inputs) = self.case_document(i);
        let result = match crate::build_model(&doc) {
            Err(e) => Err(format!("model: {e}")),
            Ok(model) => catch_unwind(AssertUnwindSafe(|| simulate(&model, None))).map_err(|p| {
                let msg = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                format!("panic: {msg}")
            }),
        };
        Row {
            sample_id: i,
            inputs,
            result,
        }
    }

    /// The config name.
    pub fn name(&self) -> String {
        self.doc.name()
    }

    /// Number of legs of the base model (per-leg columns).
    pub fn legs(&self) -> usize {
        crate::build_model(&self.doc)
            .map(|m| m.lander.legs.len())
            .unwrap_or(0)
    }
}

/// Options of one run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Hide the progress bar.
    pub quiet: bool,
}

/// What a run reports.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    /// Cases run.
    pub landings: u64,
    /// Outcome name ⇒ count.
    pub counts: std::collections::BTreeMap<String, u64>,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Landings per second (all threads).
    pub landings_per_s: f64,
    /// Threads used.
    pub threads: usize,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Run the whole campaign into `opts.out`.
pub fn run(campaign: &Campaign, opts: &RunOptions) -> anyhow::Result<Summary> {
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", opts.out.display()))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()?;
    let threads = pool.current_num_threads();
    let legs = campaign.legs();
    let schema = rows::schema(&campaign.spec.dims, legs);
    let runs = opts.out.join("runs.parquet");
    let meta = vec![
        (
            "envelope.version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("envelope.config".to_string(), campaign.doc.to_toml()),
        ("envelope.seed".to_string(), campaign.spec.seed.to_string()),
        (
            "envelope.sampler".to_string(),
            campaign.spec.sampler_name.clone(),
        ),
        ("envelope.samples".to_string(), campaign.cases.to_string()),
    ];
    let mut writer = crate::parquet_io::Writer::create(
        &runs,
        schema.clone(),
        &meta,
        &["outcome", "failure_stage"],
    )?;
    let bar = if opts.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(campaign.cases);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} landings  {per_sec}  ETA {eta}  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    };
    let start = Instant::now();
    let mut counts = std::collections::BTreeMap::new();
    let mut failures = 0u64;
    let mut first = 0;
    while first < campaign.cases {
        let last = (first + campaign.spec.chunk).min(campaign.cases);
        let chunk: Vec<Row> = pool.install(|| {
            (first..last)
                .into_par_iter()
                .map(|i| {
                    let r = campaign.run_case(i);
                    bar.inc(1);
                    r
                })
                .collect()
        });
        for r in &chunk {
            let name = rows::outcome_name(r);
            if name != "stable" {
                failures += 1;
            }
            *counts.entry(name.to_string()).or_insert(0) += 1;
        }
        bar.set_message(format!("{failures} failures"));
        writer.write(&rows::batch(&schema, &chunk, legs)?)?;
        writer.flush()?;
        first = last;
    }
    writer.finish()?;
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let summary = Summary {
        landings: campaign.cases,
        counts,
        wall_time_s: wall,
        landings_per_s: campaign.cases as f64 / wall.max(1e-9),
        threads,
        files: vec![runs.clone(), opts.out.join("manifest.json")],
    };
    write_manifest(campaign, &summary, &opts.out)?;
    Ok(summary)
}

fn write_manifest(c: &Campaign, s: &Summary, out: &Path) -> anyhow::Result<()> {
    let manifest = serde_json::json!({
        "name": c.name(),
        "version": env!("CARGO_PKG_VERSION"),
        "seed": c.spec.seed,
        "samples": c.cases,
        "sampler": c.spec.sampler_name,
        "dispersed_keys": c.spec.dims.iter().map(|d| d.key.clone()).collect::<Vec<_>>(),
        "threads": s.threads,
        "counts": s.counts,
        "wall_time_s": s.wall_time_s,
        "landings_per_s": s.landings_per_s,
        "runs": "runs.parquet",
        "config": c.doc.to_toml(),
    });
    let path = out.join("manifest.json");
    let tmp = out.join("manifest.json.tmp");
    std::fs::write(&tmp, serde_json::to_string_pretty(&manifest)?)?;
    std::fs::rename(&tmp, &path)?;
    Ok(())
}
