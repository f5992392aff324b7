//! Validation of `[soil]` and its per-pad overrides into the soil law
//! under each footpad.

use super::error::{ConfigError, ConfigResult};
use super::validate::{non_negative, positive, require};
use super::{self as config, RawConfig};
use crate::physics::lander::Lander;
use crate::physics::soil::{effective_friction_angle, BearingFactors, NormalLaw, PadShape, Soil};

/// `[soil]` and its `[[soil.overrides]]` ⇒ the soil under each pad (one per
/// leg, in the legs' order).
pub(super) fn build_soils(raw: &RawConfig, g: f64, lander: &Lander) -> ConfigResult<Vec<Soil>> {
    let base = &raw.soil;
    let n = lander.legs.len();
    // Per-pad tables: `[soil]`, merged with every override naming the pad,
    // in order; messages name the last override that applies.
    let mut per_pad: Vec<(config::RawSoil, String)> = (0..n)
        .map(|_| {
            let own = config::RawSoil {
                overrides: Vec::new(),
                ..base.clone()
            };
            (own, "soil".to_owned())
        })
        .collect();
    for (k, o) in base.overrides.iter().enumerate() {
        let key = format!("soil.overrides.{k}");
        if o.pads.is_empty() {
            return Err(ConfigError::new(
                format!("{key}.pads"),
                "expected a list of pad indices, e.g. pads = [0]",
            ));
        }
        for &idx in &o.pads {
            let slot = per_pad.get_mut(idx as usize).ok_or_else(|| {
                ConfigError::new(
                    format!("{key}.pads"),
                    format!("pad indices must be 0 to {} (one pad per leg)", n - 1),
                )
            })?;
            *slot = (o.apply(&slot.0), key.clone());
        }
    }
    let shape = pad_shape(&raw.footpad)?;
    per_pad
        .iter()
        .map(|(s, key)| build_soil(s, key, g, lander.pad_diameter_m, shape))
        .collect()
}

/// `footpad.shape` and its keys ⇒ the pad's underside.
fn pad_shape(f: &config::RawFootpad) -> ConfigResult<PadShape> {
    let rim = 0.5 * f.diameter_m;
    let needs = |key: &str, v: Option<f64>| {
        v.ok_or_else(|| {
            ConfigError::new(
                format!("footpad.{key}"),
                format!("required by footpad.shape = \"{}\"", shape_name(f.shape)),
            )
        })
    };
    match f.shape {
        config::PadShapeKind::Flat => Ok(PadShape::Flat),
        config::PadShapeKind::Dished => {
            let base = needs("base_radius_m", f.base_radius_m)?;
            if !(base > 0.0 && base < rim) {
                return Err(ConfigError::new(
                    "footpad.base_radius_m",
                    format!(
                        "must lie between 0 and the rim radius {rim} m (half footpad.diameter_m), got {base}"
                    ),
                ));
            }
            Ok(PadShape::Dished {
                base_radius_m: base,
                crown_height_m: positive(
                    "footpad.crown_height_m",
                    needs("crown_height_m", f.crown_height_m)?,
                )?,
            })
        }
        config::PadShapeKind::Spherical => {
            let r = needs("sphere_radius_m", f.sphere_radius_m)?;
            if !(r.is_finite() && r >= rim) {
                return Err(ConfigError::new(
                    "footpad.sphere_radius_m",
                    format!(
                        "must be at least the rim radius {rim} m (half footpad.diameter_m), got {r}"
                    ),
                ));
            }
            Ok(PadShape::Spherical { sphere_radius_m: r })
        }
    }
}

fn shape_name(k: config::PadShapeKind) -> &'static str {
    match k {
        config::PadShapeKind::Flat => "flat",
        config::PadShapeKind::Dished => "dished",
        config::PadShapeKind::Spherical => "spherical",
    }
}

/// Largest soil stiffness, N/m, and largest bearing force under one pad,
/// N, that are still a soil: a million tonnes-force, and a pad that sinks
/// a micrometre under it. Past them the step's forces overflow (a
/// cohesion of 1e250 Pa sank the pads with no force at all); a ground
/// that does not give is `soil.model = "rigid"`.
pub const ABSURD_SOIL: (f64, f64) = (1e12, 1e12);

