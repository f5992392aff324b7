//! The config file as typed (level one): serde mirrors of the TOML with
//! `deny_unknown_fields`, `--set` overrides on the parsed document, and the
//! per-leg override merge. Nothing here judges physical sense; `model`
//! turns a [`RawConfig`] into a validated [`crate::config::model::Model`].
//!
//! Units are in every key name; angles are degrees at this boundary.

use std::path::Path;

use serde::{Deserialize, Serialize};

pub mod check;
pub mod error;
pub mod flexible;
pub mod model;

use error::{ConfigError, ConfigResult};

/// The whole file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    /// Config name (default: the file stem); names the output folder.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// Gravity and the like.
    pub environment: RawEnvironment,
    /// Center body.
    pub body: RawBody,
    /// Footpads (same for every leg).
    pub footpad: RawFootpad,
    /// Landing gear.
    pub gear: RawGear,
    /// Soil under the footpads.
    pub soil: RawSoil,
    /// Terrain plane.
    #[serde(default)]
    pub terrain: RawTerrain,
    /// Touchdown state.
    #[serde(default)]
    pub touchdown: RawTouchdown,
    /// Residual engine thrust.
    #[serde(default)]
    pub thrust: RawThrust,
    /// Failure limits.
    #[serde(default)]
    pub limits: RawLimits,
    /// Integrator and stopping rules.
    #[serde(default)]
    pub simulation: RawSimulation,
    /// Campaign settings (read by the campaign; kept as plain TOML here).
    #[serde(default)]
    pub campaign: Option<toml::Table>,
    /// Dispersions (read by the campaign).
    #[serde(default)]
    pub dispersions: Option<toml::Table>,
    /// Envelope table definitions (read by the envelope aggregation).
    #[serde(default)]
    pub envelope: Option<Vec<toml::Table>>,
    /// Boundary sweep definitions (read by the boundary sweeps).
    #[serde(default)]
    pub boundary: Option<Vec<toml::Table>>,
    /// Static gear analysis settings (read by `envelope gear`).
    #[serde(default)]
    pub gear_analysis: Option<toml::Table>,
}

/// `[environment]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawEnvironment {
    /// Local gravity, m/s².
    pub gravity_mps2: f64,
}

/// `[body]`: the center body alone (footpads excluded, struts massless).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawBody {
    /// Mass of the center body including everything but the footpads, kg.
    pub mass_kg: f64,
    /// C.g. in body axes from the body reference point, m.
    #[serde(default)]
    pub cg_m: [f64; 3],
    /// Inertia tensor about the c.g. in body axes, kg·m².
    pub inertia_kgm2: RawInertia,
    /// Lowest structure points in body axes, m (body contact).
    #[serde(default)]
    pub clearance_points_m: Vec<[f64; 3]>,
    /// Named output points (accelerometers, instrument mounts).
    #[serde(default)]
    pub output_points: Vec<RawOutputPoint>,
    /// Free-free normal modes of the center body.
    #[serde(default)]
    pub flexible: Option<RawFlexible>,
}

/// One output point.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutputPoint {
    /// Column-name stem, e.g. `payload`.
    pub name: String,
    /// Position in body axes from the reference point, m.
    pub position_m: [f64; 3],
    /// Judge `over_g` here too (with the `[limits]` accelerations).
    #[serde(default)]
    pub over_g: bool,
}

/// `[body.flexible]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawFlexible {
    /// Superpose the modes (false: the same config, rigid).
    pub enabled: bool,
    /// The modes.
    #[serde(default)]
    pub modes: Vec<RawMode>,
}

/// One free-free mode, mass-normalised (`φᵀ M φ = 1`, shapes in 1/√kg).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawMode {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio (fraction of critical).
    #[serde(default)]
    pub damping_ratio: f64,
    /// Translation of each leg's main-strut attach point per unit modal
    /// coordinate, body axes, 1/√kg (one entry per leg).
    pub main_attach_shape: Vec<[f64; 3]>,
    /// Translations of each leg's two drag-strut attach points (+y side,
    /// −y side), body axes, 1/√kg.
    pub drag_attach_shape: Vec<[[f64; 3]; 2]>,
    /// Translation of each output point, in `body.output_points` order
    /// (missing entries are zero), 1/√kg.
    #[serde(default)]
    pub output_shape: Vec<[f64; 3]>,
}

