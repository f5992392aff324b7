//! The study sections of a config, as typed: `[campaign]`,
//! `[dispersions]`, `[[envelope]]`, `[[boundary]]` and `[requirements]`
//! (what to run and what to ask of it, not the lander).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// `[campaign]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawCampaign {
    /// Number of landings (default 1000).
    #[serde(default = "d_samples")]
    pub samples: u64,
    /// Master seed (default 0).
    #[serde(default)]
    pub seed: u64,
    /// How the cases are drawn (default `random`).
    #[serde(default)]
    pub sampler: SamplerKind,
    /// Landings per Parquet row group and per part file (default 1024).
    #[serde(default = "d_chunk")]
    pub chunk_size: u64,
    /// What the dispersions span, in words (the summary and the report say
    /// which box P(safe) refers to): e.g. "the design conditions of NASA
    /// TN D-6850". Without it they name the box by its dispersed keys.
    #[serde(default, rename = "box")]
    pub box_description: Option<String>,
    /// How the landings are chosen (default `monte_carlo`).
    #[serde(default)]
    pub method: CampaignMethod,
    /// `[campaign.subset]`: the subset simulation's settings.
    #[serde(default)]
    pub subset: RawSubset,
}

impl RawCampaign {
    /// What the dispersions span, in words: `box`, or the count of the
    /// `dispersed` inputs (the summary, the report and the subset page say
    /// which box their probabilities refer to).
    pub fn box_text(&self, dispersed: usize) -> String {
        self.box_description.clone().unwrap_or_else(|| {
            format!("the box of its [dispersions] ({dispersed} dispersed inputs)")
        })
    }
}

/// `campaign.method`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CampaignMethod {
    /// Independent landings from the sampler: envelopes, P(safe) and
    /// sensitivities.
    #[default]
    MonteCarlo,
    /// Subset simulation of small failure probabilities
    /// (`reliability.parquet`).
    Subset,
}

/// `[campaign.subset]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSubset {
    /// Landings per level, `N` (default 1000).
    #[serde(default = "d_per_level")]
    pub samples_per_level: u64,
    /// Conditional probability per level, `p0` (default 0.1).
    #[serde(default = "d_p0")]
    pub p0: f64,
    /// Most conditional levels (default 8: probabilities to about 1e-8 at
    /// `p0` = 0.1); past them the estimate is reported unconverged.
    #[serde(default = "d_max_levels")]
    pub max_levels: u64,
    /// The failure modes estimated, each a subset simulation of its own
    /// (`any_failure`: the least of the margins; or a mode with a margin).
    #[serde(default = "d_modes")]
    pub modes: Vec<String>,
    /// The chains' proposal (default `adaptive_conditional`;
    /// `modified_metropolis` for failure domains all around the nominal).
    #[serde(default)]
    pub proposal: SubsetProposal,
}

/// `campaign.subset.proposal`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SubsetProposal {
    /// Adaptive conditional sampling (Papaioannou et al. 2015).
    #[default]
    AdaptiveConditional,
    /// Au and Beck's modified Metropolis.
    ModifiedMetropolis,
}

fn d_per_level() -> u64 {
    1000
}
fn d_p0() -> f64 {
    0.1
}
fn d_max_levels() -> u64 {
    8
}
fn d_modes() -> Vec<String> {
    vec!["any_failure".into()]
}

impl Default for RawSubset {
    fn default() -> Self {
        RawSubset {
            samples_per_level: d_per_level(),
            p0: d_p0(),
            max_levels: d_max_levels(),
            modes: d_modes(),
            proposal: SubsetProposal::default(),
        }
    }
}

fn d_samples() -> u64 {
    1000
}
fn d_chunk() -> u64 {
    1024
}

impl Default for RawCampaign {
    fn default() -> Self {
        RawCampaign {
            samples: d_samples(),
            seed: 0,
            sampler: SamplerKind::default(),
            chunk_size: d_chunk(),
            box_description: None,
            method: CampaignMethod::default(),
            subset: RawSubset::default(),
        }
    }
}

/// `campaign.sampler`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SamplerKind {
    /// Independent pseudo-random draws.
    #[default]
    Random,
    /// Latin hypercube.
    Lhs,
    /// Owen-scrambled Sobol points (at most 65536).
    Sobol,
    /// Full-factorial grid of each dispersion's `levels`.
    Grid,
}

impl SamplerKind {
    /// The config value.
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Random => "random",
            SamplerKind::Lhs => "lhs",
            SamplerKind::Sobol => "sobol",
            SamplerKind::Grid => "grid",
        }
    }
}

