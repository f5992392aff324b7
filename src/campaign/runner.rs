//! A campaign's run into its folder: the landings in parallel chunks,
//! each a part with its digest, resumable; the parts joined into
//! `runs.parquet`; the manifest.

use super::*;

/// Least wall time a rate divides by, s: a run with no landings left to
/// run (all resumed) reports a rate, not an infinity.
const MIN_WALL_S: f64 = 1e-9;

/// Rows per row group of the final `runs.parquet` (parts hold one chunk
/// each): bounded memory while joining, and a small footer.
pub const RUNS_ROW_GROUP_ROWS: usize = 16_384;

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Hide the progress bar.
    pub quiet: bool,
    /// Run only shard `k` of `n` (0-based `k`).
    pub shard: Option<(u64, u64)>,
    /// Continue an interrupted run in `out`.
    pub resume: bool,
    /// Replace the outputs of another run in `out`.
    pub force: bool,
    /// Set by a signal handler: stop after the landings in flight.
    pub stop: Option<Arc<AtomicBool>>,
}

/// What a run reports.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    /// Landings on disk for this run (shard).
    pub landings: u64,
    /// Outcome name ⇒ count.
    pub counts: BTreeMap<String, u64>,
    /// Wall time of this invocation, s.
    pub wall_time_s: f64,
    /// Landings run by this invocation per second (all threads).
    pub landings_per_s: f64,
    /// Threads used.
    pub threads: usize,
    /// Whether the run stopped early on a signal.
    pub interrupted: bool,
    /// Time spent building and writing Parquet (parts and the final join), s.
    pub write_time_s: f64,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// The case range of shard `k` of `n` over `cases`.
pub fn shard_range(cases: u64, shard: Option<(u64, u64)>) -> std::ops::Range<u64> {
    match shard {
        None => 0..cases,
        Some((k, n)) => (cases * k / n)..(cases * (k + 1) / n),
    }
}

/// Identity of a run: what a resume or a merge must agree on.
pub(super) fn identity(c: &Campaign, shard: Option<(u64, u64)>) -> serde_json::Value {
    serde_json::json!({
        "config": c.plan.text(),
        "seed": c.spec.seed,
        "samples": c.cases,
        "sampler": c.spec.sampler_name,
        "chunk_size": c.spec.chunk,
        "shard": shard.map(|(k, n)| vec![k, n]),
    })
}

pub(super) fn read_parquet(path: &Path) -> crate::Result<Vec<RecordBatch>> {
    crate::io::parquet::read_all(path)
}

pub(super) fn count_outcomes(
    batches: &[RecordBatch],
    counts: &mut BTreeMap<String, u64>,
) -> crate::Result<u64> {
    let mut n = 0;
    for b in batches {
        let col = b
            .column_by_name("outcome")
            .ok_or_else(|| crate::err!(Stored, "a part has no outcome column"))?;
        let strings = arrow::compute::cast(col, &arrow::datatypes::DataType::Utf8)?;
        let strings = crate::io::parquet::typed::<arrow::array::StringArray>(&strings, "outcome")?;
        for v in strings.iter().flatten() {
            *counts.entry(v.to_string()).or_insert(0) += 1;
        }
        n += b.num_rows() as u64;
    }
    Ok(n)
}