/// Inertia tensor components (the off-diagonal keys are tensor entries,
/// i.e. minus the products of inertia).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawInertia {
    /// I_xx, kg·m².
    pub xx: f64,
    /// I_yy, kg·m².
    pub yy: f64,
    /// I_zz, kg·m².
    pub zz: f64,
    /// Tensor entry I_xy, kg·m².
    #[serde(default)]
    pub xy: f64,
    /// Tensor entry I_xz, kg·m².
    #[serde(default)]
    pub xz: f64,
    /// Tensor entry I_yz, kg·m².
    #[serde(default)]
    pub yz: f64,
}

/// `[footpad]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawFootpad {
    /// Mass of one footpad, kg.
    pub mass_kg: f64,
    /// Pad diameter, m.
    pub diameter_m: f64,
    /// `"attached"` (off the surface the pad is part of the body; the
    /// paper's default) or `"free"` (always integrated).
    #[serde(default = "default_dynamics")]
    pub dynamics: String,
    /// Optional crushable honeycomb on the pad's base.
    #[serde(default)]
    pub crush: Option<RawStrut>,
}

fn default_dynamics() -> String {
    "attached".into()
}

/// `[gear]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawGear {
    /// `"inverted_tripod"` or `"cantilever"`.
    pub kind: String,
    /// Leg azimuths in body axes from +x towards +y, deg, ascending.
    pub azimuths_deg: Vec<f64>,
    /// The leg template in leg axes (x radial out, y tangential, z body z).
    pub leg: RawLeg,
    /// Per-leg overrides: `legs = [i, ...]` plus any template keys.
    #[serde(default)]
    pub overrides: Vec<toml::Table>,
}

/// One leg in leg axes.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawLeg {
    /// Main strut upper attach point, m.
    pub main_upper_attach_m: [f64; 3],
    /// Drag strut upper attach point on the +y side (mirrored for the
    /// other), m.
    pub drag_upper_attach_m: [f64; 3],
    /// Footpad (bottom center) with the gear unstroked, m.
    pub footpad_m: [f64; 3],
    /// Cantilever only: distance from the main strut's upper attach point
    /// to the drag strut junction, m.
    #[serde(default)]
    pub junction_from_upper_m: Option<f64>,
    /// Main strut.
    pub main_strut: RawStrut,
    /// Both drag struts.
    pub drag_strut: RawStrut,
}

/// One strut (also the footpad honeycomb).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawStrut {
    /// Elastic slope, N/m.
    pub stiffness_n_per_m: f64,
    /// Compression honeycomb stages.
    #[serde(default)]
    pub compression_stages: Vec<RawStage>,
    /// Tension honeycomb stages.
    #[serde(default)]
    pub tension_stages: Vec<RawStage>,
    /// Available compression stroke, m.
    pub stroke_compression_m: f64,
    /// Available extension travel beyond the unstroked length (elastic
    /// stretch included) before the stop, m.
    pub stroke_extension_m: f64,
    /// Stop stiffness beyond the available stroke, N/m (default 10 × the
    /// elastic slope).
    #[serde(default)]
    pub bottoming_stiffness_n_per_m: Option<f64>,
    /// Load ∝ stroke velocity, N·s/m.
    #[serde(default)]
    pub damping_n_s_per_m: f64,
    /// Load ∝ stroke velocity³, N·s³/m³.
    #[serde(default)]
    pub cubic_damping_n_s3_per_m3: f64,
    /// Constant friction load, N.
    #[serde(default)]
    pub friction_n: f64,
    /// Regularisation speed of the friction load, m/s (raised to at least
    /// `friction_n · dt_s / footpad.mass_kg`, which keeps it stable at the
    /// step).
    #[serde(default = "default_friction_velocity")]
    pub friction_velocity_mps: f64,
}

fn default_friction_velocity() -> f64 {
    1e-3
}