/// `[dispersions."key"]`: one table for every distribution; each reads its
/// own keys.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawDispersion {
    /// The distribution.
    pub distribution: DistributionKind,
    /// fixed: the value.
    #[serde(default)]
    pub value: Option<f64>,
    /// uniform, truncated_normal: lower bound.
    #[serde(default)]
    pub min: Option<f64>,
    /// uniform, truncated_normal: upper bound.
    #[serde(default)]
    pub max: Option<f64>,
    /// normal, truncated_normal: mean (of the parent normal).
    #[serde(default)]
    pub mean: Option<f64>,
    /// normal, truncated_normal: standard deviation.
    #[serde(default)]
    pub std: Option<f64>,
    /// lognormal: mean of ln x.
    #[serde(default)]
    pub mu: Option<f64>,
    /// lognormal: standard deviation of ln x.
    #[serde(default)]
    pub sigma: Option<f64>,
    /// choice: the values.
    #[serde(default)]
    pub values: Option<Vec<f64>>,
    /// choice: their weights (default equal).
    #[serde(default)]
    pub weights: Option<Vec<f64>>,
    /// The sample multiplies the key's configured value (tolerances).
    #[serde(default)]
    pub relative: bool,
    /// Grid levels (grid sampler).
    #[serde(default)]
    pub levels: Option<Vec<f64>>,
    /// Free-text unit (documentation only).
    #[serde(default)]
    pub unit: Option<String>,
}

/// `dispersions.*.distribution`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DistributionKind {
    /// Always `value`.
    Fixed,
    /// Uniform on `[min, max]`.
    Uniform,
    /// Normal (`mean`, `std`).
    Normal,
    /// Normal truncated to `[min, max]`.
    TruncatedNormal,
    /// `ln x ~ N(mu, sigma)`.
    Lognormal,
    /// Discrete `values` with `weights`.
    Choice,
}

/// `[[envelope]]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawEnvelope {
    /// Name (default `x` or `x x y`).
    #[serde(default)]
    pub name: Option<String>,
    /// The column to bin.
    pub x: String,
    /// Optional second column.
    #[serde(default)]
    pub y: Option<String>,
    /// Bins of `x` (default 10 equal bins over the observed range).
    #[serde(default)]
    pub x_bins: Option<RawBins>,
    /// Bins of `y`.
    #[serde(default)]
    pub y_bins: Option<RawBins>,
    /// `any_failure` (default) or a failure mode.
    #[serde(default)]
    pub criterion: Option<String>,
    /// Failure-probability levels of the Monte Carlo boundary (default
    /// `[0.5]`).
    #[serde(default)]
    pub levels: Option<Vec<f64>>,
}

/// A bin count or a list of edges.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum RawBins {
    /// Equal bins over the observed range.
    Count(u64),
    /// Ascending edges.
    Edges(Vec<f64>),
}

/// `[[boundary]]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawBoundary {
    /// Name (default `critical y vs x`).
    #[serde(default)]
    pub name: Option<String>,
    /// The swept key.
    pub x: String,
    /// Its values.
    pub x_values: Vec<f64>,
    /// The key whose critical value is sought.
    pub y: String,
    /// Lower end of its range.
    pub y_min: f64,
    /// Upper end of its range.
    pub y_max: f64,
    /// Bisection tolerance, fraction of the y range (default 0.01).
    #[serde(default)]
    pub tolerance: Option<f64>,
    /// Points of the coarse scan from below (default 4).
    #[serde(default)]
    pub scan_points: Option<u64>,
    /// `any_failure` (default) or a failure mode.
    #[serde(default)]
    pub criterion: Option<String>,
    /// One curve per value of this key.
    #[serde(default)]
    pub series: Option<String>,
    /// The series' values.
    #[serde(default)]
    pub series_values: Option<Vec<f64>>,
    /// Fixed values of other keys, `"key.path" = value`.
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
    /// `"sweep"` (default: bisection per x value) or `"adaptive"` (a
    /// classifier-guided design over the square, `stats::adaptive`).
    #[serde(default)]
    pub method: Option<String>,
    /// Adaptive: most landings of the design (default 200).
    #[serde(default)]
    pub budget: Option<u64>,
    /// Adaptive: landings of the space-filling start (default 16).
    #[serde(default)]
    pub initial_landings: Option<u64>,
    /// Adaptive: landings per round (default 4).
    #[serde(default)]
    pub batch: Option<u64>,
    /// Adaptive: failure-probability levels of the contour (default
    /// `[0.5]`).
    #[serde(default)]
    pub levels: Option<Vec<f64>>,
    /// Adaptive: `"fixed"` (default: every other input at its configured
    /// value) or `"dispersed"` (each landing draws the campaign's other
    /// dispersions, rocks and craters, as campaign case `i` would).
    #[serde(default)]
    pub others: Option<String>,
}

/// `[requirements]`: what a campaign must show, checked at its end; a
/// requirement not met makes the run exit 1 (2 is for usage and input).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawRequirements {
    /// Least one-sided 95 % lower bound on P(safe) over the campaign.
    #[serde(default)]
    pub p_safe_lower_95_min: Option<f64>,
    /// Largest failure probability per mode (`tip_over = 0.01`, ...),
    /// judged on the mode's flag.
    #[serde(default)]
    pub max_failure_probability: BTreeMap<String, f64>,
}
