//! The state of one landing (small, `Clone`), its touchdown value, and the
//! scratch workspace reused by every step.
//!
//! The composite rigid body (center body plus every footpad attached to it)
//! is carried as its c.g. position and velocity, its attitude quaternion and
//! its angular momentum about the c.g. in world axes; the angular velocity
//! is derived, `ω = R I⁻¹ Rᵀ h`. Carrying `h` makes free flight conserve
//! linear and angular momentum to round-off. Each footpad in contact (or
//! every footpad, with `footpad.dynamics = "free"`) is a 3-DOF point mass.

use nalgebra::{Matrix2, Matrix3, Rotation3, UnitQuaternion, Vector2, Vector3};

use crate::landing::outcome::{Energy, StrutStats};
use crate::model::{initial_attitude, Model, PadDynamics};
use crate::physics::body::{composite, MassProps};
use crate::physics::flexible::MAX_MODES;
use crate::physics::gear::{LegForces, LegKinematics, LegPoints};
use crate::physics::soil::{ContactState, GroundRecord, Soil};
use crate::physics::strut::{StrutLoad, StrutState};
pub use crate::physics::terrain::Surface;

/// One footpad and its leg's plastic memory.
#[derive(Debug, Clone, Copy, Default)]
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
    /// The footprints the pad left in the ground.
    pub ground: GroundRecord,
}

/// What a pad's step changes of the pad (its contact and honeycomb
/// memories), kept in the step's scratch until the step commits: the rest
/// of the pad (its footprints above all) is not copied with every pad step.
#[derive(Debug, Clone, Copy, Default)]
pub struct PadMemory {
    /// Soil contact memory.
    pub contact: ContactState,
    /// Footpad honeycomb memory.
    pub crush: StrutState,
    /// Footpad honeycomb stroke, m.
    pub crush_stroke_m: f64,
}

impl PadMemory {
    /// The memories of `pad`.
    pub fn of(pad: &Pad) -> PadMemory {
        PadMemory {
            contact: pad.contact,
            crush: pad.crush,
            crush_stroke_m: pad.crush_stroke_m,
        }
    }

