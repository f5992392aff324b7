//! `[campaign] method = "subset"`: small failure probabilities by subset
//! simulation ([`crate::stats::subset`]) over the campaign's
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
//! distributions included, through [`crate::config::dispersion::Dispersion::quantile`]). Level 0 is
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
//! chain)).
//!
//! **Levels on disk, and shards.** Each level of each mode is written to
//! `OUT/levels/<mode>/level_J/shard_K_of_N.parquet` (the rows above plus
//! `limit_state`). [`run_level`] runs shard K of level J (a contiguous
//! share of its points or chains), after every shard of the levels below;
//! [`run`] walks the levels from 0, replays each one complete on disk
//! (its chains rerun their proposals, no landing, and every candidate must
//! be on disk at exactly the coordinates proposed), runs the others in
//! this process, and joins all levels into `runs.parquet`. The rows and
//! estimates are the same for any split (`tests/subset_campaign.rs`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use arrow::array::{ArrayRef, BooleanArray, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema, SchemaRef};
use arrow::record_batch::RecordBatch;

use super::{rows, Campaign, Row, RunOptions};
use crate::config::error::{ConfigError, ConfigResult};
use crate::config::study::{RawSubset, SubsetProposal};
use crate::landing::outcome::{Criterion, Outcome};
use crate::stats::normal::{normal_cdf, normal_quantile};
use crate::stats::subset::{Estimate, Key, LevelPlan, Next, Point, Proposal, Settings, Subset};
use rayon::prelude::*;

mod output;
mod plan;
mod walk;

use output::{join_levels, write_level, write_reliability};
pub use plan::{plan, Plan};
use walk::ModeRun;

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
    pub mode: Criterion,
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
    /// Landings this run ran (the others were replayed from the levels on
    /// disk).
    pub landed: u64,
    /// Landings per level and the level probability `p0`.
    pub per_level: (u64, f64),
    /// Wall time, s.
    pub wall_time_s: f64,
    /// Threads used.
    pub threads: usize,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// A landing of a level: where it stands, its coordinates, its limit
/// state and its row.
type Record = (Key, Vec<f64>, f64, Row);

/// A level's evaluations, as its files hold them or as they just ran:
/// (chain, step) ⇒ (coordinates, limit state).
type Evaluations = HashMap<(usize, usize), (Vec<f64>, f64)>;

/// What a level asks to be run: level 0's independent points, or a
/// conditional level's chains.
enum Work<'a> {
    Points(usize),
    Chains(&'a LevelPlan),
}

impl Work<'_> {
    fn level(&self) -> usize {
        match self {
            Work::Points(_) => 0,
            Work::Chains(p) => p.level,
        }
    }

    /// Points (level 0) or chains: the units a shard takes a share of.
    fn items(&self) -> usize {
        match self {
            Work::Points(n) => *n,
            Work::Chains(p) => p.chains(),
        }
    }
}

/// The limit state of `mode` for a landing's row (`−∞` without margins).
fn limit_state(mode: Criterion, row: &Row) -> f64 {
    let Ok(l) = &row.result else {
        return f64::NEG_INFINITY;
    };
    let m = match mode {
        Criterion::AnyFailure => l.margins.any(),
        Criterion::Mode(o) => l.margins.0[o],
    };
    match m {
        Some(g) if g.is_finite() && l.outcome != Outcome::NumericalFailure => g,
        _ => f64::NEG_INFINITY,
    }
}

/// A level with an interrupted landing is not written: the level is run
/// again on the next run (the levels before it are on disk).
fn refuse_interrupted(records: &[Record]) -> crate::Result<()> {
    if records.iter().any(|r| r.3.interrupted()) {
        return Err(crate::Error::Interrupted);
    }
    Ok(())
}

/// Where one mode's levels live: `OUT/levels/<mode>/level_<j>/`.
fn level_dir(out: &Path, mode: Criterion, level: usize) -> PathBuf {
    out.join("levels")
        .join(mode.name())
        .join(format!("level_{level}"))
}

/// What a level file of `mode` at `level` holding `rows` rows is: its
/// digest (`shard_<K>_of_<N>.json` beside it) names the campaign's config
/// and seed, the mode and the level, and holds the file's SHA-256, so a
/// changed, truncated or foreign level file is found before it is read.
fn level_expected(
    c: &Campaign,
    mode: Criterion,
    level: usize,
    rows: u64,
) -> crate::io::folder::Expected {
    let seed = c.spec.seed;
    crate::io::folder::Expected {
        range: 0..rows,
        run: crate::io::folder::hash_text(&format!(
            "{}\nseed {seed}\nsubset {} level {level}",
            c.plan.text(),
            mode.name()
        )),
        seed,
    }
}

/// A level's shard file: `shard_<K>_of_<N>.parquet` (1-based K).
fn shard_file(dir: &Path, (k, n): (u64, u64)) -> PathBuf {
    dir.join(format!("shard_{}_of_{n}.parquet", k + 1))
}

/// Shard `(k, n)`'s share of `items`: a contiguous range.
fn share(items: usize, (k, n): (u64, u64)) -> std::ops::Range<usize> {
    let at = |k: u64| (items as u128 * k as u128 / n as u128) as usize;
    at(k)..at(k + 1)
}

fn pool(threads: usize) -> crate::Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| crate::err!("cannot start the worker threads: {e}"))
}

fn plan_of(c: &Campaign) -> crate::Result<&Plan> {
    c.subset
        .as_ref()
        .ok_or_else(|| crate::err!("campaign.method is not subset"))
}