/// One honeycomb stage.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawStage {
    /// Crush load, N.
    pub crush_load_n: f64,
    /// Cumulative crushed stroke at the end of the stage, m.
    pub end_stroke_m: f64,
}

/// `[soil]`: one table for every model; each model reads its own keys.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSoil {
    /// `"pressure_cutoff"`, `"bearing_capacity"` or `"rigid"`.
    pub model: String,
    /// Coulomb friction coefficient between pad and surface.
    pub friction_coefficient: f64,
    /// pressure_cutoff: cutoff pressure, Pa.
    #[serde(default)]
    pub cutoff_pressure_pa: Option<f64>,
    /// pressure_cutoff: depth of the cutoff, m.
    #[serde(default)]
    pub cutoff_depth_m: Option<f64>,
    /// Plastic soils: unloading slope, N/m (default 5 × the loading
    /// slope: the cutoff secant, or the secant at the seating depth).
    #[serde(default)]
    pub unloading_stiffness_n_per_m: Option<f64>,
    /// bearing_capacity: internal friction angle, deg.
    #[serde(default)]
    pub friction_angle_deg: Option<f64>,
    /// bearing_capacity: relative density, 0..1.
    #[serde(default)]
    pub relative_density: Option<f64>,
    /// bearing_capacity: bulk density, kg/m³.
    #[serde(default)]
    pub density_kg_m3: Option<f64>,
    /// bearing_capacity: cohesion, Pa (default 0).
    #[serde(default)]
    pub cohesion_pa: Option<f64>,
    /// bearing_capacity: dynamic coefficient C_d (default 2).
    #[serde(default)]
    pub drag_coefficient: Option<f64>,
    /// bearing_capacity: seating depth for the surface term, m (default 0.005).
    #[serde(default)]
    pub seating_depth_m: Option<f64>,
    /// rigid: normal stiffness, N/m.
    #[serde(default)]
    pub stiffness_n_per_m: Option<f64>,
    /// rigid: normal damping, N·s/m (default: damping ratio 0.5 on the pad).
    #[serde(default)]
    pub damping_n_s_per_m: Option<f64>,
    /// Stick spring stiffness, N/m (default 1e6).
    #[serde(default)]
    pub tangential_stiffness_n_per_m: Option<f64>,
    /// Stick spring damping, N·s/m (default: damping ratio 0.7 on each pad's
    /// share of the lander mass).
    #[serde(default)]
    pub tangential_damping_n_s_per_m: Option<f64>,
}

/// `[terrain]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawTerrain {
    /// Slope angle, deg.
    #[serde(default)]
    pub slope_deg: f64,
    /// Downhill direction in the reference frame, deg from +x towards +y.
    #[serde(default)]
    pub downhill_azimuth_deg: f64,
}

/// `[touchdown]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawTouchdown {
    /// Vertical velocity, m/s, downward positive.
    #[serde(default)]
    pub vertical_velocity_mps: f64,
    /// Horizontal velocity magnitude, m/s.
    #[serde(default)]
    pub horizontal_velocity_mps: f64,
    /// Direction of the horizontal velocity in the reference frame, deg.
    #[serde(default)]
    pub velocity_azimuth_deg: f64,
    /// Pitch (rotation about body y), deg.
    #[serde(default)]
    pub pitch_deg: f64,
    /// Roll (rotation about body x), deg.
    #[serde(default)]
    pub roll_deg: f64,
    /// Yaw (rotation about z), deg.
    #[serde(default)]
    pub yaw_deg: f64,
    /// Body-axis rate about y, deg/s.
    #[serde(default)]
    pub pitch_rate_dps: f64,
    /// Body-axis rate about x, deg/s.
    #[serde(default)]
    pub roll_rate_dps: f64,
    /// Body-axis rate about z, deg/s.
    #[serde(default)]
    pub yaw_rate_dps: f64,
    /// `"vertical"` or `"surface"`.
    #[serde(default = "default_relative")]
    pub attitude_relative_to: String,
}

