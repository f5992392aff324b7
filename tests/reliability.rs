//! Nothing lost and nothing silently wrong: runs killed inside every phase
//! resume to byte-identical tables; truncated, garbled, swapped and foreign
//! parts are named, moved aside and redone; a held folder refuses a second
//! run; merge and aggregate refuse tables that do not match their
//! manifests; a folder of another run needs `--force`.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The small campaign of these tests, into `out`.
fn run(out: &Path, extra: &[&str]) -> Command {
    common::small_campaign(out, extra)
}

/// The same, told to stop at the fault point `at`.
fn run_until(out: &Path, at: &str, extra: &[&str]) -> Output {
    run(out, extra)
        .env(envelope::io::fault::KILL_AT, at)
        .output()
        .unwrap()
}

fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

const TABLES: [&str; 5] = [
    "runs.parquet",
    "envelope.parquet",
    "sensitivity.parquet",
    "worst.parquet",
    "boundary.parquet",
];

/// Every table of `a` equals `b`'s byte for byte, and so do their
/// summaries (but for the folder named in the replay commands).
fn same_tables(a: &Path, b: &Path, what: &str) {
    for t in TABLES {
        let (x, y) = (std::fs::read(a.join(t)), std::fs::read(b.join(t)));
        assert!(x.is_ok() && y.is_ok(), "{what}: {t} missing");
        assert!(x.unwrap() == y.unwrap(), "{what}: {t} differs");
    }
    let summary = |d: &Path| {
        std::fs::read_to_string(d.join("summary.json"))
            .unwrap_or_else(|_| panic!("{what}: no summary.json in {}", d.display()))
            .replace(&d.display().to_string(), "DIR")
    };
    assert_eq!(summary(a), summary(b), "{what}: summary.json differs");
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn killed_in_every_phase_then_resumed_gives_the_uninterrupted_tables() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("base");
    ok(run(&base, &[]).output().unwrap());
    for at in ["part:12", "join", "envelopes", "sweeps", "plots", "report"] {
        let out = dir.path().join(at.replace(':', "_"));
        let killed = run_until(&out, at, &[]);
        assert_eq!(killed.status.code(), None, "{at}: killed by SIGKILL");
        assert!(out.join("progress.json").exists(), "{at}: progress kept");
        ok(run(&out, &["--resume"]).output().unwrap());
        same_tables(&base, &out, at);
        assert!(!out.join("progress.json").exists(), "{at}: finished");
        let again = run(&out, &["--resume"]).output().unwrap();
        assert_eq!(again.status.code(), Some(2), "{at}: nothing left to resume");
    }
    // Ctrl-C in post-processing stops cleanly, exit 130, and resumes.
    let out = dir.path().join("int");
    let stopped = run_until(&out, "envelopes:int", &[]);
    assert_eq!(stopped.status.code(), Some(130), "{}", stderr(&stopped));
    assert!(stderr(&stopped).contains("--resume"));
    ok(run(&out, &["--resume"]).output().unwrap());
    same_tables(&base, &out, "SIGINT in envelopes");
}

/// The committed part starting at sample `first` (and its digest).
fn part(dir: &Path, first: u64) -> PathBuf {
    dir.join("parts").join(format!("{first:012}.parquet"))
}

#[test]
fn bad_parts_are_named_moved_aside_and_redone() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("base");
    ok(run(&base, &[]).output().unwrap());
    let cut = dir.path().join("cut");
    run_until(&cut, "part:24", &[]);
    let other = dir.path().join("other");
    run_until(&other, "part:0", &["--seed", "9"]);
    // Truncated, one byte flipped, copied over another, from another seed.
    let p6 = part(&cut, 6);
    let len = std::fs::metadata(&p6).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&p6)
        .unwrap()
        .set_len(len / 2)
        .unwrap();
    let mut bytes = std::fs::read(part(&cut, 12)).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 1;
    std::fs::write(part(&cut, 12), bytes).unwrap();
    std::fs::copy(part(&cut, 18), part(&cut, 24)).unwrap();
    std::fs::copy(part(&other, 0), part(&cut, 0)).unwrap();
    std::fs::copy(
        part(&other, 0).with_extension("json"),
        part(&cut, 0).with_extension("json"),
    )
    .unwrap();
    let resumed = ok(run(&cut, &["--resume"]).output().unwrap());
    let err = stderr(&resumed);
    for (first, why) in [
        (0, "another run"),
        (6, "changed"),
        (12, "changed"),
        (24, "changed"),
    ] {
        let name = format!("{first:012}.parquet");
        assert!(
            err.lines().any(|l| l.contains(&name) && l.contains(why)),
            "part {first} named ({why}): {err}"
        );
        assert!(
            cut.join("rejected").join(&name).exists(),
            "{name} moved aside"
        );
    }
    assert!(
        !err.contains("000000000018.parquet"),
        "a good part is reused"
    );
    same_tables(&base, &cut, "resumed over bad parts");
}

