//! Validation of `[terrain]`: the plane, its explicit features and the
//! site's rock population.

use nalgebra::Vector2;

use super::error::{ConfigError, ConfigResult};
use super::model::Model;
use super::validate::{finite, non_negative, positive};
use super::{self as config, FeatureKind, RawConfig};
use crate::physics::lander::Lander;
use crate::physics::terrain::craters::CraterPopulation;
use crate::physics::terrain::rocks::RockPopulation;
use crate::physics::terrain::{Crater, Rock, Terrain};

/// `[terrain]` ⇒ the plane with its explicit rocks (those placed under a
/// leg at the origin until [`place_under_legs`]) and the rock population.
pub(super) fn build_terrain(
    raw: &RawConfig,
    lander: &Lander,
) -> ConfigResult<(Terrain, Option<RockPopulation>, Option<CraterPopulation>)> {
    let t = &raw.terrain;
    let slope = finite("terrain.slope_deg", t.slope_deg)?;
    if !(0.0..80.0).contains(&slope) {
        return Err(ConfigError::new(
            "terrain.slope_deg",
            format!("must be in [0, 80) deg, got {slope}"),
        ));
    }
    let (mut rocks, mut craters) = (Vec::new(), Vec::new());
    for (k, f) in t.features.iter().enumerate() {
        feature(k, f, lander, &mut rocks, &mut craters)?;
    }
    let terrain = Terrain {
        slope_rad: slope.to_radians(),
        downhill_azimuth_rad: finite("terrain.downhill_azimuth_deg", t.downhill_azimuth_deg)?
            .to_radians(),
        rocks,
        craters,
        rock_friction_coefficient: non_negative(
            "terrain.rock_friction_coefficient",
            t.rock_friction_coefficient,
        )?,
        ..Terrain::default()
    };
    let reach = lander
        .legs
        .iter()
        .map(|l| (l.pad_m.x * l.pad_m.x + l.pad_m.y * l.pad_m.y).sqrt())
        .fold(0.0, f64::max);
    let population = t
        .rocks
        .as_ref()
        .map(|r| rock_population(r, reach))
        .transpose()?;
    let craters = t
        .craters
        .as_ref()
        .map(|c| crater_population(c, reach))
        .transpose()?;
    Ok((terrain, population, craters))
}

/// Explicit feature `k` of `[[terrain.features]]` ⇒ a rock or a crater
/// (placed at its position, or at the origin until [`place_under_legs`]).
fn feature(
    k: usize,
    f: &config::RawFeature,
    lander: &Lander,
    rocks: &mut Vec<Rock>,
    craters: &mut Vec<Crater>,
) -> ConfigResult<()> {
    let key = format!("terrain.features.{k}");
    let diameter = positive(&format!("{key}.diameter_m"), f.diameter_m)?;
    let xy =
        match (f.position_m, f.under_leg) {
            (Some(p), None) => Vector2::new(
                finite(&format!("{key}.position_m"), p[0])?,
                finite(&format!("{key}.position_m"), p[1])?,
            ),
            (None, Some(leg)) if (leg as usize) < lander.legs.len() => Vector2::zeros(),
            (None, Some(_)) => {
                return Err(ConfigError::new(
                    format!("{key}.under_leg"),
                    format!("leg indices must be 0 to {}", lander.legs.len() - 1),
                ))
            }
            _ => return Err(ConfigError::new(
                key,
                "give the feature's place as position_m = [x, y] or under_leg = i (one of them)",
            )),
        };
    let needs = |name: &str, v: Option<f64>, kind: &str| {
        v.ok_or_else(|| {
            ConfigError::new(
                format!("{key}.{name}"),
                format!("required by kind = \"{kind}\""),
            )
        })
    };
    match f.kind {
        FeatureKind::Rock => {
            let height = positive(
                &format!("{key}.height_m"),
                needs("height_m", f.height_m, "rock")?,
            )?;
            if height > 0.5 * diameter {
                return Err(ConfigError::new(
                    format!("{key}.height_m"),
                    format!(
                        "a rock is a spherical cap at most a hemisphere: height {height} m exceeds half its diameter {diameter} m"
                    ),
                ));
            }
            rocks.push(Rock {
                xy_m: xy,
                diameter_m: diameter,
                height_m: height,
            });
        }
        FeatureKind::Crater => {
            let depth = positive(
                &format!("{key}.depth_m"),
                needs("depth_m", f.depth_m, "crater")?,
            )?;
            if depth > 0.5 * diameter {
                return Err(ConfigError::new(
                    format!("{key}.depth_m"),
                    format!(
                        "a crater's bowl is at most a hemisphere: depth {depth} m exceeds half its diameter {diameter} m"
                    ),
                ));
            }
            craters.push(Crater {
                xy_m: xy,
                diameter_m: diameter,
                depth_m: depth,
                rim_height_m: non_negative(
                    &format!("{key}.rim_height_m"),
                    f.rim_height_m.unwrap_or(0.0),
                )?,
            });
        }
    }
    Ok(())
}

