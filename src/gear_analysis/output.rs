//! `gear_history.parquet`, `gear_capability.parquet` and the plots: the
//! paper's Fig. 6 (maximum energy against surface angle, a curve per
//! friction) and the load-stroke curves of every member.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow::array::{ArrayRef, BooleanArray, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;

use super::{Analysis, CaseResult};
use crate::io::parquet::{with_unit, Writer};
use crate::io::plot::{self, Panel, Series};

fn f64_col(name: &str, values: impl Iterator<Item = f64>) -> (Field, ArrayRef) {
    (
        with_unit(Field::new(name, DataType::Float64, false), name),
        Arc::new(Float64Array::from_iter_values(values)),
    )
}

fn batch(cols: Vec<(Field, ArrayRef)>) -> crate::Result<RecordBatch> {
    let (fields, arrays): (Vec<Field>, Vec<ArrayRef>) = cols.into_iter().unzip();
    Ok(RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays)?)
}

fn write(
    path: &Path,
    b: &RecordBatch,
    meta: &[(String, String)],
    dict: &[&str],
) -> crate::Result<()> {
    let mut w = Writer::create(path, b.schema(), meta, dict)?;
    w.write(b)?;
    w.finish()
}

/// Write both tables into `dir`; returns their paths.
pub fn write_tables(
    dir: &Path,
    a: &Analysis,
    results: &[CaseResult],
    meta: &[(String, String)],
) -> crate::Result<Vec<PathBuf>> {
    let history = dir.join("gear_history.parquet");
    write(&history, &batch(history_columns(a, results))?, meta, &[])?;
    let capability = dir.join("gear_capability.parquet");
    write(&capability, &batch(capability_columns(results))?, meta, &[])?;
    Ok(vec![history, capability])
}

/// `gear_history.parquet`'s columns in file order: a row per step of every
/// case.
fn history_columns(a: &Analysis, results: &[CaseResult]) -> Vec<(Field, ArrayRef)> {
    let rows: Vec<(&CaseResult, &super::HistoryRow)> = results
        .iter()
        .flat_map(|r| r.history.iter().map(move |h| (r, h)))
        .collect();
    let case = |f: fn(&super::Case) -> f64| rows.iter().map(move |(r, _)| f(&r.capability.case));
    let mut cols = vec![
        f64_col("surface_azimuth_deg", case(|c| c.surface_azimuth_deg)),
        f64_col("surface_angle_deg", case(|c| c.surface_angle_deg)),
        f64_col("friction_coefficient", case(|c| c.friction_coefficient)),
        (
            Field::new("step", DataType::UInt64, false),
            Arc::new(UInt64Array::from_iter_values(
                rows.iter().map(|(_, h)| h.step),
            )) as ArrayRef,
        ),
    ];
    type Get = fn(&super::HistoryRow) -> f64;
    let scalars: [(&str, Get); 10] = [
        ("surface_displacement_m", |h| h.surface_displacement_m),
        ("normal_force_n", |h| h.normal_force_n),
        ("friction_force_n", |h| h.friction_force_n),
        ("pad_slide_m", |h| h.pad_slide_m),
        ("footpad_crush_stroke_m", |h| h.footpad_crush_stroke_m),
        ("energy_j", |h| h.energy_j),
        ("strut_energy_j", |h| h.strut_energy_j),
        ("friction_energy_j", |h| h.friction_energy_j),
        ("footpad_crush_energy_j", |h| h.footpad_crush_energy_j),
        ("unbalance_n", |h| h.unbalance_n),
    ];
    for (name, get) in scalars {
        cols.push(f64_col(name, rows.iter().map(|(_, h)| get(h))));
    }
    cols.push((
        Field::new("footpad_sliding", DataType::Boolean, false),
        Arc::new(BooleanArray::from_iter(
            rows.iter().map(|(_, h)| Some(h.footpad_sliding)),
        )),
    ));
    for (m, name) in a.members.iter().enumerate() {
        cols.push(f64_col(
            &format!("{name}_load_n"),
            rows.iter().map(|(_, h)| h.load_n[m]),
        ));
        cols.push(f64_col(
            &format!("{name}_stroke_m"),
            rows.iter().map(|(_, h)| h.stroke_m[m]),
        ));
    }
    cols.push((
        Field::new("iterations", DataType::UInt64, false),
        Arc::new(UInt64Array::from_iter_values(
            rows.iter().map(|(_, h)| h.iterations),
        )),
    ));
    cols
}