    /// Write the memories back into `pad`.
    pub fn commit(&self, pad: &mut Pad) {
        pad.contact = self.contact;
        pad.crush = self.crush;
        pad.crush_stroke_m = self.crush_stroke_m;
    }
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
    /// The pad's tilt from the ground normal beyond its joint's limit, rad
    /// (0 on a free joint and on a rock).
    pub pad_tilt_rad: f64,
    /// Footpad honeycomb stroke, m.
    pub crush_stroke_m: f64,
    /// Soil normal force, N.
    pub soil_normal_n: f64,
    /// Soil tangential force (surface axes), N.
    pub soil_tangential_n: Vector2<f64>,
    /// Pad in-plane position (surface axes), m.
    pub surface_xy_m: Vector2<f64>,
    /// The frame of the ground the pad's step met: the plane's, or a
    /// rock's tangent plane.
    pub(crate) ground: Surface,
    /// The rock the pad's step met, if any.
    pub on_rock: Option<usize>,
    /// Whether this leg's struts and soil were evaluated this step.
    pub active: bool,
    /// Pad force per unit load of each strut ([`crate::physics::gear::pad_gradients`]).
    pub gradients: [Vector3<f64>; 3],
    /// Implicit slope of each strut load in its stroke rate over the step,
    /// `κ = k_t dt + ∂F/∂ṡ`, N·s/m.
    pub slopes: [f64; 3],
    /// Each strut load's tangent slope in its stroke rate at the start of
    /// the step, N·s/m.
    pub rate_slopes: [f64; 3],
    /// Strut loads at the end of the step, as applied to pad and body, N.
    pub applied_n: [f64; 3],
    /// Their path-dependent (law) part, N.
    pub applied_law_n: [f64; 3],
    /// Their viscous part, N.
    pub applied_rate_n: [f64; 3],
    /// Pad velocity at the end of the step (world), m/s.
    pub pad_vel: Vector3<f64>,
    /// The pad's velocity change per unit impulse in its ground contact
    /// this step (world), 1/kg.
    pub pad_delassus: Matrix3<f64>,
    /// Force on the body per unit compressive load of each strut (world).
    pub body_force_dir: [Vector3<f64>; 3],
    /// Moment about the c.g. per unit compressive load of each strut (world).
    pub body_moment_dir: [Vector3<f64>; 3],
    /// The part of each strut's stroke rate that the body's modes give (its
    /// attach points' modal velocities), held over the step as the modes
    /// are advanced explicitly; zero on a rigid body, m/s.
    pub modal_rate_mps: [f64; 3],
    /// The modal velocities of the main and drag attach points at the
    /// start of the step (world), m/s.
    pub modal_attach_v: [Vector3<f64>; 3],
    /// Strut friction impulses of the step, N·s (compression positive).
    pub friction_impulse: [f64; 3],
    /// The friction impulses the pad's step took as known, N·s.
    pub pad_known_friction: [f64; 3],
    /// Inverse mass of each strut's friction row, 1/kg.
    pub row_inverse_mass: [f64; 3],
    /// Work of each strut's friction over the step (dissipated), J.
    pub friction_work_j: [f64; 3],
    /// The pad force of the strut loads without their friction, N.
    pub pad_force_base: Vector3<f64>,
    /// The pad's memories as its step left them (to commit).
    pub pad_next: PadMemory,
    /// The pad's slide and stick anchor before its step (a pad that touches
    /// rigid ground in the friction sweeps takes its anchor and slide from
    /// where the sweeps leave it, not from where its step did).
    pub pad_contact_start: (f64, Option<Vector2<f64>>),
    /// The pad solve's unknowns last step, where this step's roots start.
    pub pad_hint: crate::physics::footpad::Hint,
    /// How the soil's normal impulse answers the pad's normal velocity
    /// this step, N·s per m/s (zero on rigid ground).
    pub pad_soil_slope: f64,
    /// Each strut load's slopes (law, viscous) in its stroke rate over the
    /// step, as the pad's step linearised them, N·s/m.
    pub applied_slopes: [(f64, f64); 3],
    /// Pad velocity at the start of the step (world), m/s.
    pub pad_start_vel: Vector3<f64>,
    /// The ground's impulse on the pad over the step (world), N·s.
    pub ground_impulse: Vector3<f64>,
    /// The ground impulse on a pad that touches rigid ground within the
    /// friction sweeps (world), N·s: normal and friction (see
    /// `touch_inv_mass`).
    pub engage_impulse: Vector3<f64>,
    /// A pad free or sliding on rigid ground touches it within the strut
    /// friction's sweeps, a contact row of its own: the inverse of its normal row's
    /// mass, `nᵀ W n`, 1/kg (zero: no touch row).
    pub touch_inv_mass: f64,
    /// The touch row's in-plane mass, `(Tᵀ W T)⁻¹` over the ground's axes
    /// `T = [t₁ t₂]`, kg: the tangential impulse that stops the pad's
    /// slip.
    pub touch_tangent_mass: Matrix2<f64>,
    /// Its inverse, `Tᵀ W T`, 1/kg.
    pub touch_tangent_w: Matrix2<f64>,
    /// The pad's step matrix `A` (world), kg.
    pub pad_matrix: Matrix3<f64>,
    /// Its inverse, the pad's Delassus matrix `W` (world), 1/kg.
    pub pad_w: Matrix3<f64>,
    /// The pad velocity its step solved for, before the strut friction, m/s.
    pub pad_solved_vel: Vector3<f64>,
    /// How the pad answers a strut friction impulse.
    pub pad_response: PadResponse,
    /// Penetration at the start of the step, m.
    pub depth_m: f64,
    /// Whether the ground is rigid (a constraint).
    pub hard_ground: bool,
    /// The friction cone: coefficient and passive impulse, N·s.
    pub cone: (f64, f64),
    /// Work of the ground's normal and friction forces on the pad over the
    /// step (impulse times mean velocity; negative: dissipated), J.
    pub ground_work_j: (f64, f64),
}

/// The center body's motion as the strut friction solve moves it within
/// the step: velocity and angular velocity (world), with the inverse mass
/// and world inverse inertia it takes impulses through.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BodyMotion {
    /// 1/kg.
    pub inv_mass: f64,
    /// World inverse inertia about the c.g., 1/(kg·m²).
    pub inv_inertia: Matrix3<f64>,
    /// Velocity of the c.g., m/s.
    pub vel: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub omega: Vector3<f64>,
}

