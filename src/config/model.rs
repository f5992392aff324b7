//! The model built from a [`RawConfig`] (level two): every section
//! validated into the plain data of [`crate::model`], radians and SI inside.

use nalgebra::{Matrix3, Vector3};

use super::error::{ConfigError, ConfigResult};
use super::gear::build_legs;
use super::soil::build_soils;
use super::terrain::{build_terrain, place_under_legs};
use super::validate::{finite, non_negative, positive, v3};
use super::{self as config, RawConfig};
pub use crate::model::*;

pub use super::gear::{is_cantilever, leg, pad_crush_law, strut_law};

/// Most steps of one landing (`max_time_s / dt_s`): 100 times the 1e5 of
/// the finest shipped step over its landing (1e-4 s for 10 s), about ten
/// seconds of one core.
pub const MAX_STEPS: f64 = 1e7;

/// Longest settle hold, s: a lander still for a minute has settled (the
/// shipped ones hold 0.5 s). A hold longer than `max_time_s` is allowed:
/// a short landing of the impact alone never settles, by design.
pub const MAX_SETTLE_HOLD_S: f64 = 60.0;

/// Most rows of a landing's recorded time history (`max_time_s /
/// record_interval_s`; at most a row a step): 25 times the default's 1e4,
/// about 100 MB for a four-legged lander's columns.
pub const MAX_RECORDED_ROWS: f64 = 2.5e5;

/// Relative slack, dimensionless, of the principal moments' triangle
/// inequality: a thin plate (I3 = I1 + I2 exactly) passes despite the
/// eigen-solve's round-off.
const TRIANGLE_ROUND_OFF: f64 = 1e-9;

/// Least step, s, the flexible body's modes are discretised with: the
/// step itself is judged (and a bad one refused, naming its key) apart.
const MIN_MODAL_DT_S: f64 = 1e-12;

/// Input checks that tests of the integrator itself may switch off; every
/// command runs with all of them ([`Checks::default`]).
#[derive(Debug, Clone, Copy)]
pub struct Checks {
    /// Refuse a `simulation.dt_s` above the explicit-stability limit.
    pub step_limit: bool,
    /// Refuse a touchdown moving away from the surface.
    pub touchdown_direction: bool,
}

impl Default for Checks {
    fn default() -> Self {
        Checks {
            step_limit: true,
            touchdown_direction: true,
        }
    }
}

impl Checks {
    /// No optional check (tests of the integrator and of free flight only).
    pub fn none() -> Self {
        Checks {
            step_limit: false,
            touchdown_direction: false,
        }
    }
}

impl TryFrom<&RawConfig> for Model {
    type Error = ConfigError;

    fn try_from(raw: &RawConfig) -> ConfigResult<Model> {
        Model::build(raw, Checks::default())
    }
}

impl Model {
    /// Validate `raw` into a model with the given checks.
    pub fn build(raw: &RawConfig, checks: Checks) -> ConfigResult<Model> {
        if let Some(name) = &raw.name {
            super::validate::plain_name("name", name)?;
        }
        let g = positive("environment.gravity_mps2", raw.environment.gravity_mps2)?;
        let lander = build_lander(raw, g)?;
        let soils = build_soils(raw, g, &lander)?;
        let dt = positive("simulation.dt_s", raw.simulation.dt_s)?;
        if checks.step_limit {
            let limit = crate::physics::step_limit::explicit_limit(&lander);
            if dt > limit.dt_max_s {
                return Err(ConfigError::new("simulation.dt_s", limit.refusal(dt)));
            }
        }
        let (terrain, rock_population, crater_population) = build_terrain(raw, &lander)?;
        let touchdown = build_touchdown(raw, checks)?;
        let (thrust, limits) = build_thrust_and_limits(raw)?;
        let sim = build_sim(raw, dt)?;
        let mut model = Model {
            name: raw.name.clone().unwrap_or_default(),
            lander,
            soils,
            terrain,
            rock_population,
            crater_population,
            touchdown,
            thrust,
            limits,
            sim,
            gravity_mps2: g,
        };
        place_under_legs(raw, &mut model)?;
        model.terrain.index_rocks();
        Ok(model)
    }
}

