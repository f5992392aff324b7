//! The `runs.parquet` row layout: `sample_id`, every dispersed input (named
//! by its key path), `outcome` and `failure_stage` (dictionary strings), one
//! boolean per mode, the landing metrics as flat unit-suffixed `f64`
//! columns, per strut and per footpad columns, `contact_changes`,
//! `contact_chatter` and `steps`.

use std::sync::Arc;

use arrow::array::{ArrayRef, BooleanArray, DictionaryArray, Float64Array, UInt64Array};
use arrow::datatypes::{DataType, Field, Int32Type, Schema, SchemaRef};
use arrow::record_batch::RecordBatch;

use super::dispersion::Dispersion;
use super::Row;
use crate::io::parquet::with_unit;
use crate::landing::outcome::{FailureStage, LandingResult, Outcome};
use crate::physics::lander::STRUT_NAMES as STRUTS;

type Metric = (&'static str, fn(&LandingResult) -> f64);

/// Scalar metrics, in column order.
const METRICS: [Metric; 28] = [
    ("first_failure_time_s", |r| r.first_failure_time_s),
    ("tip_time_s", |r| r.tip_time_s),
    ("settle_time_s", |r| r.settle_time_s),
    ("max_stroke_fraction", |r| r.max_stroke_fraction),
    ("min_stability_margin_m", |r| r.min_stability_margin_m),
    ("min_stability_margin_deg", |r| r.min_stability_margin_deg),
    ("tip_energy_margin_j", |r| r.tip_energy_margin_j),
    ("tip_reference_energy_j", |r| r.tip_reference_energy_j),
    ("peak_cg_accel_g", |r| r.peak_cg_accel_g),
    ("peak_normal_accel_g", |r| r.peak_normal_accel_g),
    ("peak_longitudinal_accel_g", |r| r.peak_longitudinal_accel_g),
    ("peak_transverse_accel_g", |r| r.peak_transverse_accel_g),
    ("peak_lateral_accel_g", |r| r.peak_lateral_accel_g),
    ("min_body_clearance_m", |r| r.min_body_clearance_m),
    ("rocks_met", |r| r.rocks_met as f64),
    ("craters_met", |r| r.craters_met as f64),
    ("tallest_rock_under_pad_m", |r| r.tallest_rock_under_pad_m),
    ("tallest_rock_under_body_m", |r| r.tallest_rock_under_body_m),
    ("first_contact_pad", |r| {
        r.first_contact_pad.map_or(f64::NAN, |i| i as f64)
    }),
    ("net_slide_m", |r| r.net_slide_m),
    ("final_tilt_deg", |r| r.final_tilt_deg),
    ("energy_error_fraction", |r| r.energy_error_fraction),
    ("initial_kinetic_energy_j", |r| r.initial_kinetic_j),
    ("strut_energy_j", |r| r.energy.strut_j),
    ("soil_energy_j", |r| r.energy.soil_j),
    ("friction_energy_j", |r| r.energy.friction_j),
    ("footpad_crush_energy_j", |r| r.energy.footpad_crush_j),
    ("simulated_time_s", |r| r.simulated_time_s),
];

/// The overall margin column: the least of the mode margins.
pub const MARGIN_ANY: &str = "margin_any";

/// What the per-leg and per-output-point columns depend on.
#[derive(Debug, Clone, Default)]
pub struct Layout {
    /// Legs.
    pub legs: usize,
    /// Output point names.
    pub points: Vec<String>,
}

impl Layout {
    /// The layout of `model`.
    pub fn of(model: &crate::Model) -> Layout {
        Layout {
            legs: model.lander.legs.len(),
            points: model
                .lander
                .output_points
                .iter()
                .map(|p| p.name.clone())
                .collect(),
        }
    }
}

type PointMetric = (
    &'static str,
    fn(&crate::landing::outcome::PointPeaks) -> f64,
);

/// Peak accelerations per output point: `<name>_peak_accel_g`, ...
const POINT_METRICS: [PointMetric; 3] = [
    ("peak_accel_g", |p| p.peak_accel_g),
    ("peak_normal_accel_g", |p| p.peak_normal_accel_g),
    ("peak_lateral_accel_g", |p| p.peak_lateral_accel_g),
];

/// Per-leg column names and accessors.
fn leg_columns(legs: usize) -> Vec<(String, usize, usize)> {
    // (name, leg, kind): kind 0..9 strut metrics, 9..13 pad metrics.
    let mut out = Vec::new();
    for i in 0..legs {
        for (j, s) in STRUTS.iter().enumerate() {
            out.push((format!("leg{i}_{s}_max_compression_m"), i, 3 * j));
            out.push((format!("leg{i}_{s}_max_load_n"), i, 3 * j + 1));
            out.push((format!("leg{i}_{s}_max_stroke_fraction"), i, 3 * j + 2));
        }
        out.push((format!("pad{i}_max_penetration_m"), i, 9));
        out.push((format!("pad{i}_net_slide_m"), i, 10));
        out.push((format!("pad{i}_slide_path_m"), i, 11));
        out.push((format!("pad{i}_max_tilt_deg"), i, 12));
    }
    out
}

fn leg_value(r: &LandingResult, leg: usize, kind: usize) -> f64 {
    if kind < 9 {
        let s = &r.struts[leg][kind / 3];
        [s.max_compression_m, s.max_load_n, s.max_stroke_fraction][kind % 3]
    } else {
        let p = &r.pads[leg];
        [
            p.max_penetration_m,
            p.net_slide_m,
            p.slide_path_m,
            p.max_tilt_deg,
        ][kind - 9]
    }
}

/// The margin columns in order: one per mode with a margin, then
/// [`MARGIN_ANY`].
pub fn margin_columns() -> Vec<&'static str> {
    Outcome::with_margins()
        .filter_map(|m| m.margin_column())
        .chain(std::iter::once(MARGIN_ANY))
        .collect()
}