impl BodyMotion {
    /// Take an impulse: force `f` (N·s) and moment `t` about the c.g.
    /// (N·m·s), as [`LegScratch::body_impulse`] gives them.
    pub fn take(&mut self, (f, t): (Vector3<f64>, Vector3<f64>)) {
        self.vel += f * self.inv_mass;
        self.omega += self.inv_inertia * t;
    }
}

/// How a pad answers an impulse of its struts' friction within the step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum PadResponse {
    /// Off the ground: freely.
    #[default]
    Free,
    /// Sliding: along the surface only.
    Sliding,
    /// Stuck: not at all (the ground takes it).
    Stuck,
}

impl PadResponse {
    /// How the pad left its step: off the ground, sliding or stuck.
    pub fn after(step: &crate::physics::footpad::PadStep) -> PadResponse {
        if step.normal_n <= 0.0 {
            PadResponse::Free
        } else if step.slipping {
            PadResponse::Sliding
        } else {
            PadResponse::Stuck
        }
    }

    /// The pad's velocity change per unit impulse given its Delassus
    /// matrix `w` on the surface `s`: on rigid ground (`hard`) a sliding
    /// pad keeps its normal velocity and a stuck one all of it; on soil the
    /// normal is a force law, so the pad moves along it freely (a sliding
    /// pad in every direction, a stuck one along the normal only).
    ///
    /// A sliding pad takes the change of its normal impulse `ΔPₙ` with its
    /// friction, `ΔP = d ΔPₙ`, `d = n + μ f̂` (`f̂` the direction of its
    /// friction), `Δv = W (q + d ΔPₙ)`: on rigid ground `nᵀ Δv = 0` gives
    /// `Δv = (W − W d nᵀ W / nᵀ W d) q`; on soil, whose normal impulse
    /// answers the normal velocity as `ΔPₙ = −κ nᵀ Δv` (`κ` the soil's
    /// slope, [`PadStep::normal_slope`]), `Δv = (W − κ W d nᵀ W / (1 +
    /// κ nᵀ W d)) q`, which tends to the rigid one as `κ` grows. A pad stuck
    /// in soil is held in the plane and answers along the normal the same
    /// way with `d = n`.
    ///
    /// [`PadStep::normal_slope`]: crate::physics::footpad::PadStep::normal_slope
    pub(crate) fn matrix(
        self,
        w: &Matrix3<f64>,
        s: &Surface,
        hard: bool,
        slide: &Vector3<f64>,
        soil_slope: f64,
    ) -> Matrix3<f64> {
        // `w` with the velocity along the columns of `c` held.
        let held = |c: &[Vector3<f64>]| -> Matrix3<f64> {
            let mut out = *w;
            for (k, ck) in c.iter().enumerate() {
                // Sequential projection (exact for the orthogonal axes here,
                // since each step keeps the earlier ones held).
                let _ = k;
                let wc = out * ck;
                let d = ck.dot(&wc);
                if d > 0.0 {
                    out -= wc * wc.transpose() / d;
                }
            }
            out
        };
        // `w` with the normal impulse answering along `d` with slope `κ`.
        let soil = |d: &Vector3<f64>, kappa: f64| -> Matrix3<f64> {
            let wd = w * d;
            let den = 1.0 + kappa * s.n.dot(&wd);
            if kappa > 0.0 && den > 0.0 {
                w - wd * (s.n.transpose() * w) * (kappa / den)
            } else {
                *w
            }
        };
        match (self, hard) {
            (PadResponse::Free, _) => *w,
            (PadResponse::Sliding, false) => soil(slide, soil_slope),
            (PadResponse::Sliding, true) => {
                let wd = w * slide;
                let nw = s.n.transpose() * w;
                let den = s.n.dot(&wd);
                if den > 0.0 {
                    w - wd * nw / den
                } else {
                    held(&[s.n])
                }
            }
            (PadResponse::Stuck, true) => Matrix3::zeros(),
            (PadResponse::Stuck, false) => {
                let mut out = soil(&s.n, soil_slope);
                for c in [s.t1, s.t2] {
                    let wc = out * c;
                    let d = c.dot(&wc);
                    if d > 0.0 {
                        out -= wc * (c.transpose() * out) / d;
                    }
                }
                out
            }
        }
    }
}

