//! One landing: `simulate(&Model, recorder) -> LandingResult`.
//!
//! State. The composite rigid body (center body plus every footpad attached
//! to it) is carried as its c.g. position and velocity, its attitude
//! quaternion and its angular momentum about the c.g. in world axes; the
//! angular velocity is derived, `ω = R I⁻¹ Rᵀ h`. Carrying `h` makes free
//! flight conserve linear and angular momentum to round-off. Each footpad in
//! contact (or every footpad, with `footpad.dynamics = "free"`) is a 3-DOF
//! point mass.
//!
//! A step is a fixed list of stages, each `inputs ⇒ outputs`:
//!
//! 1. `contact_transitions`: pad penetration ⇒ which pads are attached,
//!    composite mass properties (momentum-conserving re-basing; a pad
//!    re-attaching is a plastic impact whose loss is booked as damping);
//! 2. `body_kinematics`: (q, h) ⇒ R, ω, attach and pad points;
//! 3. `strut_loads`: leg points ⇒ strokes, rates, strut loads, leg forces;
//! 4. `soil_loads`: pad points ⇒ soil normal and stick-slip friction forces;
//! 5. `integrate`: forces ⇒ semi-implicit (symplectic) Euler update;
//! 6. `monitor`: state ⇒ margins, clearance, accelerations, energy, verdict.
//!
//! Energy bookkeeping uses the trapezoid rule on realised displacements,
//! `W += ½ (F_{n−1} + F_n) · (x_n − x_{n−1})`, which for symplectic Euler
//! matches the kinetic-energy change of a point mass exactly up to boundary
//! terms, so the balance residual measures the integration error only.
//!
//! Nothing in the step allocates: per-leg scratch lives in [`Workspace`],
//! sized once per landing.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector2, Vector3};

use crate::body::{composite, MassProps};
use crate::filter::LowPass;
use crate::flexible::{MAX_MODES, MAX_POINTS};
use crate::gear::{self, LegForces, LegKinematics, LegPoints};
use crate::model::{AttitudeReference, Model, PadDynamics};
use crate::outcome::{Energy, LandingResult, Outcome, PadStats, PointPeaks, StrutStats};
use crate::soil::ContactState;
use crate::stability;
use crate::strut::{StrutLoad, StrutState};
use crate::timeseries::Recorder;

/// Standard gravity used to express accelerations in g, m/s².
pub const G0: f64 = 9.80665;

/// One footpad and its leg's plastic memory.
#[derive(Debug, Clone, Copy)]
pub struct Pad {
    /// Part of the composite body (off the surface, attached mode).
    pub attached: bool,
    /// Position in body axes from the reference point while attached, m.
    pub rel_b: Vector3<f64>,
    /// World position (valid while free), m.
    pub pos: Vector3<f64>,
    /// World velocity (valid while free), m/s.
    pub vel: Vector3<f64>,
    /// Soil contact memory.
    pub contact: ContactState,
    /// Strut memories (main, drag, drag).
    pub struts: [StrutState; 3],
    /// Footpad honeycomb memory.
    pub crush: StrutState,
    /// Footpad honeycomb stroke, m: the soil sees the pad's base this much
    /// above the pad's reference point.
    pub crush_stroke_m: f64,
}

/// The state of one landing (small, `Clone`).
#[derive(Debug, Clone)]
pub struct LandingState {
    /// Time since touchdown, s.
    pub t: f64,
    /// Composite mass properties.
    pub props: MassProps,
    /// Composite c.g. position, m.
    pub pos: Vector3<f64>,
    /// Composite c.g. velocity, m/s.
    pub vel: Vector3<f64>,
    /// Attitude, body to world.
    pub q: UnitQuaternion<f64>,
    /// Angular momentum about the composite c.g., world, kg·m²/s.
    pub h: Vector3<f64>,
    /// Footpads.
    pub pads: Vec<Pad>,
    /// Modal coordinates of the flexible body, √kg·m.
    pub modal_q: [f64; MAX_MODES],
    /// Modal velocities, √kg·m/s.
    pub modal_v: [f64; MAX_MODES],
}

/// Per-leg scratch of one step.
#[derive(Debug, Clone, Copy, Default)]
pub struct LegScratch {
    /// End points.
    pub points: Option<LegPoints>,
    /// Strokes and rates.
    pub kin: LegKinematics,
    /// Strut loads.
    pub loads: [StrutLoad; 3],
    /// Forces on pad and body.
    pub forces: LegForces,
    /// Penetration of the pad's base into the soil, m.
    pub penetration_m: f64,
    /// Footpad honeycomb stroke, m.
    pub crush_stroke_m: f64,
    /// Soil normal force, N.
    pub soil_normal_n: f64,
    /// Soil tangential force (surface axes), N.
    pub soil_tangential_n: Vector2<f64>,
    /// Pad in-plane position (surface axes), m.
    pub surface_xy_m: Vector2<f64>,
    /// Whether this leg's struts and soil were evaluated this step.
    pub active: bool,
}

/// Bookkeeping carried from one step to the next, per leg.
#[derive(Debug, Clone, Copy, Default)]
struct LegHistory {
    valid: bool,
    stroke_m: [f64; 3],
    law_n: [f64; 3],
    rate_n: [f64; 3],
    penetration_m: f64,
    crush_stroke_m: f64,
    normal_n: f64,
    surface_xy_m: Vector2<f64>,
    tangential_n: Vector2<f64>,
}

