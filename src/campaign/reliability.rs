//! `[campaign] method = "subset"`: small failure probabilities by subset
//! simulation ([`crate::envelope::subset`]) over the campaign's
//! dispersions, one estimate per configured mode.
//!
//! **The limit state.** A landing's `g` is the mode's margin
//! (`margin_<mode>`, negative when the mode failed; `any_failure` the least
//! of the margins, `margin_any`). A landing with no margin (a numerical
//! failure, or a model the sampled values cannot build) counts as failed,
//! `g = −∞`, and is counted in `numerical_failures`: a conservative
//! verdict, never a silent one.
//!
//! **Standard-normal space.** Every dispersion maps its coordinate `u` to
//! its value by its inverse CDF, `x = F⁻¹(Φ(u))` (choice and truncated
//! distributions included, through [`Dispersion::quantile`]). Level 0 is
//! the campaign's sampler (its unit quantiles `v`, `u = Φ⁻¹(v)`), with
//! `samples_per_level` points.
//!
//! **Rows.** Every landing of every level is a row of `runs.parquet` with
//! its `subset_mode`, `level`, `chain`, `step` and its coordinates
//! `u.<key>`, in that order of (mode, level, chain, step); `sample_id`
//! packs the four (`mode << 56 | level << 48 | chain << 24 | step`). The
//! rows are not an independent sample (the conditional levels crowd the
//! failure region), so a subset campaign writes no envelopes, P(safe) or
//! sensitivities: `reliability.parquet` holds the estimates, one row per
//! mode, and `report.html` shows them ([`crate::envelope::report_subset`]). Runs are deterministic (chains seeded from (seed, mode, level,
//! chain)); a subset campaign is one job: no `--shard` and no `--resume`.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use arrow::array::{ArrayRef, BooleanArray, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;

use super::dispersion::{normal_cdf, normal_quantile};
use super::{rows, Campaign, Row, RunOptions};
use crate::config::error::{ConfigError, ConfigResult};
use crate::config::study::{RawSubset, SubsetProposal};
use crate::envelope::subset::{self, Estimate, Key, Proposal, Settings};
use crate::landing::outcome::Outcome;

/// A mode the subset simulation estimates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Any failure: the least of the margins.
    Any,
    /// One failure mode with a margin.
    One(Outcome),
}

impl Mode {
    /// The mode's name in the config and the tables.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Any => "any_failure",
            Mode::One(m) => m.name(),
        }
    }
}

/// The validated `[campaign.subset]`.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The estimator's settings.
    pub settings: Settings,
    /// The modes, each estimated in turn.
    pub modes: Vec<Mode>,
}

