//! Helpers shared by the integration tests: configs with overrides.
#![allow(dead_code)]

use std::path::PathBuf;

use envelope::config::Document;
use envelope::Model;

pub mod source;

/// The built `envelope` binary as a command.
pub fn envelope_bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_envelope"))
}

/// Every shipped lander config with a lander of its own (files that only
/// extend one with another campaign, and gear-only files, aside).
pub const LANDERS: [&str; 4] = ["viking", "apollo-lm", "surveyor", "mars-flexible"];

/// Path of a shipped config.
pub fn config_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("configs")
        .join(format!("{name}.toml"))
}

/// A shipped config with `--set` style overrides.
pub fn model(name: &str, sets: &[&str]) -> Model {
    let mut doc = Document::load(&config_path(name)).expect("config loads");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    doc.apply_sets(&sets).expect("overrides apply");
    envelope::build_model(&doc).unwrap_or_else(|e| panic!("model builds: {e}"))
}

/// As [`model`] without the optional input checks (step limit, upward
/// touchdown): for tests of the integrator itself.
pub fn model_unchecked(name: &str, sets: &[&str]) -> Model {
    let mut doc = Document::load(&config_path(name)).expect("config loads");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    doc.apply_sets(&sets).expect("overrides apply");
    envelope::build_model_with(&doc, envelope::config::model::Checks::none())
        .unwrap_or_else(|e| panic!("model builds: {e}"))
}

/// Overrides for the rigid-pivot case: four legs, between legs downhill,
/// landing aligned with a `theta_deg` slope at `vv` m/s vertical, nearly
/// rigid non-crushing gear, plastic soil, no-slip friction.
pub fn rigid_pivot_sets(theta_deg: f64, vv: f64) -> Vec<String> {
    vec![
        "gear.azimuths_deg=[45.0, 135.0, 225.0, 315.0]".to_string(),
        "terrain.downhill_azimuth_deg=0".into(),
        format!("terrain.slope_deg={theta_deg}"),
        "touchdown.attitude_relative_to=surface".into(),
        format!("touchdown.vertical_velocity_mps={vv}"),
        "touchdown.velocity_azimuth_deg=0".into(),
        "gear.leg.main_strut.compression_stages=[]".into(),
        "gear.leg.main_strut.stiffness_n_per_m=5e7".into(),
        "gear.leg.drag_strut.stiffness_n_per_m=5e7".into(),
        "gear.leg.main_strut.friction_n=0".into(),
        // Stiff struts are springs, and an undamped spring gear bounces the
        // lander off its pads: damped near critically on the body (about
        // 2 √(k m) with the 60 kg the body shows at a pad), the gear takes
        // the pivot impact plastically, as the rigid-pivot criterion does.
        "gear.leg.main_strut.damping_n_s_per_m=1e5".into(),
        "gear.leg.drag_strut.damping_n_s_per_m=1e5".into(),
        "footpad.mass_kg=2.0".into(),
        "soil.model=rigid".into(),
        "soil.friction_coefficient=5.0".into(),
        "simulation.dt_s=2e-5".into(),
        "simulation.max_time_s=4".into(),
        "simulation.accel_filter_hz=0".into(),
        "limits.max_normal_accel_g=1000".into(),
        "limits.max_lateral_accel_g=1000".into(),
    ]
}

/// The planar rigid-pivot criterion solved for the horizontal velocity:
/// tip-over when `(u h − w d)² / (k² + r²) > 2 g r (1 − cos(β₀ − θ))`, with
/// `u = vh cos θ + vv sin θ`, `w = vv cos θ − vh sin θ`, `r = √(d² + h²)`,
/// `β₀ = atan(d/h)`, `k` the radius of gyration about the pivot axis through
/// the c.g. (pivot edge through the pads at ±45 deg).
pub fn planar_critical_velocity(m: &Model, theta_deg: f64, vv: f64) -> f64 {
    let pads: Vec<nalgebra::Vector3<f64>> = m.lander.legs.iter().map(|l| l.pad_m).collect();
    let props = envelope::physics::body::composite(&m.lander, pads.iter());
    let h = props.cg_m.z - pads[0].z;
    let d = pads[0].x - props.cg_m.x;
    let r = (d * d + h * h).sqrt();
    let k2 = props.inertia[(1, 1)] / props.mass_kg;
    let beta0 = (d / h).atan();
    let theta = theta_deg.to_radians();
    let need = (2.0 * m.gravity_mps2 * r * (1.0 - (beta0 - theta).cos()) * (k2 + r * r)).sqrt();
    (need + vv * (d * theta.cos() - h * theta.sin())) / (h * theta.cos() + d * theta.sin())
}

/// The campaign of `doc` with `samples` landings and, if given, `seed`
/// (as `--samples` and `--seed` set them).
pub fn campaign(doc: Document, samples: u64, seed: Option<u64>) -> envelope::campaign::Campaign {
    envelope::campaign::Campaign::new(
        envelope::config::plan::StudyPlan::new(&doc).unwrap(),
        &envelope::campaign::Overrides {
            samples: Some(samples),
            seed,
            ..Default::default()
        },
    )
    .unwrap()
}

