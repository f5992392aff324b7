//! Slurm job arrays: a campaign split into `--shard K/N` tasks, one per
//! array task, and a merge job that depends on the array.
//!
//! * `--shard slurm` reads K and N from `SLURM_ARRAY_TASK_ID` (relative to
//!   `SLURM_ARRAY_TASK_MIN`) and `SLURM_ARRAY_TASK_COUNT`, and the threads
//!   from `SLURM_CPUS_PER_TASK`.
//! * `envelope slurm` writes `OUT/slurm/array.sbatch` (tasks `1-N`, each
//!   writing `OUT/shards/shard_K_of_N`, resuming an interrupted shard and
//!   skipping a finished one, so a rerun of a failed task redoes that shard
//!   only) and `OUT/slurm/merge.sbatch` (`envelope merge`, then `envelope
//!   aggregate` for the envelope tables), with the resolved config beside
//!   them in `OUT/slurm/config.toml`. When the config has `[[boundary]]`
//!   tables the merge job runs them (`envelope boundary`, on its CPUs)
//!   before the envelope tables, so that the plots draw them.
//! * A subset-simulation campaign runs its levels as array steps. Each
//!   level is a barrier (its threshold and seeds come from the whole level
//!   before); within a level the points (level 0) or the chains are
//!   independent given the level's plan, so `OUT/slurm/level.sbatch J`
//!   is an array of `N` tasks, each `--level J --shard K/N`, writing
//!   `OUT/levels/<mode>/level_J/shard_K_of_N.parquet`. The arrays of levels
//!   0 to `max_levels` are submitted in a chain (`afterok` on the one
//!   before; a level past every mode's last finds nothing to run and ends
//!   at once), then `OUT/slurm/subset.sbatch`, which replays the levels
//!   from their files and writes `runs.parquet`, `reliability.parquet` and
//!   `report.html`. A failed task K of level J reruns alone with `sbatch
//!   --array=K level.sbatch J` (its file is rewritten, the same rows).

use std::path::{Path, PathBuf};

/// `--shard slurm` ⇒ 0-based `(k, n)` from the array variables, read
/// through `get` (the environment, or a map in tests).
pub fn shard_from_env(get: impl Fn(&str) -> Option<String>) -> Result<(u64, u64), String> {
    let read = |name: &str| -> Result<Option<u64>, String> {
        match get(name) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse()
                .map(Some)
                .map_err(|_| format!("--shard slurm: {name}={v:?} is not a whole number")),
        }
    };
    let missing = |name: &str| {
        format!(
            "--shard slurm: {name} is not set: run inside a Slurm job array \
             (sbatch --array=1-N, e.g. the script `envelope slurm` writes) or give --shard K/N"
        )
    };
    let id = read("SLURM_ARRAY_TASK_ID")?.ok_or_else(|| missing("SLURM_ARRAY_TASK_ID"))?;
    let count = read("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| missing("SLURM_ARRAY_TASK_COUNT"))?;
    // Slurm sets the array's first index; without it assume 1-based ids
    // (0 can only be a 0-based array).
    let min = read("SLURM_ARRAY_TASK_MIN")?.unwrap_or(if id == 0 { 0 } else { 1 });
    if count == 0 || id < min || id - min >= count {
        return Err(format!(
            "--shard slurm: task {id} is outside an array of {count} tasks starting at {min} \
             (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT, SLURM_ARRAY_TASK_MIN)"
        ));
    }
    Ok((id - min, count))
}

/// Threads from `SLURM_CPUS_PER_TASK`, if set.
pub fn cpus_from_env(get: impl Fn(&str) -> Option<String>) -> Result<Option<usize>, String> {
    match get("SLURM_CPUS_PER_TASK") {
        None => Ok(None),
        Some(v) => match v.trim().parse::<usize>() {
            Ok(n) if n > 0 => Ok(Some(n)),
            _ => Err(format!(
                "SLURM_CPUS_PER_TASK={v:?} is not a positive whole number (or give --threads)"
            )),
        },
    }
}

/// What the two batch scripts need.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Campaign name (job names).
    pub name: String,
    /// The `envelope` binary (on the shared file system).
    pub binary: PathBuf,
    /// Output folder (shared).
    pub out: PathBuf,
    /// Array tasks (shards).
    pub tasks: u64,
    /// Partition, if any.
    pub partition: Option<String>,
    /// Time limit per task, `[D-]HH:MM:SS`.
    pub time: Option<String>,
    /// CPUs per task (the threads of each shard).
    pub cpus_per_task: u32,
    /// The config has `[[boundary]]` tables (run by the merge job).
    pub boundaries: bool,
}