impl LegScratch {
    /// The ground's impulse on the pad over the step, with what it takes of
    /// the strut friction's change from the load the pad's step knew
    /// (`A Δv = g Δλ + ΔP`), N·s.
    pub fn ground_impulse_with_friction(&self) -> Vector3<f64> {
        if self.pad_response == PadResponse::Free {
            // Only what the ground gave it touching in the sweeps.
            return self.engage_impulse;
        }
        let mut strut = Vector3::zeros();
        for j in 0..3 {
            strut += self.gradients[j] * (self.friction_impulse[j] - self.pad_known_friction[j]);
        }
        self.ground_impulse + self.pad_matrix * (self.pad_delassus * strut) - strut
    }

    /// The impulse (force, moment about the c.g.) the body receives when
    /// strut `j` takes a friction impulse `amount` and the pad's velocity
    /// changes by `dv` with it: the unit load itself, less the change of
    /// the struts' implicit loads, `−κ_k dt g_k·dv`, which the body takes
    /// as the pad does.
    pub fn body_impulse(
        &self,
        j: usize,
        amount: f64,
        dv: &Vector3<f64>,
        dt: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (mut f, mut t) = (
            self.body_force_dir[j] * amount,
            self.body_moment_dir[j] * amount,
        );
        for k in 0..3 {
            let (law, rate) = self.applied_slopes[k];
            let load = -(law + rate) * dt * self.gradients[k].dot(dv);
            f += self.body_force_dir[k] * load;
            t += self.body_moment_dir[k] * load;
        }
        (f, t)
    }

    /// Strut `j`'s stroke rate at the end of the step with the pad at its
    /// solved velocity, the body at `(vel, omega)` and its modes as they
    /// started the step, m/s.
    pub fn stroke_rate(&self, j: usize, vel: &Vector3<f64>, omega: &Vector3<f64>) -> f64 {
        self.stroke_rate_at(j, &self.pad_vel, vel, omega) + self.modal_rate_mps[j]
    }

    /// Strut `j`'s stroke rate with the pad at `pad` and the rigid body at
    /// `(vel, omega)` (or their changes: it is linear), m/s.
    pub fn stroke_rate_at(
        &self,
        j: usize,
        pad: &Vector3<f64>,
        vel: &Vector3<f64>,
        omega: &Vector3<f64>,
    ) -> f64 {
        -(self.gradients[j].dot(pad)
            + self.body_force_dir[j].dot(vel)
            + self.body_moment_dir[j].dot(omega))
    }

    /// The friction cone's impulse under a normal impulse `normal`, N·s.
    pub fn cone_impulse(&self, normal: f64) -> f64 {
        self.cone.0 * normal + self.cone.1
    }
}

/// Bookkeeping carried from one step to the next, per leg: the previous
/// evaluation's displacements and forces, for the trapezoid work.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct LegHistory {
    pub valid: bool,
    pub rate_mps: [f64; 3],
    pub law_n: [f64; 3],
    pub rate_n: [f64; 3],
    pub crush_stroke_m: f64,
    pub normal_n: f64,
    pub ground_work_j: (f64, f64),
    pub friction_work_j: [f64; 3],
}

impl LegHistory {
    /// Work `(law, rate)` of each strut's applied loads over the last step,
    /// J: the load times the mean of the stroke rates at the step's start
    /// (stored) and end (`rate`), times the step. Every velocity is
    /// updated by its step's impulse, so impulse times mean velocity is
    /// exactly each point's kinetic-energy change, impacts included.
    pub fn strut_work(&self, rate: &[f64; 3], dt: f64) -> [(f64, f64); 3] {
        std::array::from_fn(|j| {
            let ds = 0.5 * (rate[j] + self.rate_mps[j]) * dt;
            (self.law_n[j] * ds, self.rate_n[j] * ds)
        })
    }
}

/// Book strut work into the energy terms and, when given, the per-strut
/// totals.
pub(crate) fn book_struts(
    work: &[(f64, f64); 3],
    energy: &mut Energy,
    stats: Option<&mut [StrutStats; 3]>,
) {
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

/// The ground under a pad over one step: its frame, the pad's depth, the
/// rock it is on, and the soil law on that ground. The pad does not move
/// within the step, so every round of its step meets the same ground.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PadGround {
    pub frame: Surface,
    pub depth_m: f64,
    pub rock: Option<usize>,
    pub soil: Soil,
}