/// Run a campaign on `threads` threads into `out`; returns the row groups
/// and batches of its `runs.parquet`.
pub fn run_campaign(
    c: &envelope::campaign::Campaign,
    out: &std::path::Path,
    threads: usize,
) -> (usize, Vec<arrow::record_batch::RecordBatch>) {
    envelope::campaign::run(
        c,
        &envelope::campaign::RunOptions {
            out: out.to_path_buf(),
            threads,
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    read_parquet(&out.join("runs.parquet"))
}

/// Row groups and batches of a Parquet file.
pub fn read_parquet(path: &std::path::Path) -> (usize, Vec<arrow::record_batch::RecordBatch>) {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(path).unwrap()).unwrap();
    let groups = builder.metadata().num_row_groups();
    (
        groups,
        builder.build().unwrap().map(|b| b.unwrap()).collect(),
    )
}

/// The values of column `name` (of arrow type `A`) over all `batches`, in
/// order, each taken by `value`.
pub fn column<A: 'static, T>(
    batches: &[arrow::record_batch::RecordBatch],
    name: &str,
    value: impl Fn(&A) -> Vec<T>,
) -> Vec<T> {
    batches
        .iter()
        .flat_map(|b| {
            let a = b
                .column_by_name(name)
                .unwrap_or_else(|| panic!("no column {name}"))
                .as_any()
                .downcast_ref::<A>()
                .unwrap_or_else(|| panic!("{name} is not {}", std::any::type_name::<A>()));
            value(a)
        })
        .collect()
}

/// The values of float column `name` over all `batches`, in order.
pub fn float_column(batches: &[arrow::record_batch::RecordBatch], name: &str) -> Vec<f64> {
    column(batches, name, |a: &arrow::array::Float64Array| {
        a.values().to_vec()
    })
}

/// The values of `UInt64` column `name` over all `batches`, in order.
pub fn u64_column(batches: &[arrow::record_batch::RecordBatch], name: &str) -> Vec<u64> {
    column(batches, name, |a: &arrow::array::UInt64Array| {
        a.values().to_vec()
    })
}

/// The values of string column `name` over all `batches`, in order (a
/// null as "").
pub fn string_column(batches: &[arrow::record_batch::RecordBatch], name: &str) -> Vec<String> {
    column(batches, name, |a: &arrow::array::StringArray| {
        a.iter().map(|v| v.unwrap_or("").to_string()).collect()
    })
}

/// A stable 64-bit digest (FNV-1a) of every value of every column of
/// `batches`, in order: floats by their bits, strings and dictionary
/// values by their text, nulls marked. Independent of the Parquet file's
/// metadata (config text, version), so it pins the rows alone.
pub fn rows_digest(batches: &[arrow::record_batch::RecordBatch]) -> u64 {
    use arrow::array::{Array, BooleanArray, Float64Array, StringArray, UInt64Array};
    use arrow::datatypes::DataType;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= *b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for b in batches {
        for (f, c) in b.schema().fields().iter().zip(b.columns()) {
            eat(f.name().as_bytes());
            let c = match c.data_type() {
                DataType::Dictionary(_, _) => arrow::compute::cast(c, &DataType::Utf8).unwrap(),
                _ => c.clone(),
            };
            for i in 0..c.len() {
                if c.is_null(i) {
                    eat(b"\0null");
                    continue;
                }
                let any = c.as_any();
                if let Some(a) = any.downcast_ref::<Float64Array>() {
                    eat(&a.value(i).to_bits().to_le_bytes());
                } else if let Some(a) = any.downcast_ref::<UInt64Array>() {
                    eat(&a.value(i).to_le_bytes());
                } else if let Some(a) = any.downcast_ref::<BooleanArray>() {
                    eat(&[a.value(i) as u8]);
                } else if let Some(a) = any.downcast_ref::<StringArray>() {
                    eat(a.value(i).as_bytes());
                } else {
                    panic!(
                        "column {} of type {} is not digested",
                        f.name(),
                        c.data_type()
                    );
                }
            }
        }
    }
    h
}

/// A small mars campaign on the command line (40 landings in parts of 6,
/// short landings, the config's boundary sweep) into `out`.
pub fn small_campaign(out: &std::path::Path, extra: &[&str]) -> std::process::Command {
    let mut cmd = envelope_bin();
    cmd.arg("--config").arg(config_path("mars"));
    for s in [
        "campaign.samples=40",
        "campaign.chunk_size=6",
        "simulation.max_time_s=2.5",
    ] {
        cmd.args(["--set", s]);
    }
    cmd.arg("--quiet").arg("--out").arg(out).args(extra);
    cmd
}

/// `envelope merge --out OUT SHARD...`, its output.
pub fn merge(out: &std::path::Path, shards: &[std::path::PathBuf]) -> std::process::Output {
    let mut cmd = envelope_bin();
    cmd.arg("merge").arg("--out").arg(out);
    cmd.args(shards);
    cmd.output().unwrap()
}

/// The `summary.json` of the campaign in `out`.
pub fn summary(out: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json"))
        .unwrap_or_else(|e| panic!("{}: {e}", out.join("summary.json").display()));
    serde_json::from_str(&text).unwrap()
}
