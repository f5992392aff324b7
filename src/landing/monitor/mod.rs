//! The monitor of one landing: state ⇒ extremes, energy balance, flags,
//! margins and the verdict.
//!
//! Each step `Monitor::observe` runs, in order:
//!
//! 1. **energy balance** — the residual of the balance over the energy
//!    scale; past `simulation.max_energy_error_fraction` the landing ends as
//!    `numerical_failure` (`energy_balance`) before any physical verdict is
//!    taken from this step;
//! 2. **struts and pads** — strokes, loads, penetrations, slides;
//!    `stroke_exceedance` beyond the available stroke;
//! 3. **tip-over** — margins and energies about the support polygon's
//!    edges ([`crate::physics::stability::pivot`]). A tip-over is decided
//!    physically: once the c.g. has crossed an edge the run goes on until
//!    it is back inside (no tip-over) or has rotated `tip_confirm_deg` past
//!    the edge, where the rotational energy can no longer bring it back; a
//!    run that ends (`max_time_s`) with the c.g. still outside is a
//!    tip-over too. The flag's time is the crossing, `tip_time_s`;
//! 4. **body clearance** — `body_contact` when a clearance point reaches
//!    the surface. The surface exerts no force on the body, so after a
//!    contact the run follows the structure (every other monitor frozen)
//!    until its clearance has risen [`FOLLOW_RISE_M`] above its least value
//!    or [`FOLLOW_MAX_S`] has passed: the margin then says how far below
//!    the surface the body would have gone;
//! 5. **accelerations** — filtered c.g. and output-point accelerations
//!    against the `[limits]`; `over_g`;
//! 6. **slide** — how far the lander has travelled along the surface: the
//!    least net slide (first to latest contact position) over the footpads
//!    that have touched, so that the c.g. swinging over a pivot edge or the
//!    legs scrubbing as they stroke is not a slide, while a lander moving
//!    on all its pads is; `sliding` beyond `limits.max_slide_m`;
//! 7. **settle** — every pad stuck (in-plane slip speed below
//!    `settle_speed_mps`, whatever its force ratio: a pad at rest on its
//!    friction cone is stuck) and the body at rest (speed, rate and the
//!    whole lander's kinetic energy) for `settle_hold_s`.
//!
//! At the end (`Monitor::finish`) a lander that did not settle and did
//! not end on a terminal failure is `unsettled`; the verdict follows the
//! priority rule of [`crate::landing::outcome`], and every margin is derived from the
//! physical extremes, independently of the flags (see
//! [`crate::landing::outcome::Margins`]).

use nalgebra::{Vector2, Vector3};

use super::stages::ground_at;
use super::state::{book_struts, mechanical_energy, omega_of, LandingState, Surface, Workspace};
use crate::landing::outcome::{
    Energy, FailureStage, LandingResult, Margins, Outcome, PadStats, PerMode, PointPeaks,
    StrutStats,
};
use crate::model::Model;
use crate::physics::clearance::{body_clearance, ClearanceScratch};
use crate::physics::filter::LowPass;
use crate::physics::flexible::MAX_POINTS;
use crate::physics::stability::{self, Inertial};

mod verdict;

/// Standard gravity used to express accelerations in g, m/s².
pub const G0: f64 = 9.80665;

/// Rise of the body's clearance above its least value that ends the
/// follow-through after a body contact, m: a millimetre, well above the
/// step-to-step motion of a body at rest and well below any rebound.
pub const FOLLOW_RISE_M: f64 = 1e-3;

/// Longest follow-through after a body contact, s: a lander that has
/// sunk onto its body settles within this at Mars or lunar gravity.
pub const FOLLOW_MAX_S: f64 = 0.5;

/// Smallest rotational energy of a tip-over's crossing, as a fraction of
/// the tip reference energy: keeps the margin of a lander that crossed
/// with no rotation about the edge (the polygon moved under it) strictly
/// negative.
const TINY_TIP_FRACTION: f64 = 1e-9;

