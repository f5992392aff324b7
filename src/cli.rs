//! Command-line interface: flags ⇒ commands. Library code has typed errors;
//! only here do they become `anyhow` messages and exit codes.

use std::path::{Path, PathBuf};

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use clap::{Args, Parser, Subcommand};

use envelope::landing::simulate;
use envelope::outcome::Outcome;
use envelope::timeseries::Recorder;
use envelope::{check, plot};

/// `println!` that returns an error instead of panicking when stdout is
/// closed; `main` treats a broken pipe as success (`envelope ... | head`).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)?
    }};
}

/// Landing dynamics and stability envelopes for legged landers.
#[derive(Debug, Parser)]
#[command(name = "envelope", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    common: Common,
    #[command(flatten)]
    campaign: CampaignArgs,
}

/// The campaign (no subcommand).
#[derive(Debug, Args, Clone)]
struct CampaignArgs {
    /// Number of landings (overrides campaign.samples).
    #[arg(long)]
    samples: Option<u64>,
    /// Master seed (overrides campaign.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Run only shard K of N (1-based K, e.g. `--shard 2/4`), or `slurm`:
    /// K and N from the job array (SLURM_ARRAY_TASK_ID, _COUNT), threads
    /// from SLURM_CPUS_PER_TASK.
    #[arg(long, value_name = "K/N|slurm")]
    shard: Option<String>,
    /// Continue an interrupted run in the output folder.
    #[arg(long)]
    resume: bool,
}

/// `--shard K/N` (1-based K) ⇒ 0-based (k, n).
fn parse_shard(s: &str) -> anyhow::Result<(u64, u64)> {
    let bad = || anyhow::anyhow!("--shard {s}: expected K/N with 1 <= K <= N, e.g. --shard 2/4");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (u64, u64) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok((k - 1, n))
}

#[derive(Debug, Args, Clone)]
struct Common {
    /// Lander config (TOML).
    #[arg(long, global = true)]
    config: Option<PathBuf>,
    /// Override a config key: `--set touchdown.vertical_velocity_mps=3.0`.
    #[arg(long = "set", value_name = "KEY=VALUE", global = true)]
    sets: Vec<String>,
    /// Output folder.
    #[arg(long, global = true)]
    out: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Validate a config and print derived quantities.
    Check {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Simulate one landing: result.json, timeseries.parquet and plots.
    Simulate {
        /// Also run the same config with a rigid body
        /// (body.flexible.enabled=false) and overlay both (paper's Fig. 9).
        #[arg(long)]
        compare_rigid: bool,
    },
    /// Run just the [[boundary]] sweeps: boundary.parquet.
    Boundary {
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Recompute envelope.parquet from an existing runs.parquet.
    Aggregate {
        /// Campaign output folder.
        dir: PathBuf,
    },
    /// Large-Displacement Gear Analysis of the [gear] leg under
    /// [gear_analysis]: gear_history.parquet, gear_capability.parquet, plots.
    Gear,
    /// Write (and with --submit, submit) a Slurm job array of shards and a
    /// merge job that depends on it.
    Slurm(SlurmArgs),
    /// Join finished shard folders into one runs.parquet.
    Merge {
        /// Shard output folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
    },
}

/// `envelope slurm`.
#[derive(Debug, Args, Clone)]
struct SlurmArgs {
    /// Array tasks (shards); give each thousands of landings.
    #[arg(long)]
    tasks: u64,
    /// Partition.
    #[arg(long)]
    partition: Option<String>,
    /// Time limit per task, HH:MM:SS or D-HH:MM:SS.
    #[arg(long)]
    time: Option<String>,
    /// CPUs per task (threads per shard).
    #[arg(long, default_value_t = 2)]
    cpus_per_task: u32,
    /// Submit with sbatch (otherwise print the commands).
    #[arg(long)]
    submit: bool,
}

fn config_path(c: &Common) -> anyhow::Result<&Path> {
    c.config.as_deref().ok_or_else(|| {
        anyhow::anyhow!("--config FILE is required (for example --config configs/mars.toml)")
    })
}

/// Run the command line; returns the exit code.
pub fn run() -> anyhow::Result<i32> {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return Ok(code);
        }
    };
    match cli.command {
        Some(Command::Check { json }) => cmd_check(&cli.common, json),
        Some(Command::Simulate { compare_rigid }) => cmd_simulate(&cli.common, compare_rigid),
        Some(Command::Gear) => cmd_gear(&cli.common),
        Some(Command::Slurm(s)) => cmd_slurm(&cli.common, &cli.campaign, s),
        Some(Command::Merge { shards }) => cmd_merge(&cli.common, &shards),
        Some(Command::Aggregate { dir }) => cmd_aggregate(&cli.common, &dir),
        Some(Command::Boundary { threads }) => cmd_boundary(&cli.common, threads),
        None => cmd_campaign(&cli.common, &cli.campaign),
    }
}

