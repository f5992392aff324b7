//! `[gear_analysis]` and the `[gear]` leg template as the gear analysis
//! reads them (typed, `deny_unknown_fields`), validated into an
//! [`Analysis`].

use serde::{Deserialize, Serialize};

use super::solver::Controls;
use super::{Analysis, Case};
use crate::config::error::{ConfigError, ConfigResult};
use crate::config::model;
use crate::config::{self, RawLeg, RawStrut};

/// `[gear_analysis]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawGearAnalysis {
    /// Surface angles from horizontal, deg.
    #[serde(default = "default_angles")]
    pub surface_angles_deg: Vec<f64>,
    /// Downhill azimuths in leg axes from +x (radially out) towards +y, deg
    /// (180 = downhill towards the lander's center).
    #[serde(default = "default_azimuths")]
    pub surface_azimuths_deg: Vec<f64>,
    /// Footpad–surface friction coefficients.
    pub friction_coefficients: Vec<f64>,
    /// Surface displacement per step, m.
    pub step_m: f64,
    /// Load unbalance tolerance, N (N·m on the junction rotation).
    #[serde(default = "default_tolerance")]
    pub tolerance_n: f64,
    /// Most unbalance iterations per step before the step is halved.
    #[serde(default = "default_iterations")]
    pub max_iterations: usize,
    /// Stop here if no member has run out of stroke, m (default: the main
    /// strut's length).
    #[serde(default)]
    pub max_surface_displacement_m: Option<f64>,
    /// Cantilever: axial stiffness of the upper main-strut element, N/m
    /// (default: the main strut's elastic slope).
    #[serde(default)]
    pub main_upper_axial_stiffness_n_per_m: Option<f64>,
    /// Cantilever: bending stiffness EI of the upper main-strut element, N·m².
    #[serde(default)]
    pub main_upper_bending_stiffness_n_m2: Option<f64>,
    /// Cantilever: bending stiffness EI of the lower main-strut element, N·m².
    #[serde(default)]
    pub main_lower_bending_stiffness_n_m2: Option<f64>,
    /// Crushable honeycomb on the footpad's base (compression stages).
    #[serde(default)]
    pub footpad_crush: Option<RawStrut>,
}

fn default_angles() -> Vec<f64> {
    (0..=8).map(|i| 5.0 * i as f64).collect()
}
fn default_azimuths() -> Vec<f64> {
    vec![180.0]
}
fn default_tolerance() -> f64 {
    1e-3
}
fn default_iterations() -> usize {
    30
}

/// Most displacement steps of one gear-analysis case (`max displacement /
/// step_m`): about 70 times the shipped gear's 1.4e3 (0.5 mm steps along
/// its 0.71 m main strut); a 1e-12 m step grew past 3 GB in a minute.
pub const MAX_STEPS: f64 = 1e5;

/// `[gear]` as the gear analysis reads it: the kind and the leg template.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGearOnly {
    kind: config::GearKind,
    leg: RawLeg,
    /// A lander's leg azimuths (not used here).
    #[serde(default)]
    #[allow(dead_code)]
    azimuths_deg: Option<toml::Value>,
    /// A lander's per-leg overrides (not used here: the template is analysed).
    #[serde(default)]
    #[allow(dead_code)]
    overrides: Option<toml::Value>,
}

/// A gear-analysis file: `[gear]` and `[gear_analysis]`; a full lander
/// config's other sections may be present and are not read.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
pub(super) struct RawGearFile {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: Option<String>,
    gear: RawGearOnly,
    gear_analysis: RawGearAnalysis,
    #[serde(default)]
    environment: Option<toml::Value>,
    #[serde(default)]
    body: Option<toml::Value>,
    #[serde(default)]
    footpad: Option<toml::Value>,
    #[serde(default)]
    soil: Option<toml::Value>,
    #[serde(default)]
    terrain: Option<toml::Value>,
    #[serde(default)]
    touchdown: Option<toml::Value>,
    #[serde(default)]
    thrust: Option<toml::Value>,
    #[serde(default)]
    limits: Option<toml::Value>,
    #[serde(default)]
    simulation: Option<toml::Value>,
    #[serde(default)]
    campaign: Option<toml::Value>,
    #[serde(default)]
    dispersions: Option<toml::Value>,
    #[serde(default)]
    envelope: Option<toml::Value>,
    #[serde(default)]
    boundary: Option<toml::Value>,
    #[serde(default)]
    requirements: Option<toml::Value>,
}

/// `gear_analysis.step_m`: positive, at most 5 % of the main strut's
/// `main_length` and at most [`MAX_STEPS`] over `max_displacement`.
fn step(step_m: f64, main_length: f64, max_displacement: f64) -> ConfigResult<f64> {
    let key = "gear_analysis.step_m";
    if !(step_m.is_finite() && step_m > 0.0) {
        return Err(ConfigError::new(
            key,
            format!("must be a positive number, got {step_m}"),
        ));
    }
    let too = |what: String| {
        Err(ConfigError::new(
            key,
            format!("{step_m} m {what} (e.g. {:.4})", 0.005 * main_length),
        ))
    };
    if step_m > 0.05 * main_length {
        return too(format!(
            "is over 5 % of the main strut's {main_length:.3} m: use a smaller step"
        ));
    }
    let steps = max_displacement / step_m;
    if steps > MAX_STEPS {
        return too(format!(
            "takes {steps:.3e} steps over the {max_displacement} m displacement: at most \
             {MAX_STEPS:e}; use a larger step"
        ));
    }
    Ok(step_m)
}

