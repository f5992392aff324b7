//! Campaigns: determinism across thread counts, and bad dispersions
//! refused before any landing runs.

mod common;

use std::fs::File;
use std::process::Command;

use arrow::record_batch::RecordBatch;
use envelope::campaign::{self, Campaign, Overrides, RunOptions};
use envelope::config::Document;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

fn small_campaign(extra: &[&str]) -> Campaign {
    let mut doc = Document::load(&common::config_path("mars")).unwrap();
    let mut sets: Vec<String> = vec![
        "simulation.max_time_s=2.5".into(),
        "campaign.chunk_size=7".into(),
    ];
    sets.extend(extra.iter().map(|s| s.to_string()));
    doc.apply_sets(&sets).unwrap();
    Campaign::new(
        doc,
        &Overrides {
            samples: Some(20),
            seed: Some(5),
        },
    )
    .unwrap()
}

/// Row groups and batches of a Parquet file.
fn read(path: &std::path::Path) -> (usize, Vec<RecordBatch>) {
    let builder = ParquetRecordBatchReaderBuilder::try_new(File::open(path).unwrap()).unwrap();
    let groups = builder.metadata().num_row_groups();
    (
        groups,
        builder.build().unwrap().map(|b| b.unwrap()).collect(),
    )
}

#[test]
fn rows_are_identical_for_one_and_two_threads() {
    for sampler in ["lhs", "random", "sobol"] {
        let set = format!("campaign.sampler={sampler}");
        let c = small_campaign(&[&set]);
        let dir = tempfile::tempdir().unwrap();
        let run = |threads: usize, name: &str| {
            let out = dir.path().join(name);
            campaign::run(
                &c,
                &RunOptions {
                    out: out.clone(),
                    threads,
                    quiet: true,
                },
            )
            .unwrap();
            read(&out.join("runs.parquet"))
        };
        let (groups, one) = run(1, "one");
        let (_, two) = run(2, "two");
        assert_eq!(groups, 3, "20 rows in chunks of 7 are 3 row groups");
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
    assert_eq!(a.case_document(13).1, b.case_document(13).1);
    assert_ne!(a.case_document(13).1, a.case_document(14).1);
}

fn bad(sets: &[&str], needle: &str) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_envelope"));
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
