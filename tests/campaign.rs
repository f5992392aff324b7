//! Campaigns: determinism across thread counts, and bad dispersions
//! refused before any landing runs.

mod common;

use std::process::Command;

use arrow::record_batch::RecordBatch;
use envelope::campaign::{self, Campaign, Overrides, RunOptions};
use envelope::config::Document;

fn small_campaign(extra: &[&str]) -> Campaign {
    let mut doc = Document::load(&common::config_path("mars")).unwrap();
    let mut sets: Vec<String> = vec![
        "simulation.max_time_s=2.5".into(),
        "campaign.chunk_size=7".into(),
    ];
    sets.extend(extra.iter().map(|s| s.to_string()));
    doc.apply_sets(&sets).unwrap();
    common::campaign(doc, 20, Some(5))
}

use common::read_parquet as read;

#[test]
fn rows_are_identical_for_one_and_two_threads() {
    for sampler in ["lhs", "random", "sobol"] {
        let set = format!("campaign.sampler={sampler}");
        let c = small_campaign(&[&set]);
        let dir = tempfile::tempdir().unwrap();
        let run =
            |threads: usize, name: &str| common::run_campaign(&c, &dir.path().join(name), threads);
        let (groups, one) = run(1, "one");
        let (_, two) = run(2, "two");
        // Landings ran in 3 chunks of at most 7; runs.parquet joins them
        // into row groups of up to 16 384 rows.
        assert_eq!(groups, 1);
        assert_eq!(one, two, "{sampler}");
        let rows: usize = one.iter().map(|b| b.num_rows()).sum();
        assert_eq!(rows, 20);
        // The dispersed inputs are columns named after their keys and vary.
        let v = one[0]
            .column_by_name("touchdown.vertical_velocity_mps")
            .unwrap();
        let v = v
            .as_any()
            .downcast_ref::<arrow::array::Float64Array>()
            .unwrap();
        assert!(v.values().iter().any(|x| (x - v.value(0)).abs() > 1e-6));
    }
}

#[test]
fn a_case_depends_only_on_seed_and_index() {
    let a = small_campaign(&[]);
    let b = small_campaign(&[]);
    assert_eq!(a.case_inputs(13), b.case_inputs(13));
    assert_ne!(a.case_inputs(13), a.case_inputs(14));
}

fn bad(sets: &[&str], needle: &str) {
    let mut cmd = common::envelope_bin();
    cmd.arg("--config").arg(common::config_path("mars")).args([
        "--quiet",
        "--set",
        "campaign.samples=4",
    ]);
    let dir = tempfile::tempdir().unwrap();
    cmd.arg("--out").arg(dir.path());
    for s in sets {
        cmd.args(["--set", s]);
    }
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{sets:?}: {stderr}");
    assert!(stderr.contains(needle), "{sets:?}: {stderr}");
    assert!(
        !dir.path().join("runs.parquet").exists(),
        "no landing may run"
    );
}

#[test]
fn bad_dispersions_exit_2_naming_the_key() {
    bad(
        &["dispersions.body.mas_kg={distribution=\"uniform\", min=1.0, max=2.0}"],
        "mas_kg",
    );
    bad(
        &["dispersions.terrain.slope_deg={distribution=\"uniform\", min=20.0, max=10.0}"],
        "terrain.slope_deg",
    );
    bad(
        &["dispersions.body.mass_kg={distribution=\"normal\", mean=600.0, std=-1.0}"],
        "body.mass_kg",
    );
    bad(
        &["dispersions.body.mass_kg={distribution=\"normal\", mean=600.0, std=400.0}"],
        "body.mass_kg",
    );
    bad(&["campaign.sampler=magic"], "campaign.sampler");
    bad(
        &["campaign.sampler=sobol", "campaign.samples=100000"],
        "campaign.samples",
    );
}

