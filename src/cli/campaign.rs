//! The campaign (no subcommand): run, aggregate, sweep, plot, summarise.

use super::boundary::print_boundaries;
use super::*;

pub fn cmd_campaign(c: &Common, a: &CampaignArgs) -> anyhow::Result<i32> {
    let mut doc = envelope::config::Document::load(config_path(c)?)?;
    doc.apply_sets(&c.sets)?;
    let overrides = envelope::campaign::Overrides {
        samples: a.samples,
        seed: a.seed,
        fixed_sets: false,
    };
    // Every section is checked before any landing runs.
    let plan = envelope::config::plan::StudyPlan::new(&doc)?;
    let study = envelope::envelope::validate::study(&plan, &overrides)?;
    let campaign = study.campaign;
    let out = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("envelopes").join(campaign.name()));
    let (shard, threads) = shard_and_threads(a, campaign.cases)?;
    if c.dry_run {
        return dry_run(&campaign, &study.sweeps, threads, shard);
    }
    // Ctrl-C / SIGTERM: finish the landings in flight, keep every finished
    // chunk on disk, exit 130; `--resume` continues.
    let stop = interrupt()?;
    let opts = envelope::campaign::RunOptions {
        out,
        threads: threads.unwrap_or(0),
        quiet: a.quiet,
        shard,
        resume: a.resume,
        force: a.force,
        stop: Some(Arc::clone(&stop)),
    };
    if campaign.subset.is_some() {
        return subset(&campaign, &opts, a.level);
    }
    if a.level.is_some() {
        anyhow::bail!(
            "--level runs one level of a subset simulation: the config's campaign.method is \
             not \"subset\" (a Monte Carlo campaign's shards need --shard K/N only)"
        );
    }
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
    let mut code = 0;
    if shard.is_none() {
        let Some(done) =
            envelope::envelope::post::finish(&plan, &opts.out, opts.threads, Some(&stop))?
        else {
            eprintln!(
                "envelope: interrupted after the landings: runs.parquet is complete in {}; rerun \
                 the same command with --resume to finish the tables and plots",
                opts.out.display()
            );
            return Ok(130);
        };
        summarize(&done.summary)?;
        print_boundaries(&done.points)?;
        // The finished run's list holds the landings' files too.
        for f in done.files {
            if !files.contains(&f) {
                files.push(f);
            }
        }
        code = report_requirements(&done.summary)?;
    }
    for f in &files {
        outln!("  wrote {}", f.display());
    }
    Ok(code)
}

/// `--dry-run`: the dispersion table, the landings and an estimate of the
/// time, from a few of the campaign's own landings timed on one thread
/// (nothing is written).
fn dry_run(
    campaign: &envelope::campaign::Campaign,
    sweeps: &[envelope::envelope::boundary::Sweep],
    threads: Option<usize>,
    shard: Option<Shard>,
) -> anyhow::Result<i32> {
    let spec = &campaign.spec;
    outln!(
        "{}: {} landings, sampler {}, seed {} (dry run: nothing runs or is written)",
        campaign.name(),
        campaign.cases,
        spec.sampler_name,
        spec.seed
    );
    outln!("  dispersed keys:");
    for d in &spec.dims {
        outln!(
            "    {:<52} {}{}",
            d.key,
            d.distribution,
            if d.relative {
                " x configured value"
            } else {
                ""
            }
        );
    }
    if let Some(plan) = &campaign.subset {
        // Landings: N at level 0 and N (1 − p0) per conditional level, for
        // each mode; the levels a run takes depend on the probability.
        let n = plan.settings.samples_per_level as f64;
        let per_level = n * (1.0 - plan.settings.p0);
        let names: Vec<&str> = plan.modes.iter().map(|m| m.name()).collect();
        outln!(
            "  subset simulation of {}: {} landings at level 0 and {:.0} per further level; each mode: {:.0} landings to reach p0^3 = {:.0e}, at most {:.0} over {} levels",
            names.join(", "),
            n,
            per_level,
            plan.modes.len() as f64 * (n + 3.0 * per_level),
            plan.settings.p0.powi(3),
            plan.modes.len() as f64 * (n + plan.settings.max_levels as f64 * per_level),
            plan.settings.max_levels
        );
        return Ok(0);
    }
    let range = envelope::campaign::shard_range(campaign.cases, shard);
    let sweep_landings: u64 = sweeps.iter().map(|s| s.landings()).sum();
    // Cases spread over the range (a sampler's first points are not a
    // fair draw: Sobol's start at the box's corners), until the budget.
    let cases = range.end - range.start;
    let stride = (cases / DRY_RUN_PROBE).max(1);
    let start = std::time::Instant::now();
    let mut ws = envelope::landing::Workspace::default();
    let mut probe = 0;
    for i in (range.start..range.end)
        .step_by(stride as usize)
        .take(DRY_RUN_PROBE as usize)
    {
        campaign.run_case(i, &mut ws);
        probe += 1;
        if start.elapsed().as_secs_f64() > DRY_RUN_BUDGET_S {
            break;
        }
    }
    let per_landing = start.elapsed().as_secs_f64() / probe.max(1) as f64;
    let threads =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let landings = range.end - range.start + if shard.is_none() { sweep_landings } else { 0 };
    outln!(
        "  {} landings here{}: about {:.0} s on {threads} threads ({:.2} ms per landing, timed on {probe})",
        landings,
        if sweep_landings > 0 && shard.is_none() {
            format!(" ({sweep_landings} of them in {} boundary sweeps)", sweeps.len())
        } else {
            String::new()
        },
        per_landing * landings as f64 / threads as f64,
        1e3 * per_landing
    );
    Ok(0)
}

