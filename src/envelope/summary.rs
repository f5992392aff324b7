//! `summary.json`: the numbers of the campaign's summary, for scripts. It
//! holds what was run, P(safe) with its one-sided 95 % bound, the counts per
//! outcome and per failure mode, each margin's least value and the landings
//! near its boundary, the top drivers of each mode, the worst landings per
//! mode with the command that replays each, the numerical failures per
//! `failure_stage` with what to do about them, and the `[requirements]`
//! verdicts. The terminal summary prints the same numbers.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::requirements::{judge, parse};
use super::Aggregate;
use crate::landing::outcome::{failure_stage_advice, Outcome};
use crate::stats::interval::clopper_pearson_upper;

/// Drivers listed per mode.
pub const DRIVERS: usize = 3;

/// Fewest failures (and fewest safe landings) of a mode for its drivers to
/// be listed: a logistic regression on fewer events than this fits noise
/// (two numerical failures in 3000 landings gave "drivers" of ±6 log-odds
/// per standard deviation). Ten events per input is the usual rule for
/// stable coefficients (Peduzzi et al. 1996, J. Clin. Epidemiol. 49(12));
/// ten in all is the least below which no ranking means anything.
/// `sensitivity.parquet` keeps every coefficient with its `events`.
pub const MIN_DRIVER_EVENTS: u64 = 10;

/// One driver of a failure mode.
#[derive(Debug, Clone, Serialize)]
pub struct Driver {
    /// Dispersed input.
    pub input: String,
    /// Logistic-regression coefficient: change of log-odds per standard
    /// deviation of the input.
    pub log_odds_per_std: f64,
}

/// What a mode's drivers were fitted on.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DriverBasis {
    /// Failures of the mode among the landings at risk of it.
    pub events: u64,
    /// Inputs of the regression.
    pub inputs: u64,
}

impl DriverBasis {
    /// Whether the coefficients' sizes are rough: fewer than ten failures
    /// per input (Peduzzi et al. 1996), where the prior
    /// ([`super::sensitivity::PRIOR_SD`]) rather than the data bounds them
    /// and the order of the inputs is what can be read.
    pub fn rough(&self) -> bool {
        self.events < 10 * self.inputs
    }

    /// The caveat for rough sizes, or nothing.
    pub fn caveat(&self) -> String {
        if self.rough() {
            format!(
                "{} failures for {} inputs, fewer than 10 per input: read the order, not the sizes",
                self.events, self.inputs
            )
        } else {
            String::new()
        }
    }
}

/// A margin's distribution at a glance.
#[derive(Debug, Clone, Serialize)]
pub struct MarginSummary {
    /// `margin_<mode>` column.
    pub column: String,
    /// Least value.
    pub least: f64,
    /// Landings below zero (failed).
    pub failed: u64,
    /// Landings within [`super::NEAR_BOUNDARY`] of zero.
    pub near_boundary: u64,
    /// Landings with the margin.
    pub n: u64,
}

/// One of the worst landings of a mode.
#[derive(Debug, Clone, Serialize)]
pub struct WorstLanding {
    /// Sample id.
    pub sample_id: u64,
    /// The mode's margin.
    pub margin: f64,
    /// Outcome.
    pub outcome: String,
    /// The command that replays it.
    pub replay: String,
}

/// One requirement's verdict.
#[derive(Debug, Clone, Serialize)]
pub struct RequirementVerdict {
    /// Config key.
    pub key: String,
    /// Required value.
    pub required: f64,
    /// Achieved value.
    pub achieved: f64,
    /// Landings with no verdict on the requirement's mode (numerical
    /// failures), counted as failures of it for `met`.
    pub numerical_failures: u64,
    /// Met.
    pub met: bool,
}

/// The whole summary.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Config name.
    pub name: String,
    /// Tool version.
    pub version: &'static str,
    /// Landings.
    pub landings: u64,
    /// Landings that did not fail.
    pub safe: u64,
    /// P(safe), the fraction of landings that did not fail.
    pub p_safe: f64,
    /// One-sided 95 % lower bound on P(safe) (Clopper-Pearson).
    pub p_safe_lower_95: f64,
    /// The box of inputs P(safe) refers to (`campaign.box`).
    pub p_safe_box: String,
    /// Landings per outcome.
    pub outcomes: std::collections::BTreeMap<String, u64>,
    /// Landings flagged per failure mode (modes combine).
    pub modes: std::collections::BTreeMap<String, u64>,
    /// Per margin column.
    pub margins: Vec<MarginSummary>,
    /// Top drivers per criterion (`any_failure` and each mode).
    pub drivers: std::collections::BTreeMap<String, Vec<Driver>>,
    /// What each criterion's drivers were fitted on.
    pub driver_basis: std::collections::BTreeMap<String, DriverBasis>,
    /// The worst landings per mode.
    pub worst: std::collections::BTreeMap<String, Vec<WorstLanding>>,
    /// `[requirements]` verdicts.
    pub requirements: Vec<RequirementVerdict>,
    /// The numerical failures per `failure_stage`, with what to do.
    pub numerical_failures: std::collections::BTreeMap<String, NumericalFailures>,
    /// The boundary points whose landings met numerical failures: where
    /// in the sweeps they were (their curves bracket around them).
    pub sweep_numerical_failures: Vec<SweepFailures>,
}

/// A boundary point whose landings met numerical failures.
#[derive(Debug, Clone, Serialize)]
pub struct SweepFailures {
    /// `boundary` of the point.
    pub boundary: String,
    /// Its x column and value.
    pub x: String,
    /// X value.
    pub x_value: f64,
    /// Its series value (NaN without a series).
    pub series_value: f64,
    /// Its landings with no verdict.
    pub numerical_failures: u64,
    /// Whether its crossing lies next to one (could not be narrowed).
    pub near_numerical_failure: bool,
}