/// Validate `[campaign.subset]` (the keys named in every message).
pub fn plan(raw: &RawSubset, sampler: &str, dims: usize) -> ConfigResult<Plan> {
    let key = |k: &str| format!("campaign.subset.{k}");
    if dims == 0 {
        return Err(ConfigError::new(
            "campaign.method",
            "subset simulation needs at least one [dispersions] entry to sample",
        ));
    }
    if sampler == "grid" {
        return Err(ConfigError::new(
            "campaign.sampler",
            "a grid has no level-0 points for subset simulation: use random, lhs or sobol",
        ));
    }
    if !(raw.p0 > 0.0 && raw.p0 <= 0.5) {
        return Err(ConfigError::new(
            key("p0"),
            format!(
                "{}: the fraction of a level that seeds the next must be in (0, 0.5] (0.1 is usual)",
                raw.p0
            ),
        ));
    }
    let n = raw.samples_per_level;
    let seeds = (raw.p0 * n as f64).round() as u64;
    if !(100..=1_000_000).contains(&n) || seeds < 10 || !n.is_multiple_of(seeds) {
        return Err(ConfigError::new(
            key("samples_per_level"),
            format!(
                "{n}: needs 100 to 1,000,000 landings a level, with p0 x N (here {seeds}) at least \
                 10 chains dividing N (e.g. 1000 with p0 = 0.1)"
            ),
        ));
    }
    if !(1..=20).contains(&raw.max_levels) {
        return Err(ConfigError::new(
            key("max_levels"),
            format!("{}: 1 to 20 conditional levels", raw.max_levels),
        ));
    }
    let mut modes = Vec::new();
    for (i, name) in raw.modes.iter().enumerate() {
        let mode = if name == "any_failure" {
            Mode::Any
        } else {
            match Outcome::FAILURES
                .iter()
                .find(|m| m.name() == name && m.margin_column().is_some())
            {
                Some(m) => Mode::One(*m),
                None => {
                    return Err(ConfigError::new(
                        format!("campaign.subset.modes.{i}"),
                        format!(
                            "`{name}`: any_failure, or a mode with a margin (tip_over, \
                             stroke_exceedance, body_contact, over_g, sliding)"
                        ),
                    ))
                }
            }
        };
        if modes.contains(&mode) {
            return Err(ConfigError::new(
                format!("campaign.subset.modes.{i}"),
                format!("`{name}` is listed twice"),
            ));
        }
        modes.push(mode);
    }
    if modes.is_empty() {
        return Err(ConfigError::new(
            key("modes"),
            "list at least one mode, e.g. [\"any_failure\"]",
        ));
    }
    Ok(Plan {
        settings: Settings {
            samples_per_level: n as usize,
            p0: raw.p0,
            max_levels: raw.max_levels as usize,
            proposal_std: 1.0,
            proposal: match raw.proposal {
                SubsetProposal::AdaptiveConditional => Proposal::AdaptiveConditional,
                SubsetProposal::ModifiedMetropolis => Proposal::ModifiedMetropolis,
            },
        },
        modes,
    })
}

/// The `sample_id` of an evaluation.
pub fn sample_id(mode: usize, key: Key) -> u64 {
    ((mode as u64) << 56)
        | ((key.level as u64) << 48)
        | ((key.chain as u64) << 24)
        | key.step as u64
}

/// One mode's estimate and its landings.
#[derive(Debug, Clone)]
pub struct ModeEstimate {
    /// The mode.
    pub mode: Mode,
    /// The estimate.
    pub estimate: Estimate,
    /// Landings run for it.
    pub landings: u64,
    /// Landings with no margin (counted as failed).
    pub numerical_failures: u64,
}