/// Filtered acceleration and peaks at one output point.
#[derive(Debug, Clone)]
struct PointMonitor {
    filters: [LowPass; 3],
    accel_g: Vector3<f64>,
    peaks: PointPeaks,
}

/// One footpad's record over the landing.
#[derive(Debug, Clone, Copy, Default)]
struct PadTrack {
    stats: PadStats,
    first_xy: Option<Vector2<f64>>,
    in_contact: bool,
    /// Out of contact after a touchdown: the highest the pad has risen
    /// above the ground since (followed up to [`FLIGHT_HEIGHT_M`]), m.
    flight_m: Option<f64>,
}

/// Height a pad must rise above the ground for its time off it to count
/// as a flight (issue 40): 1 mm, far above the micrometres of a pad
/// vibrating on its struts and below any hop a lander makes.
pub const FLIGHT_HEIGHT_M: f64 = 1e-3;

impl PadTrack {
    /// Contact changes that are neither the touchdown nor a flight's
    /// lift-off and landing ([`PadStats::chatter`]).
    fn chatter(&self) -> u64 {
        let flying = self.flight_m.is_some_and(|h| h > FLIGHT_HEIGHT_M);
        let clean =
            u64::from(self.stats.contact_changes > 0) + 2 * self.stats.flights + u64::from(flying);
        self.stats.contact_changes.saturating_sub(clean)
    }
}

/// The tip-over watch: energy margin while inside, crossing while outside.
#[derive(Debug, Clone, Copy)]
struct TipWatch {
    /// Least potential energy still needed to tip, over the phases with
    /// the c.g. inside the support polygon, J.
    min_potential_j: f64,
    /// Time and tipping kinetic energy of the current crossing (the c.g.
    /// outside since then), J.
    outside_since: Option<(f64, f64)>,
}

/// Running extremes, energy and verdict of one landing.
#[derive(Debug, Clone)]
pub(crate) struct Monitor {
    pub energy: Energy,
    pub struts: Vec<[StrutStats; 3]>,
    pub failure_stage: Option<FailureStage>,
    initial_kinetic_j: f64,
    initial_potential_j: f64,
    energy_scale_j: f64,
    max_residual_j: f64,
    pads: Vec<PadTrack>,
    min_margin_m: f64,
    min_margin_rad: f64,
    margin_m: f64,
    margin_rad: f64,
    pivot: stability::Pivot,
    tip: TipWatch,
    min_clearance_m: f64,
    /// The step's least clearance: exact when `exact_clearance` or while a
    /// body contact is followed, else exact only below `min_clearance_m`
    /// ([`Monitor::clearance`]).
    clearance_m: f64,
    /// Whether each step's clearance is needed exactly (an observer reads
    /// it).
    pub exact_clearance: bool,
    /// Which rocks a pad bore on (one per rock of the terrain).
    rocks_met: Vec<bool>,
    /// Which craters a pad bore on the soil of (within its rim).
    craters_met: Vec<bool>,
    /// The tallest rock under the body (within its clearance points'
    /// circle) at any step, m.
    tallest_rock_under_body_m: f64,
    /// The body's underside and the craters near it, rebuilt each step.
    clearance_scratch: ClearanceScratch,
    /// The pad that touched the ground first.
    first_contact_pad: Option<usize>,
    peaks: [f64; 5],
    worst_g_ratio: f64,
    filters: [LowPass; 3],
    accel_g: Vector3<f64>,
    points: Vec<PointMonitor>,
    max_slide_m: f64,
    modal_input_j: f64,
    first: PerMode<f64>,
    quiet_since: Option<f64>,
    settle_time_s: f64,
    touched: bool,
    following_since: Option<f64>,
    thrust_prev: Option<(Vector3<f64>, Vector3<f64>)>,
}

