//! Replay by id: the model of one row of a finished campaign, rebuilt from
//! the config embedded in its `runs.parquet` and the row's dispersed
//! values (exactly the case the campaign ran).

use std::path::Path;

use arrow::array::{Float64Array, UInt64Array};

use crate::config::plan::StudyPlan;
use crate::Model;

/// One row to replay.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The case's model.
    pub model: Model,
    /// The campaign's study (as embedded).
    pub plan: StudyPlan,
    /// The row's dispersed values, by key.
    pub inputs: Vec<(String, f64)>,
}

/// The model of row `sample_id` of `dir/runs.parquet`, and the study it
/// was built from.
pub fn replay(dir: &Path, sample_id: u64) -> crate::Result<Replay> {
    // The table is the one its run wrote (a changed config or row would
    // land another lander): verified against the manifest's digest, as
    // `aggregate` does. A subset run's folder has no manifest: its level
    // files are verified as they are read back.
    let subset = dir.join("reliability.parquet").exists();
    if dir.join(crate::io::folder::MANIFEST).exists() || !subset {
        crate::io::folder::verified_manifest(dir)?;
    }
    let path = dir.join("runs.parquet");
    let builder = crate::io::parquet::reader(&path)?;
    let meta = |key: &str| crate::io::parquet::footer_value(&builder, key);
    let text = meta("envelope.config")
        .ok_or_else(|| crate::err!(Stored, "{}: no embedded config", path.display()))?;
    let seed = meta("envelope.seed").and_then(|v| v.parse::<u64>().ok());
    let plan = StudyPlan::stored(&text, "replay")?;
    let seed = seed.unwrap_or(plan.campaign().seed);
    let keys = plan.dispersed_keys();
    for batch in builder.build()? {
        let batch = batch?;
        let ids = crate::io::parquet::column::<UInt64Array>(&batch, "sample_id", "runs.parquet")?;
        let Some(row) = (0..ids.len()).find(|&i| ids.value(i) == sample_id) else {
            continue;
        };
        let mut values = Vec::with_capacity(keys.len());
        for k in &keys {
            let c = crate::io::parquet::column::<Float64Array>(&batch, k, "runs.parquet")?;
            values.push(c.value(row));
        }
        let mut model = plan.case_builder(&keys)?.model(&values)?;
        // The row's own rocks, as its campaign sampled them.
        model.place_features(seed, sample_id);
        return Ok(Replay {
            model,
            plan,
            inputs: keys.into_iter().zip(values).collect(),
        });
    }
    crate::bail!(
        Stored,
        "{}: no row with sample_id {sample_id}",
        path.display()
    )
}