fn cmd_check(c: &Common, json: bool) -> anyhow::Result<i32> {
    let (_, model) = envelope::load_model(config_path(c)?, &c.sets)?;
    let report = check::report(&model);
    if json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        outln!("{}", report.to_string().trim_end());
    }
    Ok(0)
}

fn cmd_campaign(c: &Common, a: &CampaignArgs) -> anyhow::Result<i32> {
    let mut doc = envelope::config::Document::load(config_path(c)?)?;
    doc.apply_sets(&c.sets)?;
    let overrides = envelope::campaign::Overrides {
        samples: a.samples,
        seed: a.seed,
    };
    let campaign_doc = doc.clone();
    let campaign = envelope::campaign::Campaign::new(doc, &overrides)?;
    // Sweeps are checked before any landing runs.
    envelope::envelope::boundary::sweeps(&campaign_doc)?;
    let out = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("envelopes").join(campaign.name()));
    let from_env = |k: &str| std::env::var(k).ok();
    let slurm = a.shard.as_deref() == Some("slurm");
    let shard = match a.shard.as_deref() {
        Some("slurm") => {
            Some(envelope::slurm::shard_from_env(from_env).map_err(anyhow::Error::msg)?)
        }
        Some(s) => Some(parse_shard(s)?),
        None => None,
    };
    let threads = match a.threads {
        Some(t) => Some(t),
        None if slurm => envelope::slurm::cpus_from_env(from_env).map_err(anyhow::Error::msg)?,
        None => None,
    };
    if let Some((k, n)) = shard {
        if n > campaign.cases {
            anyhow::bail!(
                "--shard {}/{n}: more shards than the {} samples",
                k + 1,
                campaign.cases
            );
        }
    }
    // Ctrl-C / SIGTERM: finish the landings in flight, keep every finished
    // chunk on disk, exit 130; `--resume` continues.
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))?;
    }
    let opts = envelope::campaign::RunOptions {
        out,
        threads: threads.unwrap_or(0),
        quiet: a.quiet,
        shard,
        resume: a.resume,
        stop: Some(stop),
    };
    let s = envelope::campaign::run(&campaign, &opts)?;
    if s.interrupted {
        eprintln!(
            "envelope: interrupted: {} landings are on disk in {}; rerun the same command with --resume to finish",
            s.landings,
            opts.out.display()
        );
        return Ok(130);
    }
    outln!(
        "{}: {} landings in {:.1} s ({:.1} landings/s on {} threads, {:.1} per core-second)",
        campaign.name(),
        s.landings,
        s.wall_time_s,
        s.landings_per_s,
        s.threads,
        s.landings_per_s / s.threads as f64
    );
    for (outcome, n) in &s.counts {
        outln!(
            "  {outcome:<18} {n:>8}  ({:.2} %)",
            100.0 * *n as f64 / s.landings as f64
        );
    }
    let mut files = s.files.clone();
    if shard.is_none() {
        let agg = envelope::envelope::aggregate(&opts.out, None)?;
        summarize(&agg, config_path(c)?, &c.sets)?;
        files.push(agg.path.clone());
        files.push(agg.sensitivity_path.clone());
        files.push(agg.worst_path.clone());
        let (points, boundary_files) = run_boundaries(&campaign_doc, &opts.out, opts.threads)?;
        files.extend(boundary_files);
        files.extend(envelope::envelope::plot(
            &opts.out,
            &campaign.name(),
            &agg,
            &points,
        )?);
    }
    for f in &files {
        outln!("  wrote {}", f.display());
    }
    Ok(0)
}