/// A part whose `.parquet` is gone while its digest stays is named as
/// missing (not the `rejected/` destination), its digest set aside, and
/// the resume recovers to the uninterrupted run's tables.
#[test]
fn a_missing_part_is_named_and_redone() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("base");
    ok(run(&base, &[]).output().unwrap());
    let cut = dir.path().join("cut");
    run_until(&cut, "part:12", &[]);
    assert!(part(&cut, 6).with_extension("json").exists());
    std::fs::remove_file(part(&cut, 6)).unwrap();
    let resumed = ok(run(&cut, &["--resume"]).output().unwrap());
    let err = stderr(&resumed);
    assert!(
        err.lines()
            .any(|l| l.contains("000000000006.parquet is missing")),
        "{err}"
    );
    assert!(cut.join("rejected").join("000000000006.json").exists());
    same_tables(&base, &cut, "resumed over a missing part");
}

#[test]
fn a_second_run_into_a_held_folder_exits_2_and_the_first_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let base = dir.path().join("base");
    ok(run(&base, &[]).output().unwrap());
    let out = dir.path().join("shared");
    // The first run stops itself (SIGSTOP) after its first part, holding
    // the folder; the second is refused; then the first goes on.
    let mut first = run(&out, &[])
        .env(envelope::io::fault::KILL_AT, "part:0:stop")
        .spawn()
        .unwrap();
    let lock = out.join(".envelope.lock");
    let t0 = std::time::Instant::now();
    while !part(&out, 0).with_extension("json").exists() {
        assert!(
            t0.elapsed().as_secs() < 60,
            "the first run never committed a part"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let second = run(&out, &["--seed", "8"]).output().unwrap();
    let pid = first.id().to_string();
    // Continue it only once it has stopped (state T), or it would stop for good.
    let stat = format!("/proc/{pid}/stat");
    while !std::fs::read_to_string(&stat)
        .unwrap_or_default()
        .rsplit(')')
        .next()
        .is_some_and(|rest| rest.trim_start().starts_with('T'))
    {
        assert!(t0.elapsed().as_secs() < 60, "the first run never stopped");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(Command::new("kill")
        .args(["-CONT", &pid])
        .status()
        .unwrap()
        .success());
    let first_status = first.wait().unwrap();
    assert!(first_status.success());
    assert_eq!(second.status.code(), Some(2), "{}", stderr(&second));
    assert!(
        stderr(&second).contains(&format!("pid {pid}")),
        "{}",
        stderr(&second)
    );
    assert!(lock.exists());
    same_tables(&base, &out, "the first run");
}

#[test]
fn merge_and_aggregate_refuse_tables_that_do_not_match_their_manifests() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    for k in 1..=2 {
        ok(run(&p(&format!("s{k}")), &["--shard", &format!("{k}/2")])
            .output()
            .unwrap());
    }
    let merge = |out: &str, shards: &[&str]| {
        let shards: Vec<_> = shards.iter().map(|s| p(s)).collect();
        common::merge(&p(out), &shards)
    };
    ok(merge("merged", &["s1", "s2"]));
    ok(common::envelope_bin()
        .arg("aggregate")
        .arg(p("merged"))
        .output()
        .unwrap());
    // A shard whose table was copied in from another shard.
    std::fs::copy(p("s1").join("runs.parquet"), p("s3.parquet")).unwrap();
    let s2 = std::fs::read(p("s2").join("runs.parquet")).unwrap();
    std::fs::copy(p("s1").join("runs.parquet"), p("s2").join("runs.parquet")).unwrap();
    let swapped = merge("m1", &["s1", "s2"]);
    assert_eq!(swapped.status.code(), Some(2));
    assert!(
        stderr(&swapped).contains("s2/runs.parquet"),
        "{}",
        stderr(&swapped)
    );
    std::fs::write(p("s2").join("runs.parquet"), s2).unwrap();
    // A shard still in progress.
    std::fs::write(p("s2").join("progress.json"), "{}").unwrap();
    let busy = merge("m2", &["s1", "s2"]);
    assert_eq!(busy.status.code(), Some(2));
    assert!(stderr(&busy).contains("unfinished"), "{}", stderr(&busy));
    // Aggregate of a folder whose runs.parquet is any other Parquet file.
    std::fs::copy(p("s3.parquet"), p("merged").join("runs.parquet")).unwrap();
    let foreign = common::envelope_bin()
        .arg("aggregate")
        .arg(p("merged"))
        .output()
        .unwrap();
    assert_eq!(foreign.status.code(), Some(2));
    assert!(
        stderr(&foreign).contains("does not match"),
        "{}",
        stderr(&foreign)
    );
}

#[test]
fn a_folder_of_another_run_needs_force_and_the_same_run_replaces_itself() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    ok(run(&out, &[]).output().unwrap());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let digest = |o: &Path| common::rows_digest(&common::read_parquet(&o.join("runs.parquet")).1);
    let first = digest(&out);
    let other = run(&out, &["--seed", "8"]).output().unwrap();
    assert_eq!(other.status.code(), Some(2));
    assert!(
        stderr(&other).contains("--force") && stderr(&other).contains("seed"),
        "{}",
        stderr(&other)
    );
    assert_eq!(digest(&out), first, "the refused run touched nothing");
    ok(run(&out, &[]).output().unwrap());
    assert_eq!(digest(&out), first, "the same run again");
    ok(run(&out, &["--seed", "8", "--force"]).output().unwrap());
    assert_ne!(digest(&out), first, "--force replaced the run");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    // A truncated manifest is named as corrupt, not as another version's;
    // --force over it removes the figures the manifest listed (named as
    // the tool names them) and a file of the user's in parts/ stays.
    std::fs::write(out.join("manifest.json"), "{\"config\": \"trunc").unwrap();
    std::fs::write(out.join("boundary_stale_sweep.svg"), "<svg/>").unwrap();
    std::fs::create_dir_all(out.join("parts")).unwrap();
    std::fs::write(out.join("parts").join("mine.txt"), "mine").unwrap();
    let corrupt = run(&out, &[]).output().unwrap();
    assert_eq!(corrupt.status.code(), Some(2));
    let err = stderr(&corrupt);
    assert!(
        err.contains("corrupt") && !err.contains("another version"),
        "{err}"
    );
    ok(run(&out, &["--force"]).output().unwrap());
    assert!(!out.join("boundary_stale_sweep.svg").exists());
    assert!(out.join("parts").join("mine.txt").exists());
    assert_eq!(digest(&out), first, "the run again over the corrupt folder");
}

