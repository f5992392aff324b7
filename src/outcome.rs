//! What one landing ends as, and the metrics it reports.

use serde::Serialize;

/// The verdict of one landing: the first failure in time, else stable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Settled (or ran out of time) upright, no failure.
    Stable,
    /// The c.g. left the support polygon and the lander rotated past the
    /// pivot edge.
    TipOver,
    /// A strut went beyond its available stroke.
    StrokeExceedance,
    /// A clearance point reached the surface.
    BodyContact,
    /// A c.g. acceleration exceeded its limit.
    OverG,
    /// The state became non-finite or absurd.
    NumericalFailure,
}

impl Outcome {
    /// The column value.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Stable => "stable",
            Outcome::TipOver => "tip_over",
            Outcome::StrokeExceedance => "stroke_exceedance",
            Outcome::BodyContact => "body_contact",
            Outcome::OverG => "over_g",
            Outcome::NumericalFailure => "numerical_failure",
        }
    }

    /// The failure modes (every outcome but `Stable`).
    pub const FAILURES: [Outcome; 5] = [
        Outcome::TipOver,
        Outcome::StrokeExceedance,
        Outcome::BodyContact,
        Outcome::OverG,
        Outcome::NumericalFailure,
    ];
}

/// Extremes of one strut over the landing.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StrutStats {
    /// Largest compression stroke, m.
    pub max_compression_m: f64,
    /// Largest extension stroke, m (positive).
    pub max_extension_m: f64,
    /// Largest stroke as a fraction of the available stroke that way.
    pub max_stroke_fraction: f64,
    /// Largest load magnitude, N.
    pub max_load_n: f64,
    /// Energy absorbed by the strut (law and rate terms), J.
    pub energy_j: f64,
}

/// Extremes of one footpad over the landing.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct PadStats {
    /// Deepest penetration, m.
    pub max_penetration_m: f64,
    /// Distance slid on the surface, m.
    pub slide_m: f64,
}

/// Energy terms, J: where the touchdown energy went.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Energy {
    /// Kinetic energy (body, attached and free pads).
    pub kinetic_j: f64,
    /// Potential energy relative to touchdown.
    pub potential_j: f64,
    /// Elastic-plastic strut work (stored + crushed).
    pub strut_j: f64,
    /// Normal soil work.
    pub soil_j: f64,
    /// Tangential (friction) work.
    pub friction_j: f64,
    /// Footpad honeycomb work (stored + crushed).
    pub footpad_crush_j: f64,
    /// Elastic energy of the flexible body's modes (kinetic + strain).
    pub elastic_j: f64,
    /// Work dissipated by modal damping.
    pub modal_damping_j: f64,
    /// Strut rate terms, and pad re-attachment impacts.
    pub damping_j: f64,
    /// Work done by residual thrust (an input).
    pub thrust_j: f64,
}

impl Energy {
    /// Initial energy plus inputs minus everything accounted for.
    pub fn residual(&self, initial_kinetic_j: f64) -> f64 {
        initial_kinetic_j + self.thrust_j
            - (self.kinetic_j
                + self.potential_j
                + self.strut_j
                + self.soil_j
                + self.friction_j
                + self.footpad_crush_j
                + self.elastic_j
                + self.modal_damping_j
                + self.damping_j)
    }
}

/// Peak accelerations at one output point (filtered if set), g.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct PointPeaks {
    /// Magnitude.
    pub peak_accel_g: f64,
    /// Normal (body z).
    pub peak_normal_accel_g: f64,
    /// Lateral (body x-y).
    pub peak_lateral_accel_g: f64,
}

/// Everything one landing reports.
#[derive(Debug, Clone, Serialize)]
pub struct LandingResult {
    /// The verdict.
    pub outcome: Outcome,
    /// Per-mode flags (modes combine).
    pub tip_over: bool,
    /// Any strut beyond its available stroke.
    pub stroke_exceedance: bool,
    /// Body reached the surface.
    pub body_contact: bool,
    /// Acceleration over a limit.
    pub over_g: bool,
    /// Numerical failure.
    pub numerical_failure: bool,
    /// Stage that failed numerically, if any.
    pub failure_stage: Option<&'static str>,
    /// Time of the first failure, s (NaN: none).
    pub first_failure_time_s: f64,
    /// Whether the settle criterion was met.
    pub settled: bool,
    /// Time at which the lander came to rest, s (NaN: did not).
    pub settle_time_s: f64,
    /// Largest stroke fraction over all struts.
    pub max_stroke_fraction: f64,
    /// Least stability margin over the landing, m.
    pub min_stability_margin_m: f64,
    /// Least stability margin over the landing, deg.
    pub min_stability_margin_deg: f64,
    /// Peak c.g. acceleration magnitude (filtered if set), g.
    pub peak_cg_accel_g: f64,
    /// Peak normal (body z) c.g. acceleration, g.
    pub peak_normal_accel_g: f64,
    /// Peak longitudinal (body x) c.g. acceleration, g.
    pub peak_longitudinal_accel_g: f64,
    /// Peak transverse (body y) c.g. acceleration, g.
    pub peak_transverse_accel_g: f64,
    /// Peak lateral (body x-y) c.g. acceleration, g.
    pub peak_lateral_accel_g: f64,
    /// Peak accelerations at each output point (`body.output_points`
    /// order).
    pub output_points: Vec<PointPeaks>,
    /// Least clearance of the body's clearance points, m.
    pub min_body_clearance_m: f64,
    /// Final angle between body z and the vertical, deg.
    pub final_tilt_deg: f64,
    /// Largest energy balance residual as a fraction of the energy to absorb.
    pub energy_error_fraction: f64,
    /// Energy terms at the end.
    pub energy: Energy,
    /// Kinetic energy at touchdown, J.
    pub initial_kinetic_j: f64,
    /// Integration steps.
    pub steps: u64,
    /// Simulated time, s.
    pub simulated_time_s: f64,
    /// Per leg: main strut, drag strut (+y), drag strut (−y).
    pub struts: Vec<[StrutStats; 3]>,
    /// Per footpad.
    pub pads: Vec<PadStats>,
}