/// `[touchdown]` ⇒ the touchdown state (radians inside).
fn build_touchdown(raw: &RawConfig, checks: Checks) -> ConfigResult<Touchdown> {
    let td = &raw.touchdown;
    let reference = match td.attitude_relative_to {
        config::AttitudeFrame::Vertical => AttitudeReference::Vertical,
        config::AttitudeFrame::Surface => AttitudeReference::Surface,
    };
    let vv = finite("touchdown.vertical_velocity_mps", td.vertical_velocity_mps)?;
    if checks.touchdown_direction && vv < 0.0 {
        return Err(ConfigError::new(
            "touchdown.vertical_velocity_mps",
            format!(
                "{vv} m/s moves the lander away from the surface (the velocity is downward \
                 positive); use a value >= 0 (0 releases the lander at rest with its lowest \
                 footpad on the surface)"
            ),
        ));
    }
    let touchdown = Touchdown {
        vertical_velocity_mps: vv,
        horizontal_velocity_mps: non_negative(
            "touchdown.horizontal_velocity_mps",
            td.horizontal_velocity_mps,
        )?,
        velocity_azimuth_rad: finite("touchdown.velocity_azimuth_deg", td.velocity_azimuth_deg)?
            .to_radians(),
        yaw_pitch_roll_rad: [
            finite("touchdown.yaw_deg", td.yaw_deg)?.to_radians(),
            finite("touchdown.pitch_deg", td.pitch_deg)?.to_radians(),
            finite("touchdown.roll_deg", td.roll_deg)?.to_radians(),
        ],
        body_rates_radps: Vector3::new(
            finite("touchdown.roll_rate_dps", td.roll_rate_dps)?.to_radians(),
            finite("touchdown.pitch_rate_dps", td.pitch_rate_dps)?.to_radians(),
            finite("touchdown.yaw_rate_dps", td.yaw_rate_dps)?.to_radians(),
        ),
        reference,
    };
    Ok(touchdown)
}

/// `[thrust]` and `[limits]`.
fn build_thrust_and_limits(raw: &RawConfig) -> ConfigResult<(Thrust, Limits)> {
    let th = &raw.thrust;
    let thrust = Thrust {
        force_n: non_negative("thrust.force_n", th.force_n)?,
        shutdown_delay_s: non_negative("thrust.shutdown_delay_s", th.shutdown_delay_s)?,
        decay_time_s: non_negative("thrust.decay_time_s", th.decay_time_s)?,
    };
    let lim = &raw.limits;
    let limits = Limits {
        max_normal_accel_g: match lim.max_normal_accel_g {
            Some(v) => positive("limits.max_normal_accel_g", v)?,
            None => f64::INFINITY,
        },
        max_lateral_accel_g: match lim.max_lateral_accel_g {
            Some(v) => positive("limits.max_lateral_accel_g", v)?,
            None => f64::INFINITY,
        },
        max_slide_m: positive("limits.max_slide_m", lim.max_slide_m)?,
    };
    Ok((thrust, limits))
}

/// `[simulation]` at the validated step `dt`.
fn build_sim(raw: &RawConfig, dt: f64) -> ConfigResult<SimOptions> {
    let s = &raw.simulation;
    let max_time = positive("simulation.max_time_s", s.max_time_s)?;
    let steps = max_time / dt;
    if steps > MAX_STEPS {
        return Err(ConfigError::new(
            "simulation.max_time_s",
            format!(
                "{steps:.3e} steps of {dt:e} s: at most {MAX_STEPS:e} a landing (each landing \
                 of a campaign may take them all); raise dt_s or lower max_time_s"
            ),
        ));
    }
    let hold = positive("simulation.settle_hold_s", s.settle_hold_s)?;
    if hold > MAX_SETTLE_HOLD_S {
        return Err(ConfigError::new(
            "simulation.settle_hold_s",
            format!(
                "{hold} s: at most {MAX_SETTLE_HOLD_S} s (a lander still for that long has \
                 settled; default 0.5 s)"
            ),
        ));
    }
    let record = positive("simulation.record_interval_s", s.record_interval_s)?;
    let rows = max_time / record.max(dt);
    if rows > MAX_RECORDED_ROWS {
        return Err(ConfigError::new(
            "simulation.record_interval_s",
            format!(
                "{rows:.3e} recorded rows over max_time_s: at most {MAX_RECORDED_ROWS:e} (the \
                 time history of `envelope simulate` is held in memory); raise \
                 record_interval_s"
            ),
        ));
    }
    let sim = SimOptions {
        dt_s: dt,
        max_time_s: max_time,
        accel_filter_hz: non_negative("simulation.accel_filter_hz", s.accel_filter_hz)?,
        settle_hold_s: hold,
        settle_speed_mps: positive("simulation.settle_speed_mps", s.settle_speed_mps)?,
        settle_rate_radps: positive("simulation.settle_rate_dps", s.settle_rate_dps)?.to_radians(),
        tip_confirm_rad: positive("simulation.tip_confirm_deg", s.tip_confirm_deg)?.to_radians(),
        max_energy_error_fraction: positive(
            "simulation.max_energy_error_fraction",
            s.max_energy_error_fraction,
        )?,
        record_interval_s: record,
    };
    Ok(sim)
}

