//! `envelope merge`: shard folders joined into the `runs.parquet` a single
//! run gives, refusing missing, duplicated or foreign shards.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::{count_outcomes, read_parquet, write_json, Summary, RUNS_ROW_GROUP_ROWS};
use crate::io::folder::{self, FolderLock};

/// A JSON pointer of a dotted key.
fn pointer(key: &str) -> String {
    format!("/{}", key.replace('.', "/"))
}

/// `envelope merge`: join shard folders into one `runs.parquet`, refusing
/// shards of different campaigns, missing shards and duplicates, and an
/// `out` holding another run's outputs unless `force` (then only the
/// tool's own files there are removed). Returns the merged counts.
pub fn merge(out: &Path, shards: &[PathBuf], force: bool) -> Result<Summary, MergeError> {
    // The shards are checked before `out` is touched: a refused merge
    // creates nothing.
    let same = |a: &Path| match (std::fs::canonicalize(a), std::fs::canonicalize(out)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if let Some(s) = shards.iter().find(|s| same(s)) {
        return Err(MergeError::Input(format!(
            "{}: the --out folder of this merge is also given as a shard: merge into another \
             folder",
            s.display()
        )));
    }
    let seen = shard_manifests(shards)?;
    let _lock = FolderLock::acquire(out).map_err(MergeError::Io)?;
    make_room(out, &seen, force)?;
    join_shards(out, shards, &seen)
}

/// The merged run's identity: its shards' without the shard.
fn merged_identity(seen: &Shards) -> serde_json::Value {
    let mut identity = seen[&0].1["identity"].clone();
    identity["shard"] = serde_json::Value::Null;
    identity
}

/// Clear `out` for the merged table: nothing there, or this campaign's
/// merge again (its own files replaced), or `force`; another run's outputs
/// are refused.
fn make_room(out: &Path, seen: &Shards, force: bool) -> Result<(), MergeError> {
    let refuse = |what: String| {
        MergeError::Input(format!(
            "{} holds {what}: use another --out, or --force to replace them (only envelope's \
             own files are removed)",
            out.display()
        ))
    };
    match folder::prior_identity(out) {
        Ok(None) => return Ok(()),
        Ok(Some(prior)) if prior == merged_identity(seen) || force => {}
        Err(_) if force => {}
        Ok(Some(_)) => return Err(refuse("the outputs of another run".into())),
        Err(what) => return Err(refuse(what)),
    }
    folder::clear_owned(out).map_err(MergeError::Io)
}

/// The verified manifest of one finished shard folder: not in progress
/// (no live lock, no progress file), its `runs.parquet` the one its run
/// wrote.
fn finished_shard(dir: &Path) -> Result<serde_json::Value, MergeError> {
    if let Some(pid) = FolderLock::holder(dir) {
        if pid.trim() == std::process::id().to_string() {
            return Err(MergeError::Input(format!(
                "{}: the --out folder of this merge is also given as a shard: merge into \
                 another folder",
                dir.display()
            )));
        }
        return Err(MergeError::Input(format!(
            "{}: a run is writing it (pid {pid}); merge when it has finished",
            dir.display()
        )));
    }
    if dir.join(folder::PROGRESS).exists() {
        return Err(MergeError::Input(format!(
            "{}: its run is unfinished ({} is there): finish it with --resume",
            dir.display(),
            folder::PROGRESS
        )));
    }
    folder::verified_manifest(dir).map_err(|e| MergeError::Input(e.to_string()))
}

/// Shard index ⇒ (folder, manifest), once every shard of one campaign is
/// there exactly once.
type Shards = BTreeMap<u64, (PathBuf, serde_json::Value)>;

/// Read every shard's manifest and check that they form one campaign:
/// same config, seed, samples, sampler and shard count, no shard twice,
/// none missing.
fn shard_manifests(shards: &[PathBuf]) -> Result<Shards, MergeError> {
    let mut seen: Shards = BTreeMap::new();
    let mut reference: Option<(PathBuf, serde_json::Value)> = None;
    let mut total_n = None;
    for dir in shards {
        let m = finished_shard(dir)?;
        let shard = m["shard"]
            .as_array()
            .and_then(|a| Some((a.first()?.as_u64()?, a.get(1)?.as_u64()?)));
        let Some((k, n)) = shard else {
            return Err(MergeError::Input(format!(
                "{}: not a shard (run with --shard K/N)",
                dir.display()
            )));
        };
        for key in ["config", "seed", "samples", "sampler", "runs_digest.run"] {
            if let Some((rdir, r)) = &reference {
                if r.pointer(&pointer(key)) != m.pointer(&pointer(key)) {
                    return Err(MergeError::Input(format!(
                        "{}: {key} differs from {}; shards of different campaigns cannot be merged",
                        dir.display(),
                        rdir.display()
                    )));
                }
            }
        }
        if *total_n.get_or_insert(n) != n {
            return Err(MergeError::Input(format!(
                "{}: shard of {n}, the others are of {}",
                dir.display(),
                total_n.unwrap_or(0)
            )));
        }
        if let Some((other, _)) = seen.get(&k) {
            return Err(MergeError::Input(format!(
                "{}: shard {}/{n} again (also in {})",
                dir.display(),
                k + 1,
                other.display()
            )));
        }
        if reference.is_none() {
            reference = Some((dir.clone(), m.clone()));
        }
        seen.insert(k, (dir.clone(), m));
    }
    let n = total_n.ok_or_else(|| MergeError::Input("no shard folders given".into()))?;
    let missing: Vec<String> = (0..n)
        .filter(|k| !seen.contains_key(k))
        .map(|k| format!("{}/{n}", k + 1))
        .collect();
    if !missing.is_empty() {
        return Err(MergeError::Input(format!(
            "missing shard(s) {}",
            missing.join(", ")
        )));
    }
    Ok(seen)
}

/// Join the checked shards' rows, in sample order, into `out/runs.parquet`
/// and write the merged manifest.
fn join_shards(out: &Path, shards: &[PathBuf], seen: &Shards) -> Result<Summary, MergeError> {
    let start = Instant::now();
    let io = |e: crate::Error| MergeError::Io(e);
    crate::io::fs::create_dir_all(out).map_err(io)?;
    let (_, m0) = &seen[&0];
    let mut writer: Option<crate::io::parquet::Writer> = None;
    let mut counts = BTreeMap::new();
    let mut next_id = 0u64;
    for (k, (dir, m)) in seen {
        let first = m["first_sample_id"].as_u64().unwrap_or(u64::MAX);
        if first != next_id {
            return Err(MergeError::Input(format!(
                "{}: shard {} starts at sample {first}, expected {next_id}",
                dir.display(),
                k + 1
            )));
        }
        next_id = m["end_sample_id"].as_u64().unwrap_or(first);
        let batches = read_parquet(&dir.join("runs.parquet")).map_err(io)?;
        let rows = count_outcomes(&batches, &mut counts).map_err(io)?;
        if rows != next_id - first {
            return Err(MergeError::Input(format!(
                "{}: {rows} rows for samples {first}..{next_id}",
                dir.display()
            )));
        }
        for b in batches {
            if writer.is_none() {
                let meta = crate::io::parquet::metadata(
                    m0["config"].as_str().unwrap_or(""),
                    &[
                        ("seed", m0["seed"].to_string()),
                        ("sampler", m0["sampler"].as_str().unwrap_or("").to_string()),
                        ("samples", m0["samples"].to_string()),
                    ],
                );
                writer = Some(
                    crate::io::parquet::Writer::with_row_groups(
                        &out.join("runs.parquet"),
                        b.schema(),
                        &meta,
                        &["outcome", "failure_stage"],
                        Some(RUNS_ROW_GROUP_ROWS),
                    )
                    .map_err(io)?,
                );
            }
            if let Some(w) = writer.as_mut() {
                w.write(&b).map_err(io)?;
            }
        }
    }
    if let Some(w) = writer {
        w.finish().map_err(io)?;
    }
    let mut manifest = m0.clone();
    let landings: u64 = counts.values().sum();
    // The merged table is the unsharded run's: its identity has no shard.
    let identity = merged_identity(seen);
    let runs = out.join("runs.parquet");
    let expected = folder::Expected {
        range: 0..next_id,
        run: folder::run_digest(&identity),
        seed: identity["seed"].as_u64().unwrap_or(u64::MAX),
    };
    let digest = folder::Digest::of(&runs, &expected).map_err(io)?;
    manifest["identity"] = identity;
    manifest["runs_digest"] = serde_json::to_value(&digest).map_err(|e| io(e.into()))?;
    manifest["files"] = vec!["runs.parquet", folder::MANIFEST].into();
    manifest["shard"] = serde_json::Value::Null;
    manifest["first_sample_id"] = 0.into();
    manifest["end_sample_id"] = next_id.into();
    manifest["counts"] = serde_json::to_value(&counts).unwrap_or_default();
    manifest["landings"] = landings.into();
    manifest["merged_from"] = shards
        .iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>()
        .into();
    write_json(&out.join("manifest.json"), &manifest).map_err(io)?;
    Ok(Summary {
        landings,
        counts,
        wall_time_s: start.elapsed().as_secs_f64(),
        landings_per_s: 0.0,
        threads: 1,
        interrupted: false,
        write_time_s: 0.0,
        files: vec![out.join("runs.parquet"), out.join("manifest.json")],
    })
}

/// Why a merge failed.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// The shard folders do not form one campaign (exit 2).
    #[error("{0}")]
    Input(String),
    /// Reading or writing failed.
    #[error("{0:#}")]
    Io(crate::Error),
}
