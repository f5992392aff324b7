//! Slurm: `--shard slurm` from the array variables, and the batch scripts
//! `envelope slurm` writes. The run against a real Slurm is `.ci/slurm.sh`.

mod common;

use std::process::Command;

fn envelope() -> Command {
    let mut c = common::envelope_bin();
    for k in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_CPUS_PER_TASK",
    ] {
        c.env_remove(k);
    }
    c
}

const SETS: [&str; 6] = [
    "--set",
    "campaign.samples=30",
    "--set",
    "simulation.max_time_s=1.0",
    "--set",
    "campaign.chunk_size=5",
];

#[test]
fn shard_slurm_reads_the_array_variables() {
    let dir = tempfile::tempdir().unwrap();
    // Without them: exit 2 naming the variable.
    let out = envelope()
        .arg("--config")
        .arg(common::config_path("mars"))
        .args(SETS)
        .args(["--shard", "slurm", "--quiet", "--out"])
        .arg(dir.path().join("none"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("SLURM_ARRAY_TASK_ID is not set"));
    // With them: the same rows as --shard 2/3, threads from the CPUs.
    let run = |name: &str, args: &[&str], env: &[(&str, &str)]| {
        let mut c = envelope();
        c.arg("--config")
            .arg(common::config_path("mars"))
            .args(SETS)
            .args(args)
            .args(["--quiet", "--out"])
            .arg(dir.path().join(name));
        for (k, v) in env {
            c.env(k, v);
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let stdout = run(
        "slurm",
        &["--shard", "slurm"],
        &[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_CPUS_PER_TASK", "1"),
        ],
    );
    assert!(stdout.contains("on 1 threads"), "{stdout}");
    run("plain", &["--shard", "2/3"], &[]);
    let manifest = |name: &str| -> serde_json::Value {
        serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(name).join("manifest.json")).unwrap(),
        )
        .unwrap()
    };
    assert_eq!(manifest("slurm")["shard"], manifest("plain")["shard"]);
    let bytes = |name: &str| std::fs::read(dir.path().join(name).join("runs.parquet")).unwrap();
    assert_eq!(bytes("slurm"), bytes("plain"));
}

#[test]
fn slurm_writes_an_array_and_a_dependent_merge() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("campaign dir");
    let o = envelope()
        .args(["slurm", "--config"])
        .arg(common::config_path("mars"))
        .args(SETS)
        .args([
            "--tasks",
            "4",
            "--cpus-per-task",
            "2",
            "--time",
            "01:30:00",
            "--partition",
            "short",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("--dependency=afterok:"), "{stdout}");
    let array = std::fs::read_to_string(out.join("slurm/array.sbatch")).unwrap();
    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).unwrap();
    for (script, needles) in [
        (
            &array,
            vec![
                "#SBATCH --array=1-4",
                "#SBATCH --cpus-per-task=2",
                "#SBATCH --time=01:30:00",
                "#SBATCH --partition=short",
                "--shard slurm",
                "--resume",
            ],
        ),
        (
            &merge,
            vec![
                "merge --out",
                "shard_4_of_4",
                "aggregate",
                "afterok",
                "boundary --config",
            ],
        ),
    ] {
        for n in needles {
            assert!(script.contains(n), "{n} in\n{script}");
        }
        assert!(script.contains(&*out.to_string_lossy()), "{script}");
    }
    for f in ["array.sbatch", "merge.sbatch"] {
        let ok = Command::new("bash")
            .arg("-n")
            .arg(out.join("slurm").join(f))
            .status()
            .unwrap();
        assert!(ok.success(), "bash -n {f}");
    }
    // The resolved config is what the tasks read.
    let config = std::fs::read_to_string(out.join("slurm/config.toml")).unwrap();
    assert!(config.contains("samples = 30"), "{config}");
    // Impossible requests exit 2 naming the flag.
    for (args, needle) in [
        (vec!["--tasks", "31"], "--tasks 31"),
        (vec!["--tasks", "2", "--time", "2h"], "--time"),
    ] {
        let o = envelope()
            .args(["slurm", "--config"])
            .arg(common::config_path("mars"))
            .args(SETS)
            .args(args)
            .arg("--out")
            .arg(dir.path().join("bad"))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains(needle));
    }
}

/// A subset-simulation campaign's levels are array steps: `--tasks 2`
/// writes `level.sbatch` (an array of two `--level J --shard slurm` tasks,
/// the level its argument) and `subset.sbatch` (the estimates, no shard),
/// both valid bash, and says how to chain levels 0 to `max_levels`.
#[test]
fn slurm_runs_a_subset_campaign_level_by_level() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("subset");
    let o = envelope()
        .args(["slurm", "--config"])
        .arg(common::config_path("mars"))
        .args(SETS)
        .args(["--set", "campaign.method=subset"])
        .args(["--set", "campaign.subset.max_levels=3", "--tasks", "2"])
        .args(["--cpus-per-task", "4", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("levels 0 to 3") && said.contains("seq 1 3"),
        "{said}"
    );
    let level = std::fs::read_to_string(out.join("slurm/level.sbatch")).unwrap();
    for n in [
        "#SBATCH --array=1-2",
        "#SBATCH --cpus-per-task=4",
        "--level \"$level\" --shard slurm",
        "config.toml",
    ] {
        assert!(level.contains(n), "{n} in\n{level}");
    }
    let job = std::fs::read_to_string(out.join("slurm/subset.sbatch")).unwrap();
    for n in ["#SBATCH --cpus-per-task=4", "--threads", "config.toml"] {
        assert!(job.contains(n), "{n} in\n{job}");
    }
    assert!(
        !job.contains("--shard") && !job.contains("--array"),
        "{job}"
    );
    assert!(!out.join("slurm/array.sbatch").exists());
    for script in ["level.sbatch", "subset.sbatch"] {
        let ok = Command::new("bash")
            .arg("-n")
            .arg(out.join("slurm").join(script))
            .status()
            .unwrap();
        assert!(ok.success(), "{script}");
    }
}
