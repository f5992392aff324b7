//! `envelope slurm`: write (and submit) a Slurm job array and its merge job.

use super::*;

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    std::path::absolute(p).map_err(|e| anyhow::anyhow!("cannot resolve {}: {e}", p.display()))
}

/// The job-array flags against a campaign of `cases` landings.
fn check_slurm_args(s: &SlurmArgs, cases: u64) -> anyhow::Result<()> {
    if s.tasks == 0 || s.tasks > cases {
        anyhow::bail!(
            "--tasks {}: give 1 to {} tasks (the campaign's samples); each task should run \
             thousands of landings",
            s.tasks,
            cases
        );
    }
    if s.cpus_per_task == 0 {
        anyhow::bail!("--cpus-per-task 0: give at least 1");
    }
    if let Some(t) = &s.time {
        envelope::cluster::slurm::check_time(t).map_err(anyhow::Error::msg)?;
    }
    if let Some(p) = &s.partition {
        if p.is_empty() || p.contains(char::is_whitespace) {
            anyhow::bail!("--partition {p:?}: expected a partition name");
        }
    }
    Ok(())
}

/// `envelope slurm`: validate, write the scripts, submit.
pub fn cmd_slurm(c: &Common, a: &CampaignArgs, s: SlurmArgs) -> anyhow::Result<i32> {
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
    let study_plan = envelope::config::plan::StudyPlan::new(&doc)?;
    let study = envelope::envelope::validate::study(&study_plan, &Default::default())?;
    let campaign = study.campaign;
    let subset = campaign.subset.as_ref().map(|p| p.settings.max_levels);
    check_slurm_args(&s, campaign.cases)?;
    let out = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("envelopes").join(campaign.name()));
    let plan = envelope::cluster::slurm::Plan {
        name: campaign.name(),
        binary: std::env::current_exe()?,
        out: absolute(&out)?,
        tasks: s.tasks,
        partition: s.partition,
        time: s.time,
        cpus_per_task: s.cpus_per_task,
        boundaries: !study.sweeps.is_empty(),
    };
    let dir = plan.dir();
    if c.dry_run {
        outln!(
            "{}: {} landings in {} tasks; scripts would go to {} (dry run: nothing is written)",
            plan.name,
            campaign.cases,
            plan.tasks,
            dir.display()
        );
        return Ok(0);
    }
    envelope::io::fs::create_dir_all(&dir.join("logs"))?;
    envelope::io::fs::write(&plan.config(), study_plan.text())?;
    if let Some(max_levels) = subset {
        return subset_jobs(&plan, max_levels, s.submit);
    }
    let array = dir.join("array.sbatch");
    let merge = dir.join("merge.sbatch");
    envelope::io::fs::write(&array, plan.array_script())?;
    envelope::io::fs::write(&merge, plan.merge_script())?;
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
    let array_id = sbatch(&["--parsable".into(), array.to_string_lossy().into_owned()])?;
    let merge_id = sbatch(&[
        "--parsable".into(),
        format!("--dependency=afterok:{array_id}"),
        merge.to_string_lossy().into_owned(),
    ])?;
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

/// A subset-simulation campaign's jobs (one array per level, then the
/// estimates): write, and submit or say how.
fn subset_jobs(
    plan: &envelope::cluster::slurm::Plan,
    max_levels: usize,
    submit: bool,
) -> anyhow::Result<i32> {
    let level = plan.dir().join("level.sbatch");
    let job = plan.dir().join("subset.sbatch");
    envelope::io::fs::write(&level, plan.level_script())?;
    envelope::io::fs::write(&job, plan.subset_script())?;
    outln!(
        "{}: subset simulation, levels 0 to {max_levels} each an array of {} tasks ({} CPUs each), then the estimates",
        plan.name,
        plan.tasks,
        plan.cpus_per_task
    );
    outln!("  wrote {}", plan.config().display());
    outln!("        {}", level.display());
    outln!("        {}", job.display());
    if !submit {
        outln!("submit with (each level after the one before):");
        outln!("  jid=$(sbatch --parsable {} 0)", level.display());
        outln!(
            "  for j in $(seq 1 {max_levels}); do jid=$(sbatch --parsable --dependency=afterok:${{jid%%;*}} {} $j); done",
            level.display()
        );
        outln!(
            "  sbatch --dependency=afterok:${{jid%%;*}} {}",
            job.display()
        );
        return Ok(0);
    }
    let mut ids = Vec::new();
    let level_str = level.to_string_lossy().into_owned();
    for j in 0..=max_levels {
        let mut args = vec!["--parsable".to_string()];
        if let Some(prev) = ids.last() {
            args.push(format!("--dependency=afterok:{prev}"));
        }
        args.push(level_str.clone());
        args.push(j.to_string());
        ids.push(sbatch(&args)?);
    }
    let last = ids.last().cloned().unwrap_or_default();
    let id = sbatch(&[
        "--parsable".to_string(),
        format!("--dependency=afterok:{last}"),
        job.to_string_lossy().into_owned(),
    ])?;
    outln!("level jobs: {}", ids.join(","));
    outln!("subset job: {id}");
    outln!("watch with: squeue -j {},{id}", ids.join(","));
    outln!("logs in {}", plan.dir().join("logs").display());
    outln!(
        "a failed task K of level J reruns alone with: sbatch --array=K {} J",
        level.display()
    );
    Ok(0)
}

/// Run `sbatch`, returning the job id (`--parsable`).
fn sbatch(args: &[String]) -> anyhow::Result<String> {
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
}
