//! `envelope check`: validate a config and print derived quantities.

use super::*;

pub fn cmd_check(c: &Common, json: bool) -> anyhow::Result<i32> {
    let (doc, model) = envelope::load_model(config_path(c)?, &c.sets)?;
    // What every command checks before it runs: the study sections and,
    // when present, the gear analysis.
    envelope::envelope::validate::study(&doc, &envelope::campaign::Overrides::default())?;
    if doc.table.contains_key("gear_analysis") {
        envelope::gear_analysis::Analysis::from_document(&doc)?;
    }
    let report = check_report::report(&model);
    if json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        outln!("{}", report.to_string().trim_end());
    }
    Ok(0)
}