/// Every column of a set of batches as strings-for-dictionaries, joined,
/// so that files with different row-group splits compare by row.
fn columns(batches: &[RecordBatch]) -> Vec<(String, arrow::array::ArrayRef)> {
    let schema = batches[0].schema();
    schema
        .fields()
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let parts: Vec<arrow::array::ArrayRef> = batches
                .iter()
                .map(|b| {
                    let c = b.column(i);
                    if matches!(c.data_type(), arrow::datatypes::DataType::Dictionary(..)) {
                        arrow::compute::cast(c, &arrow::datatypes::DataType::Utf8).unwrap()
                    } else {
                        c.clone()
                    }
                })
                .collect();
            let refs: Vec<&dyn arrow::array::Array> = parts.iter().map(|a| a.as_ref()).collect();
            (f.name().clone(), arrow::compute::concat(&refs).unwrap())
        })
        .collect()
}

#[test]
fn shards_merged_equal_a_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    assert!(common::small_campaign(&p("single"), &[])
        .status()
        .unwrap()
        .success());
    for k in 1..=3 {
        let shard = format!("{k}/3");
        assert!(
            common::small_campaign(&p(&format!("s{k}")), &["--shard", &shard])
                .status()
                .unwrap()
                .success()
        );
    }
    let merge = |out: &str, shards: &[&str]| {
        let shards: Vec<_> = shards.iter().map(|s| p(s)).collect();
        common::merge(&p(out), &shards)
    };
    let ok = merge("merged", &["s2", "s1", "s3"]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let (_, single) = read(&p("single").join("runs.parquet"));
    let (_, merged) = read(&p("merged").join("runs.parquet"));
    assert_eq!(columns(&single), columns(&merged));
    // Missing, duplicated and foreign shards are refused, naming the shard.
    let missing = merge("m1", &["s1", "s3"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("missing shard(s) 2/3"));
    assert!(!p("m1").exists(), "a refused merge creates nothing");
    let dup = merge("m2", &["s1", "s2", "s2", "s3"]);
    assert_eq!(dup.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&dup.stderr).contains("s2"));
    assert!(
        common::small_campaign(&p("other"), &["--shard", "2/3", "--seed", "99"])
            .status()
            .unwrap()
            .success()
    );
    let foreign = merge("m3", &["s1", "other", "s3"]);
    assert_eq!(foreign.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&foreign.stderr);
    assert!(
        stderr.contains("other") && stderr.contains("seed"),
        "{stderr}"
    );
    // A merge into another run's folder is refused without --force and,
    // with it, replaces only envelope's own files there (a user's file in
    // parts/ and beside it survive).
    std::fs::write(p("other").join("notes.txt"), "mine").unwrap();
    std::fs::create_dir_all(p("other").join("parts")).unwrap();
    std::fs::write(p("other").join("parts").join("mine.txt"), "mine").unwrap();
    let before = std::fs::read(p("other").join("runs.parquet")).unwrap();
    let into_other = merge("other", &["s1", "s2", "s3"]);
    assert_eq!(into_other.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&into_other.stderr);
    assert!(
        stderr.contains("another run") && stderr.contains("--force"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read(p("other").join("runs.parquet")).unwrap(),
        before
    );
    let mut forced = common::envelope_bin();
    forced.args(["merge", "--force", "--out"]).arg(p("other"));
    forced.args(["s1", "s2", "s3"].map(p));
    let forced = forced.output().unwrap();
    assert!(
        forced.status.success(),
        "{}",
        String::from_utf8_lossy(&forced.stderr)
    );
    let (_, remerged) = read(&p("other").join("runs.parquet"));
    assert_eq!(columns(&single), columns(&remerged));
    assert!(p("other").join("notes.txt").exists());
    assert!(p("other").join("parts").join("mine.txt").exists());
    // The same campaign merged again needs no --force; a shard that is
    // also the --out folder is named as such, not as a run writing it.
    assert!(merge("merged", &["s1", "s2", "s3"]).status.success());
    let own = merge("s1", &["s1", "s2", "s3"]);
    assert_eq!(own.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&own.stderr);
    assert!(stderr.contains("--out folder of this merge"), "{stderr}");
}

#[test]
fn interrupt_then_resume_equals_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let big = [
        "--set",
        "campaign.samples=400",
        "--set",
        "campaign.chunk_size=10",
    ];
    assert!(common::small_campaign(&p("full"), &big)
        .status()
        .unwrap()
        .success());
    let mut child = common::small_campaign(&p("cut"), &big).spawn().unwrap();
    // Wait until some chunks are on disk, then send SIGINT.
    let parts = p("cut").join("parts");
    let t0 = std::time::Instant::now();
    let committed = || {
        std::fs::read_dir(&parts).map_or(0, |d| {
            d.filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "json"))
            })
            .count()
        })
    };
    while committed() < 3 {
        assert!(t0.elapsed().as_secs() < 60, "no parts appeared");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "interrupted runs exit 130");
    assert!(!p("cut").join("runs.parquet").exists());
    let done = committed();
    assert!((3..40).contains(&done), "{done} parts");
    let resumed = common::small_campaign(&p("cut"), &big)
        .arg("--resume")
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let (_, full) = read(&p("full").join("runs.parquet"));
    let (_, cut) = read(&p("cut").join("runs.parquet"));
    assert_eq!(columns(&full), columns(&cut));
    assert!(
        !parts.exists(),
        "parts are removed once runs.parquet is complete"
    );
}