/// Check a Slurm time limit: `HH:MM:SS` or `D-HH:MM:SS`.
pub fn check_time(t: &str) -> Result<(), String> {
    let (days, hms) = match t.split_once('-') {
        Some((d, rest)) => (Some(d), rest),
        None => (None, t),
    };
    let parts: Vec<&str> = hms.split(':').collect();
    let num = |s: &str| !s.is_empty() && s.len() <= 2 && s.chars().all(|c| c.is_ascii_digit());
    let ok = days.is_none_or(|d| !d.is_empty() && d.chars().all(|c| c.is_ascii_digit()))
        && parts.len() == 3
        && parts.iter().all(|p| num(p))
        && parts[1].parse::<u32>().is_ok_and(|m| m < 60)
        && parts[2].parse::<u32>().is_ok_and(|s| s < 60);
    if ok {
        Ok(())
    } else {
        Err(format!(
            "--time {t:?}: expected HH:MM:SS or D-HH:MM:SS, e.g. --time 02:00:00"
        ))
    }
}

/// Single-quote a path or word for bash.
pub fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn q(p: &Path) -> String {
    quote(&p.to_string_lossy())
}

impl Plan {
    /// Folder of the scripts, the resolved config and the logs.
    pub fn dir(&self) -> PathBuf {
        self.out.join("slurm")
    }

    /// The resolved config the tasks read.
    pub fn config(&self) -> PathBuf {
        self.dir().join("config.toml")
    }

    /// Output folder of shard `k` (1-based).
    pub fn shard_dir(&self, k: u64) -> PathBuf {
        self.out
            .join("shards")
            .join(format!("shard_{k}_of_{}", self.tasks))
    }

    fn header(&self, job: &str, log: &str) -> String {
        let mut s = String::from("#!/bin/bash\n");
        s += &format!("#SBATCH --job-name={job}\n");
        s += &format!("#SBATCH --cpus-per-task={}\n", self.cpus_per_task);
        if let Some(t) = &self.time {
            s += &format!("#SBATCH --time={t}\n");
        }
        if let Some(p) = &self.partition {
            s += &format!("#SBATCH --partition={p}\n");
        }
        s += &format!(
            "#SBATCH --output={}\n",
            self.dir().join("logs").join(log).display()
        );
        s
    }

    /// The header of an array of `tasks` tasks.
    fn array_header(&self, job: &str, log: &str) -> String {
        let mut s = self.header(job, log);
        s.insert_str(
            s.find("#SBATCH --cpus").unwrap_or(0),
            &format!("#SBATCH --array=1-{}\n", self.tasks),
        );
        s
    }

    /// The job-array script: one shard per task.
    pub fn array_script(&self) -> String {
        let n = self.tasks;
        let mut s = self.array_header(
            &format!("envelope-{}", self.name),
            &format!("shard_%a_of_{n}.out"),
        );
        s += &format!(
            r#"# Campaign {name}: shard K of {n} per array task, into {shards}/shard_K_of_{n}.
# A task that failed or hit its time limit is rerun alone with
#   sbatch --array=K {script}
# and resumes that shard only; a finished shard is skipped.
set -euo pipefail
k="${{SLURM_ARRAY_TASK_ID:?run this script with sbatch --array}}"
shard={shards}/"shard_${{k}}_of_{n}"
if [ -e "$shard/manifest.json" ]; then
  echo "shard $k/{n} is complete in $shard"
  exit 0
fi
resume=()
if [ -e "$shard/progress.json" ]; then
  resume=(--resume)
fi
exec {bin} --config {config} --shard slurm --quiet --out "$shard" "${{resume[@]}}"
"#,
            name = self.name,
            shards = q(&self.out.join("shards")),
            script = q(&self.dir().join("array.sbatch")),
            bin = q(&self.binary),
            config = q(&self.config()),
        );
        s
    }