impl LegHistory {
    /// Trapezoid work `(law, rate)` of each strut from the stored strokes
    /// and loads to `stroke` under `loads`, J.
    fn strut_work(&self, stroke: &[f64; 3], loads: &[StrutLoad; 3]) -> [(f64, f64); 3] {
        std::array::from_fn(|j| {
            let ds = stroke[j] - self.stroke_m[j];
            (
                0.5 * (self.law_n[j] + loads[j].law_n) * ds,
                0.5 * (self.rate_n[j] + loads[j].rate_n) * ds,
            )
        })
    }
}

/// Book strut work into the energy terms and, when given, the per-strut
/// totals.
fn book_struts(work: &[(f64, f64); 3], energy: &mut Energy, stats: Option<&mut [StrutStats; 3]>) {
    for (law, rate) in work {
        energy.strut_j += law;
        energy.damping_j += rate;
    }
    if let Some(stats) = stats {
        for (st, (law, rate)) in stats.iter_mut().zip(work) {
            st.energy_j += law + rate;
        }
    }
}

/// Scratch reused by every step of a landing (and across landings).
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    /// Per leg.
    pub legs: Vec<LegScratch>,
    history: Vec<LegHistory>,
    pad_points: Vec<Vector3<f64>>,
    /// Rotation body to world.
    pub rot: Matrix3<f64>,
    /// Angular velocity, world, rad/s.
    pub omega: Vector3<f64>,
    /// Body reference point, world, m.
    pub origin: Vector3<f64>,
    /// Net non-gravity force on the composite, N.
    pub body_force: Vector3<f64>,
    /// Angular acceleration of the last step, world, rad/s².
    pub alpha: Vector3<f64>,
    /// Modal accelerations of the last step.
    pub modal_accel: [f64; MAX_MODES],
    /// Work of the modal forces over the last step, J.
    pub modal_work_j: f64,
    thrust_point: Vector3<f64>,
    thrust_force: Vector3<f64>,
    surface: Surface,
}

/// Surface frame: unit normal and two in-plane axes (world).
#[derive(Debug, Clone, Copy, Default)]
struct Surface {
    n: Vector3<f64>,
    t1: Vector3<f64>,
    t2: Vector3<f64>,
}

impl Surface {
    fn new(model: &Model) -> Surface {
        let n = model.terrain.normal();
        let t1 = model.terrain.downhill();
        Surface {
            n,
            t1,
            t2: n.cross(&t1),
        }
    }
    fn height(&self, p: &Vector3<f64>) -> f64 {
        self.n.dot(p)
    }
    fn xy(&self, p: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(self.t1.dot(p), self.t2.dot(p))
    }
    fn world(&self, v: &Vector2<f64>) -> Vector3<f64> {
        self.t1 * v.x + self.t2 * v.y
    }
}

/// Attitude at touchdown (body to world).
pub fn initial_attitude(model: &Model) -> UnitQuaternion<f64> {
    let [yaw, pitch, roll] = model.touchdown.yaw_pitch_roll_rad;
    let ypr = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll);
    match model.touchdown.reference {
        AttitudeReference::Vertical => ypr,
        AttitudeReference::Surface => {
            let n = model.terrain.normal();
            let r = UnitQuaternion::rotation_between(&Vector3::z(), &n)
                .unwrap_or_else(UnitQuaternion::identity);
            r * ypr
        }
    }
}

/// Build the touchdown state: attitude and velocity as configured, the
/// lowest footpad just touching the surface.
pub fn initial_state(model: &Model) -> LandingState {
    let l = &model.lander;
    let surface = Surface::new(model);
    let q = initial_attitude(model);
    let rot = q.to_rotation_matrix();
    let attached = l.pad_dynamics == PadDynamics::Attached;
    let lowest = l
        .legs
        .iter()
        .map(|leg| surface.height(&(rot * leg.pad_m)))
        .fold(f64::INFINITY, f64::min);
    // Reference point placed so that the lowest pad is at height zero.
    let origin = -surface.n * lowest;
    let props = if attached {
        composite(l, l.legs.iter().map(|leg| &leg.pad_m))
    } else {
        composite(l, std::iter::empty())
    };
    let td = &model.touchdown;
    let vel = Vector3::new(
        td.horizontal_velocity_mps * td.velocity_azimuth_rad.cos(),
        td.horizontal_velocity_mps * td.velocity_azimuth_rad.sin(),
        -td.vertical_velocity_mps,
    );
    let omega = rot * td.body_rates_radps;
    let pos = origin + rot * props.cg_m;
    let h = rot * (props.inertia * (rot.transpose() * omega));
    let pads = l
        .legs
        .iter()
        .map(|leg| {
            let p = origin + rot * leg.pad_m;
            Pad {
                attached,
                rel_b: leg.pad_m,
                pos: p,
                vel: vel + omega.cross(&(p - pos)),
                contact: ContactState::default(),
                struts: [StrutState::default(); 3],
                crush: StrutState::default(),
                crush_stroke_m: 0.0,
            }
        })
        .collect();
    LandingState {
        t: 0.0,
        props,
        pos,
        vel,
        q,
        h,
        pads,
        modal_q: [0.0; MAX_MODES],
        modal_v: [0.0; MAX_MODES],
    }
}

impl Workspace {
    /// Size the scratch for `model`.
    pub fn for_model(model: &Model) -> Workspace {
        let n = model.lander.legs.len();
        Workspace {
            legs: vec![LegScratch::default(); n],
            history: vec![LegHistory::default(); n],
            pad_points: vec![Vector3::zeros(); n],
            surface: Surface::new(model),
            ..Default::default()
        }
    }
}

