//! `envelope check`: validate a config and print derived quantities.

use super::*;

/// Validate every section present, as every command would before it runs
/// (a `--set` on a dispersed key included: the campaign refuses it), and
/// print the lander's derived quantities, or the gear analysis's cases.
pub fn cmd_check(c: &Common, json: bool) -> anyhow::Result<i32> {
    let mut doc = envelope::config::Document::load(config_path(c)?)?;
    doc.apply_sets(&c.sets)?;
    let valid = envelope::envelope::validate::document(&doc, &Default::default())?;
    if let Some(study) = &valid.study {
        let plan = study.campaign.plan();
        let model = plan.model()?;
        let report = check_report::report(&model).with_design_limits(&model, plan.dispersions());
        // The digest of the resolved config (overrides applied), as
        // report.html shows it for the run.
        let digest = envelope::io::folder::hash_text(&plan.text());
        if json {
            let mut v = serde_json::to_value(&report)?;
            v["config_digest"] = digest.into();
            outln!("{}", serde_json::to_string_pretty(&v)?);
        } else {
            outln!("{}", report.to_string().trim_end());
            outln!("  config digest        {}", &digest[..16]);
        }
    }
    if let Some(g) = valid.gear {
        if json && valid.study.is_none() {
            outln!(
                "{}",
                serde_json::json!({"name": g.name, "gear_analysis_cases": g.cases.len()})
            );
        } else if !json {
            outln!(
                "gear analysis {}: {} cases, members {}",
                g.name,
                g.cases.len(),
                g.members.join(", ")
            );
        }
    }
    Ok(0)
}