/// P(safe) with its bound and the worst landings, each with the command
/// that replays it.
fn summarize(
    agg: &envelope::envelope::Aggregate,
    config: &Path,
    sets: &[String],
) -> anyhow::Result<()> {
    let overall = &agg.rows[0];
    let p_safe = 1.0 - overall.p_failure();
    let bound = 1.0
        - envelope::envelope::interval::clopper_pearson_upper(overall.failures, overall.n, 0.05);
    outln!(
        "  P(safe) = {:.2} % ({} of {}), >= {:.2} % at 95 % confidence (one-sided Clopper-Pearson)",
        100.0 * p_safe,
        overall.n - overall.failures,
        overall.n,
        100.0 * bound
    );
    let criteria = std::iter::once("any_failure").chain(Outcome::FAILURES.iter().map(|m| m.name()));
    for mode in criteria {
        let mut drivers: Vec<_> = agg
            .sensitivity
            .iter()
            .filter(|r| r.method == "logistic" && r.target == mode && r.value.is_finite())
            .collect();
        drivers.sort_by(|a, b| b.value.abs().total_cmp(&a.value.abs()));
        if let Some(top) = drivers.first() {
            let list: Vec<String> = drivers
                .iter()
                .take(3)
                .map(|r| format!("{} ({:+.2})", r.input, r.value))
                .collect();
            outln!(
                "  {mode} is driven by {} (log-odds per std, {} landings, {} events)",
                list.join(", "),
                top.n,
                top.events
            );
        }
    }
    for h in &agg.histograms {
        if h.n > 0 {
            outln!(
                "  {:<26} least {:+8.3}, {} failed ({:.2} %), {} within {} of the boundary",
                h.column,
                h.min,
                h.below,
                100.0 * h.below as f64 / h.n as f64,
                h.near,
                envelope::envelope::NEAR_BOUNDARY
            );
        }
    }
    let per_mode = &overall.per_mode;
    let unsettled = per_mode[Outcome::Unsettled];
    if unsettled > 0 {
        outln!(
            "  {unsettled} landings did not settle by simulation.max_time_s: they have no \
             verdict of their own; raise max_time_s to decide them"
        );
    }
    let numeric = per_mode[Outcome::NumericalFailure];
    if numeric > 0 {
        outln!(
            "  {numeric} landings failed numerically (non-finite state or energy balance): they \
             have no margins; lower simulation.dt_s"
        );
    }
    outln!(
        "  worst landings per mode, by its margin (all {} in worst.parquet; replay with the command shown):",
        envelope::envelope::worst::WORST
    );
    for (mode, list) in &agg.worst.lists {
        for w in list.iter().take(SUMMARY_WORST) {
            let mut cmd = format!("envelope simulate --config {}", config.display());
            for s in sets {
                cmd.push_str(&format!(" --set '{s}'"));
            }
            for (k, v) in &w.inputs {
                cmd.push_str(&format!(" --set {k}={v:?}"));
            }
            outln!(
                "    {:<18} #{:<6} margin {:+8.3}  outcome {}",
                mode.name(),
                w.sample_id,
                w.margin,
                w.outcome
            );
            outln!("      {cmd}");
        }
    }
    Ok(())
}

/// Worst landings per mode printed in the summary.
const SUMMARY_WORST: usize = 3;