/// Most landings `--dry-run` times for its estimate.
const DRY_RUN_PROBE: u64 = 32;

/// Seconds after which `--dry-run` stops timing landings.
const DRY_RUN_BUDGET_S: f64 = 3.0;

/// A 0-based shard `(k, n)`.
type Shard = (u64, u64);

/// `--shard` (K/N or from the Slurm array) and `--threads` (or the Slurm
/// task's CPUs) for a campaign of `cases` landings.
fn shard_and_threads(
    a: &CampaignArgs,
    cases: u64,
) -> anyhow::Result<(Option<Shard>, Option<usize>)> {
    let from_env = |k: &str| std::env::var(k).ok();
    let slurm = a.shard.as_deref() == Some("slurm");
    let shard = match a.shard.as_deref() {
        Some("slurm") => {
            Some(envelope::cluster::slurm::shard_from_env(from_env).map_err(anyhow::Error::msg)?)
        }
        Some(s) => Some(parse_shard(s)?),
        None => None,
    };
    let threads = match check_threads(a.threads)? {
        Some(t) => Some(t),
        None if slurm => {
            envelope::cluster::slurm::cpus_from_env(from_env).map_err(anyhow::Error::msg)?
        }
        None => None,
    };
    if let Some((k, n)) = shard {
        if n > cases {
            anyhow::bail!(
                "--shard {}/{n}: more shards than the {} samples",
                k + 1,
                cases
            );
        }
    }
    Ok((shard, threads))
}

/// Print each `[requirements]` verdict; exit code 1 if one is not met.
pub fn report_requirements(sum: &envelope::envelope::summary::Summary) -> anyhow::Result<i32> {
    let verdicts = &sum.requirements;
    for v in verdicts {
        let undecided = match v.numerical_failures {
            0 => String::new(),
            n => format!(" (and {n} numerical failures, counted as failing it)"),
        };
        outln!(
            "  requirement {}: required {:.6}, achieved {:.6}{undecided}: {}",
            v.key,
            v.required,
            v.achieved,
            if v.met { "met" } else { "NOT MET" }
        );
    }
    Ok(if verdicts.iter().all(|v| v.met) { 0 } else { 1 })
}

/// P(safe) with its bound, the drivers, the margins and the worst landings,
/// each with the command that replays it (the numbers of `summary.json`).
fn summarize(sum: &envelope::envelope::summary::Summary) -> anyhow::Result<()> {
    outln!(
        "  P(safe) = {:.2} % ({} of {}), >= {:.2} % at 95 % confidence (one-sided Clopper-Pearson)",
        100.0 * sum.p_safe,
        sum.safe,
        sum.landings,
        100.0 * sum.p_safe_lower_95
    );
    outln!("  P(safe) is over {}", sum.p_safe_box);
    let criteria = std::iter::once("any_failure").chain(Outcome::FAILURES.iter().map(|m| m.name()));
    for mode in criteria {
        if let Some(list) = sum.drivers.get(mode) {
            let text: Vec<String> = list
                .iter()
                .map(|d| format!("{} ({:+.2})", d.input, d.log_odds_per_std))
                .collect();
            let caveat = sum
                .driver_basis
                .get(mode)
                .map(|b| b.caveat())
                .filter(|c| !c.is_empty())
                .map_or(String::new(), |c| format!("; {c}"));
            outln!(
                "  {mode} is driven by {} (log-odds per std{caveat})",
                text.join(", ")
            );
        }
    }
    for m in &sum.margins {
        outln!(
            "  {:<26} least {:+8.3}, {} failed ({:.2} %), {} within {} of the boundary",
            m.column,
            m.least,
            m.failed,
            100.0 * m.failed as f64 / m.n as f64,
            m.near_boundary,
            envelope::envelope::NEAR_BOUNDARY
        );
    }
    let unsettled = sum.modes.get("unsettled").copied().unwrap_or(0);
    if unsettled > 0 {
        outln!(
            "  {unsettled} landings did not settle by simulation.max_time_s: they have no \
             verdict of their own; raise max_time_s to decide them"
        );
    }
    for f in &sum.sweep_numerical_failures {
        outln!(
            "  boundary {} at {} = {}: {} landings failed numerically (no verdict){}",
            f.boundary,
            f.x,
            f.x_value,
            f.numerical_failures,
            if f.near_numerical_failure {
                "; its crossing lies next to one"
            } else {
                ""
            }
        );
    }
    // Numerical failures have no margins; what cures them depends on the
    // stage that failed.
    for (stage, f) in &sum.numerical_failures {
        outln!(
            "  {} landings failed numerically in {stage} (no margins): {}",
            f.landings,
            f.advice
        );
        for command in f.replay.iter().take(SUMMARY_WORST) {
            outln!("    {command}");
        }
    }
    outln!(
        "  worst landings per mode, by its margin (all {} in worst.parquet and summary.json):",
        envelope::envelope::worst::WORST
    );
    for mode in Outcome::with_margins().map(|m| m.name()) {
        let Some(list) = sum.worst.get(mode) else {
            continue;
        };
        for w in list.iter().take(SUMMARY_WORST) {
            outln!(
                "    {:<18} #{:<6} margin {:+8.3}  outcome {:<18} {}",
                mode,
                w.sample_id,
                w.margin,
                w.outcome,
                w.replay
            );
        }
    }
    Ok(())
}

