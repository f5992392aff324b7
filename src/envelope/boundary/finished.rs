//! Finished sweeps kept on disk while the others run: `DIR/sweeps/sweep_<k>.parquet`
//! with its digest beside it (`sweep_<k>.json`: SHA-256, rows, and the
//! config and the sweep it is of), so an interrupted `envelope boundary`
//! or post-processing goes on from the sweeps it finished instead of
//! landing them again. The folder goes once `boundary.parquet` is written
//! (`io::folder::remove_kept_sweeps`).

use super::*;
use crate::io::folder::{self, Expected};

/// Sweep `k`'s file.
fn file(dir: &Path, k: usize) -> std::path::PathBuf {
    dir.join(folder::SWEEPS).join(format!("sweep_{k}.parquet"))
}

/// What sweep `k` (named `name`) of the study `plan` with `rows` points is.
fn expected(plan: &StudyPlan, k: usize, name: &str, rows: u64) -> Expected {
    Expected {
        range: 0..rows,
        run: folder::hash_text(&format!("{}\nsweep {k} {name}", plan.text())),
        seed: 0,
    }
}

/// Sweep `k`'s points as an earlier run of this study left them, if they
/// are there and verified (a changed or foreign file is removed and the
/// sweep run again).
pub(super) fn reused(
    plan: &StudyPlan,
    dir: &Path,
    k: usize,
    name: &str,
) -> crate::Result<Option<Vec<Point>>> {
    let path = file(dir, k);
    if !path.exists() {
        return Ok(None);
    }
    let verified =
        folder::read_digest(&path).and_then(|d| d.verify(&path, &expected(plan, k, name, d.rows)));
    if verified.is_err() {
        crate::io::fs::remove_file(&path)?;
        crate::io::fs::remove_file(&folder::digest_path(&path))?;
        return Ok(None);
    }
    eprintln!(
        "envelope: sweep {name:?}: reused from {} (finished by an earlier run)",
        path.display()
    );
    Ok(Some(super::table::read(&path)?))
}

/// Keep sweep `k`'s `points` on disk until the study's table is written.
pub(super) fn keep(
    plan: &StudyPlan,
    dir: &Path,
    k: usize,
    name: &str,
    points: &[Point],
    meta: &[(String, String)],
) -> crate::Result<()> {
    let path = file(dir, k);
    crate::io::fs::create_dir_all(&dir.join(folder::SWEEPS))?;
    super::table::write(&path, points, meta)?;
    folder::write_digest(&path, &expected(plan, k, name, points.len() as u64))
}
