//! `envelope boundary`: the `[[boundary]]` sweeps, and their printout and plots for campaigns.

use super::*;

/// Print each curve point of the sweeps.
pub fn print_boundaries(points: &[envelope::envelope::boundary::Point]) -> anyhow::Result<()> {
    if points.is_empty() {
        return Ok(());
    }
    let landings: u64 = points.iter().map(|p| p.landings).sum();
    outln!("  boundaries: {} points, {landings} landings", points.len());
    for p in points {
        let series = if p.series.is_empty() {
            String::new()
        } else {
            format!("{} = {:<6} ", p.series, p.series_value)
        };
        let mut flags = [
            (p.non_monotonic, " non-monotonic"),
            (p.fails_at_min, " fails at y_min"),
            (p.safe_at_max, " safe to y_max"),
        ]
        .iter()
        .filter(|(f, _)| *f)
        .map(|(_, s)| *s)
        .collect::<String>();
        if p.numerical_failures > 0 {
            flags.push_str(&format!(
                " {} numerical failures{}",
                p.numerical_failures,
                if p.near_numerical_failure {
                    " (next to the crossing)"
                } else {
                    ""
                }
            ));
        }
        let band = if p.method == "adaptive" {
            format!(
                " (P = {}, band {:.4} to {:.4})",
                p.level, p.y_safe, p.y_fail
            )
        } else {
            String::new()
        };
        outln!(
            "    {}{} = {:<8} critical {} = {:.4}{band}{flags}",
            series,
            p.x,
            p.x_value,
            p.y,
            p.y_critical
        );
    }
    Ok(())
}

pub fn cmd_boundary(c: &Common, threads: Option<usize>) -> anyhow::Result<i32> {
    let mut doc = envelope::config::Document::load(config_path(c)?)?;
    doc.apply_sets(&c.sets)?;
    let overrides = envelope::campaign::Overrides {
        fixed_sets: true,
        ..Default::default()
    };
    let plan = envelope::config::plan::StudyPlan::new(&doc)?;
    let study = envelope::envelope::validate::study(&plan, &overrides)?;
    let dir = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("envelopes").join(plan.name()));
    if c.dry_run {
        let landings: u64 = study.sweeps.iter().map(|s| s.landings()).sum();
        outln!(
            "{}: {} boundary sweeps, at most {landings} landings, into {} (dry run: nothing runs)",
            plan.name(),
            study.sweeps.len(),
            dir.display()
        );
        return Ok(if study.sweeps.is_empty() { 2 } else { 0 });
    }
    let start = std::time::Instant::now();
    interrupt()?;
    let threads = check_threads(threads)?.unwrap_or(0);
    let (points, files) = match envelope::envelope::boundary::run_all(&plan, &dir, threads) {
        Err(envelope::Error::Interrupted) => {
            eprintln!("envelope: interrupted: no boundary written; rerun the same command");
            return Ok(130);
        }
        done => done?,
    };
    print_boundaries(&points)?;
    if !points.is_empty() {
        outln!("  in {:.1} s", start.elapsed().as_secs_f64());
    }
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