impl SweepFailures {
    /// The points of `points` that met numerical failures.
    pub fn of(points: &[super::boundary::Point]) -> Vec<SweepFailures> {
        points
            .iter()
            .filter(|p| p.numerical_failures > 0 || p.near_numerical_failure)
            .map(|p| SweepFailures {
                boundary: p.boundary.clone(),
                x: p.x.clone(),
                x_value: p.x_value,
                series_value: p.series_value,
                numerical_failures: p.numerical_failures,
                near_numerical_failure: p.near_numerical_failure,
            })
            .collect()
    }
}

/// The numerical failures of one `failure_stage`.
#[derive(Debug, Clone, Serialize)]
pub struct NumericalFailures {
    /// Landings.
    pub landings: u64,
    /// What to do about them ([`crate::landing::outcome::FAILURE_STAGES`]).
    pub advice: &'static str,
    /// The commands that replay the first of them (least sample ids).
    pub replay: Vec<String>,
}

/// The summary of the campaign in `dir` from its envelope tables and the
/// outcome counts of its manifest.
pub fn build(
    name: &str,
    dir: &Path,
    agg: &Aggregate,
    points: &[super::boundary::Point],
    outcomes: std::collections::BTreeMap<String, u64>,
    worst_per_mode: usize,
) -> crate::Result<Summary> {
    let requirements = parse(&agg.requirements)?;
    let overall = &agg.rows[0];
    let safe = overall.n - overall.failures;
    let (drivers, driver_basis) = drivers_of(agg);
    let worst = agg
        .worst
        .lists
        .iter()
        .map(|(mode, list)| {
            let rows = list
                .iter()
                .take(worst_per_mode)
                .map(|w| WorstLanding {
                    sample_id: w.sample_id,
                    margin: w.margin,
                    outcome: w.outcome.clone(),
                    replay: replay(dir, w.sample_id),
                })
                .collect();
            (mode.name().to_string(), rows)
        })
        .collect();
    Ok(Summary {
        name: name.to_string(),
        version: env!("CARGO_PKG_VERSION"),
        landings: overall.n,
        safe,
        p_safe: safe as f64 / overall.n.max(1) as f64,
        p_safe_lower_95: 1.0 - clopper_pearson_upper(overall.failures, overall.n, 0.05),
        p_safe_box: agg.box_description.clone(),
        outcomes,
        modes: Outcome::FAILURES
            .iter()
            .map(|m| (m.name().to_string(), overall.per_mode[*m]))
            .collect(),
        margins: agg
            .histograms
            .iter()
            .filter(|h| h.n > 0)
            .map(|h| MarginSummary {
                column: h.column.to_string(),
                least: h.min,
                failed: h.below,
                near_boundary: h.near,
                n: h.n,
            })
            .collect(),
        drivers,
        driver_basis,
        worst,
        numerical_failures: agg
            .numerical_failures
            .iter()
            .map(|(stage, f)| {
                let failures = NumericalFailures {
                    landings: f.landings,
                    advice: failure_stage_advice(stage),
                    replay: f.samples.iter().map(|&id| replay(dir, id)).collect(),
                };
                (stage.clone(), failures)
            })
            .collect(),
        sweep_numerical_failures: SweepFailures::of(points),
        requirements: judge(&requirements, overall)
            .into_iter()
            .map(|v| RequirementVerdict {
                key: v.key,
                required: v.required,
                achieved: v.achieved,
                numerical_failures: v.numerical_failures,
                met: v.met,
            })
            .collect(),
    })
}

/// The drivers of each mode ranked by the size of their logistic
/// coefficient (the first [`DRIVERS`]), for the modes with enough failures
/// and safe landings, with what they were fitted on.
fn drivers_of(agg: &Aggregate) -> (BTreeMap<String, Vec<Driver>>, BTreeMap<String, DriverBasis>) {
    let mut drivers = BTreeMap::new();
    let mut driver_basis = BTreeMap::new();
    let criteria = std::iter::once("any_failure").chain(Outcome::FAILURES.iter().map(|m| m.name()));
    for mode in criteria {
        let mut list: Vec<_> = agg
            .sensitivity
            .iter()
            .filter(|r| {
                r.method == "logistic"
                    && r.target == mode
                    && r.value.is_finite()
                    && r.events >= MIN_DRIVER_EVENTS
                    && r.n - r.events >= MIN_DRIVER_EVENTS
            })
            .collect();
        list.sort_by(|a, b| b.value.abs().total_cmp(&a.value.abs()));
        if let Some(first) = list.first() {
            driver_basis.insert(
                mode.to_string(),
                DriverBasis {
                    events: first.events,
                    inputs: list.len() as u64,
                },
            );
            drivers.insert(
                mode.to_string(),
                list.iter()
                    .take(DRIVERS)
                    .map(|r| Driver {
                        input: r.input.clone(),
                        log_odds_per_std: r.value,
                    })
                    .collect(),
            );
        }
    }
    (drivers, driver_basis)
}

/// The command that replays landing `id` of the campaign in `dir`.
fn replay(dir: &Path, id: u64) -> String {
    format!("envelope simulate --from {} --sample {id}", dir.display())
}

/// Write `dir/summary.json`; returns its path.
pub fn write(dir: &Path, summary: &Summary) -> crate::Result<std::path::PathBuf> {
    let path = dir.join("summary.json");
    crate::io::fs::write_atomic(&path, serde_json::to_string_pretty(summary)?)?;
    Ok(path)
}