/// What an observer (the time-history recorder) may read of the monitor.
#[derive(Debug, Clone, Copy)]
pub struct MonitorView {
    /// Filtered c.g. acceleration in body axes, g.
    pub accel_g: Vector3<f64>,
    /// Energy terms.
    pub energy: Energy,
    /// Initial kinetic energy, J.
    pub initial_kinetic_j: f64,
    /// Current margin, m.
    pub margin_m: f64,
    /// Current margin, rad.
    pub margin_rad: f64,
    /// Current least clearance, m.
    pub clearance_m: f64,
    /// Potential energy the c.g. still needs to tip over an edge now, J.
    pub potential_to_tip_j: f64,
    /// Rotational kinetic energy carrying it over the pivot edge now, J.
    pub tipping_kinetic_j: f64,
    /// Filtered acceleration at each output point in body axes, g.
    pub points_g: [Vector3<f64>; MAX_POINTS],
}

impl Monitor {
    pub fn new(model: &Model, s: &LandingState) -> Monitor {
        let rot = s.q.to_rotation_matrix().into_inner();
        let (ke, pe) = mechanical_energy(model, s, &omega_of(s, &rot));
        let n = model.lander.legs.len();
        let lp = || LowPass::new(model.sim.accel_filter_hz, model.sim.dt_s);
        Monitor {
            energy: Energy::default(),
            struts: vec![[StrutStats::default(); 3]; n],
            failure_stage: None,
            initial_kinetic_j: ke,
            initial_potential_j: pe,
            energy_scale_j: ke.max(model.lander.tip_reference_energy_j),
            max_residual_j: 0.0,
            pads: vec![PadTrack::default(); n],
            min_margin_m: f64::INFINITY,
            min_margin_rad: f64::INFINITY,
            margin_m: f64::INFINITY,
            margin_rad: f64::INFINITY,
            pivot: stability::Pivot {
                margin_m: f64::INFINITY,
                margin_rad: f64::INFINITY,
                potential_to_tip_j: f64::INFINITY,
                tipping_kinetic_j: 0.0,
            },
            tip: TipWatch {
                min_potential_j: f64::INFINITY,
                outside_since: None,
            },
            min_clearance_m: f64::INFINITY,
            clearance_m: f64::INFINITY,
            exact_clearance: false,
            rocks_met: vec![false; model.terrain.rocks.len()],
            craters_met: vec![false; model.terrain.craters.len()],
            tallest_rock_under_body_m: 0.0,
            clearance_scratch: ClearanceScratch::for_points(
                &model.lander.clearance_points_m,
                model.terrain.craters.len(),
            ),
            first_contact_pad: None,
            peaks: [0.0; 5],
            worst_g_ratio: 0.0,
            filters: [lp(), lp(), lp()],
            accel_g: Vector3::zeros(),
            points: model
                .lander
                .output_points
                .iter()
                .map(|_| PointMonitor {
                    filters: [lp(), lp(), lp()],
                    accel_g: Vector3::zeros(),
                    peaks: PointPeaks::default(),
                })
                .collect(),
            max_slide_m: 0.0,
            modal_input_j: 0.0,
            first: PerMode::splat(f64::NAN),
            quiet_since: None,
            settle_time_s: f64::NAN,
            touched: false,
            following_since: None,
            thrust_prev: None,
        }
    }

    fn flag(&mut self, mode: Outcome, t: f64) {
        if self.first[mode].is_nan() {
            self.first[mode] = t;
        }
    }

    fn failed(&self, mode: Outcome) -> bool {
        !self.first[mode].is_nan()
    }

    /// A load or state guard tripped at `t` in `stage`. During the
    /// follow-through after a body contact the verdict is already taken,
    /// so the follow-through just ends.
    pub fn numerical_failure(&mut self, stage: FailureStage, t: f64) {
        if self.following_since.is_none() {
            self.failure_stage = Some(stage);
            self.flag(Outcome::NumericalFailure, t);
        }
    }

