//! The validated model (level two): plain data built once from a
//! [`RawConfig`], shared read-only by every landing. Radians and SI inside.

use nalgebra::{Matrix3, Vector3};

use crate::config::error::{ConfigError, ConfigResult};
use crate::config::{self, RawConfig, RawStrut};
use crate::physics::soil::{effective_friction_angle, BearingFactors, NormalLaw, Soil};
use crate::physics::strut::{Stage, StrutLaw};

/// Most legs a lander may have (fixed-size per-leg scratch).
pub const MAX_LEGS: usize = 8;

/// Everything one landing needs.
#[derive(Debug, Clone)]
pub struct Model {
    /// Config name.
    pub name: String,
    /// The lander.
    pub lander: Lander,
    /// Soil under every pad.
    pub soil: Soil,
    /// Terrain plane.
    pub terrain: Terrain,
    /// Touchdown state.
    pub touchdown: Touchdown,
    /// Residual thrust.
    pub thrust: Thrust,
    /// Failure limits.
    pub limits: Limits,
    /// Integrator and stopping rules.
    pub sim: SimOptions,
    /// Local gravity, m/s².
    pub gravity_mps2: f64,
}

pub use crate::physics::lander::{Junction, Lander, Leg, PadDynamics};
pub use crate::physics::terrain::Terrain;

/// Attitude reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AttitudeReference {
    /// Angles from the vertical (gravity) frame.
    Vertical,
    /// Angles from the surface frame (z along the slope normal).
    Surface,
}

/// Touchdown state (radians inside).
#[derive(Debug, Clone, Copy)]
pub struct Touchdown {
    /// Downward vertical velocity, m/s.
    pub vertical_velocity_mps: f64,
    /// Horizontal speed, m/s.
    pub horizontal_velocity_mps: f64,
    /// Azimuth of the horizontal velocity, rad.
    pub velocity_azimuth_rad: f64,
    /// Yaw, pitch, roll (Z-Y-X), rad.
    pub yaw_pitch_roll_rad: [f64; 3],
    /// Body rates (roll, pitch, yaw) about body x, y, z, rad/s.
    pub body_rates_radps: Vector3<f64>,
    /// Attitude reference.
    pub reference: AttitudeReference,
}

/// Residual thrust along body +z through the body c.g.
#[derive(Debug, Clone, Copy, Default)]
pub struct Thrust {
    /// Thrust at touchdown, N.
    pub force_n: f64,
    /// Shutdown delay, s.
    pub shutdown_delay_s: f64,
    /// Decay time, s.
    pub decay_time_s: f64,
}

impl Thrust {
    /// Thrust at time `t`, N.
    pub fn at(&self, t: f64) -> f64 {
        if self.force_n == 0.0 || t < self.shutdown_delay_s {
            self.force_n
        } else if self.decay_time_s > 0.0 {
            self.force_n * (-(t - self.shutdown_delay_s) / self.decay_time_s).exp()
        } else {
            0.0
        }
    }
}

/// Failure limits.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Normal over-g limit, g (infinite: none).
    pub max_normal_accel_g: f64,
    /// Lateral over-g limit, g.
    pub max_lateral_accel_g: f64,
    /// Largest net slide of the lander after first contact, m.
    pub max_slide_m: f64,
}

/// Integrator and stopping rules.
#[derive(Debug, Clone, Copy)]
pub struct SimOptions {
    /// Step, s.
    pub dt_s: f64,
    /// Longest simulated time, s.
    pub max_time_s: f64,
    /// Acceleration filter cutoff, Hz (0: off).
    pub accel_filter_hz: f64,
    /// Settle hold time, s.
    pub settle_hold_s: f64,
    /// Settle speed, m/s.
    pub settle_speed_mps: f64,
    /// Settle rate, rad/s.
    pub settle_rate_radps: f64,
    /// Rotation past a pivot edge that decides a tip-over, rad.
    pub tip_confirm_rad: f64,
    /// Largest energy residual as a fraction of the energy scale.
    pub max_energy_error_fraction: f64,
    /// Time-history interval, s.
    pub record_interval_s: f64,
}

fn positive(key: &str, v: f64) -> ConfigResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a positive number, got {v}"),
        ))
    }
}

fn non_negative(key: &str, v: f64) -> ConfigResult<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(ConfigError::new(
            key,
            format!("must be zero or positive, got {v}"),
        ))
    }
}

fn finite(key: &str, v: f64) -> ConfigResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a finite number, got {v}"),
        ))
    }
}

