//! `[campaign] method = "subset"` on landings (issue: failure probabilities
//! of one in ten thousand): agreement with plain Monte Carlo on a cheap
//! case, identical rows on any thread count, the tables, and the errors.

mod common;

use envelope::campaign::{reliability, Campaign, Overrides, RunOptions};
use envelope::config::Document;

/// A cheap case: the Viking lander on rigid ground without rocks, 1.5 s of
/// landing, the vertical velocity N(4.0, 0.6) m/s and the slope uniform
/// on 0-15 deg: P(stroke_exceedance) about 7 %.
fn cheap(sets: &[&str]) -> Document {
    let mut doc = Document::load(&common::config_path("viking")).unwrap();
    let t = &mut doc.table;
    t["terrain"].as_table_mut().unwrap().remove("rocks");
    t.remove("envelope");
    let extra: toml::Table = r#"
[soil]
model = "rigid"
friction_coefficient = 0.6
[campaign]
samples = 5000
seed = 5
sampler = "lhs"
[campaign.subset]
samples_per_level = 500
modes = ["stroke_exceedance"]
[dispersions."touchdown.vertical_velocity_mps"]
distribution = "normal"
mean = 4.0
std = 0.6
[dispersions."terrain.slope_deg"]
distribution = "uniform"
min = 0.0
max = 15.0
"#
    .parse()
    .unwrap();
    for (k, v) in extra {
        t.insert(k, v);
    }
    let mut sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    sets.push("simulation.max_time_s=1.5".into());
    doc.apply_sets(&sets).unwrap();
    doc
}

