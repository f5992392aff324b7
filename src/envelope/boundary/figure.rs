//! The sweep figures and their captions.

use super::*;

/// The caption of sweep figure `boundary_<name>` (and of the heat map its curve
/// is drawn on): the conditions the sweep holds fixed.
pub fn caption(s: &Sweep) -> String {
    let held: Vec<String> = s
        .fixed
        .iter()
        .map(|(k, v)| {
            format!(
                "{} = {v}",
                crate::io::plot::lower_first(&crate::io::plot::label(k))
            )
        })
        .collect();
    let (y, x) = (
        crate::io::plot::lower_first(&crate::io::plot::label(&s.y.0)),
        crate::io::plot::lower_first(&crate::io::plot::label(&s.x.0)),
    );
    let mut text = match &s.method {
        Method::Sweep => format!(
            "Direct sweep ({}): critical {y} against {x}, bisected to {} of its range",
            s.criterion.name(),
            s.tolerance
        ),
        Method::Adaptive { budget, levels, .. } => format!(
            "Adaptive boundary ({}): the contour of P(fail) = {} in {y} against {x}, from at \
             most {budget} landings placed where a local logistic classifier was least sure; \
             thin lines bound its band (where the classifier cannot tell the side at 95 %, \
             narrowed by the landings on each x value), the design stopping when every band \
             is under {} of the y range",
            s.criterion.name(),
            levels
                .iter()
                .map(|l| l.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            s.tolerance
        ),
    };
    let dispersed = matches!(
        s.method,
        Method::Adaptive {
            dispersed: true,
            ..
        }
    );
    if dispersed {
        text.push_str(
            "; every other dispersed input (and the rocks and craters) drawn per landing as \
             the campaign's case of the same index",
        );
    } else if !held.is_empty() {
        text.push_str(&format!(
            "; every other dispersed input held at its configured value: {}",
            held.join(", ")
        ));
    }
    text.push_str(
        ". A marker at the top of the range means safe up to it; where the verdict turns safe \
         again above the crossing, a second line marks the highest safe value found (the band \
         in which it flips).",
    );
    text
}

/// Critical y against x, one line per series value, per sweep.
pub(super) fn plot_boundaries(
    config: &str,
    dir: &Path,
    points: &[Point],
) -> crate::Result<Vec<std::path::PathBuf>> {
    let mut names: Vec<&str> = points.iter().map(|p| p.boundary.as_str()).collect();
    names.dedup();
    let mut files = Vec::new();
    for name in &names {
        let pts: Vec<_> = points.iter().filter(|p| p.boundary == *name).collect();
        let mut series: Vec<f64> = pts.iter().map(|p| p.series_value).collect();
        series.dedup_by(|a, b| a == b || (a.is_nan() && b.is_nan()));
        let mut data: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
        for s in &series {
            let of: Vec<_> = pts
                .iter()
                .filter(|p| p.series_value == *s || (s.is_nan() && p.series_value.is_nan()))
                .collect();
            let label = if s.is_nan() {
                crate::io::plot::label(&pts[0].y)
            } else {
                format!("{} = {s}", crate::io::plot::label(&pts[0].series))
            };
            let x: Vec<f64> = of.iter().map(|p| p.x_value).collect();
            // Each point's critical value, or `other` where `when` holds.
            let curve = |when: fn(&Point) -> bool, other: fn(&Point) -> f64| -> Vec<f64> {
                of.iter()
                    .map(|p| if when(p) { other(p) } else { p.y_critical })
                    .collect()
            };
            // Safe to the top of the range: drawn there (the curve's lower
            // bound), not left out.
            let y = curve(|p| p.safe_at_max, |p| p.y_safe);
            let adaptive = of.iter().any(|p| p.method == "adaptive");
            let levels: Vec<f64> = {
                let mut l: Vec<f64> = of.iter().map(|p| p.level).collect();
                l.dedup_by(|a, b| a == b || (a.is_nan() && b.is_nan()));
                l
            };
            if adaptive {
                // One curve and its band per level.
                for level in levels {
                    let at: Vec<_> = of.iter().filter(|p| p.level == level).collect();
                    let xs: Vec<f64> = at.iter().map(|p| p.x_value).collect();
                    let name = match pts[0].series.is_empty() {
                        true => format!("P(fail) = {level}"),
                        false => format!("{label}, P = {level}"),
                    };
                    let line = |f: fn(&Point) -> f64| at.iter().map(|p| f(p)).collect::<Vec<_>>();
                    data.push((
                        name.clone(),
                        xs.clone(),
                        line(|p| {
                            if p.safe_at_max {
                                p.y_safe
                            } else {
                                p.y_critical
                            }
                        }),
                    ));
                    data.push((format!("{name}: band from"), xs.clone(), line(|p| p.y_safe)));
                    data.push((format!("{name}: band to"), xs, line(|p| p.y_fail)));
                }
                continue;
            }
            data.push((label.clone(), x.clone(), y));
            // Where the verdict is not monotonic, the top of the band in
            // which it flips (the highest safe value found).
            if of.iter().any(|p| p.non_monotonic) {
                let top = curve(|p| p.non_monotonic, |p| p.y_highest_safe);
                data.push((format!("{label}: safe again up to"), x, top));
            }
        }
        let panel = crate::io::plot::Panel {
            y_label: format!(
                "Critical {}",
                crate::io::plot::lower_first(&crate::io::plot::label(&pts[0].y))
            ),
            series: data
                .iter()
                .map(|(l, x, y)| crate::io::plot::Series {
                    label: l.clone(),
                    x,
                    y,
                })
                .collect(),
        };
        files.extend(crate::io::plot::line_figure(
            &dir.join(format!("boundary_{}", crate::io::plot::slug(name))),
            &format!("{config}: {name} ({})", pts[0].criterion),
            &crate::io::plot::label(&pts[0].x),
            &[panel],
        )?);
    }
    Ok(files)
}
