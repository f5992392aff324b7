//! Validation of `[soil]` into the soil law of every footpad.

use super::error::{ConfigError, ConfigResult};
use super::validate::{non_negative, positive, require};
use super::{self as config, RawConfig};
use crate::physics::lander::Lander;
use crate::physics::soil::{effective_friction_angle, BearingFactors, NormalLaw, Soil};

pub(super) fn build_soil(raw: &RawConfig, g: f64, lander: &Lander) -> ConfigResult<Soil> {
    let s = &raw.soil;
    retired(s)?;
    let mu = non_negative("soil.friction_coefficient", s.friction_coefficient)?;
    let diameter = lander.pad_diameter_m;
    let area = 0.25 * std::f64::consts::PI * diameter * diameter;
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
        config::SoilModel::BearingCapacity => bearing_capacity(s, g, diameter, mu)?,
        config::SoilModel::Rigid => (NormalLaw::Rigid, f64::INFINITY),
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
    Ok(Soil {
        normal,
        pad_diameter_m: diameter,
        unloading_stiffness_n_per_m: unloading,
        friction_coefficient: mu,
    })
}

/// `soil.model = "bearing_capacity"` ⇒ its normal law (the local-shear
/// reduction and the factors precomputed) and its loading slope (the
/// secant at the seating depth), N/m.
fn bearing_capacity(
    s: &config::RawSoil,
    g: f64,
    diameter: f64,
    mu: f64,
) -> ConfigResult<(NormalLaw, f64)> {
    let model = s.model.name();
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
            format!("{rho} kg/m³ is not a soil; regolith is 1000 to 2500 kg/m³ (g/cm³ × 1000)"),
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
    };
    Ok((law, probe.loading_force(seating) / seating))
}

/// Keys of the penalty contact and the stick spring, which the exact
/// contact step retired: refused with the fix rather than silently ignored.
fn retired(s: &config::RawSoil) -> ConfigResult<()> {
    let keys = [
        (
            "soil.stiffness_n_per_m",
            s.stiffness_n_per_m,
            "rigid ground is an exact unilateral contact without a penalty spring",
        ),
        (
            "soil.damping_n_s_per_m",
            s.damping_n_s_per_m,
            "rigid ground is an exact, plastic contact without a damper",
        ),
        (
            "soil.tangential_stiffness_n_per_m",
            s.tangential_stiffness_n_per_m,
            "friction sticks exactly, without a stick spring",
        ),
        (
            "soil.tangential_damping_n_s_per_m",
            s.tangential_damping_n_s_per_m,
            "friction sticks exactly, without a stick spring",
        ),
    ];
    for (key, value, why) in keys {
        if value.is_some() {
            return Err(ConfigError::new(
                key,
                format!("is no longer used: {why}; remove the key"),
            ));
        }
    }
    Ok(())
}