#[test]
fn io_errors_name_the_operation_and_the_path_once() {
    let out = run(Path::new("/proc/envelope-test/run"), &[])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert_eq!(
        err.matches("/proc/envelope-test").count(),
        1,
        "named once: {err}"
    );
    assert!(
        err.contains("cannot create folder /proc/envelope-test"),
        "{err}"
    );
    let out = common::envelope_bin()
        .args(["aggregate", "/proc/envelope-test"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("/proc/envelope-test"),
        "{}",
        stderr(&out)
    );
}

/// Start `cmd`, send it `signal` after `after`, and return its exit code
/// and how long it took to exit after the signal.
fn interrupted(mut cmd: Command, after: std::time::Duration, signal: &str) -> (Option<i32>, f64) {
    let mut child = cmd
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    assert!(
        child.try_wait().unwrap().is_none(),
        "it ended before the signal: make the case longer"
    );
    let sent = std::time::Instant::now();
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args([signal, &pid])
        .status()
        .unwrap()
        .success());
    let status = child.wait().unwrap();
    (status.code(), sent.elapsed().as_secs_f64())
}

/// A subset campaign on SIGINT (and SIGTERM) stops within 2 s with exit
/// 130 (it ran on to the end and exited 0), and the same command then
/// finishes from the levels on disk to the tables of an uninterrupted run.
#[test]
fn a_subset_campaign_stops_on_sigint_and_resumes_to_the_same_tables() {
    let dir = tempfile::tempdir().unwrap();
    let subset = |out: &Path| {
        let mut cmd = common::envelope_bin();
        cmd.arg("--config").arg(common::config_path("viking"));
        for s in [
            "campaign.method=subset",
            "campaign.subset.modes=[\"any_failure\", \"tip_over\"]",
        ] {
            cmd.args(["--set", s]);
        }
        cmd.args(["--samples", "200", "--threads", "1", "--quiet", "--out"])
            .arg(out);
        cmd
    };
    let full = dir.path().join("full");
    ok(subset(&full).output().unwrap());
    for signal in ["-INT", "-TERM"] {
        let cut = dir.path().join(format!("cut{signal}"));
        let (code, took) =
            interrupted(subset(&cut), std::time::Duration::from_millis(1500), signal);
        assert_eq!(code, Some(130), "{signal}");
        assert!(took < 2.0, "{signal}: {took:.2} s to stop");
        ok(subset(&cut).output().unwrap());
        for table in ["runs.parquet", "reliability.parquet"] {
            let (_, a) = common::read_parquet(&full.join(table));
            let (_, b) = common::read_parquet(&cut.join(table));
            assert_eq!(
                common::rows_digest(&a),
                common::rows_digest(&b),
                "{signal}: {table}"
            );
        }
    }
}