fn margin_of(r: &LandingResult, column: &str) -> Option<f64> {
    if column == MARGIN_ANY {
        return r.margins.any();
    }
    Outcome::with_margins()
        .find(|m| m.margin_column() == Some(column))
        .and_then(|m| r.margins.0[m])
}

/// The Arrow schema for `dims` and a layout.
pub fn schema(dims: &[Dispersion], layout: &Layout) -> SchemaRef {
    let legs = layout.legs;
    let dict = DataType::Dictionary(Box::new(DataType::Int32), Box::new(DataType::Utf8));
    let mut fields = vec![Field::new("sample_id", DataType::UInt64, false)];
    for d in dims {
        let unit_name = d.key.rsplit('.').next().unwrap_or(&d.key);
        fields.push(with_unit(
            Field::new(&d.key, DataType::Float64, false),
            unit_name,
        ));
    }
    fields.push(Field::new("outcome", dict.clone(), false));
    fields.push(Field::new("failure_stage", dict, true));
    for m in Outcome::FAILURES {
        fields.push(Field::new(m.name(), DataType::Boolean, false));
    }
    fields.push(Field::new("settled", DataType::Boolean, false));
    for name in margin_columns() {
        fields.push(with_unit(
            Field::new(name, DataType::Float64, true),
            "_fraction",
        ));
    }
    for (name, _) in METRICS {
        fields.push(with_unit(Field::new(name, DataType::Float64, false), name));
    }
    for (name, _, _) in leg_columns(legs) {
        fields.push(with_unit(
            Field::new(&name, DataType::Float64, false),
            &name,
        ));
    }
    for p in &layout.points {
        for (m, _) in POINT_METRICS {
            let name = format!("{p}_{m}");
            fields.push(with_unit(
                Field::new(&name, DataType::Float64, false),
                &name,
            ));
        }
    }
    fields.push(Field::new("contact_changes", DataType::UInt64, false));
    fields.push(Field::new("contact_chatter", DataType::UInt64, false));
    fields.push(Field::new("steps", DataType::UInt64, false));
    Arc::new(Schema::new(fields))
}