impl Analysis {
    /// Validate a parsed document.
    pub fn from_document(doc: &config::Document) -> ConfigResult<Analysis> {
        if !doc.table.contains_key("gear_analysis") {
            return Err(ConfigError::new(
                "gear_analysis",
                "missing: add a [gear_analysis] block with friction_coefficients and step_m \
                 (see configs/lm-cantilever-gear.toml)",
            ));
        }
        let raw: RawGearFile = config::from_value(toml::Value::Table(doc.table.clone()), "")?;
        let cantilever = model::is_cantilever(raw.gear.kind);
        let leg = model::leg(&raw.gear.leg, "gear.leg", cantilever, 0.0)?;
        let a = &raw.gear_analysis;
        let key = |k: &str| format!("gear_analysis.{k}");
        check_lists(a)?;
        let positive = |k: &str, v: f64| -> ConfigResult<f64> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(ConfigError::new(
                    key(k),
                    format!("must be a positive number, got {v}"),
                ))
            }
        };
        let main_length = leg.lengths_m[0];
        let tolerance_n = positive("tolerance_n", a.tolerance_n)?;
        if a.max_iterations == 0 {
            return Err(ConfigError::new(
                key("max_iterations"),
                "must be at least 1",
            ));
        }
        let max_displacement_m = match a.max_surface_displacement_m {
            Some(v) => positive("max_surface_displacement_m", v)?,
            None => main_length,
        };
        let step_m = step(a.step_m, main_length, max_displacement_m)?;
        let upper_axial = match a.main_upper_axial_stiffness_n_per_m {
            Some(v) => positive("main_upper_axial_stiffness_n_per_m", v)?,
            None => leg.struts[0].stiffness_n_per_m,
        };
        let bending = if cantilever {
            let ei = |k: &str, v: Option<f64>| -> ConfigResult<f64> {
                let v = v.ok_or_else(|| {
                    ConfigError::new(
                        key(k),
                        "required for a cantilever gear: the main strut element's EI in N·m^2",
                    )
                })?;
                positive(k, v)
            };
            [
                ei(
                    "main_upper_bending_stiffness_n_m2",
                    a.main_upper_bending_stiffness_n_m2,
                )?,
                ei(
                    "main_lower_bending_stiffness_n_m2",
                    a.main_lower_bending_stiffness_n_m2,
                )?,
            ]
        } else {
            [0.0, 0.0]
        };
        let pad_crush = match &a.footpad_crush {
            Some(r) => Some(model::pad_crush_law(&key("footpad_crush"), r)?),
            None => None,
        };
        let cases = cases(a);
        let members = if cantilever {
            vec!["main_upper", "main_lower", "drag_a", "drag_b"]
        } else {
            crate::physics::lander::STRUT_NAMES.to_vec()
        };
        Ok(Analysis {
            name: raw.name.unwrap_or_else(|| doc.stem.clone()),
            leg,
            members: members.into_iter().map(String::from).collect(),
            cases,
            step_m,
            controls: Controls {
                tolerance_n,
                max_iterations: a.max_iterations,
            },
            max_displacement_m,
            upper_axial_n_per_m: upper_axial,
            bending_n_m2: bending,
            pad_crush,
        })
    }
}

/// Every case, azimuth-major, then angle, then friction.
fn cases(a: &RawGearAnalysis) -> Vec<Case> {
    let mut cases = Vec::new();
    for &az in &a.surface_azimuths_deg {
        for &angle in &a.surface_angles_deg {
            for &mu in &a.friction_coefficients {
                cases.push(Case {
                    surface_azimuth_deg: az,
                    surface_angle_deg: angle,
                    friction_coefficient: mu,
                });
            }
        }
    }
    cases
}

/// The case lists: non-empty, every value finite and in its range.
fn check_lists(a: &RawGearAnalysis) -> ConfigResult<()> {
    let list = |k: &str, v: &[f64], lo: f64, hi: f64| -> ConfigResult<()> {
        let key = format!("gear_analysis.{k}");
        if v.is_empty() {
            return Err(ConfigError::new(key, "needs at least one value"));
        }
        for (i, x) in v.iter().enumerate() {
            if !(x.is_finite() && *x >= lo && *x <= hi) {
                return Err(ConfigError::new(
                    format!("{key}.{i}"),
                    format!("{x} is outside {lo} to {hi}"),
                ));
            }
        }
        Ok(())
    };
    list("surface_angles_deg", &a.surface_angles_deg, 0.0, 80.0)?;
    list(
        "surface_azimuths_deg",
        &a.surface_azimuths_deg,
        -360.0,
        360.0,
    )?;
    list("friction_coefficients", &a.friction_coefficients, 0.0, 10.0)
}