/// Run the campaign (or one shard of it) into `opts.out`, holding the
/// folder's lock.
///
/// Every chunk of landings is written as its own part file
/// (`parts/<first sample id>.parquet`, under a temporary name and renamed)
/// and committed by its digest (`parts/<id>.json`), so an interrupted or
/// killed run loses at most the chunk in flight, and `resume` reuses every
/// part whose digest verifies (a bad one is moved to `rejected/` and
/// redone). At the end the parts are joined into `runs.parquet` (again
/// written aside and renamed), its digest goes into `manifest.json`, and
/// the parts are removed. A run whose landings are already joined returns
/// their counts at once (post-processing resumes above this layer).
pub fn run(campaign: &Campaign, opts: &RunOptions) -> crate::Result<Summary> {
    let out = &opts.out;
    let _lock = FolderLock::acquire(out)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()?;
    let threads = pool.current_num_threads();
    let layout = campaign.layout();
    let schema = rows::schema(&campaign.spec.dims, &layout);
    let parts = out.join("parts");
    let id = identity(campaign, opts.shard);
    let mut progress = prepare_folder(opts, &id)?;
    let range = shard_range(campaign.cases, opts.shard);
    if progress.is_done(Phase::Join) {
        folder::remove_parts(&parts)?;
        return joined_summary(out, threads);
    }
    fs::create_dir_all(&parts)?;
    let meta = table_metadata(campaign);
    let run_id = folder::run_digest(&id);
    let expect = |r: std::ops::Range<u64>| Expected {
        range: r,
        run: run_id.clone(),
        seed: campaign.spec.seed,
    };
    let bar = progress_bar(opts.quiet, range.end - range.start);
    let stopped = || {
        opts.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    };
    let start = Instant::now();
    let mut counts = BTreeMap::new();
    let mut ran = 0u64;
    let mut interrupted = false;
    let mut first = range.start;
    let mut part_files = Vec::new();
    let mut write_time = 0.0;
    while first < range.end {
        let last = (first + campaign.spec.chunk).min(range.end);
        let part = parts.join(format!("{first:012}.parquet"));
        part_files.push(part.clone());
        if reuse_part(out, &part, &expect(first..last), &mut counts)? {
            bar.inc(last - first);
            first = last;
            continue;
        }
        if stopped() {
            interrupted = true;
            break;
        }
        let Some(chunk) = land_chunk(&pool, campaign, first..last, &bar, &stopped) else {
            interrupted = true;
            break;
        };
        for r in &chunk {
            *counts.entry(rows::outcome_name(r).to_string()).or_insert(0) += 1;
        }
        bar.set_message(format!("{} failures", failures(&counts)));
        let t_write = Instant::now();
        commit_part(
            &part,
            (&schema, &meta, &layout),
            &chunk,
            &expect(first..last),
        )?;
        write_time += t_write.elapsed().as_secs_f64();
        crate::io::fault::point(&format!("part:{first}"));
        ran += chunk.len() as u64;
        first = last;
    }
    bar.finish_and_clear();
    let mut summary = Summary::of_landings(counts, start, ran, threads, interrupted, write_time);
    if interrupted {
        summary.files.push(parts);
        return Ok(summary);
    }
    progress.mark(out, Phase::Landings, &[])?;
    let expected = expect(range.clone());
    join_run(
        campaign,
        opts,
        &mut summary,
        (schema, &meta),
        &part_files,
        (&id, &expected),
    )?;
    progress.mark(out, Phase::Join, &summary.files)?;
    folder::remove_parts(&parts)?;
    if opts.shard.is_some() {
        // A shard's run ends with its table: merge takes it from here.
        fs::remove_file(&out.join(folder::PROGRESS))?;
    }
    Ok(summary)
}

/// Join the parts, in sample order, into `runs.parquet`, and write the
/// manifest with its digest.
fn join_run(
    campaign: &Campaign,
    opts: &RunOptions,
    summary: &mut Summary,
    (schema, meta): (arrow::datatypes::SchemaRef, &[(String, String)]),
    part_files: &[PathBuf],
    (id, expected): (&serde_json::Value, &Expected),
) -> crate::Result<()> {
    let out = &opts.out;
    let t_join = Instant::now();
    let runs = out.join("runs.parquet");
    join_parts(&runs, schema, meta, part_files)?;
    crate::io::fault::point("join");
    summary.write_time_s += t_join.elapsed().as_secs_f64();
    let digest = Digest::of(&runs, expected)?;
    let range = expected.range.clone();
    write_manifest(campaign, summary, (id, &digest), opts.shard, range, out)?;
    summary.files = vec![runs, out.join(folder::MANIFEST)];
    Ok(())
}

impl Summary {
    /// The landings' summary: their counts, the wall time since `start`,
    /// the rate of the `ran` landings this run landed, the time spent
    /// writing.
    fn of_landings(
        counts: BTreeMap<String, u64>,
        start: Instant,
        ran: u64,
        threads: usize,
        interrupted: bool,
        write_time_s: f64,
    ) -> Summary {
        let wall = start.elapsed().as_secs_f64();
        Summary {
            landings: counts.values().sum(),
            counts,
            wall_time_s: wall,
            landings_per_s: ran as f64 / wall.max(MIN_WALL_S),
            threads,
            interrupted,
            write_time_s,
            files: vec![],
        }
    }
}