/// Run the sweeps of `doc` into `dir/boundary.parquet`; prints each curve.
fn run_boundaries(
    doc: &envelope::config::Document,
    dir: &Path,
    threads: usize,
) -> anyhow::Result<(Vec<envelope::envelope::boundary::Point>, Vec<PathBuf>)> {
    let sweeps = envelope::envelope::boundary::sweeps(doc)?;
    if sweeps.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let start = std::time::Instant::now();
    let mut points = Vec::new();
    for s in &sweeps {
        points.extend(pool.install(|| s.run(doc))?);
    }
    let landings: u64 = points.iter().map(|p| p.landings).sum();
    outln!(
        "  boundaries: {} points, {landings} landings in {:.1} s",
        points.len(),
        start.elapsed().as_secs_f64()
    );
    for p in &points {
        let series = if p.series.is_empty() {
            String::new()
        } else {
            format!("{} = {:<6} ", p.series, p.series_value)
        };
        let flags = [
            (p.non_monotonic, " non-monotonic"),
            (p.fails_at_min, " fails at y_min"),
            (p.safe_at_max, " safe to y_max"),
        ]
        .iter()
        .filter(|(f, _)| *f)
        .map(|(_, s)| *s)
        .collect::<String>();
        outln!(
            "    {}{} = {:<8} critical {} = {:.4}{flags}",
            series,
            p.x,
            p.x_value,
            p.y,
            p.y_critical
        );
    }
    std::fs::create_dir_all(dir)?;
    let path = dir.join("boundary.parquet");
    let meta = vec![
        (
            "envelope.version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("envelope.config".to_string(), doc.to_toml()),
    ];
    envelope::envelope::boundary::write_replacing(&path, "sweep", &points, &meta)?;
    let mut files = vec![path];
    files.extend(plot_boundaries(doc, dir, &points)?);
    Ok((points, files))
}

/// Critical y against x, one line per series value, per sweep.
fn plot_boundaries(
    doc: &envelope::config::Document,
    dir: &Path,
    points: &[envelope::envelope::boundary::Point],
) -> anyhow::Result<Vec<PathBuf>> {
    let mut names: Vec<&str> = points.iter().map(|p| p.boundary.as_str()).collect();
    names.dedup();
    let mut files = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let pts: Vec<_> = points.iter().filter(|p| p.boundary == *name).collect();
        let mut series: Vec<f64> = pts.iter().map(|p| p.series_value).collect();
        series.dedup_by(|a, b| a == b || (a.is_nan() && b.is_nan()));
        let data: Vec<(String, Vec<f64>, Vec<f64>)> = series
            .iter()
            .map(|s| {
                let of: Vec<_> = pts
                    .iter()
                    .filter(|p| p.series_value == *s || (s.is_nan() && p.series_value.is_nan()))
                    .collect();
                let label = if s.is_nan() {
                    pts[0].y.clone()
                } else {
                    format!("{} = {s}", pts[0].series)
                };
                (
                    label,
                    of.iter().map(|p| p.x_value).collect(),
                    of.iter().map(|p| p.y_critical).collect(),
                )
            })
            .collect();
        let panel = envelope::plot::Panel {
            y_label: format!("critical {}", pts[0].y),
            series: data
                .iter()
                .map(|(l, x, y)| envelope::plot::Series {
                    label: l.clone(),
                    x,
                    y,
                })
                .collect(),
        };
        files.extend(envelope::plot::line_figure(
            &dir.join(format!("boundary_{k}")),
            &format!("{}: {name} ({})", doc.name(), pts[0].criterion),
            &pts[0].x,
            &[panel],
        )?);
    }
    Ok(files)
}

fn cmd_boundary(c: &Common, threads: Option<usize>) -> anyhow::Result<i32> {
    let mut doc = envelope::config::Document::load(config_path(c)?)?;
    doc.apply_sets(&c.sets)?;
    envelope::build_model(&doc)?;
    let dir = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("envelopes").join(doc.name()));
    let (_, files) = run_boundaries(&doc, &dir, threads.unwrap_or(0))?;
    if files.is_empty() {
        anyhow::bail!(
            "{} has no [[boundary]] tables to sweep",
            config_path(c)?.display()
        );
    }
    for f in files {
        outln!("  wrote {}", f.display());
    }
    Ok(0)
}

