//! The output folder of a run: who holds it (an advisory lock), which run
//! it belongs to (its identity), what is done (`progress.json`), and the
//! digests that prove each part and each `runs.parquet` is the one this run
//! wrote.
//!
//! * **Lock**: `.envelope.lock`, an advisory `flock` held while a command
//!   writes the folder, with the holder's pid in it. The kernel drops the
//!   lock of a killed process, so a lock left by a killed run is simply
//!   taken over; a live holder makes the second run exit 2, naming its pid.
//! * **Identity**: config, seed, samples, sampler, chunk size and shard.
//!   A run into a folder of another identity refuses without `--force`;
//!   `--resume` and `merge` refuse anything foreign.
//! * **Digest**: SHA-256, size, rows, sample-id range, run identity digest
//!   and seed of a committed file, recorded next to it (`parts/N.json`) or
//!   in `manifest.json` (`runs_digest`), and verified before it is reused.

use std::collections::HashSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};
use sha2::{Digest as _, Sha256};

use super::fs;

/// The lock file's name.
pub const LOCK: &str = ".envelope.lock";
/// The progress file's name (present while a run is not finished).
pub const PROGRESS: &str = "progress.json";
/// The manifest's name (present once the landings are joined).
pub const MANIFEST: &str = "manifest.json";
/// The folder bad parts are moved to.
pub const REJECTED: &str = "rejected";

/// Files a run writes under fixed names (plots are recorded as written).
pub const OWNED: [&str; 9] = [
    "runs.parquet",
    MANIFEST,
    PROGRESS,
    "envelope.parquet",
    "sensitivity.parquet",
    "worst.parquet",
    "boundary.parquet",
    "summary.json",
    "report.html",
];

/// Folders this process holds the lock of (a nested acquire is a no-op).
static HELD: Mutex<Option<HashSet<PathBuf>>> = Mutex::new(None);

/// The advisory lock of an output folder, held until dropped.
#[derive(Debug)]
pub struct FolderLock {
    /// The open lock file (None: this process already held the folder).
    file: Option<std::fs::File>,
    key: PathBuf,
}

impl FolderLock {
    /// Take the lock of `dir` (creating the folder), or say who holds it.
    pub fn acquire(dir: &Path) -> crate::Result<FolderLock> {
        fs::create_dir_all(dir)?;
        let key = fs::at("resolve", dir, dir.canonicalize())?;
        let mut held = HELD.lock().unwrap_or_else(|e| e.into_inner());
        let set = held.get_or_insert_with(HashSet::new);
        if set.contains(&key) {
            return Ok(FolderLock { file: None, key });
        }
        let path = dir.join(LOCK);
        let file = fs::at(
            "open",
            &path,
            std::fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .read(true)
                .write(true)
                .open(&path),
        )?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let pid = std::fs::read_to_string(&path).unwrap_or_default();
                crate::bail!(
                    Folder,
                    "{} is in use by another envelope run (pid {}): wait for it to finish, \
                     stop it, or use another --out",
                    dir.display(),
                    pid.trim()
                );
            }
            // A file system without locks (Lustre mounted without `flock`,
            // some NFS): say so and go on unlocked rather than refuse the
            // cluster's scratch space.
            Err(std::fs::TryLockError::Error(e)) if unsupported(&e) => {
                eprintln!(
                    "envelope: warning: {} does not support file locks ({e}); running without \
                     the folder lock: do not start two runs into this folder",
                    dir.display()
                );
            }
            Err(std::fs::TryLockError::Error(e)) => return fs::at("lock", &path, Err(e)),
        }
        // The pid is for the message of a second run; a stale pid of a
        // killed holder is overwritten here.
        fs::at("write", &path, file.set_len(0))?;
        fs::at(
            "write",
            &path,
            std::io::Write::write_all(&mut &file, std::process::id().to_string().as_bytes()),
        )?;
        set.insert(key.clone());
        Ok(FolderLock {
            file: Some(file),
            key,
        })
    }

    /// The pid holding `dir`'s lock, if another process holds it.
    pub fn holder(dir: &Path) -> Option<String> {
        let path = dir.join(LOCK);
        let file = std::fs::OpenOptions::new().read(true).open(&path).ok()?;
        match file.try_lock_shared() {
            Err(std::fs::TryLockError::WouldBlock) => Some(
                std::fs::read_to_string(&path)
                    .unwrap_or_default()
                    .trim()
                    .to_string(),
            ),
            _ => None,
        }
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let mut held = HELD.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(set) = held.as_mut() {
                set.remove(&self.key);
            }
        }
    }
}