/// Filtered acceleration and peaks at one output point.
#[derive(Debug, Clone)]
struct PointMonitor {
    filters: [LowPass; 3],
    accel_g: Vector3<f64>,
    peaks: PointPeaks,
}

/// Running extremes, energy and verdict of one landing.
#[derive(Debug, Clone)]
struct Monitor {
    energy: Energy,
    initial_kinetic_j: f64,
    initial_potential_j: f64,
    energy_scale_j: f64,
    max_residual_j: f64,
    struts: Vec<[StrutStats; 3]>,
    pads: Vec<PadStats>,
    min_margin_m: f64,
    min_margin_rad: f64,
    min_clearance_m: f64,
    peaks: [f64; 5],
    filters: [LowPass; 3],
    accel_g: Vector3<f64>,
    points: Vec<PointMonitor>,
    modal_input_j: f64,
    first: [f64; 5],
    failure_stage: Option<&'static str>,
    quiet_since: Option<f64>,
    settle_time_s: f64,
    touched: bool,
    margin_m: f64,
    margin_rad: f64,
    clearance_m: f64,
    thrust_prev: Option<(Vector3<f64>, Vector3<f64>)>,
}

const TIP: usize = 0;
const STROKE: usize = 1;
const BODY: usize = 2;
const OVER_G: usize = 3;
const NUMERIC: usize = 4;

/// Kinetic and potential energy of the whole lander.
fn mechanical_energy(model: &Model, s: &LandingState, omega: &Vector3<f64>) -> (f64, f64) {
    let g = model.gravity_mps2;
    let mp = model.lander.pad_mass_kg;
    let mut ke = 0.5 * s.props.mass_kg * s.vel.norm_squared() + 0.5 * omega.dot(&s.h);
    let mut pe = g * s.props.mass_kg * s.pos.z;
    for p in s.pads.iter().filter(|p| !p.attached) {
        ke += 0.5 * mp * p.vel.norm_squared();
        pe += g * mp * p.pos.z;
    }
    (ke, pe)
}

impl LandingState {
    /// Angular velocity, world axes, rad/s (derived from `h`).
    pub fn angular_velocity(&self) -> Vector3<f64> {
        omega_of(self, &self.q.to_rotation_matrix().into_inner())
    }

    /// Linear momentum and angular momentum about the world origin of the
    /// whole lander (composite and free pads).
    pub fn momenta(&self, pad_mass_kg: f64) -> (Vector3<f64>, Vector3<f64>) {
        let mut p = self.vel * self.props.mass_kg;
        let mut l = self.h + self.pos.cross(&p);
        for pad in self.pads.iter().filter(|p| !p.attached) {
            p += pad.vel * pad_mass_kg;
            l += pad.pos.cross(&(pad.vel * pad_mass_kg));
        }
        (p, l)
    }
}

fn omega_of(s: &LandingState, rot: &Matrix3<f64>) -> Vector3<f64> {
    rot * (s.props.inertia_inv * (rot.transpose() * s.h))
}

/// Stage 1: pad penetration ⇒ attached set and composite mass properties.
///
/// An unloaded pad moving away from the soil re-attaches once it moves with
/// its body point (relative speed below [`ATTACH_SPEED_MPS`]) or has risen
/// [`LIFT_GAP_M`] above the crater floor, so that the momentary unloading
/// of a pad vibrating on its struts is not mistaken for a lift-off, and a
/// pad that has lifted does not vibrate on in flight. Kinetic energy lost in the merge is booked as damping, and the
/// last half step of the leg's strut work (the trapezoid's open end) as
/// strut work.
fn contact_transitions(
    model: &Model,
    s: &mut LandingState,
    ws: &mut Workspace,
    surface: &Surface,
    energy: &mut Energy,
    mut strut_stats: Option<&mut [[StrutStats; 3]]>,
) {
    if model.lander.pad_dynamics == PadDynamics::Free {
        return;
    }
    // Attitude and reference point are unchanged by a transition; ω is
    // unchanged by a detach and recomputed after an attach.
    let (rot, origin) = (ws.rot, ws.origin);
    let mut omega = ws.omega;
    for i in 0..s.pads.len() {
        let pad = s.pads[i];
        if pad.attached {
            let p = origin + rot * pad.rel_b;
            let depth = -surface.height(&p) - pad.crush_stroke_m;
            if depth > model.soil.floor_depth(&pad.contact) {
                // Detach: the pad leaves the composite with the velocity of
                // its body point; momentum is unchanged.
                let v = s.vel + omega.cross(&(p - s.pos));
                s.pads[i].attached = false;
                s.pads[i].pos = p;
                s.pads[i].vel = v;
                // A new touchdown: friction anchors where the pad lands.
                s.pads[i].contact.anchored = false;
                s.pads[i].contact.slipping = false;
                rebase(model, s, &rot, origin, omega);
                ws.history[i].valid = false;
            }
        } else {
            let depth = -surface.height(&pad.pos) - pad.crush_stroke_m;
            let rate = -surface.n.dot(&pad.vel);
            let unloaded = ws.legs[i].soil_normal_n <= 0.0;
            let relative = (pad.vel - s.vel - omega.cross(&(pad.pos - s.pos))).norm();
            let floor = model.soil.floor_depth(&pad.contact);
            let lifted = depth < floor - LIFT_GAP_M || relative < ATTACH_SPEED_MPS;
            if unloaded && rate < 0.0 && depth < floor && lifted {
                // Close the strut work trapezoid at the current strokes.
                let leg = &model.lander.legs[i];
                let at = |b: &Vector3<f64>| origin + rot * b;
                let points = LegPoints {
                    main: at(&leg.main_upper_m),
                    drag: [at(&leg.drag_upper_m[0]), at(&leg.drag_upper_m[1])],
                    pad: pad.pos,
                    main_v: Vector3::zeros(),
                    drag_v: [Vector3::zeros(); 2],
                    pad_v: Vector3::zeros(),
                };
                let kin = gear::kinematics(leg, &points);
                let hist = &mut ws.history[i];
                if hist.valid {
                    let work = hist.strut_work(&kin.stroke_m, &[StrutLoad::default(); 3]);
                    book_struts(
                        &work,
                        energy,
                        strut_stats.as_deref_mut().map(|st| &mut st[i]),
                    );
                }
                hist.valid = false;
                // Attach: a plastic impact of the pad with its body point.
                let (ke0, _) = mechanical_energy(model, s, &omega);
                let mp = model.lander.pad_mass_kg;
                let m0 = s.props.mass_kg;
                let m1 = m0 + mp;
                let pos1 = (s.pos * m0 + pad.pos * mp) / m1;
                let vel1 = (s.vel * m0 + pad.vel * mp) / m1;
                let h1 = s.h
                    + (s.pos - pos1).cross(&(s.vel * m0))
                    + (pad.pos - pos1).cross(&(pad.vel * mp));
                s.pads[i].attached = true;
                s.pads[i].rel_b = rot.transpose() * (pad.pos - origin);
                s.props = props_of(model, s);
                s.pos = origin + rot * s.props.cg_m;
                debug_assert!((s.pos - pos1).norm() < 1e-9);
                s.vel = vel1;
                s.h = h1;
                omega = omega_of(s, &rot);
                let (ke1, _) = mechanical_energy(model, s, &omega);
                energy.damping_j += ke0 - ke1;
                ws.legs[i].active = false;
            }
        }
    }
    ws.omega = omega;
}

