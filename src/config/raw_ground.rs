//! `[soil]` and `[terrain]` as typed: the soil models' keys, the per-pad
//! soil overrides, the plane, explicit features and the site populations.

use serde::{Deserialize, Serialize};

/// `[soil]`: one table for every model; each model reads its own keys.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSoil {
    /// The soil model.
    pub model: SoilModel,
    /// Coulomb friction coefficient between pad and surface.
    pub friction_coefficient: f64,
    /// pressure_cutoff: cutoff pressure, Pa.
    #[serde(default)]
    pub cutoff_pressure_pa: Option<f64>,
    /// pressure_cutoff: depth of the cutoff, m.
    #[serde(default)]
    pub cutoff_depth_m: Option<f64>,
    /// Plastic soils: secant slope of a full unload below the crater, N/m
    /// (default 5 × the loading slope: the cutoff secant, or the secant at
    /// the seating depth); the hysteresis branches start at twice it.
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
    /// bearing_capacity: cohesion, Pa (default 0: cohesionless).
    #[serde(default)]
    pub cohesion_pa: f64,
    /// bearing_capacity: dynamic coefficient C_d of `½ C_d ρ v²` (default
    /// [`DEFAULT_DRAG_COEFFICIENT`]).
    #[serde(default = "d_drag")]
    pub drag_coefficient: f64,
    /// bearing_capacity: settlement at which the bearing capacity is
    /// mobilised, as a fraction of the pad diameter, s_f/B (default from
    /// the relative density, `0.25 − 0.20 D_r`, after Vesić's plate tests:
    /// 5 % dense to 25 % loose).
    #[serde(default)]
    pub failure_settlement_ratio: Option<f64>,
    /// bearing_capacity: strain-rate coefficient K of `1 + K log₁₀(r/r₀)`
    /// on the bearing capacity while penetrating faster than 20 mm/s
    /// (default [`DEFAULT_RATE_COEFFICIENT`]).
    #[serde(default = "d_rate_coefficient")]
    pub rate_coefficient: f64,
    /// Per-pad soil: `pads = [i, ...]` plus any `[soil]` key (not
    /// `overrides`), merged over this table for those pads, in order.
    #[serde(default)]
    pub overrides: Vec<RawSoilOverride>,
    /// Retired (the bearing capacity is mobilised over the failure
    /// settlement): refused with the fix.
    #[serde(default)]
    pub seating_depth_m: Option<f64>,
    /// Retired (rigid ground is an exact constraint): refused with the fix.
    #[serde(default)]
    pub stiffness_n_per_m: Option<f64>,
    /// Retired (rigid ground is an exact constraint): refused with the fix.
    #[serde(default)]
    pub damping_n_s_per_m: Option<f64>,
    /// Retired (friction sticks exactly, no stick spring): refused with the fix.
    #[serde(default)]
    pub tangential_stiffness_n_per_m: Option<f64>,
    /// Retired (friction sticks exactly, no stick spring): refused with the fix.
    #[serde(default)]
    pub tangential_damping_n_s_per_m: Option<f64>,
}

/// Default `soil.drag_coefficient`: 2, the drag coefficient of a flat
/// plate moving normal to itself (an assumption of this tool for the
/// dynamic bearing term).
pub const DEFAULT_DRAG_COEFFICIENT: f64 = 2.0;
fn d_drag() -> f64 {
    DEFAULT_DRAG_COEFFICIENT
}

/// Default `soil.rate_coefficient`: 0.1, the low end of the strain-rate
/// coefficients reported for sands in dynamic penetration (an assumption
/// of this tool: dry granular soil, whose rate effect is small; clays reach
/// 1 and more).
pub const DEFAULT_RATE_COEFFICIENT: f64 = 0.1;
fn d_rate_coefficient() -> f64 {
    DEFAULT_RATE_COEFFICIENT
}