/// Scratch reused by every step of a landing (and across landings).
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    /// Per leg.
    pub legs: Vec<LegScratch>,
    /// Each leg as its pad step left it (before the strut friction), so
    /// that a later round of the step can reuse a leg whose friction agreed.
    pub(crate) pad_solved: Vec<LegScratch>,
    pub(crate) history: Vec<LegHistory>,
    pub(crate) pad_points: Vec<Vector3<f64>>,
    /// The ground under each pad this step, once taken.
    pub(crate) grounds: Vec<Option<PadGround>>,
    /// The ground under each free pad where the contact transitions left
    /// it this step (frame, penetration, rock), for its pad step.
    pub(crate) free_grounds: Vec<Option<(Surface, f64, Option<usize>)>>,
    /// Rotation body to world.
    pub rot: Matrix3<f64>,
    /// Angular velocity, world, rad/s.
    pub omega: Vector3<f64>,
    /// Body reference point, world, m.
    pub origin: Vector3<f64>,
    /// Net non-gravity force on the composite, N.
    pub body_force: Vector3<f64>,
    /// How this step's joint solve went (iterations, rounds, residual),
    /// when the step took it ([`super::joint::step`]).
    pub joint_report: crate::landing::joint::Report,
    /// The composite's c.g. velocity at the end of the step, m/s.
    pub body_vel: Vector3<f64>,
    /// Its angular momentum at the end of the step, kg·m²/s.
    pub body_h: Vector3<f64>,
    /// Angular acceleration of the last step, world, rad/s².
    pub alpha: Vector3<f64>,
    /// Modal accelerations of the last step.
    pub modal_accel: [f64; MAX_MODES],
    /// Work of the modal forces over the last step, J.
    pub modal_work_j: f64,
    pub(crate) thrust_point: Vector3<f64>,
    pub(crate) thrust_force: Vector3<f64>,
    pub(crate) surface: Surface,
}

impl Workspace {
    /// Size the scratch for `model`.
    pub fn for_model(model: &Model) -> Workspace {
        let n = model.lander.legs.len();
        Workspace {
            legs: vec![LegScratch::default(); n],
            pad_solved: vec![LegScratch::default(); n],
            history: vec![LegHistory::default(); n],
            pad_points: vec![Vector3::zeros(); n],
            grounds: vec![None; n],
            free_grounds: vec![None; n],
            surface: Surface::new(&model.terrain),
            ..Default::default()
        }
    }

    /// Make this workspace ready for a new landing of `model`, keeping its
    /// allocations when the leg count matches.
    pub fn reset(&mut self, model: &Model) {
        let n = model.lander.legs.len();
        self.legs.clear();
        self.legs.resize(n, LegScratch::default());
        self.pad_solved.clear();
        self.pad_solved.resize(n, LegScratch::default());
        self.history.clear();
        self.history.resize(n, LegHistory::default());
        self.pad_points.clear();
        self.pad_points.resize(n, Vector3::zeros());
        self.grounds.clear();
        self.grounds.resize(n, None);
        self.free_grounds.clear();
        self.free_grounds.resize(n, None);
        self.surface = Surface::new(&model.terrain);
        self.rot = Matrix3::zeros();
        self.omega = Vector3::zeros();
        self.origin = Vector3::zeros();
        self.body_force = Vector3::zeros();
        self.alpha = Vector3::zeros();
        self.modal_accel = [0.0; MAX_MODES];
        self.modal_work_j = 0.0;
        self.thrust_point = Vector3::zeros();
        self.thrust_force = Vector3::zeros();
    }

    /// World position of pad `i` at the last evaluated step, m.
    pub fn pad_point(&self, i: usize) -> Vector3<f64> {
        self.pad_points[i]
    }
}