/// Whether a lock error means the file system has no locks (ENOLCK,
/// ENOSYS, EOPNOTSUPP on Linux), as opposed to a failure to report.
fn unsupported(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::Unsupported || matches!(e.raw_os_error(), Some(37 | 38 | 95))
}

/// SHA-256 (hex) and size of a file, read in 1 MiB blocks.
pub fn hash_file(path: &Path) -> crate::Result<(String, u64)> {
    let mut f = fs::open(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut bytes = 0u64;
    loop {
        let n = fs::at("read", path, f.read(&mut buf))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
        bytes += n as u64;
    }
    Ok((hex(&h.finalize()), bytes))
}

/// SHA-256 (hex) of a string.
pub fn hash_text(text: &str) -> String {
    hex(&Sha256::digest(text.as_bytes()))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// What a committed table is: recorded when it is written, verified
/// before it is reused.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Digest {
    /// SHA-256 of the file's bytes.
    pub sha256: String,
    /// File size, bytes.
    pub bytes: u64,
    /// Rows.
    pub rows: u64,
    /// First sample id.
    pub first_sample_id: u64,
    /// One past the last sample id.
    pub end_sample_id: u64,
    /// SHA-256 of the run's identity (config, seed, samples, sampler,
    /// chunk size; the shard is not part of it).
    pub run: String,
    /// Master seed.
    pub seed: u64,
}

/// What a table is expected to be.
#[derive(Debug, Clone)]
pub struct Expected {
    /// Sample ids it covers.
    pub range: std::ops::Range<u64>,
    /// The run's identity digest.
    pub run: String,
    /// Master seed.
    pub seed: u64,
}

impl Digest {
    /// The digest of `path`, just written with the rows of `e.range`.
    pub fn of(path: &Path, e: &Expected) -> crate::Result<Digest> {
        let (sha256, bytes) = hash_file(path)?;
        Ok(Digest {
            sha256,
            bytes,
            rows: e.range.end - e.range.start,
            first_sample_id: e.range.start,
            end_sample_id: e.range.end,
            run: e.run.clone(),
            seed: e.seed,
        })
    }

    /// Check `path` against this digest and the expectation; the reason
    /// in words when it does not match.
    pub fn verify(&self, path: &Path, e: &Expected) -> Result<(), String> {
        if self.run != e.run || self.seed != e.seed {
            return Err(format!(
                "it belongs to another run (seed {}, run {}…; this run is seed {}, run {}…)",
                self.seed,
                &self.run[..self.run.len().min(12)],
                e.seed,
                &e.run[..e.run.len().min(12)]
            ));
        }
        if (self.first_sample_id, self.end_sample_id) != (e.range.start, e.range.end)
            || self.rows != e.range.end - e.range.start
        {
            return Err(format!(
                "its digest is for samples {}..{}, expected {}..{}",
                self.first_sample_id, self.end_sample_id, e.range.start, e.range.end
            ));
        }
        let (sha, bytes) = hash_file(path).map_err(|err| err.to_string())?;
        if bytes != self.bytes || sha != self.sha256 {
            return Err(format!(
                "its content changed since it was written ({bytes} bytes, SHA-256 {}…; \
                 recorded {} bytes, {}…)",
                &sha[..12],
                self.bytes,
                &self.sha256[..self.sha256.len().min(12)]
            ));
        }
        Ok(())
    }
}

/// Record the digest of `path` (just written as `e` says) beside it, in
/// `digest_path(path)`: how every part, level file and kept sweep is
/// committed.
pub fn write_digest(path: &Path, e: &Expected) -> crate::Result<()> {
    let digest = Digest::of(path, e)?;
    fs::write_atomic(&digest_path(path), serde_json::to_string_pretty(&digest)?)
}

/// The digest file of a part.
pub fn digest_path(part: &Path) -> PathBuf {
    part.with_extension("json")
}

/// Read the digest recorded next to a part.
pub fn read_digest(part: &Path) -> Result<Digest, String> {
    let path = digest_path(part);
    let text = std::fs::read_to_string(&path)
        .map_err(|_| "it has no digest (it was never committed)".to_string())?;
    serde_json::from_str(&text)
        .map_err(|e| format!("its digest {} is unreadable: {e}", path.display()))
}

/// Move a bad part (and its digest) aside into `rejected/`, and say so.
/// A part that is gone while its digest stays is named as missing, and
/// its digest moved aside in its place.
pub fn reject(out: &Path, part: &Path, why: &str) -> crate::Result<PathBuf> {
    let dir = out.join(REJECTED);
    fs::create_dir_all(&dir)?;
    let name = part.file_name().map(PathBuf::from).unwrap_or_default();
    let to = dir.join(&name);
    let digest = digest_path(part);
    if !part.exists() {
        if digest.exists() {
            fs::rename(&digest, &digest_path(&to))?;
        }
        eprintln!(
            "envelope: {} is missing (its digest {} is there); its digest moved to {} and the \
             part redone",
            part.display(),
            digest.display(),
            dir.display()
        );
        return Ok(to);
    }
    fs::rename(part, &to)?;
    if digest.exists() {
        fs::rename(&digest, &digest_path(&to))?;
    }
    eprintln!(
        "envelope: {} is bad ({why}); moved to {} and redone",
        part.display(),
        to.display()
    );
    Ok(to)
}

/// A phase of a run, recorded in `progress.json` when done.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Every landing in a verified part.
    Landings,
    /// Parts joined into `runs.parquet`, `manifest.json` written.
    Join,
    /// `envelope.parquet`, `sensitivity.parquet`, `worst.parquet`.
    Envelopes,
    /// The `[[boundary]]` sweeps in `boundary.parquet` and their plots.
    Sweeps,
    /// The envelope and margin plots.
    Plots,
    /// `summary.json`.
    Report,
}