/// `[[soil.overrides]]`: the pads it applies to (0-based, the legs'
/// order) and the `[soil]` keys that differ under them, e.g. one pad in
/// loose drift.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSoilOverride {
    /// Pad indices (0-based, ascending leg azimuth).
    pub pads: Vec<u64>,
    /// See [`RawSoil::model`].
    #[serde(default)]
    pub model: Option<SoilModel>,
    /// See [`RawSoil::friction_coefficient`].
    #[serde(default)]
    pub friction_coefficient: Option<f64>,
    /// See [`RawSoil::cutoff_pressure_pa`].
    #[serde(default)]
    pub cutoff_pressure_pa: Option<f64>,
    /// See [`RawSoil::cutoff_depth_m`].
    #[serde(default)]
    pub cutoff_depth_m: Option<f64>,
    /// See [`RawSoil::unloading_stiffness_n_per_m`].
    #[serde(default)]
    pub unloading_stiffness_n_per_m: Option<f64>,
    /// See [`RawSoil::friction_angle_deg`].
    #[serde(default)]
    pub friction_angle_deg: Option<f64>,
    /// See [`RawSoil::relative_density`].
    #[serde(default)]
    pub relative_density: Option<f64>,
    /// See [`RawSoil::density_kg_m3`].
    #[serde(default)]
    pub density_kg_m3: Option<f64>,
    /// See [`RawSoil::cohesion_pa`].
    #[serde(default)]
    pub cohesion_pa: Option<f64>,
    /// See [`RawSoil::drag_coefficient`].
    #[serde(default)]
    pub drag_coefficient: Option<f64>,
    /// See [`RawSoil::failure_settlement_ratio`].
    #[serde(default)]
    pub failure_settlement_ratio: Option<f64>,
    /// See [`RawSoil::rate_coefficient`].
    #[serde(default)]
    pub rate_coefficient: Option<f64>,
}

impl RawSoilOverride {
    /// `base` (without its overrides) with the keys this override sets.
    pub fn apply(&self, base: &RawSoil) -> RawSoil {
        let mut s = RawSoil {
            overrides: Vec::new(),
            ..base.clone()
        };
        macro_rules! take {
            ($($f:ident),*) => {$(if let Some(v) = self.$f { s.$f = v; })*};
        }
        macro_rules! take_optional {
            ($($f:ident),*) => {$(if self.$f.is_some() { s.$f = self.$f; })*};
        }
        take!(
            model,
            friction_coefficient,
            cohesion_pa,
            drag_coefficient,
            rate_coefficient
        );
        take_optional!(
            cutoff_pressure_pa,
            cutoff_depth_m,
            unloading_stiffness_n_per_m,
            friction_angle_deg,
            relative_density,
            density_kg_m3,
            failure_settlement_ratio
        );
        s
    }
}

/// `soil.model`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SoilModel {
    /// Pressure rising linearly to a cutoff, plastic.
    #[default]
    PressureCutoff,
    /// Static bearing capacity plus a dynamic term, plastic.
    BearingCapacity,
    /// A hard surface: exact unilateral contact (a test surface).
    Rigid,
}

impl SoilModel {
    /// The config value.
    pub fn name(self) -> &'static str {
        match self {
            SoilModel::PressureCutoff => "pressure_cutoff",
            SoilModel::BearingCapacity => "bearing_capacity",
            SoilModel::Rigid => "rigid",
        }
    }
}

/// `[terrain]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawTerrain {
    /// Slope angle, deg.
    #[serde(default)]
    pub slope_deg: f64,
    /// Downhill direction in the reference frame, deg from +x towards +y.
    #[serde(default)]
    pub downhill_azimuth_deg: f64,
    /// Coulomb friction between a footpad and rock (default
    /// [`DEFAULT_ROCK_FRICTION`]).
    #[serde(default = "d_rock_friction")]
    pub rock_friction_coefficient: f64,
    /// The site's rock population, sampled for each landing.
    #[serde(default)]
    pub rocks: Option<RawRocks>,
    /// The site's crater population, sampled for each landing.
    #[serde(default)]
    pub craters: Option<RawCraters>,
    /// Explicit features, e.g. a rock under one leg.
    #[serde(default)]
    pub features: Vec<RawFeature>,
}

