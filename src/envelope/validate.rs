//! The one validator of a whole config: the lander, `[campaign]`,
//! `[dispersions]`, `[[envelope]]` (against the columns the campaign will
//! write), `[[boundary]]`, `[requirements]` and `[gear_analysis]`, all
//! before the first landing. Every command that reads a config calls
//! [`document`], so `check` refuses exactly what they would.

use arrow::datatypes::DataType;

use super::boundary::{self, Sweep};
use super::definition::{definitions, Definition};
use super::requirements::{self, Requirement};
use crate::campaign::{rows, Campaign, Overrides};
use crate::config::error::{ConfigError, ConfigResult};
use crate::config::plan::StudyPlan;
use crate::config::Document;
use crate::gear_analysis::Analysis;

/// Everything a campaign of `doc` will run and judge, validated.
pub struct Study {
    /// The campaign.
    pub campaign: Campaign,
    /// Its envelope tables.
    pub envelopes: Vec<Definition>,
    /// Its boundary sweeps.
    pub sweeps: Vec<Sweep>,
    /// Its requirements.
    pub requirements: Vec<Requirement>,
}

/// A validated document: a lander study, a gear analysis, or both.
pub struct Validated {
    /// The lander and its study (a document with a `[body]`, or without a
    /// `[gear_analysis]`).
    pub study: Option<Study>,
    /// The gear analysis, when `[gear_analysis]` is present.
    pub gear: Option<Analysis>,
}

/// Validate every section of `doc` that is present (with the command
/// line's overrides).
pub fn document(doc: &Document, overrides: &Overrides) -> ConfigResult<Validated> {
    let study = if doc.is_lander() {
        Some(study(&StudyPlan::new(doc)?, overrides)?)
    } else {
        None
    };
    let gear = if doc.table.contains_key("gear_analysis") {
        Some(Analysis::from_document(doc)?)
    } else {
        None
    };
    Ok(Validated { study, gear })
}

/// Validate the lander's study `plan` (with the command line's
/// overrides).
pub fn study(plan: &StudyPlan, overrides: &Overrides) -> ConfigResult<Study> {
    let campaign = Campaign::new(plan.clone(), overrides)?;
    let schema = rows::schema(&campaign.spec.dims, &campaign.layout());
    let columns: Vec<String> = schema
        .fields()
        .iter()
        .filter(|f| f.data_type() == &DataType::Float64)
        .map(|f| f.name().clone())
        .collect();
    let dispersed: Vec<String> = campaign.spec.dims.iter().map(|d| d.key.clone()).collect();
    let envelopes = definitions(plan.envelopes(), &dispersed, &columns)?;
    let sweeps = boundary::sweeps(plan)?;
    unique_figures("envelope", envelopes.iter().map(|d| d.name.as_str()))?;
    unique_figures("boundary", sweeps.iter().map(|s| s.name.as_str()))?;
    let requirements = requirements::parse(plan.requirements())?;
    Ok(Study {
        campaign,
        envelopes,
        sweeps,
        requirements,
    })
}

/// Two envelopes (or two boundaries) whose names give one figure file
/// (`tip-over!` and `tip over?` both draw `envelope_tip_over.svg`) would
/// overwrite each other: refused, naming both.
fn unique_figures<'a>(kind: &str, names: impl Iterator<Item = &'a str>) -> ConfigResult<()> {
    let mut seen: Vec<(String, &str)> = Vec::new();
    for (j, name) in names.enumerate() {
        let file = format!("{kind}_{}.svg", crate::io::plot::slug(name));
        if let Some(i) = seen.iter().position(|(f, _)| *f == file) {
            return Err(ConfigError::new(
                format!("{kind}.{j}.name"),
                format!(
                    "{name:?} and {:?} ({kind}.{i}) both draw {file}: give them names that \
                     differ in their letters or digits",
                    seen[i].1
                ),
            ));
        }
        seen.push((file, name));
    }
    Ok(())
}