/// What `progress.json` holds: the run's identity, the phases done and the
/// files they wrote (relative to the folder).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Identity of the run.
    pub identity: serde_json::Value,
    /// Phases done, in order.
    pub done: Vec<Phase>,
    /// Files written by the phases done.
    pub files: Vec<String>,
}

impl Progress {
    /// The progress of the run in `out`, if one is unfinished there.
    pub fn read(out: &Path) -> crate::Result<Option<Progress>> {
        let path = out.join(PROGRESS);
        if !path.exists() {
            return Ok(None);
        }
        let text = fs::read_to_string(&path)?;
        serde_json::from_str(&text).map(Some).map_err(|e| {
            // Truncated or not JSON is corrupt; JSON of other fields is
            // another version's.
            let what = if e.is_data() {
                "not a progress file of this version"
            } else {
                "corrupt (truncated or not JSON)"
            };
            crate::err!(
                Folder,
                "{} is {what} ({e}): rerun with --force",
                path.display()
            )
        })
    }

    /// Write it (atomically).
    pub fn write(&self, out: &Path) -> crate::Result<()> {
        fs::write_atomic(&out.join(PROGRESS), serde_json::to_string_pretty(self)?)
    }

    /// Whether `phase` is done.
    pub fn is_done(&self, phase: Phase) -> bool {
        self.done.contains(&phase)
    }

