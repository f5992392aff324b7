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
use crate::landing::outcome::Outcome;
use crate::stats::normal::{normal_cdf, normal_quantile};
use crate::stats::subset::{Estimate, Key, LevelPlan, Next, Point, Proposal, Settings, Subset};
use rayon::prelude::*;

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

/// Where one mode's levels live: `OUT/levels/<mode>/level_<j>/`.
fn level_dir(out: &Path, mode: Mode, level: usize) -> PathBuf {
    out.join("levels")
        .join(mode.name())
        .join(format!("level_{level}"))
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

/// One mode's subset simulation over the campaign's landings.
struct ModeRun<'a> {
    c: &'a Campaign,
    plan: &'a Plan,
    /// The mode's index in the plan (its `sample_id` bits and stream).
    index: usize,
    mode: Mode,
}

impl ModeRun<'_> {
    fn seed(&self) -> u64 {
        self.c.spec.seed ^ ((self.index as u64 + 1) << 32)
    }

    /// Level 0's point `k`: the campaign's sampler, `u = Φ⁻¹(v)`.
    fn level0(&self, k: usize) -> Vec<f64> {
        let dims = &self.c.spec.dims;
        let mut v = vec![0.5; dims.len()];
        let n = self.plan.settings.samples_per_level as u64;
        self.c.sampler.units(k as u64, n, self.c.spec.seed, &mut v);
        v.iter().map(|p| normal_quantile(*p)).collect()
    }

    /// Land the items `range` of a level (in parallel), in key order.
    fn evaluate(&self, work: &Work, range: std::ops::Range<usize>) -> Vec<Record> {
        let records: Mutex<Vec<Record>> = Mutex::new(Vec::new());
        let g = |u: &[f64], key: Key| -> f64 {
            let inputs: Vec<f64> = self
                .c
                .spec
                .dims
                .iter()
                .zip(u)
                .enumerate()
                .map(|(j, (d, x))| self.c.scaled(j, d.quantile(normal_cdf(*x))))
                .collect();
            let mut ws = crate::landing::Workspace::default();
            let row = self
                .c
                .run_inputs(sample_id(self.index, key), inputs, &mut ws);
            let v = limit_state(self.mode, &row);
            records
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push((key, u.to_vec(), v, row));
            v
        };
        match work {
            Work::Points(_) => range.into_par_iter().for_each(|k| {
                let key = Key {
                    level: 0,
                    chain: k,
                    step: 0,
                };
                g(&self.level0(k), key);
            }),
            Work::Chains(p) => range.into_par_iter().for_each(|chain| {
                p.run_chain(chain, |u, step| {
                    let level = p.level;
                    g(u, Key { level, chain, step })
                });
            }),
        }
        let mut recs = records.into_inner().unwrap_or_else(|e| e.into_inner());
        recs.sort_by_key(|r| r.0);
        recs
    }

    /// A level's states from its evaluations: the chains rerun their
    /// proposals (cheap, no landing) and read each candidate's limit state
    /// from `evals`, which must hold exactly the candidates proposed, at
    /// exactly their coordinates: files of another campaign, or a missing
    /// or extra landing, are refused.
    fn replay(&self, work: &Work, evals: &Evaluations) -> Result<(Vec<Vec<Point>>, usize), String> {
        let mut used = 0;
        let mut bad: Option<String> = None;
        let mut look = |chain: usize, step: usize, u: &[f64]| -> f64 {
            used += 1;
            match evals.get(&(chain, step)) {
                Some((su, g)) if su.as_slice() == u => *g,
                found => {
                    bad.get_or_insert_with(|| {
                        format!(
                            "chain {chain} step {step} is {}",
                            if found.is_some() {
                                "at other coordinates than this campaign proposes"
                            } else {
                                "missing"
                            }
                        )
                    });
                    f64::INFINITY
                }
            }
        };
        let (chains, accepted) = match work {
            Work::Points(n) => {
                let chains = (0..*n)
                    .map(|k| {
                        let u = self.level0(k);
                        let g = look(k, 0, &u);
                        vec![(u, g)]
                    })
                    .collect();
                (chains, 0)
            }
            Work::Chains(p) => {
                let mut accepted = 0;
                let chains = (0..p.chains())
                    .map(|chain| {
                        let (states, a) = p.run_chain(chain, |u, step| look(chain, step, u));
                        accepted += a;
                        states
                    })
                    .collect();
                (chains, accepted)
            }
        };
        if let Some(b) = bad {
            return Err(b);
        }
        if used != evals.len() {
            return Err(format!("{} landings on disk, {used} proposed", evals.len()));
        }
        Ok((chains, accepted))
    }

    /// Walk the levels from 0: a level whose shards are all on disk is
    /// replayed from them; the first that is not, or level `target`
    /// whatever is on disk, is run by `missing` (`Ok(None)` stops the walk
    /// there). Returns the estimate when the walk closed it.
    fn walk(
        &self,
        out: &Path,
        target: Option<usize>,
        mut missing: impl FnMut(&Work, &Path) -> crate::Result<Option<Vec<Record>>>,
        mut level_done: impl FnMut(usize, Vec<PathBuf>),
    ) -> crate::Result<Option<Estimate>> {
        let mut sub = Subset::new(self.seed(), &self.plan.settings);
        let mut plan: Option<LevelPlan> = None;
        loop {
            let work = match &plan {
                None => Work::Points(sub.level0_points()),
                Some(p) => Work::Chains(p),
            };
            let dir = level_dir(out, self.mode, work.level());
            let found = if target == Some(work.level()) {
                None
            } else {
                stored(self.c, &dir)?
            };
            let (files, evals) = match found {
                Some(found) => found,
                None => match missing(&work, &dir)? {
                    None => return Ok(None),
                    Some(records) => {
                        let file = shard_file(&dir, (0, 1));
                        write_level(self.c, self.plan, &file, self.index, &records)?;
                        let evals = records
                            .into_iter()
                            .map(|r| ((r.0.chain, r.0.step), (r.1, r.2)))
                            .collect();
                        (vec![file], evals)
                    }
                },
            };
            let (chains, accepted) = self.replay(&work, &evals).map_err(|e| {
                crate::err!(
                    "{}: {e}: these files are not this campaign's level {} (another config, seed \
                     or version): rerun without --shard with --force to replace {}",
                    dir.display(),
                    work.level(),
                    out.join("levels").display()
                )
            })?;
            level_done(work.level(), files);
            match sub.close(chains, accepted) {
                Next::Done(e) => return Ok(Some(e)),
                Next::Level(p) => plan = Some(p),
            }
        }
    }
}