/// Relative speed below which an unloaded pad re-attaches to the body, m/s.
pub const ATTACH_SPEED_MPS: f64 = 0.05;

/// Height above the crater floor at which an unloaded pad moving away has
/// clearly lifted off and re-attaches whatever its vibration, m.
pub const LIFT_GAP_M: f64 = 2e-3;

fn props_of(model: &Model, s: &LandingState) -> MassProps {
    composite(
        &model.lander,
        s.pads.iter().filter(|p| p.attached).map(|p| &p.rel_b),
    )
}

/// Recompute the composite after pads left it, keeping the rigid motion.
fn rebase(
    model: &Model,
    s: &mut LandingState,
    rot: &Matrix3<f64>,
    origin: Vector3<f64>,
    omega: Vector3<f64>,
) {
    s.props = props_of(model, s);
    let pos1 = origin + rot * s.props.cg_m;
    s.vel += omega.cross(&(pos1 - s.pos));
    s.pos = pos1;
    s.h = rot * (s.props.inertia * (rot.transpose() * omega));
}

/// Stage 0: (q, h) ⇒ rotation, angular velocity, body reference point.
fn body_frame(s: &LandingState, ws: &mut Workspace) {
    ws.rot = s.q.to_rotation_matrix().into_inner();
    ws.omega = omega_of(s, &ws.rot);
    ws.origin = s.pos - ws.rot * s.props.cg_m;
}

/// Stage 2: body frame ⇒ thrust, leg end points.
fn body_kinematics(model: &Model, s: &LandingState, ws: &mut Workspace) {
    ws.thrust_point = ws.origin + ws.rot * model.lander.body_cg_m;
    ws.thrust_force = ws.rot.column(2) * model.thrust.at(s.t);
    let point = |b: &Vector3<f64>, ws: &Workspace| {
        let p = ws.origin + ws.rot * b;
        (p, s.vel + ws.omega.cross(&(p - s.pos)))
    };
    // A body point displaced by the modes `(u, u̇)` (body axes).
    let moved = |b: &Vector3<f64>, (u, du): (Vector3<f64>, Vector3<f64>), ws: &Workspace| {
        let p = ws.origin + ws.rot * (b + u);
        (p, s.vel + ws.omega.cross(&(p - s.pos)) + ws.rot * du)
    };
    let flex = model.lander.flexible.as_ref();
    for (i, leg) in model.lander.legs.iter().enumerate() {
        let pad = &s.pads[i];
        let (pad_p, pad_v) = if pad.attached {
            point(&pad.rel_b, ws)
        } else {
            (pad.pos, pad.vel)
        };
        ws.pad_points[i] = pad_p;
        if pad.attached {
            ws.legs[i].points = None;
            continue;
        }
        let (main, main_v, d0, d0v, d1, d1v) = match flex {
            None => {
                let (main, main_v) = point(&leg.main_upper_m, ws);
                let (d0, d0v) = point(&leg.drag_upper_m[0], ws);
                let (d1, d1v) = point(&leg.drag_upper_m[1], ws);
                (main, main_v, d0, d0v, d1, d1v)
            }
            Some(f) => {
                let mut u = [(Vector3::zeros(), Vector3::zeros()); 3];
                for (k, m) in f.modes.iter().enumerate() {
                    let (q, v) = (s.modal_q[k], s.modal_v[k]);
                    for (j, phi) in [m.main[i], m.drag[i][0], m.drag[i][1]].iter().enumerate() {
                        u[j].0 += phi * q;
                        u[j].1 += phi * v;
                    }
                }
                let (main, main_v) = moved(&leg.main_upper_m, u[0], ws);
                let (d0, d0v) = moved(&leg.drag_upper_m[0], u[1], ws);
                let (d1, d1v) = moved(&leg.drag_upper_m[1], u[2], ws);
                (main, main_v, d0, d0v, d1, d1v)
            }
        };
        ws.legs[i].points = Some(LegPoints {
            main,
            drag: [d0, d1],
            pad: pad_p,
            main_v,
            drag_v: [d0v, d1v],
            pad_v,
        });
    }
}

