//! `envelope boundary`: the `[[boundary]]` sweeps, and their printout and plots for campaigns.

use super::*;

/// Run the sweeps of `doc` into `dir/boundary.parquet`; prints each curve.
pub fn run_boundaries(
    doc: &envelope::config::Document,
    dir: &Path,
    threads: usize,
) -> anyhow::Result<(Vec<envelope::envelope::boundary::Point>, Vec<PathBuf>)> {
    let sweeps = envelope::envelope::boundary::sweeps(doc)?;
    if sweeps.is_empty() {
        return Ok((Vec::new(), Vec::new()));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let start = std::time::Instant::now();
    let mut points = Vec::new();
    for s in &sweeps {
        points.extend(pool.install(|| s.run())?);
    }
    let landings: u64 = points.iter().map(|p| p.landings).sum();
    outln!(
        "  boundaries: {} points, {landings} landings in {:.1} s",
        points.len(),
        start.elapsed().as_secs_f64()
    );
    for p in &points {
        let series = if p.series.is_empty() {
            String::new()
        } else {
            format!("{} = {:<6} ", p.series, p.series_value)
        };
        let flags = [
            (p.non_monotonic, " non-monotonic"),
            (p.fails_at_min, " fails at y_min"),
            (p.safe_at_max, " safe to y_max"),
        ]
        .iter()
        .filter(|(f, _)| *f)
        .map(|(_, s)| *s)
        .collect::<String>();
        outln!(
            "    {}{} = {:<8} critical {} = {:.4}{flags}",
            series,
            p.x,
            p.x_value,
            p.y,
            p.y_critical
        );
    }
    std::fs::create_dir_all(dir)?;
    let path = dir.join("boundary.parquet");
    let meta = envelope::io::parquet::metadata(&doc.to_toml(), &[]);
    envelope::envelope::boundary::write_replacing(&path, "sweep", &points, &meta)?;
    let mut files = vec![path];
    files.extend(plot_boundaries(doc, dir, &points)?);
    Ok((points, files))
}

/// Critical y against x, one line per series value, per sweep.
fn plot_boundaries(
    doc: &envelope::config::Document,
    dir: &Path,
    points: &[envelope::envelope::boundary::Point],
) -> anyhow::Result<Vec<PathBuf>> {
    let mut names: Vec<&str> = points.iter().map(|p| p.boundary.as_str()).collect();
    names.dedup();
    let mut files = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let pts: Vec<_> = points.iter().filter(|p| p.boundary == *name).collect();
        let mut series: Vec<f64> = pts.iter().map(|p| p.series_value).collect();
        series.dedup_by(|a, b| a == b || (a.is_nan() && b.is_nan()));
        let data: Vec<(String, Vec<f64>, Vec<f64>)> = series
            .iter()
            .map(|s| {
                let of: Vec<_> = pts
                    .iter()
                    .filter(|p| p.series_value == *s || (s.is_nan() && p.series_value.is_nan()))
                    .collect();
                let label = if s.is_nan() {
                    pts[0].y.clone()
                } else {
                    format!("{} = {s}", pts[0].series)
                };
                (
                    label,
                    of.iter().map(|p| p.x_value).collect(),
                    of.iter().map(|p| p.y_critical).collect(),
                )
            })
            .collect();
        let panel = envelope::io::plot::Panel {
            y_label: format!("critical {}", pts[0].y),
            series: data
                .iter()
                .map(|(l, x, y)| envelope::io::plot::Series {
                    label: l.clone(),
                    x,
                    y,
                })
                .collect(),
        };
        files.extend(envelope::io::plot::line_figure(
            &dir.join(format!("boundary_{k}")),
            &format!("{}: {name} ({})", doc.name(), pts[0].criterion),
            &pts[0].x,
            &[panel],
        )?);
    }
    Ok(files)
}

pub fn cmd_boundary(c: &Common, threads: Option<usize>) -> anyhow::Result<i32> {
    let mut doc = envelope::config::Document::load(config_path(c)?)?;
    doc.apply_sets(&c.sets)?;
    envelope::build_model(&doc)?;
    let dir = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("envelopes").join(doc.name()));
    let (_, files) = run_boundaries(&doc, &dir, threads.unwrap_or(0))?;
    if files.is_empty() {
        anyhow::bail!(
            "{} has no [[boundary]] tables to sweep",
            config_path(c)?.display()
        );
    }
    for f in files {
        outln!("  wrote {}", f.display());
    }
    Ok(0)
}