/// A level's complete set of shard files in `dir` (the smallest `N` with
/// every `K` of `N` present), in `K` order, and their evaluations; `None`
/// when no set is complete. A file of another config or seed is refused.
fn stored(c: &Campaign, dir: &Path) -> crate::Result<Option<(Vec<PathBuf>, Evaluations)>> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(None);
    };
    let mut sets: std::collections::BTreeMap<u64, Vec<u64>> = Default::default();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let parsed = name
            .strip_prefix("shard_")
            .and_then(|s| s.strip_suffix(".parquet"))
            .and_then(|s| s.split_once("_of_"))
            .and_then(|(k, n)| Some((k.parse::<u64>().ok()?, n.parse::<u64>().ok()?)));
        if let Some((k, n)) = parsed.filter(|(k, n)| (1..=*n).contains(k)) {
            sets.entry(n).or_default().push(k - 1);
        }
    }
    let Some(n) = sets
        .iter()
        .find(|(n, ks)| {
            let mut ks = (*ks).clone();
            ks.sort_unstable();
            ks.dedup();
            ks.len() as u64 == **n
        })
        .map(|(n, _)| *n)
    else {
        return Ok(None);
    };
    let files: Vec<PathBuf> = (0..n).map(|k| shard_file(dir, (k, n))).collect();
    let mut evals = Evaluations::new();
    let config = c.doc.to_toml();
    let seed = c.spec.seed.to_string();
    for f in &files {
        let builder = crate::io::parquet::reader(f)?;
        let meta = |key: &str| crate::io::parquet::footer_value(&builder, key);
        if meta("envelope.config").as_deref() != Some(config.as_str())
            || meta("envelope.seed").as_deref() != Some(seed.as_str())
        {
            crate::bail!(
                "{} is from another config or seed: rerun without --shard with --force to replace \
                 its folder's levels, or use another --out",
                f.display()
            );
        }
        for b in crate::io::parquet::read_all(f)? {
            let name = f.to_string_lossy();
            let chain = crate::io::parquet::column::<UInt64Array>(&b, "chain", &name)?;
            let step = crate::io::parquet::column::<UInt64Array>(&b, "step", &name)?;
            let g = crate::io::parquet::column::<Float64Array>(&b, "limit_state", &name)?;
            let us = c
                .spec
                .dims
                .iter()
                .map(|d| {
                    crate::io::parquet::column::<Float64Array>(&b, &format!("u.{}", d.key), &name)
                })
                .collect::<crate::Result<Vec<_>>>()?;
            for i in 0..b.num_rows() {
                let u = us.iter().map(|a| a.value(i)).collect();
                let key = (chain.value(i) as usize, step.value(i) as usize);
                evals.insert(key, (u, g.value(i)));
            }
        }
    }
    Ok(Some((files, evals)))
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
    pub modes: Vec<Mode>,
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
            "--level {level} runs one shard of a level: give --shard K/N too (or run without \
             --level to run every level in this job)"
        );
    };
    if level > plan.settings.max_levels {
        crate::bail!(
            "--level {level}: campaign.subset.max_levels is {}, so the levels are 0 to {}",
            plan.settings.max_levels,
            plan.settings.max_levels
        );
    }
    if opts.force {
        crate::bail!(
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
                        "level {} of {} is not complete in {}: run every --shard K/N of \
                         --level {} first",
                        work.level(),
                        mode.name(),
                        dir.display(),
                        work.level()
                    );
                }
                let records = pool.install(|| run.evaluate(work, share(work.items(), shard)));
                let file = shard_file(dir, shard);
                write_level(c, plan, &file, index, &records)?;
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
                .map_err(|e| crate::err!("cannot remove {}: {e}", levels.display()))?;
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