/// `[terrain.craters]`: a site's crater population, `N(D) = a D^−b`
/// craters of diameter D or larger per m².
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawCraters {
    /// Coefficient a: craters of 1 m or larger per m² (lunar equilibrium
    /// 10^−1.1 = 0.0794).
    pub density_coefficient: f64,
    /// Exponent b (default 2, the equilibrium population).
    #[serde(default)]
    pub exponent: Option<f64>,
    /// Smallest diameter sampled, m.
    pub min_diameter_m: f64,
    /// Largest diameter sampled, m.
    pub max_diameter_m: f64,
    /// Depth (rim crest to floor) over diameter.
    pub depth_ratio: f64,
    /// Rim-crest height over diameter (default 0).
    #[serde(default)]
    pub rim_height_ratio: Option<f64>,
    /// Radius of the sampled area about the touchdown point, m (default:
    /// the footpad circle's radius plus the largest crater's diameter).
    #[serde(default)]
    pub area_radius_m: Option<f64>,
}

impl Default for RawTerrain {
    fn default() -> Self {
        RawTerrain {
            slope_deg: 0.0,
            downhill_azimuth_deg: 0.0,
            rock_friction_coefficient: DEFAULT_ROCK_FRICTION,
            rocks: None,
            craters: None,
            features: Vec::new(),
        }
    }
}

/// Default `terrain.rock_friction_coefficient`: 0.5 (an assumption of
/// this tool: dry metal on rock, 0.4 to 0.7).
pub const DEFAULT_ROCK_FRICTION: f64 = 0.5;
fn d_rock_friction() -> f64 {
    DEFAULT_ROCK_FRICTION
}

/// `[terrain.rocks]`: a site's rock population (Golombek and Rapp 1997).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawRocks {
    /// Total rock abundance k: the fractional area all rocks cover.
    pub abundance: f64,
    /// Smallest diameter sampled, m (default 0.1).
    #[serde(default)]
    pub min_diameter_m: Option<f64>,
    /// Largest diameter sampled, m (default 2.0).
    #[serde(default)]
    pub max_diameter_m: Option<f64>,
    /// Rock height over diameter (default 0.5).
    #[serde(default)]
    pub height_ratio: Option<f64>,
    /// Radius of the sampled area about the touchdown point, m (default:
    /// the footpad circle's radius plus 2 m).
    #[serde(default)]
    pub area_radius_m: Option<f64>,
}

/// `[[terrain.features]]`: one explicit feature.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawFeature {
    /// `rock` or `crater`.
    pub kind: FeatureKind,
    /// Centre in plane coordinates (downhill, across) from the touchdown
    /// point below the lander's reference point, m; or `under_leg`.
    #[serde(default)]
    pub position_m: Option<[f64; 2]>,
    /// Centred under this leg's footpad at touchdown (0-based), instead of
    /// `position_m`.
    #[serde(default)]
    pub under_leg: Option<u64>,
    /// A rock's base diameter, a crater's rim-crest diameter, m.
    pub diameter_m: f64,
    /// rock: height above the plane, m.
    #[serde(default)]
    pub height_m: Option<f64>,
    /// crater: depth of its floor below the rim crest, m.
    #[serde(default)]
    pub depth_m: Option<f64>,
    /// crater: height of its rim crest above the plane, m (default 0).
    #[serde(default)]
    pub rim_height_m: Option<f64>,
}

/// `terrain.features.kind`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureKind {
    /// A rigid spherical cap.
    #[default]
    Rock,
    /// A bowl in the soil with a raised rim.
    Crater,
}
