//! The phases after the landings of a whole (unsharded) run, each recorded
//! in `progress.json` when done so that `--resume` completes only what is
//! missing: envelopes (`envelope.parquet`, `sensitivity.parquet`,
//! `worst.parquet`), sweeps (`boundary.parquet` and its plots), plots, and
//! the report (`summary.json`).
//! When all are done the manifest lists every file and `progress.json`
//! goes.
//!
//! The envelopes are recomputed on a resume even when recorded (seconds:
//! one pass over `runs.parquet`), because the summary and the plots read
//! them; they come out identical. The sweeps, which run landings, are
//! read back from `boundary.parquet` when done.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use super::boundary::{self, Point};
use super::{aggregate, plot, summary, Aggregate};
use crate::config::plan::StudyPlan;
use crate::io::folder::{self, FolderLock, Phase, Progress};

/// What the post-processing made.
pub struct Finished {
    /// The envelope tables.
    pub agg: Aggregate,
    /// The sweep points.
    pub points: Vec<Point>,
    /// Every file written by the post-processing (this invocation or an
    /// earlier one of the same run).
    pub files: Vec<PathBuf>,
    /// The numbers of `summary.json`.
    pub summary: summary::Summary,
}

/// Run the phases of `dir` not yet done, on `threads` workers; `None` when
/// `stop` was raised (between phases; `--resume` goes on from there).
pub fn finish(
    plan: &StudyPlan,
    dir: &Path,
    threads: usize,
    stop: Option<&AtomicBool>,
) -> crate::Result<Option<Finished>> {
    let _lock = FolderLock::acquire(dir)?;
    let mut progress = Progress::read(dir)?.ok_or_else(|| {
        crate::err!(
            Folder,
            "{}: no unfinished run to post-process (its {} is gone)",
            dir.display(),
            folder::PROGRESS
        )
    })?;
    if !progress.is_done(Phase::Join) {
        crate::bail!(Folder, "{}: the landings are not joined yet", dir.display());
    }
    let stopped = || stop.is_some_and(|s| s.load(Ordering::Relaxed));
    if stopped() {
        return Ok(None);
    }
    let agg = aggregate(dir, None)?;
    let tables = [
        agg.path.clone(),
        agg.sensitivity_path.clone(),
        agg.worst_path.clone(),
    ];
    progress.mark(dir, Phase::Envelopes, &tables)?;
    if stopped() {
        return Ok(None);
    }
    let points = if progress.is_done(Phase::Sweeps) {
        let path = dir.join("boundary.parquet");
        if path.exists() {
            boundary::read(&path)?
                .into_iter()
                .filter(|p| p.method != "monte_carlo")
                .collect()
        } else {
            Vec::new()
        }
    } else {
        let (points, files) = match boundary::run_all(plan, dir, threads) {
            // Between phases: `--resume` runs the sweeps again.
            Err(crate::Error::Interrupted) => return Ok(None),
            done => done?,
        };
        progress.mark(dir, Phase::Sweeps, &files)?;
        points
    };
    if stopped() {
        return Ok(None);
    }
    if !progress.is_done(Phase::Plots) {
        let files = plot(dir, &plan.name(), &agg, &points)?;
        progress.mark(dir, Phase::Plots, &files)?;
    }
    if stopped() {
        return Ok(None);
    }
    let summary = report(dir, &plan.name(), &agg, &points)?;
    if !progress.is_done(Phase::Report) {
        crate::io::fault::point("report");
        let mut files = vec![summary::write(dir, &summary)?];
        files.extend(page(dir, &summary, &agg, &progress.files)?);
        progress.mark(dir, Phase::Report, &files)?;
    }
    let files: Vec<PathBuf> = progress.files.iter().map(|f| dir.join(f)).collect();
    complete(dir, &progress)?;
    Ok(Some(Finished {
        agg,
        points,
        files,
        summary,
    }))
}

/// `report.html` of the finished run in `dir` (its tables in `agg`), with
/// the figures among `files` (relative names) and its input profiles;
/// returns the files written.
pub fn page(
    dir: &Path,
    summary: &summary::Summary,
    agg: &Aggregate,
    files: &[String],
) -> crate::Result<Vec<PathBuf>> {
    let manifest = &agg.manifest;
    let profiles = super::report::input_profiles(dir)?;
    let mut written = super::report::probability_figures(dir, &profiles)?;
    let config = manifest["config"].as_str().unwrap_or("");
    let plan = StudyPlan::stored(config, "manifest")?;
    let sweeps = boundary::sweeps(&plan)?;
    let mut figures: Vec<PathBuf> = written
        .iter()
        .chain(files.iter().map(|f| dir.join(f)).collect::<Vec<_>>().iter())
        .filter(|f| f.extension().is_some_and(|e| e == "svg"))
        .cloned()
        .collect();
    figures.sort();
    figures.dedup();
    let figures: Vec<(PathBuf, String)> = figures
        .into_iter()
        .map(|f| {
            let caption = super::report::caption(&f, &sweeps);
            (f, caption)
        })
        .collect();
    let info = super::report::RunInfo {
        dispersions: plan.dispersions(),
        manifest,
    };
    written.push(super::report::write(dir, summary, &info, &figures)?);
    Ok(written)
}

/// The summary of the finished landings in `dir` (outcome counts from the
/// manifest `agg` verified) and of its sweeps' `points`.
pub fn report(
    dir: &Path,
    name: &str,
    agg: &Aggregate,
    points: &[Point],
) -> crate::Result<summary::Summary> {
    let outcomes = serde_json::from_value(agg.manifest["counts"].clone()).unwrap_or_default();
    summary::build(name, dir, agg, points, outcomes, super::worst::WORST)
}

/// Every phase done: the manifest lists the run's files, and the progress
/// file goes (the folder now holds a finished run).
fn complete(dir: &Path, progress: &Progress) -> crate::Result<()> {
    let path = dir.join(folder::MANIFEST);
    let mut m: serde_json::Value = serde_json::from_str(&crate::io::fs::read_to_string(&path)?)?;
    m["files"] = progress.files.clone().into();
    m["phases"] = serde_json::to_value(&progress.done)?;
    crate::io::fs::write_atomic(&path, serde_json::to_string_pretty(&m)?)?;
    crate::io::fs::remove_file(&dir.join(folder::PROGRESS))
}