fn build_lander(raw: &RawConfig, g: f64) -> ConfigResult<Lander> {
    let b = &raw.body;
    let mass = positive("body.mass_kg", b.mass_kg)?;
    let i = &b.inertia_kgm2;
    let inertia = Matrix3::new(i.xx, i.xy, i.xz, i.xy, i.yy, i.yz, i.xz, i.yz, i.zz);
    for (k, v) in [("xx", i.xx), ("yy", i.yy), ("zz", i.zz)] {
        positive(&format!("body.inertia_kgm2.{k}"), v)?;
    }
    let eig = inertia.symmetric_eigenvalues();
    let (emin, emax) = (eig.min(), eig.max());
    let tri = emax <= (eig.sum() - emax) * (1.0 + TRIANGLE_ROUND_OFF);
    if emin.is_nan() || emin <= 0.0 || !tri {
        return Err(ConfigError::new(
            "body.inertia_kgm2",
            "not a physical inertia tensor: principal moments must be positive and satisfy the triangle inequality",
        ));
    }
    let cg = v3(b.cg_m);
    let pad_mass = positive("footpad.mass_kg", raw.footpad.mass_kg)?;
    let pad_diameter = positive("footpad.diameter_m", raw.footpad.diameter_m)?;
    let pad_dynamics = match raw.footpad.dynamics {
        config::FootpadDynamics::Attached => PadDynamics::Attached,
        config::FootpadDynamics::Free => PadDynamics::Free,
    };
    let pad_crush = match &raw.footpad.crush {
        Some(c) => Some(pad_crush_law("footpad.crush", c)?),
        None => None,
    };
    let pad_tilt_limit_rad = match raw.footpad.tilt_limit_deg {
        Some(t) if !(0.0..90.0).contains(&t) => {
            return Err(ConfigError::new(
                "footpad.tilt_limit_deg",
                format!(
                    "must be 0 (a pad fixed to its strut) to below 90 deg, got {t}; leave it out for a free joint"
                ),
            ))
        }
        t => t.map(f64::to_radians),
    };
    let legs = build_legs(raw)?;
    let (output_points, flexible) =
        crate::config::flexible::build(b, legs.len(), raw.simulation.dt_s.max(MIN_MODAL_DT_S))?;
    let clearance_points_m: Vec<Vector3<f64>> =
        b.clearance_points_m.iter().map(|p| v3(*p)).collect();
    if clearance_points_m.len() > MAX_CLEARANCE_POINTS {
        return Err(ConfigError::new(
            "body.clearance_points_m",
            format!(
                "{} points: at most {} (the lowest corners of the structure are enough)",
                clearance_points_m.len(),
                MAX_CLEARANCE_POINTS
            ),
        ));
    }
    let mut lander = Lander {
        body_mass_kg: mass,
        body_cg_m: cg,
        body_inertia: inertia,
        clearance_points_m,
        pad_mass_kg: pad_mass,
        pad_diameter_m: pad_diameter,
        pad_dynamics,
        pad_crush,
        pad_tilt_limit_rad,
        output_points,
        flexible,
        legs,
        tip_reference_energy_j: 0.0,
        rest_clearance_m: None,
    };
    let (tip, rest) = rest_references(&lander, g);
    if tip.is_nan() || tip <= 0.0 {
        return Err(ConfigError::new(
            "body.cg_m",
            "the c.g. is not above the footprint: the lander cannot stand on level ground",
        ));
    }
    if let Some(c) = rest.filter(|c| c.is_nan() || *c <= 0.0) {
        return Err(ConfigError::new(
            "body.clearance_points_m",
            format!(
                "a clearance point is {:.3} m below the footpads at rest on level ground: the body \
                 would stand on it",
                -c
            ),
        ));
    }
    lander.tip_reference_energy_j = tip;
    lander.rest_clearance_m = rest;
    Ok(lander)
}

/// The lander at rest on level ground, gear unstroked: the energy to tip it
/// over its nearest edge, J, and its least body clearance, m.
fn rest_references(l: &Lander, g: f64) -> (f64, Option<f64>) {
    let pads: Vec<Vector3<f64>> = l.legs.iter().map(|leg| leg.pad_m).collect();
    let props = crate::physics::body::composite(l, pads.iter());
    let still = crate::physics::stability::Inertial {
        mass_kg: props.mass_kg,
        inertia: props.inertia,
        omega: Vector3::zeros(),
        gravity_mps2: g,
    };
    let pivot = crate::physics::stability::pivot(&pads, &props.cg_m, &still);
    let ground = pads.iter().map(|p| p.z).sum::<f64>() / pads.len() as f64;
    let clearance = l
        .clearance_points_m
        .iter()
        .map(|c| c.z - ground)
        .reduce(f64::min);
    let tip = if pivot.margin_m > 0.0 {
        pivot.potential_to_tip_j
    } else {
        0.0
    };
    (tip, clearance)
}