    /// Book the work of this step's forces over the displacement since the
    /// previous evaluation (trapezoid rule).
    pub fn book_work(&mut self, ws: &mut Workspace, dt: f64) {
        if let Some((f, p)) = self.thrust_prev {
            self.energy.thrust_j += 0.5 * (f + ws.thrust_force).dot(&(ws.thrust_point - p));
        }
        self.thrust_prev = Some((ws.thrust_force, ws.thrust_point));
        for i in 0..ws.legs.len() {
            let l = &ws.legs[i];
            if !l.active {
                continue;
            }
            let hist = &mut ws.history[i];
            if hist.valid {
                let work = hist.strut_work(&l.kin.rate_mps, dt);
                book_struts(&work, &mut self.energy, Some(&mut self.struts[i]));
                // The ground's work over the last step, as the pad step
                // applied it; the footpad honeycomb's share of the normal
                // work (trapezoid on its stroke) is booked as crush.
                let dc = l.crush_stroke_m - hist.crush_stroke_m;
                let crush = 0.5 * (hist.normal_n + l.soil_normal_n) * dc;
                self.energy.footpad_crush_j += crush;
                self.energy.soil_j -= hist.ground_work_j.0 + crush;
                self.energy.friction_j -= hist.ground_work_j.1;
                for (st, w) in self.struts[i].iter_mut().zip(hist.friction_work_j) {
                    self.energy.damping_j += w;
                    st.energy_j += w;
                }
            }
            *hist = super::state::LegHistory {
                valid: true,
                rate_mps: l.kin.rate_mps,
                law_n: l.applied_law_n,
                rate_n: l.applied_rate_n,
                crush_stroke_m: l.crush_stroke_m,
                normal_n: l.soil_normal_n,
                ground_work_j: l.ground_work_j,
                friction_work_j: l.friction_work_j,
            };
        }
    }

    /// One step's observation; true when the landing is over.
    pub fn observe(
        &mut self,
        model: &Model,
        s: &LandingState,
        ws: &Workspace,
        surface: &Surface,
    ) -> bool {
        let t = s.t;
        let balanced = self.energy_balance(model, s, ws);
        if let Some(since) = self.following_since {
            self.clearance(model, ws, surface);
            return !balanced
                || self.clearance_m > self.min_clearance_m + FOLLOW_RISE_M
                || t - since >= FOLLOW_MAX_S;
        }
        if !balanced {
            self.failure_stage = Some(FailureStage::EnergyBalance);
            self.flag(Outcome::NumericalFailure, t);
            return true;
        }
        self.struts_and_pads(model, s, ws);
        if self.tip_over(model, s, ws) {
            return true;
        }
        if self.clearance(model, ws, surface) < 0.0 {
            self.flag(Outcome::BodyContact, t);
            self.following_since = Some(t);
            return false;
        }
        self.accelerations(model, s, ws);
        self.slide(model, t);
        self.settle(model, s, ws, surface)
    }

    /// Stage 1: modal and mechanical energy ⇒ balance residual; false when
    /// it is past the limit.
    fn energy_balance(&mut self, model: &Model, s: &LandingState, ws: &Workspace) -> bool {
        // Modal energy: what the modal forces put in and did not leave as
        // elastic energy was dissipated by modal damping.
        if let Some(f) = &model.lander.flexible {
            self.modal_input_j += ws.modal_work_j;
            let elastic: f64 = f
                .modes
                .iter()
                .enumerate()
                .map(|(i, m)| m.energy(s.modal_q[i], s.modal_v[i]))
                .sum();
            self.energy.elastic_j = elastic;
            self.energy.modal_damping_j = self.modal_input_j - elastic;
        }
        let (ke, pe) = mechanical_energy(model, s, &ws.omega);
        self.energy.kinetic_j = ke;
        self.energy.potential_j = pe - self.initial_potential_j;
        self.energy_scale_j = self
            .energy_scale_j
            .max(self.initial_kinetic_j - self.energy.potential_j);
        let residual = self.energy.residual(self.initial_kinetic_j).abs();
        self.max_residual_j = self.max_residual_j.max(residual);
        residual <= model.sim.max_energy_error_fraction * self.energy_scale_j
    }