#[test]
fn envelope_bins_sum_to_the_total_and_aggregate_reproduces_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let run = common::small_campaign(&out, &[]).output().unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains("P(safe)") && stdout.contains("envelope simulate --from"),
        "{stdout}"
    );
    let written = std::fs::read(out.join("envelope.parquet")).unwrap();
    let agg = envelope::envelope::aggregate(&out, None).unwrap();
    let overall = &agg.rows[0];
    assert_eq!(overall.n, 40);
    // Every configured envelope covers the whole sampled range.
    let names: std::collections::BTreeSet<&str> =
        agg.rows[1..].iter().map(|r| r.envelope.as_str()).collect();
    assert_eq!(names.len(), 4);
    for name in names {
        let rows: Vec<_> = agg.rows.iter().filter(|r| r.envelope == name).collect();
        let n: u64 = rows.iter().map(|r| r.n).sum();
        assert_eq!(n, overall.n, "{name}");
        let k: u64 = rows.iter().map(|r| r.failures).sum();
        let expect = match envelope::landing::outcome::Outcome::from_name(rows[0].criterion) {
            _ if rows[0].criterion == "any_failure" => overall.failures,
            Some(mode) => overall.per_mode[mode],
            None => panic!("{}", rows[0].criterion),
        };
        assert_eq!(k, expect, "{name}");
    }
    // `envelope aggregate` on the finished run writes the same file.
    let again = common::envelope_bin()
        .arg("aggregate")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert_eq!(
        std::fs::read(out.join("envelope.parquet")).unwrap(),
        written
    );
}

/// The direct boundary sweep on the nearly rigid gear agrees with the
/// planar rigid-pivot criterion within 5 %.
#[test]
fn boundary_sweep_matches_the_rigid_pivot_criterion() {
    let (theta, vv) = (12.0, 0.6);
    let mut doc = Document::load(&common::config_path("mars")).unwrap();
    doc.apply_sets(&common::rigid_pivot_sets(theta, vv))
        .unwrap();
    let model = envelope::build_model(&doc).unwrap();
    let expect = common::planar_critical_velocity(&model, theta, vv);
    let sweep: toml::Table = format!(
        "[[boundary]]\nx = \"terrain.slope_deg\"\nx_values = [{theta}]\ny = \"touchdown.horizontal_velocity_mps\"\ny_min = 0.0\ny_max = {}\ntolerance = 0.005\ncriterion = \"tip_over\"\nscan_points = 4",
        2.0 * expect
    )
    .parse()
    .unwrap();
    doc.table
        .insert("boundary".into(), sweep["boundary"].clone());
    let sweeps = envelope::envelope::boundary::sweeps(
        &envelope::config::plan::StudyPlan::new(&doc).unwrap(),
    )
    .unwrap();
    let points = sweeps[0].run().unwrap();
    let p = &points[0];
    assert!(
        !p.non_monotonic && !p.fails_at_min && !p.safe_at_max,
        "{p:?}"
    );
    assert!(p.y_fail - p.y_safe <= 0.005 * 2.0 * expect + 1e-12);
    assert!(
        ((p.y_critical - expect) / expect).abs() < 0.05,
        "sweep {} vs planar {expect}",
        p.y_critical
    );
    assert!(p.landings <= 4 + 10, "{} landings", p.landings);
}