/// What one shard of one level ran.
#[derive(Debug, Clone)]
pub struct LevelReport {
    /// The level run.
    pub level: usize,
    /// The modes with landings at this level (the others were closed
    /// below it).
    pub modes: Vec<Criterion>,
    /// Landings this shard ran.
    pub landings: u64,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// `--level J --shard K/N`: shard K of level J of every mode still open
/// there, into `OUT/levels/<mode>/level_J/shard_K_of_N.parquet`. Levels
/// below J must be complete on disk (every shard of some split); their
/// files are replayed, not rerun. After the last level, a run without
/// `--shard` closes the estimates from the files.
pub fn run_level(c: &Campaign, opts: &RunOptions, level: usize) -> crate::Result<LevelReport> {
    let plan = plan_of(c)?;
    let Some(shard) = opts.shard else {
        crate::bail!(
            Usage,
            "--level {level} runs one shard of a level: give --shard K/N too (or run without \
             --level to run every level in this job)"
        );
    };
    if level > plan.settings.max_levels {
        crate::bail!(
            Usage,
            "--level {level}: campaign.subset.max_levels is {}, so the levels are 0 to {}",
            plan.settings.max_levels,
            plan.settings.max_levels
        );
    }
    if opts.force {
        crate::bail!(
            Usage,
            "--force with --shard would remove the other shards' levels: rerun the whole \
             campaign without --shard with --force, or use another --out"
        );
    }
    let pool = pool(opts.threads)?;
    let mut report = LevelReport {
        level,
        modes: Vec::new(),
        landings: 0,
        files: Vec::new(),
    };
    for (index, mode) in plan.modes.iter().enumerate() {
        let run = ModeRun {
            c,
            plan,
            index,
            mode: *mode,
        };
        let before = report.files.len();
        let closed = run.walk(
            &opts.out,
            Some(level),
            |work, dir| {
                if work.level() < level {
                    crate::bail!(
                        Folder,
                        "level {} of {} is not complete in {}: run every --shard K/N of \
                         --level {} first",
                        work.level(),
                        mode.name(),
                        dir.display(),
                        work.level()
                    );
                }
                let records = pool.install(|| run.evaluate(work, share(work.items(), shard)));
                refuse_interrupted(&records)?;
                let file = shard_file(dir, shard);
                write_level(c, plan, &file, (index, level), &records)?;
                report.landings += records.len() as u64;
                report.files.push(file);
                Ok(None)
            },
            |_, _| {},
        )?;
        if closed.is_none() && report.files.len() > before {
            report.modes.push(*mode);
        }
    }
    Ok(report)
}

/// Run the subset campaign into `opts.out`: every level of every mode,
/// reusing the levels complete on disk (the shards of `--level` runs, or
/// an earlier run), then `runs.parquet` (every level's rows in (mode,
/// level, chain, step) order) and `reliability.parquet`; the layer above
/// writes the page (`envelope::report_subset::run`).
pub fn run(c: &Campaign, opts: &RunOptions) -> crate::Result<Report> {
    let plan = plan_of(c)?;
    if opts.shard.is_some() {
        crate::bail!(
            Usage,
            "a subset campaign's shards run one level at a time (each level waits for the one \
             before): give --level J with --shard K/N for J = 0, 1, ... in turn, then run \
             without --shard to close the estimates (envelope slurm writes these jobs)"
        );
    }
    crate::io::fs::create_dir_all(&opts.out)?;
    let _lock = crate::io::folder::FolderLock::acquire(&opts.out)?;
    if opts.force {
        let levels = opts.out.join("levels");
        if levels.exists() {
            std::fs::remove_dir_all(&levels)
                .map_err(|e| crate::err!(Folder, "cannot remove {}: {e}", levels.display()))?;
        }
    }
    let pool = pool(opts.threads)?;
    let threads = pool.current_num_threads();
    let start = std::time::Instant::now();
    let n = plan.settings.samples_per_level as u64;
    let mut files_per_mode: Vec<Vec<PathBuf>> = Vec::new();
    let mut modes = Vec::new();
    let mut landed = 0;
    for (index, mode) in plan.modes.iter().enumerate() {
        let run = ModeRun {
            c,
            plan,
            index,
            mode: *mode,
        };
        let mut files = Vec::new();
        let estimate = run
            .walk(
                &opts.out,
                None,
                |work, _| {
                    let records = pool.install(|| run.evaluate(work, 0..work.items()));
                    refuse_interrupted(&records)?;
                    landed += records.len() as u64;
                    Ok(Some(records))
                },
                |_, f| files.extend(f),
            )?
            .ok_or_else(|| crate::err!("the subset walk stopped short"))?;
        let (mut landings, mut numerical) = (0, 0);
        for f in &files {
            for b in crate::io::parquet::read_all(f)? {
                let g =
                    crate::io::parquet::column::<Float64Array>(&b, "limit_state", "a level file")?;
                landings += b.num_rows() as u64;
                numerical += g.iter().filter(|v| *v == Some(f64::NEG_INFINITY)).count() as u64;
            }
        }
        modes.push(ModeEstimate {
            mode: *mode,
            estimate,
            landings,
            numerical_failures: numerical,
        });
        files_per_mode.push(files);
    }
    let runs = opts.out.join("runs.parquet");
    let landings = join_levels(c, &runs, &files_per_mode)?;
    let reliability = opts.out.join("reliability.parquet");
    write_reliability(c, &reliability, &modes)?;
    let wall_time_s = start.elapsed().as_secs_f64();
    let files = vec![runs, reliability];
    Ok(Report {
        landings,
        landed,
        modes,
        per_level: (n, plan.settings.p0),
        wall_time_s,
        threads,
        files,
    })
}
