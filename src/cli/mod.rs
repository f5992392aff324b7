//! Command-line interface: flags ⇒ commands, one file per command. Library
//! code has typed errors; only here do they become `anyhow` messages and
//! exit codes.

use std::path::{Path, PathBuf};

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use clap::{Args, Parser, Subcommand};

use envelope::config::check as check_report;
use envelope::io::plot;
use envelope::io::timeseries::Recorder;
use envelope::landing::outcome::Outcome;
use envelope::landing::simulate;

/// `println!` that returns an error instead of panicking when stdout is
/// closed; `main` treats a broken pipe as success (`envelope ... | head`).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)?
    }};
}

mod aggregate;
mod boundary;
mod campaign;
mod check;
mod gear;
mod merge;
mod simulate;
mod slurm;

use aggregate::cmd_aggregate;
use boundary::cmd_boundary;
use campaign::cmd_campaign;
use check::cmd_check;
use gear::cmd_gear;
use merge::cmd_merge;
use simulate::cmd_simulate;
use slurm::cmd_slurm;

/// Landing dynamics and stability envelopes for legged landers.
#[derive(Debug, Parser)]
#[command(name = "envelope", version, about, after_help = EXAMPLES)]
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
    /// Subset simulation: run level J (0 first) of the shard --shard
    /// gives, after every shard of the levels below; a run without
    /// --shard then closes the estimates from the levels on disk.
    #[arg(long, value_name = "J", requires = "shard")]
    level: Option<usize>,
    /// Continue an interrupted run in the output folder.
    #[arg(long, conflicts_with = "force")]
    resume: bool,
    /// Replace the outputs of another run (another config, seed or sample
    /// count) in the output folder; only envelope's own files are removed.
    #[arg(long)]
    force: bool,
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
    /// Validate everything the command would, print what it would run, and
    /// run nothing.
    #[arg(long, global = true)]
    dry_run: bool,
}

/// The examples `--help` ends with.
const EXAMPLES: &str = "Examples:
  envelope --config configs/mars.toml                      the campaign into envelopes/mars/
  envelope run --config configs/mars.toml --samples 200000 the same, explicitly, overnight size
  envelope run --config configs/mars.toml --resume         finish an interrupted campaign
  envelope --config configs/mars.toml --dry-run            what it would run, and how long
  envelope check --config configs/mars.toml                validate, print derived quantities
  envelope simulate --config configs/mars.toml --set touchdown.vertical_velocity_mps=3
  envelope simulate --from envelopes/mars --sample 1234    replay one row of a campaign
  envelope aggregate envelopes/mars                        recompute the envelope tables
  envelope slurm --config configs/mars.toml --tasks 64     a cluster job array and its merge";

#[derive(Debug, Subcommand)]
enum Command {
    /// The campaign (the explicit form of `envelope --config FILE ...`):
    /// landings, envelope tables, sweeps, plots and the summary.
    Run(CampaignArgs),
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
        /// Replay a row of the campaign in DIR (with --sample) from its
        /// embedded config; output in DIR/replay/ID unless --out.
        #[arg(long, value_name = "DIR", requires = "sample")]
        from: Option<PathBuf>,
        /// The sample_id to replay (with --from).
        #[arg(long, value_name = "ID", requires = "from")]
        sample: Option<u64>,
    },
    /// Run just the [[boundary]] sweeps and adaptive designs: boundary.parquet.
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
        /// Replace another run's outputs in --out (only envelope's own
        /// files are removed).
        #[arg(long)]
        force: bool,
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

/// Most worker threads a run takes, as a multiple of the machine's cores:
/// more only adds scheduling and memory, and thousands of threads make a
/// run slow to stop.
const MAX_THREADS_PER_CORE: usize = 4;

/// `--threads`: 1 to [`MAX_THREADS_PER_CORE`] × the cores (absent: all
/// cores).
fn check_threads(threads: Option<usize>) -> anyhow::Result<Option<usize>> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = MAX_THREADS_PER_CORE * cores;
    match threads {
        Some(0) => anyhow::bail!("--threads 0: give 1 to {max} (leave it out for all {cores} cores)"),
        Some(t) if t > max => anyhow::bail!(
            "--threads {t}: at most {max} ({MAX_THREADS_PER_CORE} per core on this {cores}-core machine)"
        ),
        t => Ok(t),
    }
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
        Some(Command::Simulate {
            compare_rigid,
            from,
            sample,
        }) => cmd_simulate(&cli.common, compare_rigid, from.zip(sample)),
        Some(Command::Gear) => cmd_gear(&cli.common),
        Some(Command::Slurm(s)) => cmd_slurm(&cli.common, &cli.campaign, s),
        Some(Command::Merge { shards, force }) => cmd_merge(&cli.common, &shards, force),
        Some(Command::Aggregate { dir }) => cmd_aggregate(&cli.common, &dir),
        Some(Command::Boundary { threads }) => cmd_boundary(&cli.common, threads),
        Some(Command::Run(a)) => cmd_campaign(&cli.common, &a),
        None => cmd_campaign(&cli.common, &cli.campaign),
    }
}

/// SIGINT and SIGTERM raise the returned flag, which every landing of this
/// process also looks at (`envelope::landing::interrupt`): a command stops
/// within a second, keeps what is finished, and exits 130.
fn interrupt() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop))?;
    }
    envelope::landing::interrupt::install(Arc::clone(&stop));
    Ok(stop)
}

/// Whether `e` is the library's interrupt.
fn is_interrupt(e: &anyhow::Error) -> bool {
    matches!(
        e.downcast_ref::<envelope::Error>(),
        Some(envelope::Error::Interrupted)
    )
}