#[test]
fn bad_boundaries_exit_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let run = |sets: &[&str]| {
        let mut cmd = common::envelope_bin();
        cmd.arg("boundary")
            .arg("--config")
            .arg(common::config_path("mars"))
            .arg("--out")
            .arg(dir.path());
        for s in sets {
            cmd.args(["--set", s]);
        }
        cmd.output().unwrap()
    };
    let out = run(&["boundary.0.y_max=-1.0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("boundary.0.y_max"));
    let out = run(&["boundary.0.criterion=wobble"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("boundary.0.criterion"));
}

/// The Monte Carlo boundary (isotonic fit of the binned failure
/// probability, crossing 0.5, Wilson band) and the direct sweep agree
/// within the Monte Carlo uncertainty, with only the two swept inputs
/// dispersed. (Slopes to 5 deg: on steeper ones the pads sink into the
/// inclined soil and the body meets the ground before the struts run out
/// of stroke, up to 8 m/s.)
#[test]
fn monte_carlo_boundary_agrees_with_the_sweep() {
    let mut doc = Document::load(&common::config_path("mars")).unwrap();
    // No rocks: each landing would sample its own, a third dispersion.
    doc.table["terrain"].as_table_mut().unwrap().remove("rocks");
    doc.apply_sets(&["simulation.max_time_s=2.0".to_string()])
        .unwrap();
    let extra: toml::Table = r#"
[campaign]
samples = 400
seed = 11
sampler = "lhs"
[dispersions."terrain.slope_deg"]
distribution = "uniform"
min = 0.0
max = 5.0
[dispersions."touchdown.vertical_velocity_mps"]
distribution = "uniform"
min = 3.0
max = 6.0
[[envelope]]
name = "stroke"
x = "terrain.slope_deg"
x_bins = [0.0, 2.5, 5.0]
y = "touchdown.vertical_velocity_mps"
y_bins = 12
criterion = "stroke_exceedance"
levels = [0.5]
[[boundary]]
name = "sweep"
x = "terrain.slope_deg"
x_values = [1.25, 3.75]
y = "touchdown.vertical_velocity_mps"
y_min = 3.0
y_max = 6.0
tolerance = 0.01
criterion = "stroke_exceedance"
"#
    .parse()
    .unwrap();
    for (k, v) in extra {
        doc.table.insert(k, v);
    }
    let dir = tempfile::tempdir().unwrap();
    let c = Campaign::new(
        envelope::config::plan::StudyPlan::new(&doc).unwrap(),
        &Overrides::default(),
    )
    .unwrap();
    campaign::run(
        &c,
        &RunOptions {
            out: dir.path().to_path_buf(),
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    let agg = envelope::envelope::aggregate(dir.path(), None).unwrap();
    let sweep = envelope::envelope::boundary::sweeps(
        &envelope::config::plan::StudyPlan::new(&doc).unwrap(),
    )
    .unwrap()[0]
        .run()
        .unwrap();
    assert_eq!(agg.monte_carlo.len(), 2);
    for (mc, sw) in agg.monte_carlo.iter().zip(&sweep) {
        assert_eq!(mc.x_value, sw.x_value);
        assert!(
            mc.y_critical.is_finite() && sw.y_critical.is_finite(),
            "{mc:?} {sw:?}"
        );
        // The band, widened by half a y bin (the fit interpolates between
        // bin centres), holds the swept critical value.
        let half_bin = 0.5 * 3.0 / 12.0;
        assert!(
            sw.y_critical >= mc.y_safe - half_bin && sw.y_critical <= mc.y_fail + half_bin,
            "sweep {} outside MC band [{}, {}] (MC {})",
            sw.y_critical,
            mc.y_safe,
            mc.y_fail,
            mc.y_critical
        );
    }
    // Both kinds of rows are in boundary.parquet after a campaign-style write.
    envelope::envelope::boundary::write_replacing(
        &dir.path().join("boundary.parquet"),
        &["sweep", "adaptive"],
        &sweep,
        &[],
    )
    .unwrap();
    let all = envelope::envelope::boundary::read(&dir.path().join("boundary.parquet")).unwrap();
    assert_eq!(all.iter().filter(|p| p.method == "monte_carlo").count(), 2);
    assert_eq!(all.iter().filter(|p| p.method == "sweep").count(), 2);
}

/// `report.html` is self-contained (no script, no external resource), shows
/// every figure inline, and its P(safe) is `summary.json`'s, which is the
/// rows' safe fraction.
#[test]
fn the_report_page_and_summary_agree_with_the_rows() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    assert!(common::small_campaign(&out, &[])
        .status()
        .unwrap()
        .success());
    let summary = common::summary(&out);
    let (_, batches) = read(&out.join("runs.parquet"));
    let mut safe = 0u64;
    let mut n = 0u64;
    for b in &batches {
        let flags: Vec<&arrow::array::BooleanArray> = envelope::landing::outcome::Outcome::FAILURES
            .iter()
            .map(|m| {
                b.column_by_name(m.name())
                    .unwrap()
                    .as_any()
                    .downcast_ref::<arrow::array::BooleanArray>()
                    .unwrap()
            })
            .collect();
        for i in 0..b.num_rows() {
            n += 1;
            safe += u64::from(!flags.iter().any(|f| f.value(i)));
        }
    }
    assert_eq!(summary["landings"], n);
    assert_eq!(summary["safe"], safe);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let value = html
        .split("id=\"p-safe\" data-value=\"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .unwrap();
    assert_eq!(value.parse::<f64>().unwrap(), safe as f64 / n as f64);
    let figures = html.matches("<figure>").count();
    assert!(figures >= 3, "{figures} figures");
    assert_eq!(html.matches("<figure><svg").count(), figures);
    for banned in [
        "<script",
        "src=\"http",
        "href=\"http",
        "<img",
        "<link",
        "@import",
    ] {
        assert!(!html.contains(banned), "report.html has {banned}");
    }
}

/// On slopes of 20 to 30 deg, where the legs point relative to downhill and
/// where the lander moves relative to downhill decide tip-over: the derived
/// inputs `velocity_from_downhill_deg` (toward downhill: more tip-overs) and
/// `downhill_from_nearest_leg_deg` (between legs: more) rank among the
/// three strongest tip-over drivers, with those signs, while the raw
/// azimuths do not.
#[test]
fn relative_angles_rank_among_the_top_tip_over_drivers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("steep");
    let status = common::envelope_bin()
        .arg("--config")
        .arg(common::config_path("mars"))
        .args([
            "--samples",
            "3000",
            "--quiet",
            "--set",
            "dispersions.\"terrain.slope_deg\".min=20",
            "--set",
            "simulation.max_time_s=4",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let summary = common::summary(&out);
    let top = summary["drivers"]["tip_over"].as_array().unwrap();
    let find = |name: &str| {
        top.iter()
            .find(|d| d["input"] == name)
            .and_then(|d| d["log_odds_per_std"].as_f64())
    };
    let velocity = find("velocity_from_downhill_deg");
    let between = find("downhill_from_nearest_leg_deg");
    assert!(velocity.is_some_and(|v| v < 0.0), "{top:?}");
    assert!(between.is_some_and(|v| v > 0.0), "{top:?}");
    assert!(
        top.iter()
            .all(|d| !d["input"].as_str().unwrap().ends_with("azimuth_deg")),
        "{top:?}"
    );
}

/// A config extending mars with one sweep: the critical horizontal velocity
/// for tip-over at 20 deg, leg downhill.
fn tip_sweep_config(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("sweep.toml");
    let text = format!(
        "extends = {:?}\n[[boundary]]\nname = \"tip\"\nx = \"terrain.slope_deg\"\nx_values = [20.0]\ny = \"touchdown.horizontal_velocity_mps\"\ny_min = 0.0\ny_max = 4.0\ntolerance = 0.01\nscan_points = 5\ncriterion = \"tip_over\"\nset = {{ \"terrain.downhill_azimuth_deg\" = 0.0, \"touchdown.velocity_azimuth_deg\" = 0.0, \"touchdown.yaw_deg\" = 0.0 }}\n",
        common::config_path("mars").display().to_string()
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// The sweep's one point, with the landings whose touchdown horizontal
/// speed lies in `band` forced to fail numerically (the test-only hook
/// `ENVELOPE_TEST_DIVERGE`).
fn tip_sweep(band: Option<(f64, f64)>) -> envelope::envelope::boundary::Point {
    let dir = tempfile::tempdir().unwrap();
    let config = tip_sweep_config(dir.path());
    let out = dir.path().join("out");
    let mut cmd = common::envelope_bin();
    cmd.arg("boundary")
        .arg("--config")
        .arg(&config)
        .arg("--out")
        .arg(&out);
    cmd.args(["--set", "simulation.max_time_s=2.5"]);
    if let Some((lo, hi)) = band {
        cmd.env(envelope::landing::fault::DIVERGE, format!("{lo}:{hi}"));
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut points = envelope::envelope::boundary::read(&out.join("boundary.parquet")).unwrap();
    assert_eq!(points.len(), 1);
    points.remove(0)
}

/// A sweep never bisects across a landing that failed numerically: with
/// the landings around the true crossing forced to fail, the bracket
/// widens to the decided landings either side, the point counts the
/// failures and flags its crossing as next to one.
#[test]
fn sweeps_bracket_between_decided_landings_only() {
    let clean = tip_sweep(None);
    assert_eq!(clean.numerical_failures, 0, "{clean:?}");
    assert!(!clean.near_numerical_failure && !clean.fails_at_min && !clean.safe_at_max);
    let c = clean.y_critical;
    let band = (c - 0.3, c + 0.3);
    let p = tip_sweep(Some(band));
    assert!(p.numerical_failures >= 1, "{p:?}");
    assert!(p.near_numerical_failure, "{p:?}");
    // Nothing inside the band decided either side of the bracket.
    assert!(
        p.y_safe < band.0 && p.y_fail > band.1,
        "{p:?} around {band:?}"
    );
    // Away from the crossing, a failure band leaves the result alone.
    let far = if c > 1.0 { (0.0, 0.2) } else { (3.6, 4.0) };
    let q = tip_sweep(Some(far));
    assert!(
        q.numerical_failures >= 1 && !q.near_numerical_failure,
        "{q:?}"
    );
    assert_eq!((q.y_safe, q.y_fail), (clean.y_safe, clean.y_fail), "{q:?}");
}

/// Per-mode envelope rows keep the numerical failures out of their
/// failures, in a column of their own, and their upper bounds count them
/// failed; `any_failure` rows count them as failures.
#[test]
fn envelope_rows_count_numerical_failures_apart() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = common::small_campaign(&out, &["--set", "boundary=[]"])
        .env(envelope::landing::fault::DIVERGE, "0.5:1.0")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, batches) = read(&out.join("envelope.parquet"));
    let strings = |name: &str| common::string_column(&batches, name);
    let counts = |name: &str| common::u64_column(&batches, name);
    let (criterion, undecided) = (strings("criterion"), counts("numerical_failures"));
    let (failures, numerical) = (counts("failures"), counts("n_numerical_failure"));
    let (n, hi) = (
        counts("n"),
        common::float_column(&batches, "clopper_pearson_hi"),
    );
    let mut seen = 0;
    for i in 0..criterion.len() {
        match criterion[i].as_str() {
            "any_failure" => {
                assert_eq!(undecided[i], 0);
                assert!(failures[i] >= numerical[i]);
            }
            _ => {
                assert_eq!(undecided[i], numerical[i], "row {i}");
                assert!(failures[i] + undecided[i] <= n[i]);
                if undecided[i] > 0 && failures[i] == 0 {
                    // The upper bound holds had they all failed the mode.
                    let (_, all) =
                        envelope::stats::interval::clopper_pearson(undecided[i], n[i], 0.05);
                    assert!((hi[i] - all).abs() < 1e-12, "row {i}");
                }
            }
        }
        seen += undecided[i];
    }
    assert!(seen > 0, "no numerical failures met in per-mode rows");
    let summary = common::summary(&out);
    let by_stage = &summary["numerical_failures"]["integrate"]["landings"];
    assert!(by_stage.as_u64().unwrap() > 0, "{summary}");
}