/// A boundary sweep and one long landing (1.2e6 steps, about 6 s) stop
/// within 2 s of SIGINT, exit 130 and write nothing (the landing in flight
/// outlived SIGINT for more than 600 s; the sweeps ran to their end).
#[test]
fn a_sweep_and_a_long_landing_stop_on_sigint() {
    let dir = tempfile::tempdir().unwrap();
    let mut sweep = common::envelope_bin();
    sweep
        .args(["boundary", "--config"])
        .arg(common::config_path("mars"))
        .args([
            "--set",
            "boundary.0.tolerance=1e-6",
            "--threads",
            "1",
            "--out",
        ])
        .arg(dir.path().join("sweep"));
    let (code, took) = interrupted(sweep, std::time::Duration::from_millis(700), "-INT");
    assert_eq!(code, Some(130));
    assert!(took < 2.0, "the sweep took {took:.2} s to stop");
    assert!(!dir.path().join("sweep").join("boundary.parquet").exists());
    let mut landing = common::envelope_bin();
    landing
        .args(["simulate", "--config"])
        .arg(common::config_path("mars"))
        .args([
            "--set",
            "simulation.dt_s=5e-5",
            "--set",
            "simulation.max_time_s=200",
            "--set",
            "simulation.settle_hold_s=60",
            "--set",
            "simulation.record_interval_s=0.01",
            "--out",
        ])
        .arg(dir.path().join("landing"));
    let (code, took) = interrupted(landing, std::time::Duration::from_millis(700), "-INT");
    assert_eq!(code, Some(130));
    assert!(took < 2.0, "the landing took {took:.2} s to stop");
    assert!(!dir.path().join("landing").join("result.json").exists());
}

/// Sweeps interrupted after the first finished go on from it: the rerun
/// reuses the finished sweep (saying so) and lands only the rest, to the
/// boundary table of an uninterrupted run.
#[test]
fn an_interrupted_boundary_run_keeps_its_finished_sweeps() {
    let dir = tempfile::tempdir().unwrap();
    let boundary = |out: &Path| {
        let mut cmd = common::envelope_bin();
        cmd.args(["boundary", "--config"])
            .arg(common::config_path("mars"))
            .args(["--set", "boundary.1.budget=400", "--threads", "1", "--out"])
            .arg(out);
        cmd
    };
    let full = dir.path().join("full");
    ok(boundary(&full).output().unwrap());
    let cut = dir.path().join("cut");
    let mut child = boundary(&cut)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let kept = cut.join("sweeps").join("sweep_0.json");
    let t0 = std::time::Instant::now();
    while !kept.exists() {
        assert!(
            t0.elapsed().as_secs() < 60,
            "the first sweep never finished"
        );
        assert!(child.try_wait().unwrap().is_none(), "it ended first");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap()
        .success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
    assert!(!cut.join("boundary.parquet").exists());
    let resumed = ok(boundary(&cut).output().unwrap());
    assert!(stderr(&resumed).contains("reused"), "{}", stderr(&resumed));
    assert!(!cut.join("sweeps").exists(), "kept sweeps cleared");
    let rows = |o: &Path| common::rows_digest(&common::read_parquet(&o.join("boundary.parquet")).1);
    assert_eq!(rows(&full), rows(&cut));
}