    /// Stage 2: strokes, loads, penetrations and slides; stroke exceedance.
    fn struts_and_pads(&mut self, model: &Model, s: &LandingState, ws: &Workspace) {
        let t = s.t;
        for (i, leg) in model.lander.legs.iter().enumerate() {
            let l = &ws.legs[i];
            let contact = l.active && l.soil_normal_n > 0.0;
            let pad = &mut self.pads[i];
            if contact != pad.in_contact {
                pad.in_contact = contact;
                pad.stats.contact_changes += 1;
                if !contact {
                    pad.flight_m = Some(0.0);
                } else if pad.flight_m.take().is_some_and(|h| h > FLIGHT_HEIGHT_M) {
                    pad.stats.flights += 1;
                }
            }
            if let Some(h) = pad.flight_m.as_mut().filter(|h| **h <= FLIGHT_HEIGHT_M) {
                let (_, depth, _) = ground_at(model, &ws.surface, &ws.pad_points[i]);
                *h = h.max(s.pads[i].crush_stroke_m - depth);
            }
            if !l.active {
                continue;
            }
            for j in 0..3 {
                let law = &leg.struts[j];
                let st = &mut self.struts[i][j];
                let stroke = l.kin.stroke_m[j];
                st.max_compression_m = st.max_compression_m.max(stroke);
                st.max_extension_m = st.max_extension_m.max(-stroke);
                st.max_stroke_fraction = st
                    .max_stroke_fraction
                    .max(stroke / law.stroke_compression_m)
                    .max(-stroke / law.stroke_extension_m);
                st.max_load_n = st.max_load_n.max(l.loads[j].total().abs());
                if law.exceeded(stroke) {
                    self.flag(Outcome::StrokeExceedance, t);
                }
            }
            let pad = &mut self.pads[i];
            pad.stats.max_penetration_m = pad.stats.max_penetration_m.max(l.penetration_m);
            pad.stats.slide_path_m = s.pads[i].contact.slide_m;
            if l.soil_normal_n > 0.0 {
                pad.stats.max_tilt_deg = pad.stats.max_tilt_deg.max(l.pad_tilt_rad.to_degrees());
                self.touched = true;
                self.first_contact_pad.get_or_insert(i);
                match l.on_rock {
                    Some(k) => self.rocks_met[k] = true,
                    None => {
                        for (k, c) in model.terrain.craters.iter().enumerate() {
                            if (l.surface_xy_m - c.xy_m).norm() < 0.75 * c.diameter_m {
                                self.craters_met[k] = true;
                            }
                        }
                    }
                }
                let first = *pad.first_xy.get_or_insert(l.surface_xy_m);
                pad.stats.net_slide_m = (l.surface_xy_m - first).norm();
            }
        }
    }

    /// Stage 3: support polygon ⇒ margins, tip energy, tip-over decision;
    /// true when the lander has gone over.
    fn tip_over(&mut self, model: &Model, s: &LandingState, ws: &Workspace) -> bool {
        let (mass, cg) = s.whole_cg(model.lander.pad_mass_kg);
        let body = Inertial {
            mass_kg: mass,
            inertia: ws.rot * s.props.inertia * ws.rot.transpose(),
            omega: ws.omega,
            gravity_mps2: model.gravity_mps2,
        };
        let p = stability::pivot(&ws.pad_points, &cg, &body);
        self.pivot = p;
        self.margin_m = p.margin_m;
        self.margin_rad = p.margin_rad;
        self.min_margin_m = self.min_margin_m.min(p.margin_m);
        self.min_margin_rad = self.min_margin_rad.min(p.margin_rad);
        if p.margin_rad >= 0.0 {
            // Inside (again): a crossing that came back is no tip-over.
            self.tip.outside_since = None;
            self.tip.min_potential_j = self.tip.min_potential_j.min(p.potential_to_tip_j);
            return false;
        }
        let (since, _) = *self
            .tip
            .outside_since
            .get_or_insert((s.t, p.tipping_kinetic_j));
        if p.margin_rad < -model.sim.tip_confirm_rad {
            self.flag(Outcome::TipOver, since);
            return true;
        }
        false
    }