/// Worst landings per mode printed in the summary.
const SUMMARY_WORST: usize = 3;

/// `--level J --shard K/N` of a subset campaign: one shard of one level.
/// A subset campaign: one level's shard (`--level`) or every level; an
/// interrupt keeps the finished levels and exits 130.
fn subset(
    campaign: &envelope::campaign::Campaign,
    opts: &envelope::campaign::RunOptions,
    level: Option<usize>,
) -> anyhow::Result<i32> {
    let done = match level {
        Some(level) => subset_level(campaign, opts, level),
        None => subset_campaign(campaign, opts),
    };
    match done {
        Err(e) if is_interrupt(&e) => {
            eprintln!(
                "envelope: interrupted: the finished levels are on disk in {}; rerun the same \
                 command to go on from them",
                opts.out.join("levels").display()
            );
            Ok(130)
        }
        done => done,
    }
}

fn subset_level(
    campaign: &envelope::campaign::Campaign,
    opts: &envelope::campaign::RunOptions,
    level: usize,
) -> anyhow::Result<i32> {
    let r = envelope::campaign::reliability::run_level(campaign, opts, level)?;
    let (k, n) = opts.shard.unwrap_or((0, 1));
    if r.modes.is_empty() {
        outln!(
            "{}: subset level {level}, shard {}/{n}: nothing to run (every mode's estimate closed below level {level})",
            campaign.name(),
            k + 1
        );
    } else {
        let names: Vec<&str> = r.modes.iter().map(|m| m.name()).collect();
        outln!(
            "{}: subset level {level}, shard {}/{n}: {} landings of {}",
            campaign.name(),
            k + 1,
            r.landings,
            names.join(", ")
        );
    }
    for f in &r.files {
        outln!("  wrote {}", f.display());
    }
    Ok(0)
}

/// `method = "subset"`: the estimates per mode (`reliability.parquet`) and
/// every landing (`runs.parquet`); no envelopes (the rows are not an
/// independent sample).
fn subset_campaign(
    campaign: &envelope::campaign::Campaign,
    opts: &envelope::campaign::RunOptions,
) -> anyhow::Result<i32> {
    let r = envelope::envelope::report_subset::run(campaign, opts)?;
    outln!(
        "{}: subset simulation, {} landings ({} run now, {} replayed from {}) in {:.1} s on {} threads",
        campaign.name(),
        r.landings,
        r.landed,
        r.landings - r.landed,
        opts.out.join("levels").display(),
        r.wall_time_s,
        r.threads
    );
    for m in &r.modes {
        let e = &m.estimate;
        outln!(
            "  P({}) = {:.3e}, CoV {:.2} (chain and sibling-chain correlation included, levels taken as independent: a lower bound), \
             95 % interval [{:.3e}, {:.3e}], {} levels, {} landings{}{}",
            m.mode.name(),
            e.probability,
            e.cov,
            e.interval_95.0,
            e.interval_95.1,
            e.levels.len(),
            m.landings,
            if e.converged {
                String::new()
            } else {
                format!(
                    " (not converged: max_levels reached; P({}) is at most {:.3e}, the probability of the last level's threshold)",
                    m.mode.name(),
                    e.bound()
                )
            },
            if m.numerical_failures > 0 {
                format!(", {} numerical failures counted as failed", m.numerical_failures)
            } else {
                String::new()
            }
        );
    }
    outln!("  the rows are not an independent sample: no envelopes, P(safe) or sensitivities are written (report.html and reliability.parquet give the estimates)");
    for f in &r.files {
        outln!("  wrote {}", f.display());
    }
    Ok(0)
}