fn cmd_aggregate(c: &Common, dir: &Path) -> anyhow::Result<i32> {
    let config = match &c.config {
        Some(p) => {
            let mut doc = envelope::config::Document::load(p)?;
            doc.apply_sets(&c.sets)?;
            Some(doc.table)
        }
        None => None,
    };
    let agg = envelope::envelope::aggregate(dir, config.as_ref())?;
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let plots = envelope::envelope::plot(dir, &name, &agg, &[])?;
    outln!(
        "{}: {} envelope rows from {} landings",
        dir.display(),
        agg.rows.len(),
        agg.landings
    );
    outln!("  wrote {}", agg.path.display());
    outln!("  wrote {}", agg.sensitivity_path.display());
    outln!("  wrote {}", agg.worst_path.display());
    for f in plots {
        outln!("  wrote {}", f.display());
    }
    Ok(0)
}

fn cmd_merge(c: &Common, shards: &[PathBuf]) -> anyhow::Result<i32> {
    let out = c
        .out
        .clone()
        .ok_or_else(|| anyhow::anyhow!("merge needs --out DIR for the merged runs.parquet"))?;
    match envelope::campaign::merge(&out, shards) {
        Ok(s) => {
            outln!("merged {} shards: {} landings", shards.len(), s.landings);
            for (outcome, n) in &s.counts {
                outln!("  {outcome:<18} {n:>8}");
            }
            for f in &s.files {
                outln!("  wrote {}", f.display());
            }
            Ok(0)
        }
        Err(e) => Err(anyhow::anyhow!("merge: {e}")),
    }
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    std::path::absolute(p).map_err(|e| anyhow::anyhow!("cannot resolve {}: {e}", p.display()))
}

fn cmd_slurm(c: &Common, a: &CampaignArgs, s: SlurmArgs) -> anyhow::Result<i32> {
    let mut doc = envelope::config::Document::load(config_path(c)?)?;
    doc.apply_sets(&c.sets)?;
    if let Some(n) = a.samples {
        doc.apply_sets(&[format!("campaign.samples={n}")])?;
    }
    if let Some(seed) = a.seed {
        doc.apply_sets(&[format!("campaign.seed={seed}")])?;
    }
    if !doc.table.contains_key("name") {
        doc.table
            .insert("name".into(), toml::Value::String(doc.stem.clone()));
    }
    // The whole campaign is validated before anything is written.
    let campaign =
        envelope::campaign::Campaign::new(doc.clone(), &envelope::campaign::Overrides::default())?;
    envelope::envelope::boundary::sweeps(&doc)?;
    if s.tasks == 0 || s.tasks > campaign.cases {
        anyhow::bail!(
            "--tasks {}: give 1 to {} tasks (the campaign's samples); each task should run \
             thousands of landings",
            s.tasks,
            campaign.cases
        );
    }
    if s.cpus_per_task == 0 {
        anyhow::bail!("--cpus-per-task 0: give at least 1");
    }
    if let Some(t) = &s.time {
        envelope::slurm::check_time(t).map_err(anyhow::Error::msg)?;
    }
    if let Some(p) = &s.partition {
        if p.is_empty() || p.contains(char::is_whitespace) {
            anyhow::bail!("--partition {p:?}: expected a partition name");
        }
    }
    let out = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("envelopes").join(campaign.name()));
    let plan = envelope::slurm::Plan {
        name: campaign.name(),
        binary: std::env::current_exe()?,
        out: absolute(&out)?,
        tasks: s.tasks,
        partition: s.partition,
        time: s.time,
        cpus_per_task: s.cpus_per_task,
    };
    let dir = plan.dir();
    std::fs::create_dir_all(dir.join("logs"))
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    std::fs::write(plan.config(), doc.to_toml())?;
    let array = dir.join("array.sbatch");
    let merge = dir.join("merge.sbatch");
    std::fs::write(&array, plan.array_script())?;
    std::fs::write(&merge, plan.merge_script())?;
    let per_task = campaign.cases.div_ceil(plan.tasks);
    outln!(
        "{}: {} landings in {} tasks (about {} each, {} CPUs per task)",
        plan.name,
        campaign.cases,
        plan.tasks,
        per_task,
        plan.cpus_per_task
    );
    outln!("  wrote {}", plan.config().display());
    outln!("        {}", array.display());
    outln!("        {}", merge.display());
    if !s.submit {
        outln!("submit with:");
        outln!("  jid=$(sbatch --parsable {})", array.display());
        outln!(
            "  sbatch --dependency=afterok:${{jid%%;*}} {}",
            merge.display()
        );
        return Ok(0);
    }
    let sbatch = |args: &[&str]| -> anyhow::Result<String> {
        let o = std::process::Command::new("sbatch")
            .args(args)
            .output()
            .map_err(|e| anyhow::anyhow!("cannot run sbatch ({e}): is Slurm installed here?"))?;
        if !o.status.success() {
            anyhow::bail!(
                "sbatch {} failed: {}",
                args.join(" "),
                String::from_utf8_lossy(&o.stderr).trim()
            );
        }
        let id = String::from_utf8_lossy(&o.stdout).trim().to_string();
        Ok(id.split(';').next().unwrap_or("").to_string())
    };
    let array_str = array.to_string_lossy();
    let merge_str = merge.to_string_lossy();
    let array_id = sbatch(&["--parsable", &array_str])?;
    let dep = format!("--dependency=afterok:{array_id}");
    let merge_id = sbatch(&["--parsable", &dep, &merge_str])?;
    outln!("array job: {array_id}");
    outln!("merge job: {merge_id}");
    outln!("watch with: squeue -j {array_id},{merge_id}");
    outln!("logs in {}", dir.join("logs").display());
    outln!(
        "a failed task K reruns alone with: sbatch --array=K {}",
        array.display()
    );
    Ok(0)
}

