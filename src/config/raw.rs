//! The config file as typed (level one): serde mirrors of every TOML
//! section with `deny_unknown_fields`, choice keys as enums, defaults next
//! to their fields with their units. Nothing here judges physical sense;
//! [`super::model`] turns a [`RawConfig`] into a validated model.
//!
//! Units are in every key name; angles are degrees at this boundary.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub use super::raw_gear::*;
pub use super::raw_ground::*;
pub use super::study::*;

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
    /// Campaign settings.
    #[serde(default)]
    pub campaign: RawCampaign,
    /// Dispersions: config key path ⇒ distribution.
    #[serde(default)]
    pub dispersions: BTreeMap<String, RawDispersion>,
    /// Envelope table definitions.
    #[serde(default)]
    pub envelope: Option<Vec<RawEnvelope>>,
    /// Boundary sweep definitions.
    #[serde(default)]
    pub boundary: Vec<RawBoundary>,
    /// Static gear analysis settings (read by `envelope gear`; kept as
    /// TOML here, typed by [`crate::gear_analysis`]).
    #[serde(default)]
    pub gear_analysis: Option<toml::Table>,
    /// What the campaign must show, checked at its end (exit 1 if not).
    #[serde(default)]
    pub requirements: RawRequirements,
}

/// `[environment]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawEnvironment {
    /// Local gravity, m/s².
    pub gravity_mps2: f64,
}

/// `[body]`: the center body alone (footpads excluded, struts massless).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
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
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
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
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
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
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawFootpad {
    /// Mass of one footpad, kg.
    pub mass_kg: f64,
    /// Pad diameter (the rim), m.
    pub diameter_m: f64,
    /// The underside: `flat` (default), `dished` (an inverted sailor's
    /// hat: `base_radius_m`, `crown_height_m`) or `spherical`
    /// (`sphere_radius_m`).
    #[serde(default)]
    pub shape: PadShapeKind,
    /// dished: radius of the flat base, m (below the rim radius).
    #[serde(default)]
    pub base_radius_m: Option<f64>,
    /// dished: height of the crown from the base to the rim, m.
    #[serde(default)]
    pub crown_height_m: Option<f64>,
    /// spherical: radius of the spherical underside, m (at least the rim
    /// radius).
    #[serde(default)]
    pub sphere_radius_m: Option<f64>,
    /// Off the surface: `attached` (part of the body; the paper's
    /// default) or `free` (always integrated).
    #[serde(default)]
    pub dynamics: FootpadDynamics,
    /// How far the pad's joint lets it turn from its neutral axis (the
    /// body's vertical, carried with the main strut), deg; `0` a pad fixed
    /// to its strut. Absent: a free joint, the pad lies on the ground.
    #[serde(default)]
    pub tilt_limit_deg: Option<f64>,
    /// Optional crushable honeycomb on the pad's base.
    #[serde(default)]
    pub crush: Option<RawStrut>,
}

/// `footpad.shape`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PadShapeKind {
    /// A flat disc.
    #[default]
    Flat,
    /// An inverted sailor's hat: flat base, conical crown wall, rim.
    Dished,
    /// A spherical cap.
    Spherical,
}

/// `footpad.dynamics`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FootpadDynamics {
    /// Off the surface a footpad is part of the center body.
    #[default]
    Attached,
    /// Always integrated under strut and gravity loads.
    Free,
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
    /// The frame the attitude angles and azimuths are measured in.
    #[serde(default)]
    pub attitude_relative_to: AttitudeFrame,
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
            attitude_relative_to: AttitudeFrame::default(),
        }
    }
}

/// `touchdown.attitude_relative_to`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeFrame {
    /// The vertical (gravity) frame.
    #[default]
    Vertical,
    /// The surface frame (z along the slope normal).
    Surface,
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
/// Default `simulation.max_energy_error_fraction`: 0.5 %, the accuracy the
/// engine claims (issue 14: the rigid-soil energy balance within 0.5 % at
/// the shipped step). A converged landing stays well below it (median
/// 0.04 %, 0.3 % of the dispersed `configs/mars.toml` landings above it);
/// a landing above it is outside what the tool can sign. A step 1.2 times
/// the body-on-gear stability limit keeps its residual below 1 % while its
/// verdict is wrong (a stroke exceedance where the converged landing is
/// stable), so a looser bound would let it through.
pub const DEFAULT_MAX_ENERGY_ERROR_FRACTION: f64 = 0.005;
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