fn require(key: &str, v: Option<f64>, model: &str) -> ConfigResult<f64> {
    v.ok_or_else(|| ConfigError::new(key, format!("required by soil.model = \"{model}\"")))
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// Build a strut law, checking every value; `key` is the table's path.
pub fn strut_law(key: &str, raw: &RawStrut) -> ConfigResult<StrutLaw> {
    let k = positive(&format!("{key}.stiffness_n_per_m"), raw.stiffness_n_per_m)?;
    let stages = |name: &str, list: &[config::RawStage]| -> ConfigResult<Vec<Stage>> {
        let mut out = Vec::with_capacity(list.len());
        let mut last = 0.0;
        for (i, s) in list.iter().enumerate() {
            let p = format!("{key}.{name}.{i}");
            let load = positive(&format!("{p}.crush_load_n"), s.crush_load_n)?;
            let end = positive(&format!("{p}.end_stroke_m"), s.end_stroke_m)?;
            if end <= last {
                return Err(ConfigError::new(
                    format!("{p}.end_stroke_m"),
                    format!(
                        "stages out of order: end stroke {end} m must exceed the previous stage's {last} m"
                    ),
                ));
            }
            last = end;
            out.push(Stage {
                crush_load_n: load,
                end_stroke_m: end,
            });
        }
        Ok(out)
    };
    let bottoming = match raw.bottoming_stiffness_n_per_m {
        Some(b) => positive(&format!("{key}.bottoming_stiffness_n_per_m"), b)?,
        None => 10.0 * k,
    };
    Ok(StrutLaw {
        stiffness_n_per_m: k,
        compression: stages("compression_stages", &raw.compression_stages)?,
        tension: stages("tension_stages", &raw.tension_stages)?,
        stroke_compression_m: positive(
            &format!("{key}.stroke_compression_m"),
            raw.stroke_compression_m,
        )?,
        stroke_extension_m: positive(&format!("{key}.stroke_extension_m"), raw.stroke_extension_m)?,
        bottoming_stiffness_n_per_m: bottoming,
        damping_n_s_per_m: non_negative(
            &format!("{key}.damping_n_s_per_m"),
            raw.damping_n_s_per_m,
        )?,
        cubic_damping_n_s3_per_m3: non_negative(
            &format!("{key}.cubic_damping_n_s3_per_m3"),
            raw.cubic_damping_n_s3_per_m3,
        )?,
        friction_n: non_negative(&format!("{key}.friction_n"), raw.friction_n)?,
        friction_velocity_mps: positive(
            &format!("{key}.friction_velocity_mps"),
            raw.friction_velocity_mps,
        )?,
    })
}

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
        let g = positive("environment.gravity_mps2", raw.environment.gravity_mps2)?;
        let mut lander = build_lander(raw, g)?;
        let soil = build_soil(raw, g, &lander)?;
        let dt = positive("simulation.dt_s", raw.simulation.dt_s)?;
        if checks.step_limit {
            let limit = crate::physics::step_limit::explicit_limit(&lander, &soil);
            if dt > limit.dt_max_s {
                return Err(ConfigError::new("simulation.dt_s", limit.refusal(dt)));
            }
        }
        for leg in &mut lander.legs {
            for s in &mut leg.struts {
                stabilise_friction(s, lander.pad_mass_kg, dt);
            }
        }
        let t = &raw.terrain;
        let slope = finite("terrain.slope_deg", t.slope_deg)?;
        if !(0.0..80.0).contains(&slope) {
            return Err(ConfigError::new(
                "terrain.slope_deg",
                format!("must be in [0, 80) deg, got {slope}"),
            ));
        }
        let terrain = Terrain {
            slope_rad: slope.to_radians(),
            downhill_azimuth_rad: finite("terrain.downhill_azimuth_deg", t.downhill_azimuth_deg)?
                .to_radians(),
        };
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
            velocity_azimuth_rad: finite(
                "touchdown.velocity_azimuth_deg",
                td.velocity_azimuth_deg,
            )?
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
        let s = &raw.simulation;
        let max_time = positive("simulation.max_time_s", s.max_time_s)?;
        if max_time / dt > 1e9 {
            return Err(ConfigError::new(
                "simulation.max_time_s",
                "more than 1e9 steps; raise dt_s or lower max_time_s",
            ));
        }
        let sim = SimOptions {
            dt_s: dt,
            max_time_s: max_time,
            accel_filter_hz: non_negative("simulation.accel_filter_hz", s.accel_filter_hz)?,
            settle_hold_s: positive("simulation.settle_hold_s", s.settle_hold_s)?,
            settle_speed_mps: positive("simulation.settle_speed_mps", s.settle_speed_mps)?,
            settle_rate_radps: positive("simulation.settle_rate_dps", s.settle_rate_dps)?
                .to_radians(),
            tip_confirm_rad: positive("simulation.tip_confirm_deg", s.tip_confirm_deg)?
                .to_radians(),
            max_energy_error_fraction: positive(
                "simulation.max_energy_error_fraction",
                s.max_energy_error_fraction,
            )?,
            record_interval_s: positive("simulation.record_interval_s", s.record_interval_s)?,
        };
        if sim.accel_filter_hz > 0.0 && sim.accel_filter_hz * dt > 0.25 {
            return Err(ConfigError::new(
                "simulation.accel_filter_hz",
                format!(
                    "{} Hz is above a quarter of the step rate; lower it or lower dt_s",
                    sim.accel_filter_hz
                ),
            ));
        }
        Ok(Model {
            name: raw.name.clone().unwrap_or_default(),
            lander,
            soil,
            terrain,
            touchdown,
            thrust,
            limits,
            sim,
            gravity_mps2: g,
        })
    }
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
    let tri = emax <= (eig.sum() - emax) * (1.0 + 1e-9);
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
    let legs = build_legs(raw)?;
    let (output_points, flexible) =
        crate::config::flexible::build(b, legs.len(), raw.simulation.dt_s.max(1e-12))?;
    let clearance_points_m: Vec<Vector3<f64>> =
        b.clearance_points_m.iter().map(|p| v3(*p)).collect();
    let mut lander = Lander {
        body_mass_kg: mass,
        body_cg_m: cg,
        body_inertia: inertia,
        clearance_points_m,
        pad_mass_kg: pad_mass,
        pad_diameter_m: pad_diameter,
        pad_dynamics,
        pad_crush,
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

/// A footpad honeycomb: the strut law in compression only, without rate
/// terms (it sits between the pad and the soil and cannot pull).
pub fn pad_crush_law(key: &str, raw: &RawStrut) -> ConfigResult<StrutLaw> {
    let law = strut_law(key, raw)?;
    if !law.tension.is_empty() {
        return Err(ConfigError::new(
            format!("{key}.tension_stages"),
            "a footpad honeycomb crushes in compression only: remove tension_stages",
        ));
    }
    if law.damping_n_s_per_m != 0.0 || law.cubic_damping_n_s3_per_m3 != 0.0 || law.friction_n != 0.0
    {
        return Err(ConfigError::new(
            key,
            "a footpad honeycomb has no damping or friction load: remove damping_n_s_per_m, \
             cubic_damping_n_s3_per_m3 and friction_n",
        ));
    }
    Ok(law)
}

/// Keep a strut's regularised friction stable at the step: below its
/// regularisation speed the friction load acts as a damper `c = F/v_r` on
/// the footpad (the body is much heavier), and an explicit step of a damper
/// on a mass `m` overshoots (and chatters forever) once `c dt/m > 1`. The
/// regularisation speed is therefore at least `F dt/m`: 10 mm/s for 100 N on
/// a 2 kg pad at 0.2 ms. Faster stroking, where the friction is the constant
/// load, is unchanged.
pub fn stabilise_friction(law: &mut StrutLaw, pad_mass_kg: f64, dt_s: f64) {
    law.friction_velocity_mps = law
        .friction_velocity_mps
        .max(law.friction_n * dt_s / pad_mass_kg);
}

/// `gear.kind` ⇒ whether the gear is a cantilever.
pub fn is_cantilever(kind: config::GearKind) -> bool {
    kind == config::GearKind::Cantilever
}

fn build_legs(raw: &RawConfig) -> ConfigResult<Vec<Leg>> {
    let g = &raw.gear;
    let cantilever = is_cantilever(g.kind);
    let n = g.azimuths_deg.len();
    if !(3..=MAX_LEGS).contains(&n) {
        return Err(ConfigError::new(
            "gear.azimuths_deg",
            format!("needs 3 to {MAX_LEGS} legs, got {n}"),
        ));
    }
    for w in g.azimuths_deg.windows(2) {
        if w[1].is_nan() || w[1] <= w[0] || w[1] - g.azimuths_deg[0] >= 360.0 {
            return Err(ConfigError::new(
                "gear.azimuths_deg",
                "azimuths must ascend strictly within one turn",
            ));
        }
    }
    // Per-leg tables: the template, merged with every override naming the
    // leg, in order.
    let mut per_leg: Vec<(config::RawLeg, String)> = (0..n)
        .map(|_| (g.leg.clone(), "gear.leg".to_owned()))
        .collect();
    for (k, o) in g.overrides.iter().enumerate() {
        let key = format!("gear.overrides.{k}");
        if o.legs.is_empty() {
            return Err(ConfigError::new(
                format!("{key}.legs"),
                "expected a list of leg indices, e.g. legs = [0]",
            ));
        }
        for &idx in &o.legs {
            let slot = per_leg.get_mut(idx as usize).ok_or_else(|| {
                ConfigError::new(
                    format!("{key}.legs"),
                    format!("leg indices must be 0 to {}", n - 1),
                )
            })?;
            *slot = (o.apply(&slot.0), key.clone());
        }
    }
    let mut legs = Vec::with_capacity(n);
    for (i, (rl, key)) in per_leg.iter().enumerate() {
        legs.push(leg(rl, key, cantilever, g.azimuths_deg[i].to_radians())?);
    }
    Ok(legs)
}

/// One validated leg from its leg-axes table, turned to azimuth `az` (rad);
/// `key` names the table in messages.
pub fn leg(rl: &config::RawLeg, key: &str, cantilever: bool, az: f64) -> ConfigResult<Leg> {
    let rot = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), az);
    let mirror = |p: [f64; 3]| Vector3::new(p[0], -p[1], p[2]);
    let main_upper = rot * v3(rl.main_upper_attach_m);
    let drag = [
        rot * v3(rl.drag_upper_attach_m),
        rot * mirror(rl.drag_upper_attach_m),
    ];
    let pad = rot * v3(rl.footpad_m);
    let junction = if cantilever {
        let j = rl.junction_from_upper_m.ok_or_else(|| {
            ConfigError::new(
                format!("{key}.junction_from_upper_m"),
                "required for a cantilever gear",
            )
        })?;
        let lm = (pad - main_upper).norm();
        if !(j > 0.0 && j < lm) {
            return Err(ConfigError::new(
                format!("{key}.junction_from_upper_m"),
                format!("must lie on the main strut, between 0 and its length {lm:.3} m"),
            ));
        }
        Junction::OnMainStrut(j)
    } else {
        Junction::Pad
    };
    let junction_point = match junction {
        Junction::Pad => pad,
        Junction::OnMainStrut(j) => main_upper + (pad - main_upper).normalize() * j,
    };
    let lengths = [
        (pad - main_upper).norm(),
        (junction_point - drag[0]).norm(),
        (junction_point - drag[1]).norm(),
    ];
    if lengths.iter().any(|l| l.is_nan() || *l <= 1e-3) {
        return Err(ConfigError::new(
            key,
            "a strut has zero length: attach points coincide with the footpad or junction",
        ));
    }
    if pad.z >= main_upper.z.min(drag[0].z) {
        return Err(ConfigError::new(
            format!("{key}.footpad_m"),
            "the footpad must lie below the strut attach points (a footpad inside the body?)",
        ));
    }
    if (pad.x * pad.x + pad.y * pad.y).sqrt() < 0.05 {
        return Err(ConfigError::new(
            format!("{key}.footpad_m"),
            "footpad on the body axis: a leg must reach outward",
        ));
    }
    let main = strut_law(&format!("{key}.main_strut"), &rl.main_strut)?;
    let dragl = strut_law(&format!("{key}.drag_strut"), &rl.drag_strut)?;
    Ok(Leg {
        azimuth_rad: az,
        main_upper_m: main_upper,
        drag_upper_m: drag,
        pad_m: pad,
        junction,
        struts: [main, dragl.clone(), dragl],
        lengths_m: lengths,
    })
}