/// What a subset campaign reports.
#[derive(Debug, Clone)]
pub struct Report {
    /// One estimate per mode, in the config's order.
    pub modes: Vec<ModeEstimate>,
    /// Landings over all modes.
    pub landings: u64,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Threads used.
    pub threads: usize,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// A landing of a level: where it stands, its coordinates and its row.
type Record = (Key, Vec<f64>, Row);

/// The limit state of `mode` for a landing's row (`−∞` without margins).
fn limit_state(mode: Mode, row: &Row) -> f64 {
    let Ok(l) = &row.result else {
        return f64::NEG_INFINITY;
    };
    let m = match mode {
        Mode::Any => l.margins.any(),
        Mode::One(o) => l.margins.0[o],
    };
    match m {
        Some(g) if g.is_finite() && l.outcome != Outcome::NumericalFailure => g,
        _ => f64::NEG_INFINITY,
    }
}

/// Run the subset campaign into `opts.out`.
pub fn run(c: &Campaign, opts: &RunOptions) -> crate::Result<Report> {
    let plan = c
        .subset
        .as_ref()
        .ok_or_else(|| crate::err!("campaign.method is not subset"))?;
    if opts.shard.is_some() || opts.resume {
        crate::bail!(
            "a subset campaign is one job (each level waits for the one before): run it without \
             --shard and --resume"
        );
    }
    crate::io::fs::create_dir_all(&opts.out)?;
    let _lock = super::folder::FolderLock::acquire(&opts.out)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| crate::err!("cannot start the worker threads: {e}"))?;
    let threads = pool.current_num_threads();
    let start = std::time::Instant::now();
    let dims = &c.spec.dims;
    let n = plan.settings.samples_per_level as u64;
    let mut all: Vec<(usize, Record)> = Vec::new();
    let mut modes = Vec::new();
    for (mi, mode) in plan.modes.iter().enumerate() {
        let records: Mutex<Vec<Record>> = Mutex::new(Vec::new());
        let level0 = |k: usize| -> Vec<f64> {
            let mut v = vec![0.5; dims.len()];
            c.sampler.units(k as u64, n, c.spec.seed, &mut v);
            v.iter().map(|p| normal_quantile(*p)).collect()
        };
        let g = |u: &[f64], key: Key| -> f64 {
            let inputs: Vec<f64> = dims
                .iter()
                .zip(u)
                .enumerate()
                .map(|(j, (d, x))| c.scaled(j, d.quantile(normal_cdf(*x))))
                .collect();
            let id = sample_id(mi, key);
            let mut ws = crate::landing::Workspace::default();
            let row = c.run_inputs(id, inputs, &mut ws);
            let v = limit_state(*mode, &row);
            records
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push((key, u.to_vec(), row));
            v
        };
        let seed = c.spec.seed ^ ((mi as u64 + 1) << 32);
        let estimate = pool.install(|| subset::estimate_from(seed, &plan.settings, level0, g));
        let mut recs = records.into_inner().unwrap_or_else(|e| e.into_inner());
        recs.sort_by_key(|r| r.0);
        let numerical = recs
            .iter()
            .filter(|r| limit_state(*mode, &r.2) == f64::NEG_INFINITY)
            .count() as u64;
        modes.push(ModeEstimate {
            mode: *mode,
            estimate,
            landings: recs.len() as u64,
            numerical_failures: numerical,
        });
        all.extend(recs.into_iter().map(|r| (mi, r)));
    }
    let runs = opts.out.join("runs.parquet");
    write_runs(c, plan, &runs, &all)?;
    let reliability = opts.out.join("reliability.parquet");
    write_reliability(c, &reliability, &modes)?;
    let wall_time_s = start.elapsed().as_secs_f64();
    let raw = c.doc.raw()?;
    let box_description = raw.campaign.box_description.clone().unwrap_or_else(|| {
        format!(
            "the box of its [dispersions] ({} dispersed inputs)",
            dims.len()
        )
    });
    let page = crate::envelope::report_subset::Run {
        name: &c.name(),
        seed: c.spec.seed,
        per_level: (n, plan.settings.p0),
        landings: all.len() as u64,
        wall_time_s,
        box_description,
        dispersions: dims,
    };
    let rows: Vec<crate::envelope::report_subset::ModeRow> = modes
        .iter()
        .map(|m| crate::envelope::report_subset::ModeRow {
            mode: m.mode.name(),
            estimate: &m.estimate,
            landings: m.landings,
            numerical_failures: m.numerical_failures,
        })
        .collect();
    let mut files = vec![runs, reliability];
    files.extend(crate::envelope::report_subset::write(
        &opts.out, &page, &rows,
    )?);
    Ok(Report {
        landings: all.len() as u64,
        modes,
        wall_time_s,
        threads,
        files,
    })
}