/// `[terrain.rocks]` ⇒ the rock population; `reach` is the footpad
/// circle's radius, m.
fn rock_population(r: &config::RawRocks, reach: f64) -> ConfigResult<RockPopulation> {
    let k = r.abundance;
    if !(k > 0.0 && k < 1.0) {
        return Err(ConfigError::new(
            "terrain.rocks.abundance",
            format!(
                "must be in (0, 1): the fractional area rocks cover (Viking Lander 1 about 0.07, Lander 2 about 0.16), got {k}"
            ),
        ));
    }
    let (min, max) = diameters(
        "terrain.rocks",
        r.min_diameter_m.unwrap_or(0.1),
        r.max_diameter_m.unwrap_or(2.0),
    )?;
    let ratio = r.height_ratio.unwrap_or(0.5);
    if !(ratio > 0.0 && ratio <= 0.5) {
        return Err(ConfigError::new(
            "terrain.rocks.height_ratio",
            format!("must be in (0, 0.5] (a spherical cap at most a hemisphere), got {ratio}"),
        ));
    }
    let area = positive(
        "terrain.rocks.area_radius_m",
        r.area_radius_m.unwrap_or(reach + 2.0),
    )?;
    Ok(RockPopulation {
        abundance: k,
        min_diameter_m: min,
        max_diameter_m: max,
        height_ratio: ratio,
        area_radius_m: area,
    })
}

/// A population's `min_diameter_m` and `max_diameter_m` under `table`:
/// both positive, the largest above the smallest.
fn diameters(table: &str, min: f64, max: f64) -> ConfigResult<(f64, f64)> {
    let min = positive(&format!("{table}.min_diameter_m"), min)?;
    let max = positive(&format!("{table}.max_diameter_m"), max)?;
    if max <= min {
        return Err(ConfigError::new(
            format!("{table}.max_diameter_m"),
            format!("must exceed min_diameter_m ({min} m), got {max}"),
        ));
    }
    Ok((min, max))
}

/// `[terrain.craters]` ⇒ the crater population; `reach` is the footpad
/// circle's radius, m.
fn crater_population(c: &config::RawCraters, reach: f64) -> ConfigResult<CraterPopulation> {
    let a = positive("terrain.craters.density_coefficient", c.density_coefficient)?;
    let b = positive("terrain.craters.exponent", c.exponent.unwrap_or(2.0))?;
    let (min, max) = diameters("terrain.craters", c.min_diameter_m, c.max_diameter_m)?;
    let depth = c.depth_ratio;
    if !(depth > 0.0 && depth <= 0.5) {
        return Err(ConfigError::new(
            "terrain.craters.depth_ratio",
            format!("must be in (0, 0.5] (fresh small craters about 0.2, degraded 0.05 to 0.1), got {depth}"),
        ));
    }
    let rim = non_negative(
        "terrain.craters.rim_height_ratio",
        c.rim_height_ratio.unwrap_or(0.0),
    )?;
    let area = positive(
        "terrain.craters.area_radius_m",
        c.area_radius_m.unwrap_or(reach + max),
    )?;
    Ok(CraterPopulation {
        density_coefficient: a,
        exponent: b,
        min_diameter_m: min,
        max_diameter_m: max,
        depth_ratio: depth,
        rim_height_ratio: rim,
        area_radius_m: area,
    })
}

/// Explicit features given `under_leg = i` move under that leg's footpad
/// as the lander touches down (its touchdown attitude, the plane's
/// coordinates).
pub(super) fn place_under_legs(raw: &RawConfig, model: &mut Model) -> ConfigResult<()> {
    let t = &raw.terrain;
    if t.features.iter().all(|f| f.under_leg.is_none()) {
        return Ok(());
    }
    let rot = crate::model::initial_attitude(&model.touchdown, &model.terrain.normal());
    let (n, t1) = (model.terrain.normal(), model.terrain.downhill());
    let t2 = n.cross(&t1);
    let (mut rock, mut crater) = (0, 0);
    for f in &t.features {
        let slot = match f.kind {
            FeatureKind::Rock => {
                rock += 1;
                &mut model.terrain.rocks[rock - 1].xy_m
            }
            FeatureKind::Crater => {
                crater += 1;
                &mut model.terrain.craters[crater - 1].xy_m
            }
        };
        if let Some(leg) = f.under_leg {
            let p = rot * model.lander.legs[leg as usize].pad_m;
            *slot = Vector2::new(t1.dot(&p), t2.dot(&p));
        }
    }
    Ok(())
}