/// Build the touchdown state: attitude and velocity as configured, the
/// lowest footpad just touching the ground (the plane or a rock).
pub fn initial_state(model: &Model) -> LandingState {
    let l = &model.lander;
    let surface = Surface::new(&model.terrain);
    let q = initial_attitude(&model.touchdown, &model.terrain.normal());
    let rot = q.to_rotation_matrix();
    let attached = l.pad_dynamics == PadDynamics::Attached;
    // Each pad's height above the ground under it (the plane, or a rock's
    // top).
    let lowest = l
        .legs
        .iter()
        .map(|leg| {
            let p = rot * leg.pad_m;
            surface.height(&p) - model.terrain.ground_height(&surface.xy(&p))
        })
        .fold(f64::INFINITY, f64::min);
    // Reference point placed so that the lowest pad just touches.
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
                ground: GroundRecord::default(),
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

    /// Mass (kg) and c.g. (m, world) of the whole lander: the composite
    /// and every free footpad.
    pub fn whole_cg(&self, pad_mass_kg: f64) -> (f64, Vector3<f64>) {
        let mut m = self.props.mass_kg;
        let mut first = self.pos * m;
        for p in self.pads.iter().filter(|p| !p.attached) {
            m += pad_mass_kg;
            first += p.pos * pad_mass_kg;
        }
        (m, first / m)
    }
}

/// Angular velocity from the angular momentum, world, rad/s.
pub(crate) fn omega_of(s: &LandingState, rot: &Matrix3<f64>) -> Vector3<f64> {
    rot * (s.props.inertia_inv * (rot.transpose() * s.h))
}

/// Kinetic and potential energy of the whole lander, J.
pub(crate) fn mechanical_energy(
    model: &Model,
    s: &LandingState,
    omega: &Vector3<f64>,
) -> (f64, f64) {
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

/// Yaw, pitch, roll (Z-Y-X) of a rotation, rad.
pub fn yaw_pitch_roll(q: &UnitQuaternion<f64>) -> [f64; 3] {
    let (roll, pitch, yaw) = Rotation3::from(*q).euler_angles();
    [yaw, pitch, roll]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sliding pad's response to a strut impulse `q` is the pad's own
    /// (`A Δv = q + ΔP`) with the ground's impulse change along
    /// `d = n + μ f̂`: on rigid ground the normal velocity does not change;
    /// on soil the normal impulse answers as `ΔPₙ = −κ nᵀ Δv`, and a very
    /// stiff soil is the rigid ground. A stuck pad in soil keeps its plane
    /// velocity and answers along the normal the same way.
    #[test]
    fn pad_responses_keep_the_contact_law_to_first_order() {
        let (s, tilt) = (25f64.to_radians().sin(), 25f64.to_radians().cos());
        let surface = Surface {
            n: Vector3::new(s, 0.0, tilt),
            t1: Vector3::new(tilt, 0.0, -s),
            t2: Vector3::y(),
        };
        let a = Matrix3::new(9.0, 1.0, 2.0, 1.0, 7.0, 0.5, 2.0, 0.5, 11.0);
        let w = a.try_inverse().unwrap();
        let d = surface.n + (surface.t1 * 0.6 + surface.t2 * 0.8) * 0.9;
        let q = Vector3::new(0.3, -1.2, 0.7);
        let ground = |m: Matrix3<f64>| a * (m * q) - q;
        let along = |p: Vector3<f64>| p.cross(&d).norm() / (p.norm() * d.norm());
        // Rigid ground.
        let m = PadResponse::Sliding.matrix(&w, &surface, true, &d, 0.0);
        assert!(surface.n.dot(&(m * q)).abs() < 1e-12);
        assert!(along(ground(m)) < 1e-12);
        // Soil of slope κ.
        let kappa = 40.0;
        let m = PadResponse::Sliding.matrix(&w, &surface, false, &d, kappa);
        let dp = ground(m);
        assert!(along(dp) < 1e-12);
        let dpn = dp.dot(&surface.n) / d.dot(&surface.n);
        assert!((dpn + kappa * surface.n.dot(&(m * q))).abs() < 1e-12);
        // A very stiff soil is rigid ground.
        let stiff = PadResponse::Sliding.matrix(&w, &surface, false, &d, 1e12);
        let rigid = PadResponse::Sliding.matrix(&w, &surface, true, &d, 0.0);
        assert!((stiff - rigid).norm() < 1e-9);
        // Stuck in soil: no plane motion, the normal on the soil's slope.
        let m = PadResponse::Stuck.matrix(&w, &surface, false, &d, kappa);
        let dv = m * q;
        assert!(dv.dot(&surface.t1).abs() < 1e-12 && dv.dot(&surface.t2).abs() < 1e-12);
        assert!((ground(m).dot(&surface.n) + kappa * surface.n.dot(&dv)).abs() < 1e-12);
    }
}