    /// Stage 4: body clearance points ⇒ least clearance (returned), m:
    /// each point's height above the ground under it (the soil's surface or
    /// a rock), and the underside between the points over every rock and
    /// crater rim crest near the body
    /// ([`crate::physics::clearance::body_clearance`]).
    ///
    /// Unless an observer reads the clearance each step or a body contact
    /// is being followed, only a clearance below the least so far is
    /// needed (the margin, the verdict): rocks and crests that cannot go
    /// below it are skipped, and the current clearance is then only known
    /// to be at least the least.
    fn clearance(&mut self, model: &Model, ws: &Workspace, surface: &Surface) -> f64 {
        let known = if self.exact_clearance || self.following_since.is_some() {
            f64::INFINITY
        } else {
            self.min_clearance_m
        };
        let (clearance, tallest) = body_clearance(
            &model.lander.clearance_points_m,
            (&ws.origin, &ws.rot),
            &model.terrain,
            surface,
            &mut self.clearance_scratch,
            known,
        );
        self.tallest_rock_under_body_m = self.tallest_rock_under_body_m.max(tallest);
        self.clearance_m = clearance;
        self.min_clearance_m = self.min_clearance_m.min(clearance);
        clearance
    }

    /// Stage 5: forces ⇒ filtered accelerations, peaks, over-g.
    fn accelerations(&mut self, model: &Model, s: &LandingState, ws: &Workspace) {
        let lim = &model.limits;
        let ratio = |a: &Vector3<f64>| {
            let lateral = (a.x * a.x + a.y * a.y).sqrt();
            (a.z.abs() / lim.max_normal_accel_g).max(lateral / lim.max_lateral_accel_g)
        };
        // Specific force at the c.g. in body axes, filtered, in g.
        let a_body = ws.rot.transpose() * (ws.body_force / s.props.mass_kg) / G0;
        let a = Vector3::new(
            self.filters[0].step(a_body.x),
            self.filters[1].step(a_body.y),
            self.filters[2].step(a_body.z),
        );
        self.accel_g = a;
        let lateral = (a.x * a.x + a.y * a.y).sqrt();
        for (peak, v) in
            self.peaks
                .iter_mut()
                .zip([a.norm(), a.z.abs(), a.x.abs(), a.y.abs(), lateral])
        {
            *peak = peak.max(v);
        }
        let mut worst = ratio(&a);
        // Output points: the rigid-body specific force at the point plus
        // the modal accelerations there, body axes.
        let flex = model.lander.flexible.as_ref();
        for (k, p) in model.lander.output_points.iter().enumerate() {
            let r = ws.origin + ws.rot * p.position_m - s.pos;
            let rigid = ws.body_force / s.props.mass_kg
                + ws.alpha.cross(&r)
                + ws.omega.cross(&ws.omega.cross(&r));
            let mut a_b = ws.rot.transpose() * rigid;
            if let Some(f) = flex {
                for (i, m) in f.modes.iter().enumerate() {
                    a_b += m.outputs[k] * ws.modal_accel[i];
                }
            }
            let pm = &mut self.points[k];
            let a = Vector3::new(
                pm.filters[0].step(a_b.x / G0),
                pm.filters[1].step(a_b.y / G0),
                pm.filters[2].step(a_b.z / G0),
            );
            pm.accel_g = a;
            let lateral = (a.x * a.x + a.y * a.y).sqrt();
            pm.peaks.peak_accel_g = pm.peaks.peak_accel_g.max(a.norm());
            pm.peaks.peak_normal_accel_g = pm.peaks.peak_normal_accel_g.max(a.z.abs());
            pm.peaks.peak_lateral_accel_g = pm.peaks.peak_lateral_accel_g.max(lateral);
            if p.over_g {
                worst = worst.max(ratio(&a));
            }
        }
        self.worst_g_ratio = self.worst_g_ratio.max(worst);
        if worst > 1.0 {
            self.flag(Outcome::OverG, s.t);
        }
    }

