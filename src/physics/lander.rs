//! The lander's parameters as the laws see them: center body, footpads,
//! legs in body axes with their strut laws (validated into the model by
//! the config layer).

use nalgebra::{Matrix3, Vector3};

use super::flexible::{Flexible, OutputPoint};
use super::strut::StrutLaw;

/// Lander parameters.
#[derive(Debug, Clone)]
pub struct Lander {
    /// Center-body mass (pads excluded), kg.
    pub body_mass_kg: f64,
    /// Center-body c.g. from the reference point, body axes, m.
    pub body_cg_m: Vector3<f64>,
    /// Center-body inertia about its c.g., body axes, kg·m².
    pub body_inertia: Matrix3<f64>,
    /// Clearance points, body axes, m.
    pub clearance_points_m: Vec<Vector3<f64>>,
    /// Footpad mass, kg.
    pub pad_mass_kg: f64,
    /// Footpad diameter, m.
    pub pad_diameter_m: f64,
    /// Off-surface footpad treatment.
    pub pad_dynamics: PadDynamics,
    /// Crushable honeycomb on each footpad's base, in series with the soil.
    pub pad_crush: Option<StrutLaw>,
    /// How far a pad's joint lets it turn from its neutral axis, rad
    /// ([`crate::physics::gear::pad_tilt`]); `None`: a free joint, the pad
    /// lies on the ground.
    pub pad_tilt_limit_rad: Option<f64>,
    /// Named output points.
    pub output_points: Vec<OutputPoint>,
    /// Free-free modes of the center body, when enabled.
    pub flexible: Option<Flexible>,
    /// Legs in ascending azimuth.
    pub legs: Vec<Leg>,
    /// Energy to tip the lander over its nearest edge from rest on level
    /// ground (gear unstroked), `m g Δh`, J: the scale of the tip-over
    /// margin.
    pub tip_reference_energy_j: f64,
    /// Least body clearance at rest on level ground (gear unstroked), m;
    /// `None` without clearance points: the scale of the body-contact
    /// margin.
    pub rest_clearance_m: Option<f64>,
}

/// Off-surface footpad treatment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PadDynamics {
    /// Part of the center body while off the surface (paper's default).
    Attached,
    /// Always integrated under strut and gravity loads (paper's alternate).
    Free,
}

/// Gear kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Junction {
    /// Inverted tripod: the drag struts meet the main strut at the footpad.
    Pad,
    /// Cantilever: the drag struts meet the main strut this far (m) from its
    /// upper attach point; the main strut is rigid in bending.
    OnMainStrut(f64),
}

/// The struts of a leg in their order (`Leg::struts`): the main strut and
/// the two secondary (drag) struts, as the columns and tables name them.
pub const STRUT_NAMES: [&str; 3] = ["main", "drag_a", "drag_b"];

/// One leg in body axes.
#[derive(Debug, Clone)]
pub struct Leg {
    /// Azimuth, rad.
    pub azimuth_rad: f64,
    /// Main strut upper attach point, m.
    pub main_upper_m: Vector3<f64>,
    /// Drag strut upper attach points, m.
    pub drag_upper_m: [Vector3<f64>; 2],
    /// Unstroked footpad position, m.
    pub pad_m: Vector3<f64>,
    /// Where the drag struts meet the main strut.
    pub junction: Junction,
    /// Main strut, drag strut (+y side), drag strut (−y side).
    pub struts: [StrutLaw; 3],
    /// Unstroked strut lengths (main, drag, drag), m.
    pub lengths_m: [f64; 3],
}