    /// Record `phase` done, with the files it wrote, and save.
    pub fn mark(&mut self, out: &Path, phase: Phase, files: &[PathBuf]) -> crate::Result<()> {
        if !self.done.contains(&phase) {
            self.done.push(phase);
        }
        for f in files {
            let rel = f
                .strip_prefix(out)
                .unwrap_or(f)
                .to_string_lossy()
                .into_owned();
            if !self.files.contains(&rel) {
                self.files.push(rel);
            }
        }
        self.write(out)
    }
}

/// The identity of the run whose outputs `out` holds (unfinished or
/// finished), if any: `Err` with a description when the folder holds
/// outputs this version cannot place.
pub fn prior_identity(out: &Path) -> Result<Option<serde_json::Value>, String> {
    if let Ok(Some(p)) = Progress::read(out) {
        return Ok(Some(p.identity));
    }
    let progress = out.join(PROGRESS);
    if progress.exists() {
        return Err(format!("{} of another version", progress.display()));
    }
    let manifest = out.join(MANIFEST);
    if manifest.exists() {
        let text = std::fs::read_to_string(&manifest).unwrap_or_default();
        return match serde_json::from_str::<serde_json::Value>(&text) {
            Err(e) => Err(format!(
                "a corrupt {} (truncated or not JSON: {e})",
                manifest.display()
            )),
            Ok(m) => match m.get("identity") {
                Some(id) => Ok(Some(id.clone())),
                None => Err(format!("{} of another version", manifest.display())),
            },
        };
    }
    if out.join("runs.parquet").exists() || out.join("parts").exists() {
        return Err("a runs.parquet or parts/ without a manifest".into());
    }
    Ok(None)
}

/// The manifest in `out` as JSON, unverified (null when absent or
/// unreadable): for placing an earlier run's outputs, never for trusting
/// its table (that is [`verified_manifest`]).
fn manifest_value(out: &Path) -> serde_json::Value {
    std::fs::read_to_string(out.join(MANIFEST))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default()
}

/// Files of an earlier run recorded in `out` (progress and manifest).
fn recorded_files(out: &Path) -> Vec<String> {
    let mut files = Progress::read(out)
        .ok()
        .flatten()
        .map(|p| p.files)
        .unwrap_or_default();
    if let Some(list) = manifest_value(out).get("files").and_then(|f| f.as_array()) {
        files.extend(list.iter().filter_map(|f| f.as_str().map(str::to_owned)));
    }
    files
}

/// Remove every file the tool owns in `out` (its fixed tables, the files
/// an earlier run recorded, parts, rejected parts, temporary files); other
/// files are left alone.
pub fn clear_owned(out: &Path) -> crate::Result<()> {
    for f in recorded_files(out) {
        // Recorded names are relative and inside the folder.
        let p = Path::new(&f);
        if p.is_relative() && !f.contains("..") {
            fs::remove_file(&out.join(p))?;
        }
    }
    for f in OWNED {
        fs::remove_file(&out.join(f))?;
    }
    remove_parts(&out.join("parts"))?;
    remove_parts(&out.join(REJECTED))?;
    remove_kept_sweeps(out)?;
    for p in fs::list(out)? {
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
        if name.is_some_and(|n| {
            n.ends_with(".parquet.tmp") || n.ends_with(".json.tmp") || is_figure_name(&n)
        }) {
            fs::remove_file(&p)?;
        }
    }
    Ok(())
}

/// Whether `name` is one the tool gives a campaign's figures (removed with
/// its outputs even when the manifest that lists them is unreadable).
fn is_figure_name(name: &str) -> bool {
    let Some((stem, ext)) = name.rsplit_once('.') else {
        return false;
    };
    matches!(ext, "svg" | "png")
        && (matches!(stem, "margins" | "reliability_tail")
            || ["envelope_", "boundary_", "p_failure_"]
                .iter()
                .any(|p| stem.starts_with(p)))
}