/// The key-value metadata of the campaign's tables: the resolved config,
/// seed, sampler and sample count.
fn table_metadata(campaign: &Campaign) -> Vec<(String, String)> {
    crate::io::parquet::metadata(
        &campaign.plan.text(),
        &[
            ("seed", campaign.spec.seed.to_string()),
            ("sampler", campaign.spec.sampler_name.clone()),
            ("samples", campaign.cases.to_string()),
        ],
    )
}

/// A part already on disk whose digest verifies is kept, its outcomes
/// counted (true); one that does not is named and moved to `rejected/`.
fn reuse_part(
    out: &Path,
    part: &Path,
    expected: &Expected,
    counts: &mut BTreeMap<String, u64>,
) -> crate::Result<bool> {
    if !(part.exists() || folder::digest_path(part).exists()) {
        return Ok(false);
    }
    match verified_part(part, expected) {
        Ok(batches) => {
            count_outcomes(&batches, counts)?;
            Ok(true)
        }
        Err(why) => {
            folder::reject(out, part, &why)?;
            Ok(false)
        }
    }
}

/// Land cases `range` on `pool` (in index order), or `None` once `stopped`.
fn land_chunk(
    pool: &rayon::ThreadPool,
    campaign: &Campaign,
    range: std::ops::Range<u64>,
    bar: &indicatif::ProgressBar,
    stopped: &(dyn Fn() -> bool + Sync),
) -> Option<Vec<Row>> {
    let chunk: Vec<Option<Row>> = pool.install(|| {
        range
            .into_par_iter()
            .map_init(Workspace::default, |ws, i| {
                if stopped() {
                    return None;
                }
                let r = campaign.run_case(i, ws);
                if r.interrupted() {
                    return None;
                }
                bar.inc(1);
                Some(r)
            })
            .collect()
    });
    chunk.into_iter().collect()
}

/// Write a chunk's part and commit it with its digest.
fn commit_part(
    part: &Path,
    (schema, meta, layout): (
        &arrow::datatypes::SchemaRef,
        &[(String, String)],
        &rows::Layout,
    ),
    chunk: &[Row],
    expected: &Expected,
) -> crate::Result<()> {
    write_part(part, schema, meta, chunk, layout)?;
    folder::write_digest(part, expected)
}

/// The rows of a part on disk, if its digest verifies and it reads back
/// with the rows it should hold; else the reason.
pub(super) fn verified_part(part: &Path, expected: &Expected) -> Result<Vec<RecordBatch>, String> {
    let digest = folder::read_digest(part)?;
    digest.verify(part, expected)?;
    let batches = read_parquet(part).map_err(|e| e.to_string())?;
    let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
    if rows as u64 != digest.rows {
        return Err(format!("it holds {rows} rows, its digest {}", digest.rows));
    }
    Ok(batches)
}

/// The summary of a run whose landings are already joined (a resume that
/// only has post-processing left).
pub(super) fn joined_summary(out: &Path, threads: usize) -> crate::Result<Summary> {
    let m = folder::verified_manifest(out)?;
    let counts: BTreeMap<String, u64> =
        serde_json::from_value(m["counts"].clone()).unwrap_or_default();
    Ok(Summary {
        landings: counts.values().sum(),
        counts,
        wall_time_s: 0.0,
        landings_per_s: 0.0,
        threads,
        interrupted: false,
        write_time_s: 0.0,
        files: vec![out.join("runs.parquet"), out.join(folder::MANIFEST)],
    })
}

/// Make `opts.out` ready and return its progress: on `--resume`, check
/// that the unfinished run there is this one; otherwise refuse a folder
/// holding another run's outputs (unless `--force`), clear the files an
/// earlier run of the tool left, and record this run's identity.
pub(super) fn prepare_folder(opts: &RunOptions, id: &serde_json::Value) -> crate::Result<Progress> {
    let out = &opts.out;
    if opts.resume {
        let progress = Progress::read(out)?.ok_or_else(|| {
            crate::err!(
                Folder,
                "nothing to resume in {}: no unfinished run there (run without --resume)",
                out.display()
            )
        })?;
        if progress.identity != *id {
            crate::bail!(
                Folder,
                "cannot resume {}: it was started with another run (it differs in {})",
                out.display(),
                differences(&progress.identity, id)
            );
        }
        return Ok(progress);
    }
    match folder::prior_identity(out) {
        Ok(None) => {}
        Ok(Some(prior)) if prior == *id => {}
        _ if opts.force => {}
        Ok(Some(prior)) => crate::bail!(Folder,
            "{} holds the outputs of another run (it differs in {}): use another --out, or --force \
             to replace them (only envelope's own files are removed)",
            out.display(),
            differences(&prior, id)
        ),
        Err(what) => {
            crate::bail!(Folder,
            "{} holds {what}: use another --out, or --force to replace them (only envelope's own \
             files are removed)",
            out.display()
        )
        }
    }
    folder::clear_owned(out)?;
    let progress = Progress {
        identity: id.clone(),
        done: Vec::new(),
        files: Vec::new(),
    };
    progress.write(out)?;
    Ok(progress)
}