/// The schema of a level file and of a subset campaign's `runs.parquet`:
/// the campaign's row layout plus the subset columns.
fn subset_schema(c: &Campaign) -> (SchemaRef, SchemaRef) {
    let base = rows::schema(&c.spec.dims, &c.layout());
    let mut fields: Vec<Field> = base.fields().iter().map(|f| f.as_ref().clone()).collect();
    fields.push(Field::new("subset_mode", DataType::Utf8, false));
    for k in ["level", "chain", "step"] {
        fields.push(Field::new(k, DataType::UInt64, false));
    }
    fields.push(unit_field(
        "limit_state",
        "1 (the subset mode's margin, g; -inf: no margin, counted as failed)",
    ));
    for d in &c.spec.dims {
        fields.push(unit_field(
            &format!("u.{}", d.key),
            "1 (standard-normal coordinate of the key)",
        ));
    }
    (base, Arc::new(Schema::new(fields)))
}

fn subset_writer(
    c: &Campaign,
    path: &Path,
    schema: SchemaRef,
) -> crate::Result<crate::io::parquet::Writer> {
    let meta = crate::io::parquet::metadata(
        &c.doc.to_toml(),
        &[
            ("method", "subset".to_string()),
            ("seed", c.spec.seed.to_string()),
        ],
    );
    crate::io::parquet::Writer::create(path, schema, &meta, &["outcome", "failure_stage"])
}

/// One level shard's rows (mode `index`), atomically.
fn write_level(
    c: &Campaign,
    plan: &Plan,
    path: &Path,
    index: usize,
    records: &[Record],
) -> crate::Result<()> {
    crate::io::fs::create_dir_all(path.parent().unwrap_or(Path::new(".")))?;
    let layout = c.layout();
    let (base, schema) = subset_schema(c);
    let mut w = subset_writer(c, path, schema.clone())?;
    for chunk in records.chunks(4096) {
        let rows: Vec<Row> = chunk.iter().map(|r| r.3.clone()).collect();
        let b = rows::batch(&base, &rows, &layout)?;
        let mut cols: Vec<ArrayRef> = b.columns().to_vec();
        cols.push(Arc::new(StringArray::from_iter_values(
            chunk.iter().map(|_| plan.modes[index].name()),
        )));
        let key = |f: fn(&Key) -> usize| -> ArrayRef {
            Arc::new(UInt64Array::from_iter_values(
                chunk.iter().map(|r| f(&r.0) as u64),
            ))
        };
        cols.push(key(|k| k.level));
        cols.push(key(|k| k.chain));
        cols.push(key(|k| k.step));
        cols.push(Arc::new(Float64Array::from_iter_values(
            chunk.iter().map(|r| r.2),
        )));
        for j in 0..c.spec.dims.len() {
            cols.push(Arc::new(Float64Array::from_iter_values(
                chunk.iter().map(|r| r.1[j]),
            )));
        }
        w.write(&RecordBatch::try_new(schema.clone(), cols)?)?;
    }
    w.finish()
}

/// `runs.parquet`: the level files' rows, mode by mode and level by level
/// (each level's shards in order); the rows it holds.
fn join_levels(c: &Campaign, path: &Path, files: &[Vec<PathBuf>]) -> crate::Result<u64> {
    let (_, schema) = subset_schema(c);
    let mut w = subset_writer(c, path, schema.clone())?;
    let mut rows = 0;
    for f in files.iter().flatten() {
        for b in crate::io::parquet::read_all(f)? {
            rows += b.num_rows() as u64;
            let b = RecordBatch::try_new(schema.clone(), b.columns().to_vec())
                .map_err(|e| crate::err!("{}: {e}", f.display()))?;
            w.write(&b)?;
        }
    }
    w.finish()?;
    Ok(rows)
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