/// Remove the parts, digests and their temporary files in `dir` (`parts/`
/// or `rejected/`), then the folder if nothing else is in it: a user's own
/// file there keeps it.
pub fn remove_parts(dir: &Path) -> crate::Result<()> {
    remove_named(dir, is_part_name)
}

/// The folder where finished sweeps wait for their study's table.
pub const SWEEPS: &str = "sweeps";

/// Remove the finished sweeps kept in `out/sweeps/` (`sweep_<k>.parquet`
/// and its digest), then the folder if nothing else is in it.
pub fn remove_kept_sweeps(out: &Path) -> crate::Result<()> {
    remove_named(&out.join(SWEEPS), |name| {
        name.strip_prefix("sweep_")
            .and_then(|r| {
                r.strip_suffix(".parquet")
                    .or_else(|| r.strip_suffix(".json"))
            })
            .is_some_and(|k| !k.is_empty() && k.chars().all(|c| c.is_ascii_digit()))
    })
}

/// Remove the files of `dir` whose names are `own`, then `dir` if that
/// empties it.
fn remove_named(dir: &Path, own: fn(&str) -> bool) -> crate::Result<()> {
    if !dir.is_dir() {
        return Ok(());
    }
    for p in fs::list(dir)? {
        if p.file_name().is_some_and(|n| own(&n.to_string_lossy())) {
            fs::remove_file(&p)?;
        }
    }
    let _ = std::fs::remove_dir(dir);
    Ok(())
}

/// Whether `name` is one the tool gives a part, its digest or their
/// temporary files (`000000000150.parquet`, `.json`, `.parquet.tmp`).
fn is_part_name(name: &str) -> bool {
    let digits = name.chars().take_while(char::is_ascii_digit).count();
    digits == 12 && [".parquet", ".json", ".parquet.tmp", ".json.tmp"].contains(&&name[digits..])
}

/// The digest of a run's identity without its shard: every part and every
/// shard's table of one campaign carries the same one.
pub fn run_digest(identity: &serde_json::Value) -> String {
    let mut id = identity.clone();
    if let Some(map) = id.as_object_mut() {
        map.remove("shard");
    }
    hash_text(&id.to_string())
}

/// The manifest of the finished landings in `dir`, once its
/// `runs.parquet` is verified against the digest recorded there: the table
/// this run wrote, unchanged, of the run the manifest names.
pub fn verified_manifest(dir: &Path) -> crate::Result<serde_json::Value> {
    let path = dir.join(MANIFEST);
    let runs = dir.join("runs.parquet");
    if !path.exists() {
        crate::bail!(Folder,
            "{}: no {MANIFEST}: not the folder of a finished envelope run (run the campaign there, \
             or finish it with --resume)",
            dir.display()
        );
    }
    let m: serde_json::Value = serde_json::from_str(&fs::read_to_string(&path)?)
        .map_err(|e| crate::err!(Stored, "{} is not a manifest: {e}", path.display()))?;
    let digest: Digest = m
        .get("runs_digest")
        .and_then(|d| serde_json::from_value(d.clone()).ok())
        .ok_or_else(|| {
            crate::err!(Folder,
                "{} records no digest of runs.parquet (written by another version): rerun the campaign",
                path.display()
            )
        })?;
    let identity = m.get("identity").cloned().unwrap_or_default();
    let expected = Expected {
        range: digest.first_sample_id..digest.end_sample_id,
        run: run_digest(&identity),
        seed: identity["seed"].as_u64().unwrap_or(u64::MAX),
    };
    digest.verify(&runs, &expected).map_err(|why| {
        crate::err!(
            Folder,
            "{} does not match {}: {why}",
            runs.display(),
            path.display()
        )
    })?;
    Ok(m)
}
