//! `envelope gear`: the Large-Displacement Gear Analysis of one gear.

use super::*;

pub fn cmd_gear(c: &Common) -> anyhow::Result<i32> {
    use envelope::gear_analysis::{output, Analysis};
    let mut doc = envelope::config::Document::load(config_path(c)?)?;
    doc.apply_sets(&c.sets)?;
    let valid = envelope::envelope::validate::document(&doc, &Default::default())?;
    let analysis = match valid.gear {
        Some(a) => a,
        None => Analysis::from_document(&doc)?,
    };
    let dir = c
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("envelopes").join(&analysis.name).join("gear"));
    if c.dry_run {
        outln!(
            "{}: {} gear-analysis cases into {} (dry run: nothing runs)",
            analysis.name,
            analysis.cases.len(),
            dir.display()
        );
        return Ok(0);
    }
    envelope::io::fs::create_dir_all(&dir)?;
    let start = std::time::Instant::now();
    let results = analysis.run();
    let wall = start.elapsed().as_secs_f64();
    let meta = envelope::io::parquet::metadata(&doc.to_toml(), &[]);
    let mut paths = output::write_tables(&dir, &analysis, &results, &meta)?;
    paths.extend(output::plots(&dir, &analysis, &results)?);
    outln!(
        "{}: {} cases in {:.2} s",
        analysis.name,
        results.len(),
        wall
    );
    outln!("  azimuth  angle  friction  max energy  limiting     slid  iterations/step");
    for r in &results {
        let k = &r.capability;
        outln!(
            "  {:>7.1}  {:>5.1}  {:>8.2}  {:>8.2} J  {:<11}  {:<4}  {:.1} (max {}){}",
            k.case.surface_azimuth_deg,
            k.case.surface_angle_deg,
            k.case.friction_coefficient,
            k.max_energy_j,
            k.limiting_member,
            if k.footpad_slid { "yes" } else { "no" },
            k.mean_iterations,
            k.max_iterations,
            if k.status == "stroke_limit" {
                String::new()
            } else {
                format!("  [{}]", k.status)
            }
        );
    }
    for p in paths {
        outln!("  wrote {}", p.display());
    }
    let failed = results
        .iter()
        .filter(|r| r.capability.status == "no_convergence")
        .count();
    Ok(if failed > 0 { 1 } else { 0 })
}
