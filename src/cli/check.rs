//! `envelope check`: validate a config and print derived quantities.

use super::*;

pub fn cmd_check(c: &Common, json: bool) -> anyhow::Result<i32> {
    let (_, model) = envelope::load_model(config_path(c)?, &c.sets)?;
    let report = check_report::report(&model);
    if json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        outln!("{}", report.to_string().trim_end());
    }
    Ok(0)
}