/// Stage 3: leg points ⇒ strokes, rates, strut loads and leg forces.
fn strut_loads(model: &Model, s: &mut LandingState, ws: &mut Workspace) {
    for (i, leg) in model.lander.legs.iter().enumerate() {
        let Some(points) = ws.legs[i].points else {
            ws.legs[i].active = false;
            continue;
        };
        let kin = gear::kinematics(leg, &points);
        let mut totals = [0.0; 3];
        let mut loads = [StrutLoad::default(); 3];
        for j in 0..3 {
            loads[j] =
                leg.struts[j].load(&mut s.pads[i].struts[j], kin.stroke_m[j], kin.rate_mps[j]);
            totals[j] = loads[j].total();
        }
        let scratch = &mut ws.legs[i];
        scratch.kin = kin;
        scratch.loads = loads;
        scratch.forces = gear::forces(leg, &kin, &totals);
        scratch.active = true;
    }
}

/// Stage 4: pad points ⇒ soil normal and tangential forces on free pads.
fn soil_loads(model: &Model, s: &mut LandingState, ws: &mut Workspace, surface: &Surface) {
    let gravity = Vector3::new(0.0, 0.0, -model.gravity_mps2);
    for i in 0..s.pads.len() {
        let scratch = &mut ws.legs[i];
        if !scratch.active {
            continue;
        }
        let pad = &mut s.pads[i];
        let depth = -surface.height(&pad.pos);
        let rate = -surface.n.dot(&pad.vel);
        let (normal, depth) = match &model.lander.pad_crush {
            None => (
                model.soil.normal_force(&mut pad.contact, depth, rate),
                depth,
            ),
            Some(law) => honeycomb_on_soil(model, law, pad, depth, rate),
        };
        scratch.crush_stroke_m = pad.crush_stroke_m;
        let xy = surface.xy(&pad.pos);
        // In-plane velocity the pad reaches under its other forces.
        let mp = model.lander.pad_mass_kg;
        let h = model.sim.dt_s / mp;
        let other = scratch.forces.pad + surface.n * normal + gravity * mp;
        let v_xy = surface.xy(&(pad.vel + other * h));
        let tangential =
            model
                .soil
                .tangential_force(&mut pad.contact, xy, v_xy, normal, depth.max(0.0), h);
        scratch.penetration_m = depth;
        scratch.soil_normal_n = normal;
        scratch.soil_tangential_n = tangential;
        scratch.surface_xy_m = xy;
    }
}

/// The footpad honeycomb in series with the soil: the massless base between
/// them carries the same force, `F_h(c) = F_soil(d − c, ḋ − ċ)`, with `d`
/// the pad's depth, `c` the honeycomb stroke and `ċ = (c − c_prev)/dt`
/// (implicit). `F_h` rises with `c` and `F_soil` falls with it, so the root
/// is unique: bisection between the honeycomb's plastic set (no load) and the
/// stroke that lifts the base to the crater floor (no soil load). Commits
/// both memories; returns the force and the base's depth.
fn honeycomb_on_soil(
    model: &Model,
    law: &crate::strut::StrutLaw,
    pad: &mut Pad,
    depth: f64,
    rate: f64,
) -> (f64, f64) {
    let dt = model.sim.dt_s;
    let c_prev = pad.crush_stroke_m;
    let lo0 = pad.crush.crushed_compression_m;
    let hi0 = depth - model.soil.floor_depth(&pad.contact) + 1e-9;
    let eval = |c: f64| {
        let (mut h, mut soil) = (pad.crush, pad.contact);
        let fh = law.law_load(&mut h, c);
        let fs = model
            .soil
            .normal_force(&mut soil, depth - c, rate - (c - c_prev) / dt);
        (fh - fs, h, soil, fs)
    };
    let c = if hi0 <= lo0 {
        // The base is off the soil even with the honeycomb unloaded.
        lo0
    } else {
        let (mut lo, mut hi) = (lo0, hi0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if eval(mid).0 > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
            if hi - lo < 1e-12 {
                break;
            }
        }
        0.5 * (lo + hi)
    };
    let (_, h, soil, fs) = eval(c);
    pad.crush = h;
    pad.contact = soil;
    pad.crush_stroke_m = c;
    (fs, depth - c)
}

