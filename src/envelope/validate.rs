//! The one validator of a whole config: the lander, `[campaign]`,
//! `[dispersions]`, `[[envelope]]` (against the columns the campaign will
//! write), `[[boundary]]` and `[requirements]`, all before the first
//! landing. `check`, the campaign and `slurm` call it, so `check` refuses
//! exactly what they would.

use arrow::datatypes::DataType;

use super::boundary::{self, Sweep};
use super::definition::{definitions, Definition};
use super::requirements::{self, Requirement};
use crate::campaign::{rows, Campaign, Overrides};
use crate::config::error::ConfigResult;
use crate::config::Document;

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

/// Validate every section of `doc` (with the command line's overrides).
pub fn study(doc: &Document, overrides: &Overrides) -> ConfigResult<Study> {
    let raw = doc.raw()?;
    let campaign = Campaign::new(doc.clone(), overrides)?;
    let schema = rows::schema(&campaign.spec.dims, &campaign.layout());
    let columns: Vec<String> = schema
        .fields()
        .iter()
        .filter(|f| f.data_type() == &DataType::Float64)
        .map(|f| f.name().clone())
        .collect();
    let dispersed: Vec<String> = campaign.spec.dims.iter().map(|d| d.key.clone()).collect();
    let envelopes = definitions(raw.envelope.as_deref(), &dispersed, &columns)?;
    let sweeps = boundary::sweeps(doc)?;
    let requirements = requirements::parse(&raw.requirements)?;
    Ok(Study {
        campaign,
        envelopes,
        sweeps,
        requirements,
    })
}