/// The outcome column value of a row.
pub fn outcome_name(r: &Row) -> &'static str {
    match &r.result {
        Ok(l) => l.outcome.name(),
        Err(_) => Outcome::NumericalFailure.name(),
    }
}

fn dictionary(values: Vec<Option<&str>>) -> ArrayRef {
    let d: DictionaryArray<Int32Type> = values.into_iter().collect();
    Arc::new(d)
}

/// One record batch of rows.
pub fn batch(schema: &SchemaRef, rows: &[Row], layout: &Layout) -> crate::Result<RecordBatch> {
    let legs = layout.legs;
    let mut cols: Vec<ArrayRef> = Vec::with_capacity(schema.fields().len());
    cols.push(Arc::new(UInt64Array::from_iter_values(
        rows.iter().map(|r| r.sample_id),
    )));
    let dims = rows.first().map_or(0, |r| r.inputs.len());
    for j in 0..dims {
        cols.push(Arc::new(Float64Array::from_iter_values(
            rows.iter().map(|r| r.inputs[j]),
        )));
    }
    cols.push(dictionary(
        rows.iter().map(|r| Some(outcome_name(r))).collect(),
    ));
    cols.push(dictionary(
        rows.iter()
            .map(|r| match &r.result {
                Ok(l) => l.failure_stage,
                Err(e) => Some(e.stage()),
            })
            .map(|stage| stage.map(FailureStage::name))
            .collect(),
    ));
    for m in Outcome::FAILURES {
        cols.push(Arc::new(BooleanArray::from_iter(rows.iter().map(|r| {
            Some(match &r.result {
                Ok(l) => l.flags[m],
                Err(_) => m == Outcome::NumericalFailure,
            })
        }))));
    }
    cols.push(Arc::new(BooleanArray::from_iter(
        rows.iter()
            .map(|r| Some(r.result.as_ref().is_ok_and(|l| l.settled))),
    )));
    for name in margin_columns() {
        cols.push(Arc::new(Float64Array::from_iter(rows.iter().map(|r| {
            r.result.as_ref().ok().and_then(|l| margin_of(l, name))
        }))));
    }
    let value = |r: &Row, f: &dyn Fn(&LandingResult) -> f64| r.result.as_ref().map_or(f64::NAN, f);
    for (_, f) in METRICS {
        cols.push(Arc::new(Float64Array::from_iter_values(
            rows.iter().map(|r| value(r, &f)),
        )));
    }
    for (_, leg, kind) in leg_columns(legs) {
        cols.push(Arc::new(Float64Array::from_iter_values(
            rows.iter()
                .map(|r| value(r, &|l: &LandingResult| leg_value(l, leg, kind))),
        )));
    }
    for k in 0..layout.points.len() {
        for (_, f) in POINT_METRICS {
            cols.push(Arc::new(Float64Array::from_iter_values(rows.iter().map(
                |r| {
                    value(r, &|l: &LandingResult| {
                        l.output_points.get(k).map_or(f64::NAN, f)
                    })
                },
            ))));
        }
    }
    for f in [
        |l: &LandingResult| l.contact_changes,
        |l: &LandingResult| l.contact_chatter,
        |l: &LandingResult| l.steps,
    ] {
        cols.push(Arc::new(UInt64Array::from_iter_values(
            rows.iter().map(|r| r.result.as_ref().map_or(0, f)),
        )));
    }
    Ok(RecordBatch::try_new(schema.clone(), cols)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every float column of `runs.parquet` carries its unit (the
    /// dataframe check in `.ci/run` reads it): a metric added without a
    /// unit suffix or a named unit fails here.
    #[test]
    fn every_float_column_has_a_unit() {
        let layout = Layout {
            legs: 4,
            points: vec!["imu".into()],
        };
        let schema = schema(&[], &layout);
        for f in schema.fields() {
            if matches!(f.data_type(), DataType::Float64) {
                assert!(
                    f.metadata().contains_key("unit"),
                    "{} has no unit",
                    f.name()
                );
            }
        }
    }
}