/// `runs.parquet`: the campaign's row layout plus the subset columns.
fn write_runs(
    c: &Campaign,
    plan: &Plan,
    path: &std::path::Path,
    all: &[(usize, Record)],
) -> crate::Result<()> {
    let layout = c.layout();
    let base = rows::schema(&c.spec.dims, &layout);
    let mut fields: Vec<Field> = base.fields().iter().map(|f| f.as_ref().clone()).collect();
    fields.push(Field::new("subset_mode", DataType::Utf8, false));
    for k in ["level", "chain", "step"] {
        fields.push(Field::new(k, DataType::UInt64, false));
    }
    for d in &c.spec.dims {
        fields.push(unit_field(
            &format!("u.{}", d.key),
            "1 (standard-normal coordinate of the key)",
        ));
    }
    let schema = Arc::new(Schema::new(fields));
    let meta = crate::io::parquet::metadata(
        &c.doc.to_toml(),
        &[
            ("method", "subset".to_string()),
            ("seed", c.spec.seed.to_string()),
        ],
    );
    let mut w = crate::io::parquet::Writer::create(
        path,
        schema.clone(),
        &meta,
        &["outcome", "failure_stage"],
    )?;
    for chunk in all.chunks(4096) {
        let rows: Vec<Row> = chunk.iter().map(|(_, r)| r.2.clone()).collect();
        let b = rows::batch(&base, &rows, &layout)?;
        let mut cols: Vec<ArrayRef> = b.columns().to_vec();
        cols.push(Arc::new(StringArray::from_iter_values(
            chunk.iter().map(|(m, _)| plan.modes[*m].name()),
        )));
        cols.push(Arc::new(UInt64Array::from_iter_values(
            chunk.iter().map(|(_, r)| r.0.level as u64),
        )));
        cols.push(Arc::new(UInt64Array::from_iter_values(
            chunk.iter().map(|(_, r)| r.0.chain as u64),
        )));
        cols.push(Arc::new(UInt64Array::from_iter_values(
            chunk.iter().map(|(_, r)| r.0.step as u64),
        )));
        for j in 0..c.spec.dims.len() {
            cols.push(Arc::new(Float64Array::from_iter_values(
                chunk.iter().map(|(_, r)| r.1[j]),
            )));
        }
        w.write(&RecordBatch::try_new(schema.clone(), cols)?)?;
    }
    w.finish()
}

fn unit_field(name: &str, unit: &str) -> Field {
    Field::new(name, DataType::Float64, false).with_metadata(std::collections::HashMap::from([(
        "unit".to_string(),
        unit.to_string(),
    )]))
}

/// `reliability.parquet`: one row per mode.
fn write_reliability(
    c: &Campaign,
    path: &std::path::Path,
    modes: &[ModeEstimate],
) -> crate::Result<()> {
    let schema = Arc::new(Schema::new(vec![
        Field::new("mode", DataType::Utf8, false),
        unit_field("p_failure", "1 (probability)"),
        unit_field(
            "cov",
            "1 (coefficient of variation, chain and sibling-chain correlation included)",
        ),
        unit_field("p_failure_lower_95", "1 (probability)"),
        unit_field("p_failure_upper_95", "1 (probability)"),
        Field::new("levels", DataType::UInt64, false),
        Field::new("thresholds", DataType::Utf8, false),
        Field::new("landings", DataType::UInt64, false),
        Field::new("numerical_failures", DataType::UInt64, false),
        Field::new("converged", DataType::Boolean, false),
        unit_field(
            "p_failure_bound",
            "1 (probability; not converged: P(fail) is at most this, NaN when converged)",
        ),
    ]));
    let f = |get: fn(&ModeEstimate) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(modes.iter().map(get)))
    };
    let cols: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from_iter_values(
            modes.iter().map(|m| m.mode.name()),
        )),
        f(|m| m.estimate.probability),
        f(|m| m.estimate.cov),
        f(|m| m.estimate.interval_95.0),
        f(|m| m.estimate.interval_95.1),
        Arc::new(UInt64Array::from_iter_values(
            modes.iter().map(|m| m.estimate.levels.len() as u64),
        )),
        Arc::new(StringArray::from_iter_values(modes.iter().map(|m| {
            m.estimate
                .levels
                .iter()
                .map(|l| format!("{:e}", l.threshold))
                .collect::<Vec<_>>()
                .join(";")
        }))),
        Arc::new(UInt64Array::from_iter_values(
            modes.iter().map(|m| m.landings),
        )),
        Arc::new(UInt64Array::from_iter_values(
            modes.iter().map(|m| m.numerical_failures),
        )),
        Arc::new(BooleanArray::from_iter(
            modes.iter().map(|m| Some(m.estimate.converged)),
        )),
        f(|m| m.estimate.bound()),
    ];
    let meta = crate::io::parquet::metadata(&c.doc.to_toml(), &[("method", "subset".into())]);
    crate::io::parquet::write_table(path, schema, cols, &meta)
}