    /// A subset-simulation level's array (module doc): the level is the
    /// script's argument.
    pub fn level_script(&self) -> String {
        let n = self.tasks;
        let mut s = self.array_header(
            &format!("envelope-{}-level", self.name),
            &format!("level_job_%A_task_%a_of_{n}.out"),
        );
        s += &format!(
            r#"# Campaign {name}: subset simulation, shard K of {n} of level J (the
# script's argument), after every shard of the levels below, into
# {levels}/<mode>/level_J/shard_K_of_{n}.parquet.
# A task that failed reruns alone with
#   sbatch --array=K {script} J
set -euo pipefail
level="${{1:?give the level: sbatch {script} J}}"
exec {bin} --config {config} --quiet --out {out} --level "$level" --shard slurm
"#,
            name = self.name,
            levels = q(&self.out.join("levels")),
            script = q(&self.dir().join("level.sbatch")),
            bin = q(&self.binary),
            config = q(&self.config()),
            out = q(&self.out),
        );
        s
    }

    /// A subset-simulation campaign's closing job (module doc).
    pub fn subset_script(&self) -> String {
        let mut s = self.header(&format!("envelope-{}", self.name), "subset.out");
        s += &format!(
            r#"# Campaign {name}: subset simulation, the estimates. Submitted after the
# last level's array (afterok): replays every level from its files (a
# level not on disk runs here, on this job's CPUs), then writes
# runs.parquet, reliability.parquet and report.html.
set -euo pipefail
exec {bin} --config {config} --quiet --out {out} --threads "${{SLURM_CPUS_PER_TASK:-1}}"
"#,
            name = self.name,
            bin = q(&self.binary),
            config = q(&self.config()),
            out = q(&self.out),
        );
        s
    }

    /// The merge job: after every array task succeeded.
    pub fn merge_script(&self) -> String {
        let mut s = self.header(&format!("envelope-{}-merge", self.name), "merge.out");
        let shards: Vec<String> = (1..=self.tasks).map(|k| q(&self.shard_dir(k))).collect();
        s += &format!(
            r#"# Campaign {name}: join the {n} shards into {out}/runs.parquet, then the
# envelope tables, boundaries from the Monte Carlo data, sensitivities and
# plots. Submitted with --dependency=afterok:<array job id>.
set -euo pipefail
{bin} merge --out {out} \
  {shards}
{boundary}{bin} aggregate {out} --config {config}
"#,
            boundary = if self.boundaries {
                format!(
                    "# The [[boundary]] sweeps and adaptive designs, on this job's CPUs.\n\
                     {} boundary --config {} --out {} --threads \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
                    q(&self.binary),
                    q(&self.config()),
                    q(&self.out)
                )
            } else {
                String::new()
            },
            name = self.name,
            n = self.tasks,
            out = q(&self.out),
            bin = q(&self.binary),
            config = q(&self.config()),
            shards = shards.join(" \\\n  "),
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| m.get(k).cloned()
    }

    #[test]
    fn shard_from_the_array_variables() {
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]);
        assert_eq!(shard_from_env(e), Ok((2, 4)));
        // 0-based arrays work too.
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
        ]);
        assert_eq!(shard_from_env(e), Ok((0, 4)));
        let missing = shard_from_env(env(&[("SLURM_ARRAY_TASK_COUNT", "4")])).unwrap_err();
        assert!(
            missing.contains("SLURM_ARRAY_TASK_ID is not set"),
            "{missing}"
        );
        let missing = shard_from_env(env(&[("SLURM_ARRAY_TASK_ID", "1")])).unwrap_err();
        assert!(missing.contains("SLURM_ARRAY_TASK_COUNT"), "{missing}");
        let bad = shard_from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]))
        .unwrap_err();
        assert!(bad.contains("not a whole number"), "{bad}");
        let outside = shard_from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]))
        .unwrap_err();
        assert!(outside.contains("outside"), "{outside}");
    }

    #[test]
    fn cpus_from_the_task_variable() {
        assert_eq!(cpus_from_env(env(&[])), Ok(None));
        assert_eq!(
            cpus_from_env(env(&[("SLURM_CPUS_PER_TASK", "8")])),
            Ok(Some(8))
        );
        assert!(cpus_from_env(env(&[("SLURM_CPUS_PER_TASK", "0")])).is_err());
    }

    #[test]
    fn time_limits() {
        for ok in ["02:00:00", "1-12:00:00", "00:05:30"] {
            assert!(check_time(ok).is_ok(), "{ok}");
        }
        for bad in ["2h", "02:00", "00:61:00", "-1:00:00", "a-01:00:00"] {
            assert!(check_time(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn quoting_survives_spaces_and_quotes() {
        assert_eq!(quote("a b"), "'a b'");
        assert_eq!(quote("it's"), r"'it'\''s'");
    }
}
