//! `envelope aggregate DIR`: recompute the envelope tables of a finished run.

use super::*;

pub fn cmd_aggregate(c: &Common, dir: &Path) -> anyhow::Result<i32> {
    let config = match &c.config {
        Some(p) => {
            let mut doc = envelope::config::Document::load(p)?;
            doc.apply_sets(&c.sets)?;
            match envelope::envelope::validate::document(&doc, &Default::default())?.study {
                Some(study) => Some(study.campaign.plan().clone()),
                // A gear analysis only: refused, naming the command for it.
                None => Some(envelope::config::plan::StudyPlan::new(&doc)?),
            }
        }
        None => None,
    };
    let agg = envelope::envelope::aggregate(dir, config.as_ref())?;
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // Sweeps and adaptive boundaries already in the folder (a Slurm merge
    // job runs them first) are drawn on the heat maps.
    let path = dir.join("boundary.parquet");
    let boundaries: Vec<_> = if path.exists() {
        envelope::envelope::boundary::read(&path)?
            .into_iter()
            .filter(|p| p.method != "monte_carlo")
            .collect()
    } else {
        Vec::new()
    };
    let plots = envelope::envelope::plot(dir, &name, &agg, &boundaries)?;
    outln!(
        "{}: {} envelope rows from {} landings",
        dir.display(),
        agg.rows.len(),
        agg.landings
    );
    outln!("  wrote {}", agg.path.display());
    outln!("  wrote {}", agg.sensitivity_path.display());
    outln!("  wrote {}", agg.worst_path.display());
    for f in &plots {
        outln!("  wrote {}", f.display());
    }
    let summary = envelope::envelope::post::report(dir, &name, &agg, &boundaries)?;
    outln!(
        "  wrote {}",
        envelope::envelope::summary::write(dir, &summary)?.display()
    );
    let mut figures: Vec<String> = plots
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    // The boundaries' own figures, when they ran in this folder.
    for e in std::fs::read_dir(dir)?.flatten() {
        let n = e.file_name().to_string_lossy().into_owned();
        if n.starts_with("boundary_") && n.ends_with(".svg") {
            figures.push(n);
        }
    }
    figures.sort();
    for f in envelope::envelope::post::page(dir, &summary, &agg, &figures)? {
        outln!("  wrote {}", f.display());
    }
    super::campaign::report_requirements(&summary)
}