impl Default for RawTouchdown {
    fn default() -> Self {
        RawTouchdown {
            vertical_velocity_mps: 0.0,
            horizontal_velocity_mps: 0.0,
            velocity_azimuth_deg: 0.0,
            pitch_deg: 0.0,
            roll_deg: 0.0,
            yaw_deg: 0.0,
            pitch_rate_dps: 0.0,
            roll_rate_dps: 0.0,
            yaw_rate_dps: 0.0,
            attitude_relative_to: default_relative(),
        }
    }
}

fn default_relative() -> String {
    "vertical".into()
}

/// `[thrust]`: residual engine thrust along body +z through the c.g.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawThrust {
    /// Thrust at touchdown, N.
    #[serde(default)]
    pub force_n: f64,
    /// Time after touchdown at which shutdown starts, s.
    #[serde(default)]
    pub shutdown_delay_s: f64,
    /// Exponential decay time after shutdown, s (0: instant).
    #[serde(default)]
    pub decay_time_s: f64,
}

/// `[limits]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawLimits {
    /// Over-g limit on the normal (body z) c.g. acceleration, g.
    #[serde(default)]
    pub max_normal_accel_g: Option<f64>,
    /// Over-g limit on the lateral (body x-y) c.g. acceleration, g.
    #[serde(default)]
    pub max_lateral_accel_g: Option<f64>,
    /// Largest net slide of the lander along the surface after first
    /// contact (the least over its footpads that touched), m (default
    /// [`DEFAULT_MAX_SLIDE_M`]); beyond it the landing is `sliding`.
    #[serde(default = "d_max_slide")]
    pub max_slide_m: f64,
}

/// Default `limits.max_slide_m`, m: about one footpad-circle radius of a
/// Viking- or LM-class lander. A lander that has moved that far after
/// touchdown no longer stands on the site (slope, rocks) its landing was
/// judged on. An assumption of this tool; set the key to the mission's own
/// requirement.
pub const DEFAULT_MAX_SLIDE_M: f64 = 1.0;

fn d_max_slide() -> f64 {
    DEFAULT_MAX_SLIDE_M
}

impl Default for RawLimits {
    fn default() -> Self {
        RawLimits {
            max_normal_accel_g: None,
            max_lateral_accel_g: None,
            max_slide_m: DEFAULT_MAX_SLIDE_M,
        }
    }
}

/// `[simulation]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSimulation {
    /// Time step, s.
    #[serde(default = "d_dt")]
    pub dt_s: f64,
    /// Longest simulated time, s.
    #[serde(default = "d_max_time")]
    pub max_time_s: f64,
    /// Low-pass filter of the reported accelerations, Hz (0: off).
    #[serde(default)]
    pub accel_filter_hz: f64,
    /// Time the lander must stay quiet to count as settled, s.
    #[serde(default = "d_hold")]
    pub settle_hold_s: f64,
    /// Speed below which a point counts as at rest, m/s.
    #[serde(default = "d_speed")]
    pub settle_speed_mps: f64,
    /// Rate below which the body counts as not rotating, deg/s.
    #[serde(default = "d_rate")]
    pub settle_rate_dps: f64,
    /// Rotation past a pivot edge (the c.g. beyond the vertical over it)
    /// that decides a tip-over, deg: by then the rotational energy can no
    /// longer bring the c.g. back over the edge.
    #[serde(default = "d_tip")]
    pub tip_confirm_deg: f64,
    /// Largest energy-balance residual, as a fraction of the energy scale
    /// (touchdown energy plus potential released, at least the tip
    /// reference energy), before the landing is a `numerical_failure`
    /// (`failure_stage = "energy_balance"`).
    #[serde(default = "d_energy")]
    pub max_energy_error_fraction: f64,
    /// Time-history sample interval of `simulate`, s.
    #[serde(default = "d_record")]
    pub record_interval_s: f64,
}

fn d_dt() -> f64 {
    1e-4
}
fn d_max_time() -> f64 {
    10.0
}
fn d_hold() -> f64 {
    0.5
}
fn d_speed() -> f64 {
    0.005
}
fn d_rate() -> f64 {
    0.5
}
fn d_tip() -> f64 {
    10.0
}
fn d_record() -> f64 {
    1e-3
}
/// Default `simulation.max_energy_error_fraction`: 3 %, an order of
/// magnitude above the residual of a converged landing (at most 0.6 % over
/// the 8000 landings of `configs/mars.toml`), well below the residual of a
/// landing whose step has gone unstable (tens to thousands of times the
/// touchdown energy).
pub const DEFAULT_MAX_ENERGY_ERROR_FRACTION: f64 = 0.03;
fn d_energy() -> f64 {
    DEFAULT_MAX_ENERGY_ERROR_FRACTION
}