/// `gear_capability.parquet`'s columns in file order: a row per case.
fn capability_columns(results: &[CaseResult]) -> Vec<(Field, ArrayRef)> {
    let caps: Vec<&super::Capability> = results.iter().map(|r| &r.capability).collect();
    type Cap = fn(&super::Capability) -> f64;
    let numbers: [(&str, Cap); 12] = [
        ("surface_azimuth_deg", |c| c.case.surface_azimuth_deg),
        ("surface_angle_deg", |c| c.case.surface_angle_deg),
        ("friction_coefficient", |c| c.case.friction_coefficient),
        ("max_energy_j", |c| c.max_energy_j),
        ("strut_energy_j", |c| c.strut_energy_j),
        ("friction_energy_j", |c| c.friction_energy_j),
        ("footpad_crush_energy_j", |c| c.footpad_crush_energy_j),
        ("pad_slide_m", |c| c.pad_slide_m),
        ("surface_displacement_m", |c| c.surface_displacement_m),
        ("normal_force_n", |c| c.normal_force_n),
        ("mean_iterations", |c| c.mean_iterations),
        ("max_iterations", |c| c.max_iterations as f64),
    ];
    let mut cols = Vec::new();
    for (k, (name, get)) in numbers.iter().enumerate() {
        cols.push(f64_col(name, caps.iter().map(|c| get(c))));
        if k == 3 {
            cols.push((
                Field::new("limiting_member", DataType::Utf8, false),
                Arc::new(StringArray::from_iter_values(
                    caps.iter().map(|c| c.limiting_member.as_str()),
                )),
            ));
            cols.push((
                Field::new("footpad_slid", DataType::Boolean, false),
                Arc::new(BooleanArray::from_iter(
                    caps.iter().map(|c| Some(c.footpad_slid)),
                )),
            ));
        }
    }
    cols.push((
        Field::new("status", DataType::Utf8, false),
        Arc::new(StringArray::from_iter_values(
            caps.iter().map(|c| c.status.as_str()),
        )),
    ));
    cols.push((
        Field::new("steps", DataType::UInt64, false),
        Arc::new(UInt64Array::from_iter_values(caps.iter().map(|c| c.steps))),
    ));
    cols
}

/// The load-stroke figure's file stem, named by what it shows:
/// `gear_load_stroke_mu0p4` for μ = 0.4 (and `_az30` with several
/// azimuths; `p` for the decimal point, which a file stem cannot carry).
fn file_label(az: f64, mu: f64, azimuths: usize) -> String {
    let name = |v: f64| v.to_string().replace('.', "p").replace('-', "m");
    if azimuths > 1 {
        format!("gear_load_stroke_mu{}_az{}", name(mu), name(az))
    } else {
        format!("gear_load_stroke_mu{}", name(mu))
    }
}

fn mu_label(az: f64, mu: f64, azimuths: usize) -> String {
    if azimuths > 1 {
        format!("mu {mu} (azimuth {az} deg)")
    } else {
        format!("mu {mu}")
    }
}

/// The capability figure (Fig. 6) and, per friction, the load-stroke curves
/// of every member with a curve per surface angle; returns the paths.
pub fn plots(dir: &Path, a: &Analysis, results: &[CaseResult]) -> crate::Result<Vec<PathBuf>> {
    let mut groups: Vec<(f64, f64)> = Vec::new();
    for r in results {
        let c = &r.capability.case;
        let key = (c.surface_azimuth_deg, c.friction_coefficient);
        if !groups.contains(&key) {
            groups.push(key);
        }
    }
    let azimuths = {
        let mut v: Vec<f64> = groups.iter().map(|g| g.0).collect();
        v.dedup();
        v.len()
    };
    let of = |g: (f64, f64)| {
        results.iter().filter(move |r| {
            let c = &r.capability.case;
            (c.surface_azimuth_deg, c.friction_coefficient) == g
        })
    };
    let curves: Vec<(String, Vec<f64>, Vec<f64>)> = groups
        .iter()
        .map(|g| {
            let (x, y) = of(*g)
                .map(|r| {
                    (
                        r.capability.case.surface_angle_deg,
                        r.capability.max_energy_j,
                    )
                })
                .unzip();
            (mu_label(g.0, g.1, azimuths), x, y)
        })
        .collect();
    let panel = Panel {
        y_label: "max energy absorbed (J)".into(),
        series: curves
            .iter()
            .map(|(label, x, y)| Series {
                label: label.clone(),
                x,
                y,
            })
            .collect(),
    };
    let mut paths = plot::line_figure(
        &dir.join("gear_capability"),
        &format!("{}: maximum energy absorption capability", a.name),
        "surface angle (deg)",
        &[panel],
    )?;
    for g in &groups {
        let cases: Vec<&CaseResult> = of(*g).collect();
        let stroke: Vec<Vec<Vec<f64>>> = cases
            .iter()
            .map(|r| {
                (0..a.members.len())
                    .map(|m| r.history.iter().map(|h| h.stroke_m[m]).collect())
                    .collect()
            })
            .collect();
        let load: Vec<Vec<Vec<f64>>> = cases
            .iter()
            .map(|r| {
                (0..a.members.len())
                    .map(|m| r.history.iter().map(|h| h.load_n[m]).collect())
                    .collect()
            })
            .collect();
        let panels: Vec<Panel> = a
            .members
            .iter()
            .enumerate()
            .map(|(m, name)| Panel {
                y_label: format!("{name} load (N)"),
                series: cases
                    .iter()
                    .enumerate()
                    .map(|(c, r)| Series {
                        label: format!("{} deg", r.capability.case.surface_angle_deg),
                        x: &stroke[c][m],
                        y: &load[c][m],
                    })
                    .collect(),
            })
            .collect();
        paths.extend(plot::line_figure(
            &dir.join(file_label(g.0, g.1, azimuths)),
            &format!(
                "{}: member load against stroke, {}",
                a.name,
                mu_label(g.0, g.1, azimuths)
            ),
            "stroke (m, compression positive)",
            &panels,
        )?);
    }
    Ok(paths)
}