/// Stage 5: forces ⇒ semi-implicit Euler update of body and free pads.
fn integrate(model: &Model, s: &mut LandingState, ws: &mut Workspace, surface: &Surface) {
    let dt = model.sim.dt_s;
    let g = Vector3::new(0.0, 0.0, -model.gravity_mps2);
    let mp = model.lander.pad_mass_kg;
    let mut force = ws.thrust_force;
    let mut torque = (ws.thrust_point - s.pos).cross(&ws.thrust_force);
    for i in 0..s.pads.len() {
        let scratch = &ws.legs[i];
        if !scratch.active {
            continue;
        }
        let (Some(points), f) = (scratch.points, scratch.forces) else {
            continue;
        };
        force += f.main + f.drag[0] + f.drag[1];
        torque += (points.main - s.pos).cross(&f.main)
            + (points.drag[0] - s.pos).cross(&f.drag[0])
            + (points.drag[1] - s.pos).cross(&f.drag[1]);
        let soil = surface.n * scratch.soil_normal_n + surface.world(&scratch.soil_tangential_n);
        let pad = &mut s.pads[i];
        pad.vel += (f.pad + soil) * (dt / mp) + g * dt;
        pad.pos += pad.vel * dt;
    }
    ws.body_force = force;
    s.vel += force * (dt / s.props.mass_kg) + g * dt;
    s.pos += s.vel * dt;
    s.h += torque * dt;
    let omega = omega_of(s, &ws.rot);
    ws.alpha = (omega - ws.omega) / dt;
    if let Some(f) = &model.lander.flexible {
        integrate_modes(f, dt, s, ws);
    }
    s.q = UnitQuaternion::new_normalize(
        (UnitQuaternion::from_scaled_axis(omega * dt) * s.q).into_inner(),
    );
    s.t += dt;
}

/// The modal forces `Σ φ · F` of this step's strut loads on the body
/// (body axes), held over the step: exact transition of each mode.
fn integrate_modes(
    f: &crate::flexible::Flexible,
    dt: f64,
    s: &mut LandingState,
    ws: &mut Workspace,
) {
    let mut work = 0.0;
    let to_body = ws.rot.transpose();
    for (k, m) in f.modes.iter().enumerate() {
        let mut force = 0.0;
        for (i, l) in ws.legs.iter().enumerate() {
            if !l.active || l.points.is_none() {
                continue;
            }
            let lf = &l.forces;
            force += m.main[i].dot(&(to_body * lf.main))
                + m.drag[i][0].dot(&(to_body * lf.drag[0]))
                + m.drag[i][1].dot(&(to_body * lf.drag[1]));
        }
        let (q0, v0) = (s.modal_q[k], s.modal_v[k]);
        let (q1, v1) = m.advance(q0, v0, force);
        work += force * (q1 - q0);
        ws.modal_accel[k] = (v1 - v0) / dt;
        s.modal_q[k] = q1;
        s.modal_v[k] = v1;
    }
    ws.modal_work_j = work;
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}

/// Guard after the load stages: the first whose output is not finite.
fn check_loads(ws: &Workspace) -> Option<&'static str> {
    for l in ws.legs.iter().filter(|l| l.active) {
        if !l.loads.iter().all(|x| x.total().is_finite()) {
            return Some("strut_loads");
        }
        if !(l.soil_normal_n.is_finite()
            && l.soil_tangential_n.x.is_finite()
            && l.soil_tangential_n.y.is_finite())
        {
            return Some("soil_loads");
        }
    }
    None
}

/// Guard after integration: a non-finite or absurd state.
fn check_state(s: &LandingState) -> bool {
    let absurd = |v: &Vector3<f64>, lim: f64| !finite3(v) || v.norm() > lim;
    let body_ok = !(absurd(&s.pos, 1e4) || absurd(&s.vel, 1e3) || absurd(&s.h, 1e12))
        && s.modal_q.iter().chain(&s.modal_v).all(|x| x.is_finite());
    body_ok
        && !s
            .pads
            .iter()
            .any(|p| !p.attached && (absurd(&p.pos, 1e4) || absurd(&p.vel, 1e3)))
}

impl Monitor {
    fn new(model: &Model, s: &LandingState) -> Monitor {
        let rot = s.q.to_rotation_matrix().into_inner();
        let (ke, pe) = mechanical_energy(model, s, &omega_of(s, &rot));
        let n = model.lander.legs.len();
        let lp = || LowPass::new(model.sim.accel_filter_hz, model.sim.dt_s);
        Monitor {
            energy: Energy::default(),
            initial_kinetic_j: ke,
            initial_potential_j: pe,
            energy_scale_j: ke.max(1e-9),
            max_residual_j: 0.0,
            struts: vec![[StrutStats::default(); 3]; n],
            pads: vec![PadStats::default(); n],
            min_margin_m: f64::INFINITY,
            min_margin_rad: f64::INFINITY,
            min_clearance_m: f64::INFINITY,
            peaks: [0.0; 5],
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
            modal_input_j: 0.0,
            first: [f64::NAN; 5],
            failure_stage: None,
            quiet_since: None,
            settle_time_s: f64::NAN,
            touched: false,
            margin_m: f64::INFINITY,
            margin_rad: f64::INFINITY,
            clearance_m: f64::INFINITY,
            thrust_prev: None,
        }
    }

    fn flag(&mut self, mode: usize, t: f64) {
        if self.first[mode].is_nan() {
            self.first[mode] = t;
        }
    }

    fn failed(&self, mode: usize) -> bool {
        !self.first[mode].is_nan()
    }