/// Refuse a soil law whose loading slope or bearing force (at a pad
/// diameter's penetration) is past [`ABSURD_SOIL`], naming `key`.
fn not_absurd(
    key: &str,
    law: &NormalLaw,
    slope: f64,
    diameter: f64,
    shape: PadShape,
    mu: f64,
) -> ConfigResult<()> {
    let force = probe(*law, diameter, shape, mu).loading_force(diameter);
    let (max_slope, max_force) = ABSURD_SOIL;
    if slope.is_finite() && slope <= max_slope && force.is_finite() && force <= max_force {
        return Ok(());
    }
    Err(ConfigError::new(
        key,
        format!(
            "the soil bears {force:.3e} N under a pad at {diameter} m penetration, with a \
             loading slope of {slope:.3e} N/m: beyond {max_force:e} N and {max_slope:e} N/m no \
             soil holds, and the step's forces would overflow; for ground that does not give \
             use soil.model = \"rigid\""
        ),
    ))
}

/// One soil table (`key` names it in messages) ⇒ its law.
fn build_soil(
    s: &config::RawSoil,
    key: &str,
    g: f64,
    diameter: f64,
    shape: PadShape,
) -> ConfigResult<Soil> {
    let k = |name: &str| format!("{key}.{name}");
    retired(s, key)?;
    let mu = non_negative(&k("friction_coefficient"), s.friction_coefficient)?;
    let area = 0.25 * std::f64::consts::PI * diameter * diameter;
    let model = s.model.name();
    let (normal, loading_slope) = match s.model {
        config::SoilModel::PressureCutoff => {
            let p = positive(
                &k("cutoff_pressure_pa"),
                require(&k("cutoff_pressure_pa"), s.cutoff_pressure_pa, model)?,
            )?;
            let d = positive(
                &k("cutoff_depth_m"),
                require(&k("cutoff_depth_m"), s.cutoff_depth_m, model)?,
            )?;
            (
                NormalLaw::PressureCutoff {
                    cutoff_pressure_pa: p,
                    cutoff_depth_m: d,
                },
                p * area / d,
            )
        }
        config::SoilModel::BearingCapacity => bearing_capacity(s, key, g, diameter, shape, mu)?,
        config::SoilModel::Rigid => (NormalLaw::Rigid, f64::INFINITY),
    };
    if s.model != config::SoilModel::Rigid {
        let strength_key = match s.model {
            config::SoilModel::PressureCutoff => k("cutoff_pressure_pa"),
            // The larger of the cohesive and the weight term of the
            // bearing capacity (c against γB, their factors alike).
            _ if s.cohesion_pa > s.density_kg_m3.unwrap_or(0.0) * g * diameter => k("cohesion_pa"),
            _ => k("density_kg_m3"),
        };
        not_absurd(&strength_key, &normal, loading_slope, diameter, shape, mu)?;
    }
    let unloading = match s.unloading_stiffness_n_per_m {
        Some(u) => positive(&k("unloading_stiffness_n_per_m"), u)?,
        None => 5.0 * loading_slope,
    };
    // An unloading line softer than the loading curve would put the
    // unloaded crater floor above the surface and give back more energy
    // than the soil took: a non-passive soil.
    if s.model != config::SoilModel::Rigid && unloading < loading_slope {
        return Err(ConfigError::new(
            k("unloading_stiffness_n_per_m"),
            format!(
                "{unloading:.3e} N/m is softer than the soil's loading slope {loading_slope:.3e} N/m; a plastic soil unloads stiffer than it loads (use at least {loading_slope:.3e})"
            ),
        ));
    }
    Ok(Soil {
        normal,
        pad_diameter_m: diameter,
        shape,
        unloading_stiffness_n_per_m: unloading,
        friction_coefficient: mu,
        tilt_rad: 0.0,
    })
}