fn build_soil(raw: &RawConfig, g: f64, lander: &Lander) -> ConfigResult<Soil> {
    let s = &raw.soil;
    let mu = non_negative("soil.friction_coefficient", s.friction_coefficient)?;
    let diameter = lander.pad_diameter_m;
    let area = 0.25 * std::f64::consts::PI * diameter * diameter;
    let m = lander.pad_mass_kg;
    let model = s.model.name();
    let (normal, loading_slope) = match s.model {
        config::SoilModel::PressureCutoff => {
            let p = positive(
                "soil.cutoff_pressure_pa",
                require("soil.cutoff_pressure_pa", s.cutoff_pressure_pa, model)?,
            )?;
            let d = positive(
                "soil.cutoff_depth_m",
                require("soil.cutoff_depth_m", s.cutoff_depth_m, model)?,
            )?;
            (
                NormalLaw::PressureCutoff {
                    cutoff_pressure_pa: p,
                    cutoff_depth_m: d,
                },
                p * area / d,
            )
        }
        config::SoilModel::BearingCapacity => {
            let phi = require("soil.friction_angle_deg", s.friction_angle_deg, model)?;
            if !(phi > 0.0 && phi < 60.0) {
                return Err(ConfigError::new(
                    "soil.friction_angle_deg",
                    format!("must be in (0, 60) deg, got {phi}"),
                ));
            }
            let dr = require("soil.relative_density", s.relative_density, model)?;
            if !(0.0..=1.0).contains(&dr) {
                return Err(ConfigError::new(
                    "soil.relative_density",
                    format!("must be in [0, 1], got {dr}"),
                ));
            }
            let rho = positive(
                "soil.density_kg_m3",
                require("soil.density_kg_m3", s.density_kg_m3, model)?,
            )?;
            if rho < 100.0 {
                return Err(ConfigError::new(
                    "soil.density_kg_m3",
                    format!(
                        "{rho} kg/m³ is not a soil; regolith is 1000 to 2500 kg/m³ (g/cm³ × 1000)"
                    ),
                ));
            }
            let seating = positive("soil.seating_depth_m", s.seating_depth_m)?;
            let phi_eff = effective_friction_angle(phi.to_radians(), dr);
            let cohesion = non_negative("soil.cohesion_pa", s.cohesion_pa)?;
            let law = NormalLaw::BearingCapacity {
                friction_angle_rad: phi_eff,
                factors: BearingFactors::new(phi_eff),
                cohesion_pa: cohesion * phi_eff.tan() / phi.to_radians().tan(),
                density_kg_m3: rho,
                unit_weight_n_m3: rho * g,
                drag_coefficient: non_negative("soil.drag_coefficient", s.drag_coefficient)?,
                seating_depth_m: seating,
            };
            let probe = Soil {
                normal: law,
                pad_diameter_m: diameter,
                unloading_stiffness_n_per_m: 1.0,
                friction_coefficient: mu,
                tangential_stiffness_n_per_m: 1.0,
                tangential_damping_n_s_per_m: 0.0,
            };
            (law, probe.loading_force(seating) / seating)
        }
        config::SoilModel::Rigid => {
            let k = positive(
                "soil.stiffness_n_per_m",
                require("soil.stiffness_n_per_m", s.stiffness_n_per_m, model)?,
            )?;
            let c = match s.damping_n_s_per_m {
                Some(c) => non_negative("soil.damping_n_s_per_m", c)?,
                None => (k * m).sqrt(),
            };
            (
                NormalLaw::Rigid {
                    stiffness_n_per_m: k,
                    damping_n_s_per_m: c,
                },
                k,
            )
        }
    };
    let unloading = match s.unloading_stiffness_n_per_m {
        Some(u) => positive("soil.unloading_stiffness_n_per_m", u)?,
        None => 5.0 * loading_slope,
    };
    // An unloading line softer than the loading curve would put the
    // unloaded crater floor above the surface and give back more energy
    // than the soil took: a non-passive soil.
    if s.model != config::SoilModel::Rigid && unloading < loading_slope {
        return Err(ConfigError::new(
            "soil.unloading_stiffness_n_per_m",
            format!(
                "{unloading:.3e} N/m is softer than the soil's loading slope {loading_slope:.3e} N/m; a plastic soil unloads stiffer than it loads (use at least {loading_slope:.3e})"
            ),
        ));
    }
    let kt = positive(
        "soil.tangential_stiffness_n_per_m",
        s.tangential_stiffness_n_per_m,
    )?;
    // The stick spring carries the lander, not just the pad: damp it at a
    // ratio of 0.7 for each pad's share of the total mass, so that the
    // lander does not rock on its friction springs (an artefact of the
    // stick-slip regularisation, not physics).
    let total = lander.body_mass_kg + m * lander.legs.len() as f64;
    let share = total / lander.legs.len() as f64;
    let ct = match s.tangential_damping_n_s_per_m {
        Some(c) => non_negative("soil.tangential_damping_n_s_per_m", c)?,
        None => 1.4 * (kt * share).sqrt(),
    };
    Ok(Soil {
        normal,
        pad_diameter_m: diameter,
        unloading_stiffness_n_per_m: unloading,
        friction_coefficient: mu,
        tangential_stiffness_n_per_m: kt,
        tangential_damping_n_s_per_m: ct,
    })
}