    /// Book the work of this step's forces over the displacement since the
    /// previous evaluation (trapezoid rule).
    fn book_work(&mut self, ws: &mut Workspace) {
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
                let work = hist.strut_work(&l.kin.stroke_m, &l.loads);
                book_struts(&work, &mut self.energy, Some(&mut self.struts[i]));
                let dd = l.penetration_m - hist.penetration_m;
                self.energy.soil_j += 0.5 * (hist.normal_n + l.soil_normal_n) * dd;
                let dc = l.crush_stroke_m - hist.crush_stroke_m;
                self.energy.footpad_crush_j += 0.5 * (hist.normal_n + l.soil_normal_n) * dc;
                let dx = l.surface_xy_m - hist.surface_xy_m;
                self.energy.friction_j -= 0.5 * (hist.tangential_n + l.soil_tangential_n).dot(&dx);
            }
            *hist = LegHistory {
                valid: true,
                stroke_m: l.kin.stroke_m,
                law_n: [l.loads[0].law_n, l.loads[1].law_n, l.loads[2].law_n],
                rate_n: [l.loads[0].rate_n, l.loads[1].rate_n, l.loads[2].rate_n],
                penetration_m: l.penetration_m,
                crush_stroke_m: l.crush_stroke_m,
                normal_n: l.soil_normal_n,
                surface_xy_m: l.surface_xy_m,
                tangential_n: l.soil_tangential_n,
            };
        }
    }

    /// Stage 6: state ⇒ extremes, flags, energy residual, settle verdict.
    /// Returns true when the landing is over.
    fn observe(
        &mut self,
        model: &Model,
        s: &LandingState,
        ws: &Workspace,
        surface: &Surface,
    ) -> bool {
        let t = s.t;
        // Struts and pads.
        for (i, leg) in model.lander.legs.iter().enumerate() {
            let l = &ws.legs[i];
            if l.active {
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
                        self.flag(STROKE, t);
                    }
                }
                let pad = &mut self.pads[i];
                pad.max_penetration_m = pad.max_penetration_m.max(l.penetration_m);
                pad.slide_m = s.pads[i].contact.slide_m;
                if l.soil_normal_n > 0.0 {
                    self.touched = true;
                }
            }
        }
        // Support polygon margins, with the c.g. of the whole lander.
        let mp = model.lander.pad_mass_kg;
        let mut m_tot = s.props.mass_kg;
        let mut cg = s.pos * s.props.mass_kg;
        for p in s.pads.iter().filter(|p| !p.attached) {
            m_tot += mp;
            cg += p.pos * mp;
        }
        cg /= m_tot;
        let (mm, ma) = stability::margins(&ws.pad_points, &cg);
        self.margin_m = mm;
        self.margin_rad = ma;
        self.min_margin_m = self.min_margin_m.min(mm);
        self.min_margin_rad = self.min_margin_rad.min(ma);
        if ma < -model.sim.tip_confirm_rad {
            self.flag(TIP, t);
        }
        // Body clearance.
        let mut clearance = f64::INFINITY;
        for c in &model.lander.clearance_points_m {
            clearance = clearance.min(surface.height(&(ws.origin + ws.rot * c)));
        }
        self.clearance_m = clearance;
        self.min_clearance_m = self.min_clearance_m.min(clearance);
        if clearance < 0.0 {
            self.flag(BODY, t);
        }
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
        if a.z.abs() > model.limits.max_normal_accel_g || lateral > model.limits.max_lateral_accel_g
        {
            self.flag(OVER_G, t);
        }
        // Output points: the rigid-body specific force at the point plus
        // the modal accelerations there, body axes.
        let flex = model.lander.flexible.as_ref();
        let mut over = false;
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
            over |= p.over_g
                && (a.z.abs() > model.limits.max_normal_accel_g
                    || lateral > model.limits.max_lateral_accel_g);
        }
        if over {
            self.flag(OVER_G, t);
        }
        // Modal energy: what the modal forces put in and did not leave as
        // elastic energy was dissipated by modal damping.
        if let Some(f) = flex {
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
        // Energy balance.
        let (ke, pe) = mechanical_energy(model, s, &ws.omega);
        self.energy.kinetic_j = ke;
        self.energy.potential_j = pe - self.initial_potential_j;
        self.energy_scale_j = self
            .energy_scale_j
            .max(self.initial_kinetic_j - self.energy.potential_j);
        self.max_residual_j = self
            .max_residual_j
            .max(self.energy.residual(self.initial_kinetic_j).abs());
        // Settle: slow body, kinetic energy of the whole lander below that
        // of its mass at the settle speed (a footpad's micro-vibration on
        // its struts is not motion of the lander), and no footpad slipping
        // (a slow slide is not settled), for a hold time.
        let speed = model.sim.settle_speed_mps;
        let total_mass =
            s.props.mass_kg + mp * s.pads.iter().filter(|p| !p.attached).count() as f64;
        let quiet = self.touched
            && s.vel.norm() < speed
            && ws.omega.norm() < model.sim.settle_rate_radps
            && ke < 0.5 * total_mass * speed * speed
            && s.pads.iter().all(|p| p.attached || !p.contact.slipping);
        if quiet {
            let since = *self.quiet_since.get_or_insert(t);
            if t - since >= model.sim.settle_hold_s {
                self.settle_time_s = since;
                return true;
            }
        } else {
            self.quiet_since = None;
        }
        self.failed(TIP) || self.failed(BODY) || self.failed(NUMERIC)
    }

    fn finish(mut self, s: &LandingState, steps: u64) -> LandingResult {
        let settled = !self.settle_time_s.is_nan();
        // End-of-run verdict: still outside the support polygon means the
        // lander is going over.
        if !settled && !self.failed(TIP) && !self.failed(NUMERIC) && self.margin_rad < 0.0 {
            self.flag(TIP, s.t);
        }
        // Outcome::FAILURES is in the order of the mode indices TIP..NUMERIC.
        let modes = Outcome::FAILURES;
        let mut outcome = Outcome::Stable;
        let mut first_t = f64::INFINITY;
        for (k, mode) in modes.iter().enumerate() {
            if self.failed(k) && self.first[k] < first_t {
                first_t = self.first[k];
                outcome = *mode;
            }
        }
        let body_z = s.q * Vector3::z();
        let max_fraction = self
            .struts
            .iter()
            .flat_map(|l| l.iter().map(|st| st.max_stroke_fraction))
            .fold(0.0, f64::max);
        LandingResult {
            outcome,
            tip_over: self.failed(TIP),
            stroke_exceedance: self.failed(STROKE),
            body_contact: self.failed(BODY),
            over_g: self.failed(OVER_G),
            numerical_failure: self.failed(NUMERIC),
            failure_stage: self.failure_stage,
            first_failure_time_s: if first_t.is_finite() {
                first_t
            } else {
                f64::NAN
            },
            settled,
            settle_time_s: self.settle_time_s,
            max_stroke_fraction: max_fraction,
            min_stability_margin_m: self.min_margin_m,
            min_stability_margin_deg: self.min_margin_rad.to_degrees(),
            peak_cg_accel_g: self.peaks[0],
            peak_normal_accel_g: self.peaks[1],
            peak_longitudinal_accel_g: self.peaks[2],
            peak_transverse_accel_g: self.peaks[3],
            peak_lateral_accel_g: self.peaks[4],
            output_points: self.points.iter().map(|p| p.peaks).collect(),
            min_body_clearance_m: self.min_clearance_m,
            final_tilt_deg: body_z.z.clamp(-1.0, 1.0).acos().to_degrees(),
            energy_error_fraction: self.max_residual_j / self.energy_scale_j,
            energy: self.energy,
            initial_kinetic_j: self.initial_kinetic_j,
            steps,
            simulated_time_s: s.t,
            struts: self.struts,
            pads: self.pads,
        }
    }
}