/// The identity fields in which two runs differ, in words.
pub(super) fn differences(a: &serde_json::Value, b: &serde_json::Value) -> String {
    let keys = [
        "config",
        "seed",
        "samples",
        "sampler",
        "chunk_size",
        "shard",
    ];
    let differ: Vec<String> = keys
        .iter()
        .filter(|k| a.get(**k) != b.get(**k))
        .map(|k| match *k {
            "config" => "config".to_string(),
            k => format!(
                "{k}: {} there, {} here",
                a.get(k).unwrap_or(&serde_json::Value::Null),
                b.get(k).unwrap_or(&serde_json::Value::Null)
            ),
        })
        .collect();
    if differ.is_empty() {
        "version".into()
    } else {
        differ.join(", ")
    }
}

/// The landings progress bar (hidden when `quiet`).
pub(super) fn progress_bar(quiet: bool, landings: u64) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(landings);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} landings  {per_sec}  ETA {eta}  {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b
}

/// Landings that did not end `stable`.
pub(super) fn failures(counts: &BTreeMap<String, u64>) -> u64 {
    counts
        .iter()
        .filter(|(k, _)| k.as_str() != "stable")
        .map(|(_, v)| v)
        .sum()
}

/// One chunk's rows as a part file (written aside and renamed).
pub(super) fn write_part(
    part: &Path,
    schema: &arrow::datatypes::SchemaRef,
    meta: &[(String, String)],
    chunk: &[Row],
    layout: &rows::Layout,
) -> crate::Result<()> {
    let mut w = crate::io::parquet::Writer::create(
        part,
        schema.clone(),
        meta,
        &["outcome", "failure_stage"],
    )?;
    w.write(&rows::batch(schema, chunk, layout)?)?;
    w.finish()
}

/// Join the part files, in sample order, into `runs` (row groups of
/// [`RUNS_ROW_GROUP_ROWS`], one part in memory at a time).
pub(super) fn join_parts(
    runs: &Path,
    schema: arrow::datatypes::SchemaRef,
    meta: &[(String, String)],
    parts: &[PathBuf],
) -> crate::Result<()> {
    let mut w = crate::io::parquet::Writer::with_row_groups(
        runs,
        schema,
        meta,
        &["outcome", "failure_stage"],
        Some(RUNS_ROW_GROUP_ROWS),
    )?;
    for p in parts {
        for b in read_parquet(p)? {
            w.write(&b)?;
        }
    }
    w.finish()
}

pub(super) fn write_manifest(
    c: &Campaign,
    s: &Summary,
    (id, digest): (&serde_json::Value, &Digest),
    shard: Option<(u64, u64)>,
    range: std::ops::Range<u64>,
    out: &Path,
) -> crate::Result<()> {
    let manifest = serde_json::json!({
        "name": c.name(),
        "version": env!("CARGO_PKG_VERSION"),
        "seed": c.spec.seed,
        "samples": c.cases,
        "sampler": c.spec.sampler_name,
        "shard": shard.map(|(k, n)| vec![k, n]),
        "first_sample_id": range.start,
        "end_sample_id": range.end,
        "dispersed_keys": c.spec.dims.iter().map(|d| d.key.clone()).collect::<Vec<_>>(),
        "threads": s.threads,
        "counts": s.counts,
        "landings": s.landings,
        "wall_time_s": s.wall_time_s,
        "landings_per_s": s.landings_per_s,
        "write_time_s": s.write_time_s,
        "runs": "runs.parquet",
        "config": c.plan.text(),
        "identity": id,
        "runs_digest": digest,
    });
    write_json(&out.join(folder::MANIFEST), &manifest)
}

pub(super) fn write_json(path: &Path, value: &serde_json::Value) -> crate::Result<()> {
    fs::write_atomic(path, serde_json::to_string_pretty(value)?)
}
