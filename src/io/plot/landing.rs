//! The figures of one landing: the paper's Figs. 9 and 10, the tilt and
//! stability margin, the footpad tracks in plan view, and the rigid and
//! flexible bodies overlaid.

use super::*;

/// A rock's base or a crater's rim crest in plan view (world x, y), m.
#[derive(Debug, Clone, Copy)]
pub struct RockOutline {
    /// Centre x, m.
    pub x: f64,
    /// Centre y, m.
    pub y: f64,
    /// Base radius, m.
    pub radius: f64,
}

/// The paper's Figs. 9 and 10 for one landing (c.g. accelerations, and main
/// strut load and stroke of every leg, against time), the tilt and static
/// stability margin against time, and the footpad tracks in plan view.
pub fn landing_figures(
    dir: &Path,
    name: &str,
    rec: &Recorder,
    legs: usize,
    rocks: &[RockOutline],
) -> crate::Result<Vec<PathBuf>> {
    let t = rec.column("time_s").unwrap_or(&[]);
    let col = |n: &str| rec.column(n).unwrap_or(&[]);
    let accel = [
        Panel {
            y_label: "normal accel, g".into(),
            series: vec![Series {
                label: "normal (body z)".into(),
                x: t,
                y: col("accel_normal_g"),
            }],
        },
        Panel {
            y_label: "longitudinal accel, g".into(),
            series: vec![Series {
                label: "longitudinal (body x)".into(),
                x: t,
                y: col("accel_longitudinal_g"),
            }],
        },
    ];
    let mut files = line_figure(
        &dir.join("cg_acceleration"),
        &format!("{name}: c.g. accelerations"),
        "time, s",
        &accel,
    )?;
    let main_strut = |quantity: &str, y_label: &str| Panel {
        y_label: y_label.into(),
        series: (0..legs)
            .map(|i| Series {
                label: format!("leg {i}"),
                x: t,
                y: col(&format!("leg{i}_main_{quantity}")),
            })
            .collect(),
    };
    let strut = [
        main_strut("load_n", "main strut load, N"),
        main_strut("stroke_m", "main strut stroke, m"),
    ];
    files.extend(line_figure(
        &dir.join("main_strut"),
        &format!("{name}: main strut load and stroke"),
        "time, s",
        &strut,
    )?);
    let attitude = [
        Panel {
            y_label: "Tilt (deg)".into(),
            series: vec![Series {
                label: "body z from vertical".into(),
                x: t,
                y: col("tilt_deg"),
            }],
        },
        Panel {
            y_label: "Stability margin (deg)".into(),
            series: vec![Series {
                label: "c.g. to nearest edge".into(),
                x: t,
                y: col("stability_margin_deg"),
            }],
        },
    ];
    files.extend(line_figure(
        &dir.join("attitude"),
        &format!("{name}: tilt and static stability margin"),
        "time, s",
        &attitude,
    )?);
    files.extend(footpad_tracks(dir, name, rec, legs, rocks)?);
    Ok(files)
}

/// The footpad tracks in plan view, with the rocks near them as outlines
/// of their bases (world x, y), one series broken by NaN between rocks.
fn footpad_tracks(
    dir: &Path,
    name: &str,
    rec: &Recorder,
    legs: usize,
    rocks: &[RockOutline],
) -> crate::Result<Vec<PathBuf>> {
    let col = |n: &str| rec.column(n).unwrap_or(&[]);
    let (px, py): (Vec<f64>, Vec<f64>) = (0..legs)
        .flat_map(|i| {
            col(&format!("pad{i}_x_m"))
                .iter()
                .copied()
                .zip(col(&format!("pad{i}_y_m")).iter().copied())
        })
        .unzip();
    let (x0, x1) = bounds(px.iter());
    let (y0, y1) = bounds(py.iter());
    let mut outline = (Vec::new(), Vec::new());
    for r in rocks {
        if r.x + r.radius < x0 - 0.5
            || r.x - r.radius > x1 + 0.5
            || r.y + r.radius < y0 - 0.5
            || r.y - r.radius > y1 + 0.5
        {
            continue;
        }
        for k in 0..=32 {
            let t = std::f64::consts::TAU * k as f64 / 32.0;
            outline.0.push(r.x + r.radius * t.cos());
            outline.1.push(r.y + r.radius * t.sin());
        }
        outline.0.push(f64::NAN);
        outline.1.push(f64::NAN);
    }
    let mut series: Vec<Series> = (0..legs)
        .map(|i| Series {
            label: format!("footpad {i}"),
            x: col(&format!("pad{i}_x_m")),
            y: col(&format!("pad{i}_y_m")),
        })
        .collect();
    if !outline.0.is_empty() {
        series.push(Series {
            label: "rocks, craters".into(),
            x: &outline.0,
            y: &outline.1,
        });
    }
    let tracks = [Panel {
        y_label: "y (m)".into(),
        series,
    }];
    line_figure(
        &dir.join("footpad_tracks"),
        &format!("{name}: footpad tracks, plan view"),
        "x (m)",
        &tracks,
    )
}

/// The paper's Fig. 9 comparison: normal and longitudinal c.g.
/// accelerations of the flexible and the rigid run of one config, plus the
/// same at every output point; returns the paths.
pub fn compare_rigid(
    dir: &Path,
    name: &str,
    flexible: &Recorder,
    rigid: &Recorder,
    points: &[crate::physics::flexible::OutputPoint],
) -> crate::Result<Vec<PathBuf>> {
    let mut quantities: Vec<(String, String)> = vec![
        ("accel_normal_g".into(), "c.g. normal accel, g".into()),
        (
            "accel_longitudinal_g".into(),
            "c.g. longitudinal accel, g".into(),
        ),
    ];
    for p in points {
        quantities.push((
            format!("{}_accel_normal_g", p.name),
            format!("{} normal accel, g", p.name),
        ));
        quantities.push((
            format!("{}_accel_longitudinal_g", p.name),
            format!("{} longitudinal accel, g", p.name),
        ));
    }
    let col = |r: &'_ Recorder, n: &str| -> Vec<f64> { r.column(n).unwrap_or(&[]).to_vec() };
    let data: Vec<[Vec<f64>; 4]> = quantities
        .iter()
        .map(|(q, _)| {
            [
                col(flexible, "time_s"),
                col(flexible, q),
                col(rigid, "time_s"),
                col(rigid, q),
            ]
        })
        .collect();
    let panels: Vec<Panel> = quantities
        .iter()
        .zip(&data)
        .map(|((_, label), d)| Panel {
            y_label: label.clone(),
            series: vec![
                Series {
                    label: "flexible body".into(),
                    x: &d[0],
                    y: &d[1],
                },
                Series {
                    label: "rigid body".into(),
                    x: &d[2],
                    y: &d[3],
                },
            ],
        })
        .collect();
    line_figure(
        &dir.join("compare_rigid"),
        &format!("{name}: flexible and rigid center body"),
        "time, s",
        &panels,
    )
}
