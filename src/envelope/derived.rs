//! Derived inputs of the sensitivities: what the geometry makes of the
//! dispersed angles. An azimuth enters a linear regression only as its
//! cosine and sine, and a tip-over depends on where the downhill direction
//! and the velocity point relative to the legs and to each other:
//!
//! * `cos(<key>)`, `sin(<key>)` for every dispersed azimuth or yaw key;
//! * `downhill_from_nearest_leg_deg`: the angle between the downhill
//!   direction and the nearest leg, `min_i |wrap(ψ_d − (α_i + ψ))|`, in
//!   `[0, 180/n]` (0: a leg points downhill; `180/n`: downhill lies between
//!   two legs), with `α_i` the leg azimuths and `ψ` the yaw;
//! * `velocity_from_downhill_deg`: `|wrap(ψ_v − ψ_d)|` in `[0, 180]` (0:
//!   moving downhill, 180: uphill).
//!
//! All azimuths are in the world frame (x = 0 deg), as the config's.

use crate::config::RawConfig;

const DOWNHILL: &str = "terrain.downhill_azimuth_deg";
const VELOCITY: &str = "touchdown.velocity_azimuth_deg";
const YAW: &str = "touchdown.yaw_deg";

/// How a derived input is computed from a row.
#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Cos(String),
    Sin(String),
    DownhillFromNearestLeg,
    VelocityFromDownhill,
}

/// One derived input.
#[derive(Debug, Clone, PartialEq)]
pub struct Derived {
    /// Its name in `sensitivity.parquet`'s `input` column.
    pub name: String,
    kind: Kind,
}

/// The geometry the derived inputs need from the config.
#[derive(Debug, Clone)]
pub struct Geometry {
    legs_deg: Vec<f64>,
    downhill_deg: f64,
    velocity_deg: f64,
    yaw_deg: f64,
    inputs: Vec<Derived>,
}

/// Angle wrapped into `(−180, 180]`, deg.
fn wrap(a: f64) -> f64 {
    let w = (a + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 {
        180.0
    } else {
        w
    }
}

impl Geometry {
    /// The derived inputs of a campaign of `raw` dispersing `dispersed`.
    pub fn of(raw: &RawConfig, dispersed: &[String]) -> Geometry {
        let has = |k: &str| dispersed.iter().any(|d| d == k);
        let mut inputs = Vec::new();
        for k in dispersed
            .iter()
            .filter(|k| k.ends_with("azimuth_deg") || k.ends_with("yaw_deg"))
        {
            inputs.push(Derived {
                name: format!("cos({k})"),
                kind: Kind::Cos(k.clone()),
            });
            inputs.push(Derived {
                name: format!("sin({k})"),
                kind: Kind::Sin(k.clone()),
            });
        }
        if has(DOWNHILL) || has(YAW) {
            inputs.push(Derived {
                name: "downhill_from_nearest_leg_deg".into(),
                kind: Kind::DownhillFromNearestLeg,
            });
        }
        if has(DOWNHILL) || has(VELOCITY) {
            inputs.push(Derived {
                name: "velocity_from_downhill_deg".into(),
                kind: Kind::VelocityFromDownhill,
            });
        }
        Geometry {
            legs_deg: raw.gear.azimuths_deg.clone(),
            downhill_deg: raw.terrain.downhill_azimuth_deg,
            velocity_deg: raw.touchdown.velocity_azimuth_deg,
            yaw_deg: raw.touchdown.yaw_deg,
            inputs,
        }
    }

    /// The derived inputs, in order.
    pub fn inputs(&self) -> &[Derived] {
        &self.inputs
    }

    /// Input `d` of a row whose dispersed values `value(key)` gives (NaN
    /// for a key not dispersed: the config's value is used).
    pub fn value(&self, d: &Derived, value: &dyn Fn(&str) -> f64) -> f64 {
        let or = |k: &str, base: f64| {
            let v = value(k);
            if v.is_nan() {
                base
            } else {
                v
            }
        };
        let downhill = or(DOWNHILL, self.downhill_deg);
        match &d.kind {
            Kind::Cos(k) => value(k).to_radians().cos(),
            Kind::Sin(k) => value(k).to_radians().sin(),
            Kind::DownhillFromNearestLeg => {
                let yaw = or(YAW, self.yaw_deg);
                self.legs_deg
                    .iter()
                    .map(|a| wrap(downhill - (a + yaw)).abs())
                    .fold(f64::INFINITY, f64::min)
            }
            Kind::VelocityFromDownhill => wrap(or(VELOCITY, self.velocity_deg) - downhill).abs(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Downhill along a leg is 0, between two of three legs 60; velocity
    /// downhill 0, uphill 180, across 90; wrapping across 0/360.
    #[test]
    fn relative_angles() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/mars.toml");
        let raw = crate::config::Document::load(std::path::Path::new(path))
            .unwrap()
            .raw()
            .unwrap();
        assert_eq!(raw.gear.azimuths_deg, vec![0.0, 120.0, 240.0]);
        let keys = vec![DOWNHILL.to_string(), VELOCITY.to_string()];
        let g = Geometry::of(&raw, &keys);
        let names: Vec<&str> = g.inputs().iter().map(|d| d.name.as_str()).collect();
        assert!(names.contains(&"downhill_from_nearest_leg_deg"));
        let at = |name: &str, downhill: f64, velocity: f64| {
            let d = g.inputs().iter().find(|d| d.name == name).unwrap();
            g.value(d, &|k| match k {
                DOWNHILL => downhill,
                VELOCITY => velocity,
                _ => f64::NAN,
            })
        };
        assert!((at("downhill_from_nearest_leg_deg", 120.0, 0.0)).abs() < 1e-12);
        assert!((at("downhill_from_nearest_leg_deg", 60.0, 0.0) - 60.0).abs() < 1e-12);
        assert!((at("downhill_from_nearest_leg_deg", 350.0, 0.0) - 10.0).abs() < 1e-12);
        assert!((at("velocity_from_downhill_deg", 30.0, 30.0)).abs() < 1e-12);
        assert!((at("velocity_from_downhill_deg", 350.0, 170.0) - 180.0).abs() < 1e-12);
        assert!((at("velocity_from_downhill_deg", 10.0, 280.0) - 90.0).abs() < 1e-12);
        assert!((at("cos(touchdown.velocity_azimuth_deg)", 0.0, 60.0) - 0.5).abs() < 1e-12);
    }
}