impl Default for RawSimulation {
    fn default() -> Self {
        RawSimulation {
            dt_s: d_dt(),
            max_time_s: d_max_time(),
            accel_filter_hz: 0.0,
            settle_hold_s: d_hold(),
            settle_speed_mps: d_speed(),
            settle_rate_dps: d_rate(),
            tip_confirm_deg: d_tip(),
            max_energy_error_fraction: d_energy(),
            record_interval_s: d_record(),
        }
    }
}

/// A parsed config document plus the name it goes by.
#[derive(Debug, Clone)]
pub struct Document {
    /// The TOML table, overrides applied.
    pub table: toml::Table,
    /// Config name: `name` key, else the file stem.
    pub stem: String,
}

impl Document {
    /// Read and parse a TOML file.
    pub fn load(path: &Path) -> anyhow::Result<Document> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("cannot read config {}: {e}", path.display()))?;
        let table: toml::Table = text
            .parse()
            .map_err(|e| anyhow::anyhow!("{} is not valid TOML: {e}", path.display()))?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "config".into());
        Ok(Document { table, stem })
    }

    /// Parse from a string (tests).
    pub fn parse(text: &str, stem: &str) -> anyhow::Result<Document> {
        let table: toml::Table = text.parse()?;
        Ok(Document {
            table,
            stem: stem.into(),
        })
    }

    /// Apply `key.path=value` overrides.
    pub fn apply_sets(&mut self, sets: &[String]) -> ConfigResult<()> {
        for s in sets {
            let (key, value) = s
                .split_once('=')
                .ok_or_else(|| ConfigError::new(s.clone(), "expected --set key.path=value"))?;
            set_path(&mut self.table, key.trim(), parse_value(value.trim()))?;
        }
        Ok(())
    }

    /// The typed view of the document.
    pub fn raw(&self) -> ConfigResult<RawConfig> {
        from_value(toml::Value::Table(self.table.clone()), "")
    }

    /// The config's name.
    pub fn name(&self) -> String {
        self.table
            .get("name")
            .and_then(|v| v.as_str())
            .map(str::to_owned)
            .unwrap_or_else(|| self.stem.clone())
    }

    /// The resolved document as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.table).unwrap_or_default()
    }
}

/// Read a `--set` value as a TOML value; a bare word that is not one is a
/// string.
pub fn parse_value(text: &str) -> toml::Value {
    let wrapped = format!("v = {text}");
    match wrapped.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(text.into())),
        Err(_) => toml::Value::String(text.into()),
    }
}

/// Set `value` at dotted `key` (numeric segments index arrays). Missing
/// tables are created, so an unknown key surfaces as an unknown field when
/// the document is typed.
pub fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) -> ConfigResult<()> {
    // `dispersions.<key path>` names one dispersion whose own name is a
    // dotted key path: keep it whole.
    if let Some(rest) = key.strip_prefix("dispersions.") {
        let rest = rest.trim_matches('"');
        let d = table
            .entry("dispersions")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let t = d
            .as_table_mut()
            .ok_or_else(|| ConfigError::new("dispersions", "is not a table"))?;
        t.insert(rest.to_owned(), value);
        return Ok(());
    }
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(ConfigError::new(key, "empty segment in key path"));
    }
    let mut cur = table;
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        if last {
            cur.insert((*part).to_owned(), value);
            return Ok(());
        }
        let next_is_index = parts[i + 1].parse::<usize>().is_ok();
        let entry = cur
            .entry((*part).to_owned())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if next_is_index {
            let idx: usize = parts[i + 1].parse().unwrap_or(0);
            let arr = entry
                .as_array_mut()
                .ok_or_else(|| ConfigError::new(key, format!("`{part}` is not an array")))?;
            let len = arr.len();
            let elem = arr.get_mut(idx).ok_or_else(|| {
                ConfigError::new(key, format!("index {idx} out of range (length {len})"))
            })?;
            if i + 2 == parts.len() {
                *elem = value;
                return Ok(());
            }
            // Skip the index segment: continue inside the element.
            let rest = parts[i + 2..].join(".");
            let t = elem
                .as_table_mut()
                .ok_or_else(|| ConfigError::new(key, "array element is not a table"))?;
            return set_path(t, &rest, value).map_err(|e| ConfigError::new(key, e.message));
        }
        cur = entry
            .as_table_mut()
            .ok_or_else(|| ConfigError::new(key, format!("`{part}` is not a table")))?;
    }
    Ok(())
}