    /// Stage 6: pad contact positions ⇒ the lander's net slide; sliding.
    fn slide(&mut self, model: &Model, t: f64) {
        let slide = self
            .pads
            .iter()
            .filter(|p| p.first_xy.is_some())
            .map(|p| p.stats.net_slide_m)
            .reduce(f64::min);
        if let Some(slide) = slide {
            self.max_slide_m = self.max_slide_m.max(slide);
            if self.max_slide_m > model.limits.max_slide_m {
                self.flag(Outcome::Sliding, t);
            }
        }
    }

    /// Stage 7: every pad stuck and the body at rest for the hold time ⇒
    /// settled (true).
    fn settle(
        &mut self,
        model: &Model,
        s: &LandingState,
        ws: &Workspace,
        surface: &Surface,
    ) -> bool {
        let speed = model.sim.settle_speed_mps;
        let mp = model.lander.pad_mass_kg;
        let total_mass =
            s.props.mass_kg + mp * s.pads.iter().filter(|p| !p.attached).count() as f64;
        let stuck = |v: &Vector3<f64>| (v - surface.n * surface.n.dot(v)).norm() < speed;
        let quiet = self.touched
            && s.vel.norm() < speed
            && ws.omega.norm() < model.sim.settle_rate_radps
            && self.energy.kinetic_j < 0.5 * total_mass * speed * speed
            && s.pads.iter().all(|p| p.attached || stuck(&p.vel));
        if !quiet {
            self.quiet_since = None;
            return false;
        }
        let since = *self.quiet_since.get_or_insert(s.t);
        if s.t - since >= model.sim.settle_hold_s {
            self.settle_time_s = since;
            return true;
        }
        false
    }

    /// What an observer may read now.
    pub fn view(&self) -> MonitorView {
        MonitorView {
            accel_g: self.accel_g,
            energy: self.energy,
            initial_kinetic_j: self.initial_kinetic_j,
            margin_m: self.margin_m,
            margin_rad: self.margin_rad,
            clearance_m: self.clearance_m,
            potential_to_tip_j: self.pivot.potential_to_tip_j,
            tipping_kinetic_j: self.pivot.tipping_kinetic_j,
            points_g: std::array::from_fn(|k| {
                self.points.get(k).map_or(Vector3::zeros(), |p| p.accel_g)
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::terrain::rocks::RockPopulation;
    use rand::SeedableRng;

    /// A landing among the rocks reports the same whether an observer
    /// reads each step's exact clearance or not.
    #[test]
    fn a_landing_reports_the_same_clearance_with_an_observer() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/mars.toml");
        let sets = ["terrain.slope_deg=10".to_string()];
        let (_, mut model) = crate::load_model(&path, &sets).unwrap();
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(11);
        let pop = RockPopulation {
            abundance: 0.2,
            min_diameter_m: 0.1,
            max_diameter_m: 1.5,
            height_ratio: 0.5,
            area_radius_m: 4.0,
        };
        model.terrain.rocks = pop.sample(&mut rng);
        model.terrain.index_rocks();
        // A landing among the rocks reports the same with an observer.
        struct Reads(usize);
        impl crate::landing::Observer for Reads {
            fn sample(&mut self, _: &Model, _: &LandingState, _: &Workspace, v: &MonitorView) {
                self.0 += usize::from(v.clearance_m.is_finite());
            }
        }
        let mut reads = Reads(0);
        let seen = crate::landing::simulate(&model, Some(&mut reads));
        let alone = crate::landing::simulate(&model, None);
        assert!(reads.0 > 100);
        assert_eq!(format!("{seen:?}"), format!("{alone:?}"));
    }
}
