//! What one landing ends as, and the metrics it reports.
//!
//! The failure modes are listed once, in [`Outcome::FAILURES`], with their
//! metadata ([`Outcome::name`], [`Outcome::margin_column`],
//! [`Outcome::terminal`]); the landing monitor, the `runs.parquet` columns,
//! the envelope and boundary criteria, the summary and the tests iterate that
//! list. Per-mode values live in a [`PerMode`], indexed by the mode itself.
//!
//! **Priority rule** (the verdict of a landing with several flags):
//! `numerical_failure` first, whenever it is flagged: a blow-up is never
//! reported as a physical mode, and nothing after it can be trusted; else
//! the physical failure that happened first in time, ties broken by the
//! order of [`Outcome::FAILURES`]; `unsettled` (flagged at `max_time_s`) is
//! therefore last; `stable` only when no mode is flagged and the lander
//! settled.
//!
//! **Margins** (`margin_<mode>`, dimensionless, positive safe, negative
//! failed, `margin < 0` exactly when the mode's flag is set): see
//! [`Margins`]. They are computed from the physical quantities, independently
//! of the flags; a landing that ends on a terminal failure of another mode
//! reports the margins reached until then.

use std::ops::{Index, IndexMut};

use serde::Serialize;

/// The verdict of one landing: the first failure by the priority rule, else
/// stable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Settled before `max_time_s` on the surface, at rest, every limit
    /// respected.
    Stable,
    /// The c.g. passed a pivot edge and the lander went over it.
    TipOver,
    /// A strut went beyond its available stroke.
    StrokeExceedance,
    /// A clearance point reached the surface.
    BodyContact,
    /// An acceleration exceeded its limit.
    OverG,
    /// The lander travelled more than `limits.max_slide_m` along the
    /// surface after first contact (on every footpad that touched).
    Sliding,
    /// Not settled at `max_time_s` (a slow slide under the limit, rocking,
    /// hopping): the landing needs a longer `max_time_s`.
    Unsettled,
    /// Non-finite state or an energy residual past its limit: the landing
    /// needs a smaller step; never a physical verdict.
    NumericalFailure,
}

/// Number of failure modes.
pub const MODE_COUNT: usize = 7;

impl Outcome {
    /// The failure modes in tie-break order (every outcome but `Stable`).
    pub const FAILURES: [Outcome; MODE_COUNT] = [
        Outcome::TipOver,
        Outcome::StrokeExceedance,
        Outcome::BodyContact,
        Outcome::OverG,
        Outcome::Sliding,
        Outcome::Unsettled,
        Outcome::NumericalFailure,
    ];

    /// The `outcome` column value, the mode's flag column and its criterion
    /// name.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Stable => "stable",
            Outcome::TipOver => "tip_over",
            Outcome::StrokeExceedance => "stroke_exceedance",
            Outcome::BodyContact => "body_contact",
            Outcome::OverG => "over_g",
            Outcome::Sliding => "sliding",
            Outcome::Unsettled => "unsettled",
            Outcome::NumericalFailure => "numerical_failure",
        }
    }

    /// The margin column of a physical mode (`unsettled` and
    /// `numerical_failure` have none: they say the landing needs a longer
    /// `max_time_s` or a smaller step).
    pub fn margin_column(self) -> Option<&'static str> {
        match self {
            Outcome::TipOver => Some("margin_tip_over"),
            Outcome::StrokeExceedance => Some("margin_stroke_exceedance"),
            Outcome::BodyContact => Some("margin_body_contact"),
            Outcome::OverG => Some("margin_over_g"),
            Outcome::Sliding => Some("margin_sliding"),
            _ => None,
        }
    }

    /// Whether the landing stops when this mode is flagged (`body_contact`
    /// first follows the structure to its deepest point, see the monitor).
    pub fn terminal(self) -> bool {
        matches!(
            self,
            Outcome::TipOver | Outcome::BodyContact | Outcome::NumericalFailure
        )
    }

    /// The outcome of a column value or criterion name.
    pub fn from_name(name: &str) -> Option<Outcome> {
        std::iter::once(Outcome::Stable)
            .chain(Outcome::FAILURES)
            .find(|o| o.name() == name)
    }

    /// The failure modes that have a margin.
    pub fn with_margins() -> impl Iterator<Item = Outcome> {
        Outcome::FAILURES
            .into_iter()
            .filter(|m| m.margin_column().is_some())
    }

    fn index(self) -> usize {
        Outcome::FAILURES
            .iter()
            .position(|m| *m == self)
            .expect("`Stable` has no per-mode slot")
    }
}