/// Read the value at a dotted key path, if present.
pub fn get_path<'a>(table: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let mut parts = key.split('.');
    let mut cur = table.get(parts.next()?)?;
    for part in parts {
        cur = match cur {
            toml::Value::Table(t) => t.get(part)?,
            toml::Value::Array(a) => a.get(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// Deserialize with the failing key path in the error.
pub fn from_value<T: serde::de::DeserializeOwned>(
    value: toml::Value,
    prefix: &str,
) -> ConfigResult<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let key = match (prefix.is_empty(), path == ".") {
            (true, _) => path,
            (false, true) => prefix.to_owned(),
            (false, false) => format!("{prefix}.{path}"),
        };
        // Keep the first line: the path is already in the key.
        let message = e.into_inner().to_string();
        ConfigError::new(
            key,
            message.lines().next().unwrap_or("invalid value").trim(),
        )
    })
}

/// The `[[key]]` tables of `table` with their key paths (`key.0`, ...);
/// `None` when there are none.
pub fn table_array<'a>(
    table: &'a toml::Table,
    key: &str,
) -> ConfigResult<Option<Vec<(String, &'a toml::Table)>>> {
    let Some(list) = table.get(key) else {
        return Ok(None);
    };
    let list = list
        .as_array()
        .ok_or_else(|| ConfigError::new(key, format!("expected [[{key}]] tables")))?;
    list.iter()
        .enumerate()
        .map(|(i, v)| {
            let path = format!("{key}.{i}");
            match v.as_table() {
                Some(t) => Ok((path, t)),
                None => Err(ConfigError::new(path, "expected a table")),
            }
        })
        .collect::<ConfigResult<Vec<_>>>()
        .map(Some)
}

/// Refuse a key of the hand-read table `t` (at `path`) that is not in
/// `known`, naming it and listing the expected ones.
pub fn check_keys(t: &toml::Table, path: &str, known: &[&str]) -> ConfigResult<()> {
    match t.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => Err(ConfigError::new(
            format!("{path}.{k}"),
            format!("unknown field; expected one of {}", known.join(", ")),
        )),
        None => Ok(()),
    }
}

/// Deep-merge `over` into `base` (tables merge, everything else replaces).
pub fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_values_read_as_toml_or_bare_strings() {
        assert_eq!(parse_value("2.5"), toml::Value::Float(2.5));
        assert_eq!(parse_value("3"), toml::Value::Integer(3));
        assert_eq!(parse_value("rigid"), toml::Value::String("rigid".into()));
        assert_eq!(parse_value("\"a b\""), toml::Value::String("a b".into()));
    }

    #[test]
    fn set_path_creates_and_indexes() {
        let mut t: toml::Table = "a = [ { b = 1 } ]\n[c]\nd = 2".parse().unwrap();
        set_path(&mut t, "c.d", toml::Value::Integer(5)).unwrap();
        set_path(&mut t, "a.0.b", toml::Value::Integer(7)).unwrap();
        set_path(&mut t, "e.f", toml::Value::Integer(1)).unwrap();
        assert_eq!(get_path(&t, "c.d").unwrap().as_integer(), Some(5));
        assert_eq!(get_path(&t, "a.0.b").unwrap().as_integer(), Some(7));
        assert_eq!(get_path(&t, "e.f").unwrap().as_integer(), Some(1));
        assert!(set_path(&mut t, "a.3.b", toml::Value::Integer(1)).is_err());
    }
}