fn cmd_gear(c: &Common) -> anyhow::Result<i32> {
    use envelope::gear_analysis::{output, Analysis};
    let mut doc = envelope::config::Document::load(config_path(c)?)?;
    doc.apply_sets(&c.sets)?;
    let analysis = Analysis::from_document(&doc)?;
    let dir = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("envelopes").join(&analysis.name).join("gear"));
    std::fs::create_dir_all(&dir)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    let start = std::time::Instant::now();
    let results = analysis.run();
    let wall = start.elapsed().as_secs_f64();
    let meta = vec![
        (
            "envelope.version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("envelope.config".to_string(), doc.to_toml()),
    ];
    let mut paths = output::write_tables(&dir, &analysis, &results, &meta)?;
    paths.extend(output::plots(&dir, &analysis, &results)?);
    outln!(
        "{}: {} cases in {:.2} s",
        analysis.name,
        results.len(),
        wall
    );
    outln!("  azimuth  angle  friction  max energy  limiting     slid  iterations/step");
    for r in &results {
        let k = &r.capability;
        outln!(
            "  {:>7.1}  {:>5.1}  {:>8.2}  {:>8.2} J  {:<11}  {:<4}  {:.1} (max {}){}",
            k.case.surface_azimuth_deg,
            k.case.surface_angle_deg,
            k.case.friction_coefficient,
            k.max_energy_j,
            k.limiting_member,
            if k.footpad_slid { "yes" } else { "no" },
            k.mean_iterations,
            k.max_iterations,
            if k.status == "stroke_limit" {
                String::new()
            } else {
                format!("  [{}]", k.status)
            }
        );
    }
    for p in paths {
        outln!("  wrote {}", p.display());
    }
    let failed = results
        .iter()
        .filter(|r| r.capability.status == "no_convergence")
        .count();
    Ok(if failed > 0 { 1 } else { 0 })
}