/// One value per failure mode, indexed by the mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerMode<T>(pub [T; MODE_COUNT]);

impl<T: Copy> PerMode<T> {
    /// Every mode set to `v`.
    pub fn splat(v: T) -> Self {
        PerMode([v; MODE_COUNT])
    }
}

impl<T: Default> Default for PerMode<T> {
    fn default() -> Self {
        PerMode(std::array::from_fn(|_| T::default()))
    }
}

impl<T> PerMode<T> {
    /// `(mode, value)` in [`Outcome::FAILURES`] order.
    pub fn iter(&self) -> impl Iterator<Item = (Outcome, &T)> {
        Outcome::FAILURES.into_iter().zip(self.0.iter())
    }
}

impl<T> Index<Outcome> for PerMode<T> {
    type Output = T;
    fn index(&self, m: Outcome) -> &T {
        &self.0[m.index()]
    }
}

impl<T> IndexMut<Outcome> for PerMode<T> {
    fn index_mut(&mut self, m: Outcome) -> &mut T {
        &mut self.0[m.index()]
    }
}

/// The signed limit-state margins of one landing (dimensionless; `None`
/// where the mode cannot occur or the landing failed numerically).
///
/// * tip-over: the energy margin about the current pivot edge over the
///   lander's tip reference energy `E_ref` (the energy to tip it over its
///   nearest edge at rest on level ground, `m g Δh`). Safe landings: the
///   least potential energy the c.g. still needed to reach a tipping point
///   over the landing (at a rotation's turning point this is exactly the
///   potential still needed minus the rotational energy about the edge).
///   Tip-overs: minus the rotational kinetic energy about the edge when
///   the c.g. crossed it, which is again that difference (the potential
///   needed is zero there). For rigid pivoting both equal the conserved
///   `(m g Δh − ½ I_e ω²)/E_ref` of the pivot, and the margin is continuous
///   through the boundary.
/// * stroke: `1 − max stroke / available` over all struts (either way).
/// * body contact: least clearance over the clearance at rest on level
///   ground (after a contact the structure is followed to its deepest
///   point, so the margin keeps growing past the boundary).
/// * over-g: `1 − peak / limit`, worst configured limit.
/// * sliding: `1 − net slide / limits.max_slide_m`, the net slide being
///   the least over the footpads that touched of their travel from first
///   to latest contact, largest over the landing.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Margins(pub PerMode<Option<f64>>);