fn subset_run(doc: Document, threads: usize) -> (reliability::Report, tempfile::TempDir) {
    let c = Campaign::new(
        envelope::config::plan::StudyPlan::new(&doc).unwrap(),
        &Overrides::default(),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let r = envelope::envelope::report_subset::run(
        &c,
        &RunOptions {
            out: dir.path().to_path_buf(),
            threads,
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    (r, dir)
}

/// Subset simulation agrees with plain Monte Carlo over 5,000 landings
/// within their combined 95 % uncertainty (measured: Monte Carlo 6.72 %,
/// subset 7.42 % with a CoV of 0.145 from 950 landings).
#[test]
fn subset_agrees_with_plain_monte_carlo_on_a_cheap_case() {
    let mc_dir = tempfile::tempdir().unwrap();
    let c = Campaign::new(
        envelope::config::plan::StudyPlan::new(&cheap(&[])).unwrap(),
        &Overrides::default(),
    )
    .unwrap();
    let (_, batches) = common::run_campaign(&c, mc_dir.path(), 0);
    let flags: Vec<bool> = batches
        .iter()
        .flat_map(|b| {
            b.column_by_name("stroke_exceedance")
                .unwrap()
                .as_any()
                .downcast_ref::<arrow::array::BooleanArray>()
                .unwrap()
                .iter()
                .map(|v| v.unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(flags.len(), 5000);
    let p_mc = flags.iter().filter(|f| **f).count() as f64 / 5000.0;
    let se_mc = (p_mc * (1.0 - p_mc) / 5000.0).sqrt();
    let (r, _dir) = subset_run(cheap(&["campaign.method=subset"]), 0);
    let e = &r.modes[0].estimate;
    let se_sub = e.probability * e.cov;
    eprintln!(
        "Monte Carlo {p_mc:.4} (se {se_mc:.4}), subset {:.4} (CoV {:.3}, {} landings)",
        e.probability, e.cov, r.landings
    );
    assert!(p_mc > 0.02 && p_mc < 0.15, "the case's probability {p_mc}");
    assert!(
        (e.probability - p_mc).abs() < 1.96 * (se_mc * se_mc + se_sub * se_sub).sqrt(),
        "subset {} vs Monte Carlo {p_mc}",
        e.probability
    );
    assert!(r.landings < 2000, "{} landings", r.landings);
}

/// The same config gives identical rows and estimates on one thread and on
/// two; every landing is a row with its level, chain, step and coordinates,
/// and `reliability.parquet` has one row per mode.
#[test]
fn subset_rows_are_identical_for_any_thread_count() {
    let doc = cheap(&[
        "campaign.method=subset",
        "campaign.subset.samples_per_level=200",
        "campaign.subset.modes=[\"any_failure\", \"stroke_exceedance\"]",
    ]);
    let (a, da) = subset_run(doc.clone(), 1);
    let (b, db) = subset_run(doc, 2);
    let (_, ra) = common::read_parquet(&da.path().join("runs.parquet"));
    let (_, rb) = common::read_parquet(&db.path().join("runs.parquet"));
    assert_eq!(common::rows_digest(&ra), common::rows_digest(&rb));
    for (x, y) in a.modes.iter().zip(&b.modes) {
        assert_eq!(x.estimate, y.estimate);
    }
    let rows: usize = ra.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows as u64, a.landings);
    let u = common::float_column(&ra, "u.touchdown.vertical_velocity_mps");
    let v = common::float_column(&ra, "touchdown.vertical_velocity_mps");
    for (u, v) in u.iter().zip(&v) {
        // x = F⁻¹(Φ(u)) for N(4.0, 0.6).
        assert!((v - (4.0 + 0.6 * u)).abs() < 1e-6, "{u} -> {v}");
    }
    // A conditional level's row replays by its id (the stored values and
    // the rocks of (seed, id)) to the same landing.
    let ids: Vec<u64> = ra
        .iter()
        .flat_map(|b| {
            b.column_by_name("sample_id")
                .unwrap()
                .as_any()
                .downcast_ref::<arrow::array::UInt64Array>()
                .unwrap()
                .values()
                .to_vec()
        })
        .collect();
    let margins = common::float_column(&ra, "margin_stroke_exceedance");
    let k = ids.len() - 1;
    assert!(
        ids[k] >> 48 & 0xff > 0,
        "the last row is of a conditional level"
    );
    let replay = envelope::campaign::replay::replay(da.path(), ids[k]).unwrap();
    let again = envelope::landing::simulate(&replay.model, None);
    assert_eq!(
        again.margins.0[envelope::landing::outcome::Outcome::StrokeExceedance],
        Some(margins[k])
    );
    let (_, rel) = common::read_parquet(&da.path().join("reliability.parquet"));
    assert_eq!(rel[0].num_rows(), 2);
    // report.html shows each mode's estimate (its exact value in
    // data-value), the margin tails figure inline, and says what it leaves
    // out; converged modes have no bound.
    let page = std::fs::read_to_string(da.path().join("report.html")).unwrap();
    for m in &a.modes {
        let needle = format!(
            "id=\"p-{}\" data-value=\"{:e}\"",
            m.mode.name(),
            m.estimate.probability
        );
        assert!(page.contains(&needle), "{needle} not in report.html");
        assert_eq!(m.estimate.converged, m.estimate.bound().is_nan());
    }
    assert!(page.contains("<svg") && page.contains("no envelopes"));
    assert!(!page.contains("<script"));
    assert!(da.path().join("reliability_tail.svg").exists());
    for f in rel[0].schema().fields() {
        if f.data_type() == &arrow::datatypes::DataType::Float64 {
            assert!(
                f.metadata().contains_key("unit"),
                "{} has no unit",
                f.name()
            );
        }
    }
}

/// Impossible settings are refused naming the key and the fix.
#[test]
fn subset_settings_are_checked() {
    let refused = |sets: &[&str]| {
        let mut all = vec!["campaign.method=subset"];
        all.extend_from_slice(sets);
        match envelope::config::plan::StudyPlan::new(&cheap(&all))
            .and_then(|p| Campaign::new(p, &Overrides::default()))
        {
            Ok(_) => panic!("{sets:?} accepted"),
            Err(e) => format!("{e:#}"),
        }
    };
    assert!(refused(&["campaign.subset.p0=0.7"]).contains("campaign.subset.p0"));
    assert!(refused(&["campaign.subset.samples_per_level=50"]).contains("samples_per_level"));
    assert!(refused(&["campaign.subset.modes=[\"unsettled\"]"]).contains("campaign.subset.modes.0"));
    assert!(refused(&["campaign.subset.modes=[]"]).contains("campaign.subset.modes"));
    assert!(refused(&["campaign.subset.max_levels=0"]).contains("max_levels"));
    let shard = envelope::campaign::reliability::run(
        &Campaign::new(
            envelope::config::plan::StudyPlan::new(&cheap(&["campaign.method=subset"])).unwrap(),
            &Overrides::default(),
        )
        .unwrap(),
        &RunOptions {
            out: tempfile::tempdir().unwrap().path().to_path_buf(),
            shard: Some((0, 2)),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(shard.contains("--shard"), "{shard}");
}

/// `--dry-run` of a subset campaign says what it would run (its landings
/// per level and their bounds), not a Monte Carlo estimate.
#[test]
fn a_subset_dry_run_says_what_it_would_run() {
    let out = common::envelope_bin()
        .args(["--dry-run", "--set", "campaign.method=subset", "--config"])
        .arg(common::config_path("viking"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains(
            "subset simulation of any_failure: 1000 landings at level 0 and 900 per further level"
        ),
        "{text}"
    );
}

/// The levels run as shards (`--level J --shard K/N`, another split at
/// each level, every task of a closed level finding nothing to run) and
/// closed by a run without `--shard` give the rows and the estimates of
/// one job; a level whose levels below are not all on disk is refused,
/// naming the level to run first.
#[test]
fn subset_levels_split_across_shards_give_the_rows_of_one_job() {
    let doc = cheap(&[
        "campaign.method=subset",
        "campaign.subset.samples_per_level=200",
        "campaign.subset.modes=[\"any_failure\", \"stroke_exceedance\"]",
    ]);
    let (one, d1) = subset_run(doc.clone(), 2);
    let c = Campaign::new(
        envelope::config::plan::StudyPlan::new(&doc).unwrap(),
        &Overrides::default(),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = |shard: Option<(u64, u64)>| RunOptions {
        out: dir.path().to_path_buf(),
        threads: 1,
        quiet: true,
        shard,
        ..Default::default()
    };
    let early = reliability::run_level(&c, &opts(Some((0, 2))), 1)
        .unwrap_err()
        .to_string();
    assert!(
        early.contains("level 0 of any_failure") && early.contains("--level 0"),
        "{early}"
    );
    let levels = one
        .modes
        .iter()
        .map(|m| m.estimate.levels.len())
        .max()
        .unwrap();
    assert!(levels >= 2, "the case needs a conditional level");
    let splits = [3, 2, 4, 1];
    for level in 0..=8 {
        let n = splits[level % splits.len()];
        for k in 0..n {
            let r = reliability::run_level(&c, &opts(Some((k, n))), level).unwrap();
            // A mode closed below this level has nothing to run.
            let open = one
                .modes
                .iter()
                .filter(|m| m.estimate.levels.len() > level)
                .count();
            assert_eq!(r.modes.len(), open, "level {level}");
        }
    }
    let closed = reliability::run(&c, &opts(None)).unwrap();
    assert_eq!(one.landed, one.landings);
    assert_eq!(
        closed.landed, 0,
        "the closing run replays, it lands nothing"
    );
    for (x, y) in one.modes.iter().zip(&closed.modes) {
        assert_eq!(x.estimate, y.estimate);
        assert_eq!(x.landings, y.landings);
    }
    let (_, ra) = common::read_parquet(&d1.path().join("runs.parquet"));
    let (_, rb) = common::read_parquet(&dir.path().join("runs.parquet"));
    assert_eq!(common::rows_digest(&ra), common::rows_digest(&rb));
    // The closing run landed nothing: each level holds its shards' files
    // only (a one-job level would be shard_1_of_1).
    let level0 = dir.path().join("levels/any_failure/level_0");
    let mut names: Vec<String> = std::fs::read_dir(&level0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".parquet"))
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "shard_1_of_3.parquet",
            "shard_2_of_3.parquet",
            "shard_3_of_3.parquet"
        ]
    );
    // Another seed's run in the folder does not reuse these levels.
    let other = Campaign::new(
        envelope::config::plan::StudyPlan::new(&cheap(&[
            "campaign.method=subset",
            "campaign.seed=6",
        ]))
        .unwrap(),
        &Overrides::default(),
    )
    .unwrap();
    let refused = reliability::run(&other, &opts(None))
        .unwrap_err()
        .to_string();
    assert!(
        refused.contains("another config or seed") && refused.contains("--force"),
        "{refused}"
    );
}

/// A level file changed on disk (one byte flipped) is found by its digest
/// before it is read, named, moved aside into the level's `rejected/`,
/// and the level redone: the rows and the estimates are the untouched
/// run's. (Without digests 44 of 80 flips were read back as data.)
#[test]
fn a_changed_level_file_is_named_and_redone() {
    let doc = cheap(&[
        "campaign.method=subset",
        "campaign.subset.samples_per_level=200",
        "campaign.subset.modes=[\"any_failure\"]",
    ]);
    let c = Campaign::new(
        envelope::config::plan::StudyPlan::new(&doc).unwrap(),
        &Overrides::default(),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out: dir.path().to_path_buf(),
        threads: 2,
        quiet: true,
        ..Default::default()
    };
    let first = reliability::run(&c, &opts).unwrap();
    let (_, rows) = common::read_parquet(&dir.path().join("runs.parquet"));
    let level1 = dir.path().join("levels/any_failure/level_1");
    let file = level1.join("shard_1_of_1.parquet");
    assert!(file.with_extension("json").exists(), "the level's digest");
    let mut bytes = std::fs::read(&file).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x10;
    std::fs::write(&file, bytes).unwrap();
    let again = reliability::run(&c, &opts).unwrap();
    assert!(level1.join("rejected/shard_1_of_1.parquet").exists());
    assert!(again.landed > 0, "the changed level is landed again");
    assert!(again.landed < first.landed, "the other levels are reused");
    for (x, y) in first.modes.iter().zip(&again.modes) {
        assert_eq!(x.estimate, y.estimate);
    }
    let (_, redone) = common::read_parquet(&dir.path().join("runs.parquet"));
    assert_eq!(common::rows_digest(&rows), common::rows_digest(&redone));
}