fn cmd_simulate(c: &Common, compare_rigid: bool) -> anyhow::Result<i32> {
    let (doc, model) = envelope::load_model(config_path(c)?, &c.sets)?;
    let dir = c.out.clone().unwrap_or_else(|| {
        PathBuf::from("envelopes")
            .join(&model.name)
            .join("simulate")
    });
    std::fs::create_dir_all(&dir)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    let mut rec = Recorder::for_model(&model);
    let start = std::time::Instant::now();
    let result = simulate(&model, Some(&mut rec));
    let wall = start.elapsed().as_secs_f64();
    let mut json = result.to_json();
    if let serde_json::Value::Object(map) = &mut json {
        map.insert("config".into(), model.name.clone().into());
        map.insert("wall_time_s".into(), wall.into());
        map.insert("dt_s".into(), model.sim.dt_s.into());
    }
    let result_path = dir.join("result.json");
    std::fs::write(&result_path, serde_json::to_string_pretty(&json)?)?;
    let meta = vec![
        (
            "envelope.version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("envelope.config".to_string(), doc.to_toml()),
    ];
    let ts_path = dir.join("timeseries.parquet");
    rec.write_parquet(&ts_path, &meta)?;
    let mut figures = plot::landing_figures(&dir, &model.name, &rec, model.lander.legs.len())?;
    let mut rigid_summary = None;
    if compare_rigid {
        if model.lander.flexible.is_none() {
            anyhow::bail!(
                "--compare-rigid needs a flexible body: set body.flexible.enabled = true \
                 (e.g. configs/mars-flexible.toml)"
            );
        }
        let mut rigid_model = model.clone();
        rigid_model.lander.flexible = None;
        let mut rigid_rec = Recorder::for_model(&rigid_model);
        let rigid = simulate(&rigid_model, Some(&mut rigid_rec));
        figures.extend(plot::compare_rigid(
            &dir,
            &model.name,
            &rec,
            &rigid_rec,
            &model.lander.output_points,
        )?);
        rigid_summary = Some(rigid);
    }
    outln!("{}: {}", model.name, result.outcome.name());
    outln!(
        "  margin   {:.3} m / {:.2} deg (least over the landing)",
        result.min_stability_margin_m,
        result.min_stability_margin_deg
    );
    outln!(
        "  peak g   {:.2} g at the c.g. (normal {:.2}, lateral {:.2})",
        result.peak_cg_accel_g,
        result.peak_normal_accel_g,
        result.peak_lateral_accel_g
    );
    for (p, k) in model.lander.output_points.iter().zip(&result.output_points) {
        outln!(
            "  {}  peak {:.2} g (normal {:.2}, lateral {:.2})",
            p.name,
            k.peak_accel_g,
            k.peak_normal_accel_g,
            k.peak_lateral_accel_g
        );
    }
    outln!(
        "  stroke   {:.1} % of available (max over struts)",
        100.0 * result.max_stroke_fraction
    );
    let margins: Vec<String> = Outcome::with_margins()
        .filter_map(|m| result.margins.0[m].map(|v| format!("{} {v:+.3}", m.name())))
        .collect();
    if !margins.is_empty() {
        outln!("  margins  {} (negative: failed)", margins.join(", "));
    }
    if let Some(r) = &rigid_summary {
        outln!(
            "  rigid    {}: peak g {:.2} at the c.g., stroke {:.1} %{}",
            r.outcome.name(),
            r.peak_cg_accel_g,
            100.0 * r.max_stroke_fraction,
            r.output_points
                .iter()
                .zip(&model.lander.output_points)
                .map(|(k, p)| format!(", {} {:.2} g", p.name, k.peak_accel_g))
                .collect::<String>()
        );
    }
    outln!(
        "  time     {:.3} s simulated in {} steps ({:.3} s wall){}",
        result.simulated_time_s,
        result.steps,
        wall,
        if result.settled {
            format!(", settled at {:.3} s", result.settle_time_s)
        } else {
            String::new()
        }
    );
    outln!(
        "  energy   balance error {:.3} %",
        100.0 * result.energy_error_fraction
    );
    outln!("  wrote    {}", result_path.display());
    outln!("           {}", ts_path.display());
    for f in figures {
        outln!("           {}", f.display());
    }
    Ok(0)
}