impl Margins {
    /// The least of the mode margins (`None` when there is none).
    pub fn any(&self) -> Option<f64> {
        self.0
             .0
            .iter()
            .flatten()
            .copied()
            .fold(None, |m, v| Some(m.map_or(v, |m: f64| m.min(v))))
    }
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
    /// Largest tilt from the ground normal beyond the joint's limit while
    /// the soil bore on the pad, deg (`footpad.tilt_limit_deg`; 0 on a
    /// free joint).
    pub max_tilt_deg: f64,
    /// Net in-plane displacement of the pad from its first contact to its
    /// last, m.
    pub net_slide_m: f64,
    /// Path length of the pad's friction anchor over the landing, m (every
    /// slip, micro-slip included).
    pub slide_path_m: f64,
    /// Times the pad went into or out of ground contact (soil normal force
    /// above zero): 1 for a clean touchdown, 2 more for every bounce.
    pub contact_changes: u64,
    /// Flights: times the pad left the ground and rose more than
    /// [`crate::landing::monitor::FLIGHT_HEIGHT_M`] (1 mm) before it came
    /// back.
    pub flights: u64,
    /// Chatter: the contact changes that are neither its touchdown nor a
    /// flight's lift-off and landing (nor a last lift-off above 1 mm).
    pub chatter: u64,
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

/// What counts as a failure: any outcome but `stable`, or one mode's flag
/// (an envelope's, a boundary's, a subset simulation's mode).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Criterion {
    /// Any outcome but `stable`.
    AnyFailure,
    /// One mode's flag.
    Mode(Outcome),
}

impl Criterion {
    /// The criterion of a column value (`any_failure` or a mode name).
    pub fn from_name(name: &str) -> Option<Criterion> {
        match name {
            "any_failure" => Some(Criterion::AnyFailure),
            m => Outcome::FAILURES
                .into_iter()
                .find(|x| x.name() == m)
                .map(Criterion::Mode),
        }
    }

    /// The column value.
    pub fn name(&self) -> &'static str {
        match self {
            Criterion::AnyFailure => "any_failure",
            Criterion::Mode(m) => m.name(),
        }
    }

    /// Whether a landing fails this criterion, or `None` when it cannot
    /// say: a `numerical_failure` fails `any_failure` (it is not safe) but
    /// is neither side of one mode's criterion (its flags are of a landing
    /// that did not end).
    pub fn verdict(&self, r: &LandingResult) -> Option<bool> {
        self.verdict_given(self.fails(r), r.outcome == Outcome::NumericalFailure)
    }

    /// The verdict of a landing that `fails` this criterion and did or did
    /// not fail `numerically` (see [`Criterion::verdict`]).
    pub fn verdict_given(&self, fails: bool, numerically: bool) -> Option<bool> {
        match self {
            Criterion::Mode(m) if *m != Outcome::NumericalFailure && numerically => None,
            _ => Some(fails),
        }
    }

    /// Whether a landing fails this criterion.
    pub fn fails(&self, r: &LandingResult) -> bool {
        match self {
            Criterion::AnyFailure => r.outcome != Outcome::Stable,
            Criterion::Mode(m) => r.flags[*m],
        }
    }
}

impl PartialEq<&str> for Criterion {
    fn eq(&self, name: &&str) -> bool {
        self.name() == *name
    }
}

impl std::fmt::Display for Criterion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The `failure_stage` values of a `numerical_failure`, each with what
/// the engineer can do about it. Only the stages where the step is too
/// coarse for the model are cured by a smaller `simulation.dt_s`; a contact
/// or friction solve that did not converge can fail at smaller steps too
/// (the staggered solve of pad contact and strut friction), and is
/// looked at in its replay (`envelope simulate --from DIR --sample ID`,
/// which prints the stage, the time and this advice) rather than retried.
pub const FAILURE_STAGES: [(&str, &str); 10] = [
    (
        "energy_balance",
        "the energy balance broke (the step is too coarse for the stiffest element): \
         lower simulation.dt_s",
    ),
    (
        "strut_loads",
        "a strut load became non-finite: lower simulation.dt_s",
    ),
    (
        "soil_loads",
        "a soil load became non-finite: lower simulation.dt_s",
    ),
    (
        "footpad",
        "a footpad's contact solve did not converge; a smaller simulation.dt_s may not \
         help: see the pads up to the failure in the replay's timeseries.parquet",
    ),
    (
        "strut_friction",
        "the strut friction solve did not converge; a smaller simulation.dt_s may not \
         help: see the struts up to the failure in the replay's timeseries.parquet",
    ),
    (
        "contact_set",
        "the pads' contact set did not settle (a pad left passing into rigid ground); a \
         smaller simulation.dt_s may not help: see the pads up to the failure in the \
         replay's timeseries.parquet",
    ),
    (
        "contact_solve",
        "the joint solve of pad contact and strut friction did not converge; a smaller \
         simulation.dt_s may not help: see the pads and struts up to the failure in the \
         replay's timeseries.parquet",
    ),
    (
        "integrate",
        "the state became non-finite or absurd: lower simulation.dt_s",
    ),
    (
        "model",
        "the sampled values do not make a valid model: the replay's error names the key; \
         narrow that key's [dispersions] range",
    ),
    (
        "panic",
        "a bug in envelope: report it with the replay command",
    ),
];

