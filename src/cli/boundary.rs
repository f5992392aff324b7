//! `envelope boundary`: the `[[boundary]]` sweeps, and their printout and plots for campaigns.

use super::*;

/// Run the sweeps of `doc` into `dir/boundary.parquet`; prints each curve.
pub fn run_boundaries(
    doc: &envelope::config::Document,
    dir: &Path,
    threads: usize,
) -> anyhow::Result<(Vec<envelope::envelope::boundary::Point>, Vec<PathBuf>)> {
    let start = std::time::Instant::now();
    let (points, files) = envelope::envelope::boundary::run_all(doc, dir, threads)?;
    if points.is_empty() {
        return Ok((points, files));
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
    Ok((points, files))
}

pub fn cmd_boundary(c: &Common, threads: Option<usize>) -> anyhow::Result<i32> {
    let mut doc = envelope::config::Document::load(config_path(c)?)?;
    doc.apply_sets(&c.sets)?;
    envelope::build_model(&doc)?;
    let dir = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("envelopes").join(doc.name()));
    let (_, files) = run_boundaries(&doc, &dir, check_threads(threads)?.unwrap_or(0))?;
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