/// `soil.model = "bearing_capacity"` ⇒ its normal law (the local-shear
/// reduction and the factors precomputed) and its loading slope (the
/// secant to a third of the failure settlement, where the mobilisation is
/// 63 %), N/m.
fn bearing_capacity(
    s: &config::RawSoil,
    key: &str,
    g: f64,
    diameter: f64,
    shape: PadShape,
    mu: f64,
) -> ConfigResult<(NormalLaw, f64)> {
    let k = |name: &str| format!("{key}.{name}");
    let model = s.model.name();
    let phi = require(&k("friction_angle_deg"), s.friction_angle_deg, model)?;
    if !(phi > 0.0 && phi < 60.0) {
        return Err(ConfigError::new(
            k("friction_angle_deg"),
            format!("must be in (0, 60) deg, got {phi}"),
        ));
    }
    let dr = require(&k("relative_density"), s.relative_density, model)?;
    if !(0.0..=1.0).contains(&dr) {
        return Err(ConfigError::new(
            k("relative_density"),
            format!("must be in [0, 1], got {dr}"),
        ));
    }
    let rho = positive(
        &k("density_kg_m3"),
        require(&k("density_kg_m3"), s.density_kg_m3, model)?,
    )?;
    if rho < 100.0 {
        return Err(ConfigError::new(
            k("density_kg_m3"),
            format!("{rho} kg/m³ is not a soil; regolith is 1000 to 2500 kg/m³ (g/cm³ × 1000)"),
        ));
    }
    let settlement_ratio = match s.failure_settlement_ratio {
        Some(r) if r > 0.0 && r <= 1.0 => r,
        Some(r) => {
            return Err(ConfigError::new(
                k("failure_settlement_ratio"),
                format!(
                    "must be in (0, 1] (the settlement at failure over the pad diameter; 0.05 dense to 0.25 loose sand), got {r}"
                ),
            ))
        }
        None => 0.25 - 0.20 * dr,
    };
    let failure_settlement = settlement_ratio * diameter;
    let phi_eff = effective_friction_angle(phi.to_radians(), dr);
    let cohesion = non_negative(&k("cohesion_pa"), s.cohesion_pa)?;
    let law = NormalLaw::BearingCapacity {
        friction_angle_rad: phi_eff,
        factors: BearingFactors::new(phi_eff),
        cohesion_pa: cohesion * phi_eff.tan() / phi.to_radians().tan(),
        density_kg_m3: rho,
        unit_weight_n_m3: rho * g,
        drag_coefficient: non_negative(&k("drag_coefficient"), s.drag_coefficient)?,
        failure_settlement_m: failure_settlement,
        rate_coefficient: non_negative(&k("rate_coefficient"), s.rate_coefficient)?,
    };
    let third = failure_settlement / 3.0;
    let slope = probe(law, diameter, shape, mu).loading_force(third) / third;
    Ok((law, slope))
}

/// A soil of `law` under a level pad, to read its loading curve (its
/// unloading stiffness plays no part there).
fn probe(law: NormalLaw, diameter: f64, shape: PadShape, mu: f64) -> Soil {
    Soil {
        normal: law,
        pad_diameter_m: diameter,
        shape,
        unloading_stiffness_n_per_m: 1.0,
        friction_coefficient: mu,
        tilt_rad: 0.0,
    }
}

/// Keys of the penalty contact and the stick spring, which the exact
/// contact step retired: refused with the fix rather than silently ignored.
fn retired(s: &config::RawSoil, key: &str) -> ConfigResult<()> {
    let keys = [
        (
            "seating_depth_m",
            s.seating_depth_m,
            "the bearing capacity is mobilised over the failure settlement (soil.failure_settlement_ratio)",
        ),
        (
            "stiffness_n_per_m",
            s.stiffness_n_per_m,
            "rigid ground is an exact unilateral contact without a penalty spring",
        ),
        (
            "damping_n_s_per_m",
            s.damping_n_s_per_m,
            "rigid ground is an exact, plastic contact without a damper",
        ),
        (
            "tangential_stiffness_n_per_m",
            s.tangential_stiffness_n_per_m,
            "friction sticks exactly, without a stick spring",
        ),
        (
            "tangential_damping_n_s_per_m",
            s.tangential_damping_n_s_per_m,
            "friction sticks exactly, without a stick spring",
        ),
    ];
    for (name, value, why) in keys {
        if value.is_some() {
            return Err(ConfigError::new(
                format!("{key}.{name}"),
                format!("is no longer used: {why}; remove the key"),
            ));
        }
    }
    Ok(())
}