/// The stage a `numerical_failure` failed in: one variant per row of
/// [`FAILURE_STAGES`], in its order (its string only at the Parquet and
/// JSON boundary, [`FailureStage::name`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FailureStage {
    /// The energy balance's residual past its limit.
    EnergyBalance,
    /// A non-finite strut load.
    StrutLoads,
    /// A non-finite soil load.
    SoilLoads,
    /// A footpad's contact solve that did not converge.
    Footpad,
    /// The strut friction solve that did not converge.
    StrutFriction,
    /// The pads' contact set that did not settle.
    ContactSet,
    /// The joint solve of pad contact and strut friction that did not
    /// converge.
    ContactSolve,
    /// A non-finite or absurd state.
    Integrate,
    /// Sampled values that make no valid model.
    Model,
    /// A panic in the landing (a bug).
    Panic,
}

impl FailureStage {
    /// Every stage, in [`FAILURE_STAGES`]' order.
    pub const ALL: [FailureStage; 10] = [
        FailureStage::EnergyBalance,
        FailureStage::StrutLoads,
        FailureStage::SoilLoads,
        FailureStage::Footpad,
        FailureStage::StrutFriction,
        FailureStage::ContactSet,
        FailureStage::ContactSolve,
        FailureStage::Integrate,
        FailureStage::Model,
        FailureStage::Panic,
    ];

    /// The `failure_stage` column value.
    pub fn name(self) -> &'static str {
        FAILURE_STAGES[self as usize].0
    }

    /// What to do about it.
    pub fn advice(self) -> &'static str {
        FAILURE_STAGES[self as usize].1
    }

    /// The stage a `failure_stage` column value names.
    pub fn from_name(name: &str) -> Option<FailureStage> {
        FailureStage::ALL.into_iter().find(|s| s.name() == name)
    }
}

impl std::fmt::Display for FailureStage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for FailureStage {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// What to do about a `numerical_failure` in the stage a `failure_stage`
/// column value names (one this version does not know: its replay).
pub fn failure_stage_advice(stage: &str) -> &'static str {
    FailureStage::from_name(stage).map_or(
        "see the replay's timeseries.parquet up to the failure",
        FailureStage::advice,
    )
}