/// Stages 0 to 4: state ⇒ every force of this step (and the bookkeeping of
/// contact transitions).
fn forces(
    model: &Model,
    s: &mut LandingState,
    ws: &mut Workspace,
    energy: &mut Energy,
    strut_stats: Option<&mut [[StrutStats; 3]]>,
) {
    let surface = ws.surface;
    body_frame(s, ws);
    contact_transitions(model, s, ws, &surface, energy, strut_stats);
    body_kinematics(model, s, ws);
    strut_loads(model, s, ws);
    soil_loads(model, s, ws, &surface);
}

/// Advance one step without monitoring (for tests and tools that drive the
/// state themselves).
pub fn step(model: &Model, s: &mut LandingState, ws: &mut Workspace) {
    forces(model, s, ws, &mut Energy::default(), None);
    let surface = ws.surface;
    integrate(model, s, ws, &surface);
}

/// Simulate one landing of `model`; record a time history if asked.
pub fn simulate(model: &Model, recorder: Option<&mut Recorder>) -> LandingResult {
    let mut ws = Workspace::for_model(model);
    let mut state = initial_state(model);
    run(model, &mut state, &mut ws, recorder)
}

/// Simulate from a given state with a given workspace.
pub fn run(
    model: &Model,
    s: &mut LandingState,
    ws: &mut Workspace,
    mut recorder: Option<&mut Recorder>,
) -> LandingResult {
    let surface = ws.surface;
    let mut mon = Monitor::new(model, s);
    let max_steps = (model.sim.max_time_s / model.sim.dt_s).ceil() as u64;
    let mut steps = 0;
    let mut next_record = 0.0;
    while steps < max_steps {
        forces(model, s, ws, &mut mon.energy, Some(&mut mon.struts));
        mon.book_work(ws);
        if let Some(stage) = check_loads(ws) {
            mon.failure_stage = Some(stage);
            mon.flag(NUMERIC, s.t);
            break;
        }
        let done = mon.observe(model, s, ws, &surface);
        if let Some(rec) = recorder.as_deref_mut() {
            if s.t + 1e-12 >= next_record {
                rec.sample(model, s, ws, &mon_view(&mon));
                next_record += model.sim.record_interval_s;
            }
        }
        if done {
            break;
        }
        integrate(model, s, ws, &surface);
        steps += 1;
        if !check_state(s) {
            mon.failure_stage = Some("integrate");
            mon.flag(NUMERIC, s.t);
            break;
        }
    }
    mon.finish(s, steps)
}

/// What the recorder may read of the monitor.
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
    /// Filtered acceleration at each output point in body axes, g.
    pub points_g: [Vector3<f64>; MAX_POINTS],
}

fn mon_view(m: &Monitor) -> MonitorView {
    MonitorView {
        accel_g: m.accel_g,
        energy: m.energy,
        initial_kinetic_j: m.initial_kinetic_j,
        margin_m: m.margin_m,
        margin_rad: m.margin_rad,
        clearance_m: m.clearance_m,
        points_g: std::array::from_fn(|k| m.points.get(k).map_or(Vector3::zeros(), |p| p.accel_g)),
    }
}

/// Yaw, pitch, roll (Z-Y-X) of a rotation, rad.
pub fn yaw_pitch_roll(q: &UnitQuaternion<f64>) -> [f64; 3] {
    let (roll, pitch, yaw) = Rotation3::from(*q).euler_angles();
    [yaw, pitch, roll]
}

impl Workspace {
    /// World position of pad `i` at the last evaluated step, m.
    pub fn pad_point(&self, i: usize) -> Vector3<f64> {
        self.pad_points[i]
    }
}