/// Everything one landing reports.
#[derive(Debug, Clone, Serialize)]
pub struct LandingResult {
    /// The verdict (the priority rule of this module).
    pub outcome: Outcome,
    /// Per-mode flags (modes combine).
    #[serde(skip)]
    pub flags: PerMode<bool>,
    /// Per-mode margins.
    #[serde(skip)]
    pub margins: Margins,
    /// Stage that failed numerically, if any (one of [`FAILURE_STAGES`]).
    pub failure_stage: Option<FailureStage>,
    /// Time of the first failure, s (NaN: none).
    pub first_failure_time_s: f64,
    /// Time the c.g. crossed the pivot edge it tipped over, s (NaN: no
    /// tip-over).
    pub tip_time_s: f64,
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
    /// The tip-over margin in joules (`margin_tip_over × E_ref`), J.
    pub tip_energy_margin_j: f64,
    /// The tip reference energy `E_ref` of the lander, J.
    pub tip_reference_energy_j: f64,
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
    /// Rocks a footpad bore on.
    pub rocks_met: usize,
    /// Craters a footpad bore on the soil of (within the rim).
    pub craters_met: usize,
    /// The tallest rock a footpad bore on, m (0 with none).
    pub tallest_rock_under_pad_m: f64,
    /// The tallest rock under the body (within its clearance points'
    /// circle) during the landing, m (0 with none).
    pub tallest_rock_under_body_m: f64,
    /// The footpad that touched the ground first (legs' order).
    pub first_contact_pad: Option<usize>,
    /// The lander's net slide along the surface, m: the least net slide
    /// over the footpads that have touched, largest over the landing.
    pub net_slide_m: f64,
    /// Final angle between body z and the vertical, deg.
    pub final_tilt_deg: f64,
    /// Largest energy balance residual as a fraction of the energy scale
    /// (touchdown energy plus the potential energy released, at least the
    /// tip reference energy).
    pub energy_error_fraction: f64,
    /// Energy terms at the end.
    pub energy: Energy,
    /// Kinetic energy at touchdown, J.
    pub initial_kinetic_j: f64,
    /// Contact changes over all footpads ([`PadStats::contact_changes`]);
    /// chatter shows as a count far above the number of legs.
    pub contact_changes: u64,
    /// Chatter over all footpads ([`PadStats::chatter`]): 0 for landings
    /// whose pads only touch down and fly (above 1 mm).
    pub contact_chatter: u64,
    /// Integration steps.
    pub steps: u64,
    /// Simulated time, s.
    pub simulated_time_s: f64,
    /// Per leg: main strut, drag strut (+y), drag strut (−y).
    pub struts: Vec<[StrutStats; 3]>,
    /// Per footpad.
    pub pads: Vec<PadStats>,
    /// Stopped by the process's interrupt before its end: no verdict
    /// (never written; its landing is run again on `--resume`).
    #[serde(skip)]
    pub interrupted: bool,
}

impl LandingResult {
    /// Whether `mode` was flagged.
    pub fn failed(&self, mode: Outcome) -> bool {
        self.flags[mode]
    }

    /// `result.json`: every field, plus one key per mode flag and per
    /// margin (`tip_over`, `margin_tip_over`, ..., `margin_any`).
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).unwrap_or_default();
        if let serde_json::Value::Object(map) = &mut v {
            for (mode, flag) in self.flags.iter() {
                map.insert(mode.name().into(), (*flag).into());
                if let Some(col) = mode.margin_column() {
                    map.insert(col.into(), self.margins.0[mode].into());
                }
            }
            map.insert("margin_any".into(), self.margins.any().into());
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_round_trip_by_name_and_index() {
        for m in Outcome::FAILURES {
            assert_eq!(Outcome::from_name(m.name()), Some(m));
            let mut p = PerMode::splat(false);
            p[m] = true;
            assert_eq!(p.iter().filter(|(_, f)| **f).count(), 1);
            assert!(p[m]);
        }
        assert_eq!(Outcome::from_name("stable"), Some(Outcome::Stable));
        assert_eq!(Outcome::with_margins().count(), 5);
    }

    #[test]
    fn margin_any_is_the_least_present_margin() {
        let mut m = Margins::default();
        assert_eq!(m.any(), None);
        m.0[Outcome::TipOver] = Some(0.4);
        m.0[Outcome::Sliding] = Some(-0.2);
        assert_eq!(m.any(), Some(-0.2));
    }

    /// Each stage names its own row of the table.
    #[test]
    fn every_failure_stage_is_its_row_of_the_table() {
        for (k, stage) in FailureStage::ALL.iter().enumerate() {
            assert_eq!(stage.name(), FAILURE_STAGES[k].0);
            assert_eq!(failure_stage_advice(stage.name()), stage.advice());
            assert_eq!(FailureStage::from_name(stage.name()), Some(*stage));
        }
    }
}
