//! Stages 4 to 6 as one solve ([`super`]): every free pad's ground
//! contact and friction and every strut's load and Coulomb friction, with
//! the body's and the pads' end-of-step velocities, in one convex problem
//! per step. The struts are backward Euler at both ends (their law at the
//! end-of-step stroke, their damping at the end-of-step rate, the body's
//! end as the pad's), so a strut held by its friction holds the body and
//! the pad at once.
//!
//! Taken for a lander on rigid soil (its rocks rigid too) with no footpad
//! honeycomb: the landers the staggered solve could not carry (legs locked
//! by friction on four feet). A lander on a soil law goes through the
//! staggered stages until the soil laws join this solve (issue 40).

use nalgebra::{Matrix3, Vector2, Vector3, Vector6};

use super::{Contact, Law, Normal, PadBlock, Problem, StrutRow};
use crate::landing::outcome::FailureStage;
use crate::landing::stages::ground_at;
use crate::landing::state::{LandingState, PadGround, PadMemory, Surface, Workspace};
use crate::model::{Model, MAX_LEGS};
use crate::physics::gear;
use crate::physics::soil::NormalLaw;
use crate::physics::strut::{StrutLaw, StrutState};

/// A strut's load over the step at its end-of-step stroke rate: the law at
/// `s + dt ṡ` (on a copy of its memory) and the damping at `ṡ`, with the
/// elastic damping of the regime the step starts in.
struct StrutLoadLaw<'m> {
    law: &'m StrutLaw,
    memory: StrutState,
    stroke_m: f64,
    elastic: f64,
    dt: f64,
}

impl StrutLoadLaw<'_> {
    /// The load's law and rate parts at stroke rate `rate`, N.
    fn parts(&self, rate: f64) -> (f64, f64, f64) {
        let mut memory = self.memory;
        let (law, k) = self
            .law
            .law_load_tangent(&mut memory, self.stroke_m + self.dt * rate);
        let viscous = self.law.rate_load(rate) + self.elastic * rate;
        let slope = k * self.dt + self.law.rate_slope(rate) + self.elastic;
        (law, viscous, slope)
    }
}

impl Law for StrutLoadLaw<'_> {
    fn at(&self, rate: f64) -> (f64, f64) {
        let (law, viscous, slope) = self.parts(rate);
        (self.dt * (law + viscous), self.dt * slope)
    }
}

/// Whether this step's free pads all stand on rigid ground with no
/// honeycomb (the joint solve's domain for now); takes each active pad's
/// ground on the way.
pub(in crate::landing) fn applies(
    model: &Model,
    s: &LandingState,
    ws: &mut Workspace,
    surface: &Surface,
) -> bool {
    // Rigid soil under every pad (rocks are rigid too); a lander on a soil
    // law keeps the staggered stages, even where a pad stands on a rock.
    if model.lander.pad_crush.is_some()
        || (0..s.pads.len()).any(|i| model.soil(i).normal != NormalLaw::Rigid)
    {
        return false;
    }
    let mut any = false;
    for i in 0..s.pads.len() {
        if !ws.legs[i].active {
            continue;
        }
        let pad = &s.pads[i];
        // (Rigid soil and rocks: every pad's ground is rigid.)
        ws.grounds[i].get_or_insert_with(|| {
            let g = ws.free_grounds[i].unwrap_or_else(|| ground_at(model, surface, &pad.pos));
            crate::landing::pad_step::ground_under(model, i, g, (&ws.rot, &ws.legs[i].kin))
        });
        any = true;
    }
    any
}

/// The joint step: the problem built from the stages before, solved, and
/// its velocities, loads and impulses written where stages 4 to 6 leave
/// theirs.
pub(in crate::landing) fn solve(
    model: &Model,
    s: &mut LandingState,
    ws: &mut Workspace,
) -> Result<(), FailureStage> {
    let dt = model.sim.dt_s;
    let g = Vector3::new(0.0, 0.0, -model.gravity_mps2);
    let inertia = ws.rot * s.props.inertia * ws.rot.transpose();
    let laws = load_laws(model, s, ws);
    let mut problem = build(model, s, ws, &laws, inertia)?;
    problem.prepare().map_err(|_| FailureStage::ContactSolve)?;
    let omega_now = ws.omega;
    let body_now = Vector6::new(
        s.vel.x,
        s.vel.y,
        s.vel.z,
        omega_now.x,
        omega_now.y,
        omega_now.z,
    );
    let warm = std::array::from_fn(|i| s.pads.get(i).map_or(Vector3::zeros(), |p| p.vel));
    problem.start(Some((body_now, warm)));
    let (impulses, report) = problem.solve().map_err(|_| FailureStage::ContactSolve)?;
    ws.joint_report = report;
    let body = problem.body;
    let (v_end, w_end) = (
        Vector3::new(body[0], body[1], body[2]),
        Vector3::new(body[3], body[4], body[5]),
    );
    ws.body_vel = v_end;
    ws.body_h = inertia * w_end;
    ws.body_force = (v_end - s.vel) * (s.props.mass_kg / dt) - g * s.props.mass_kg;
    for i in 0..s.pads.len() {
        if problem.pads[i].active {
            write_leg(
                model,
                s,
                ws,
                i,
                (&problem, &impulses, &laws),
                (v_end, w_end),
            );
        }
    }
    Ok(())
}

/// Each active leg's struts' load laws over the step.
fn load_laws<'m>(
    model: &'m Model,
    s: &LandingState,
    ws: &Workspace,
) -> [[Option<StrutLoadLaw<'m>>; 3]; MAX_LEGS] {
    let dt = model.sim.dt_s;
    let mut laws: [[Option<StrutLoadLaw>; 3]; MAX_LEGS] = Default::default();
    for (i, leg) in model.lander.legs.iter().enumerate() {
        let l = &ws.legs[i];
        if !l.active {
            continue;
        }
        for (j, law) in laws[i].iter_mut().enumerate() {
            *law = Some(StrutLoadLaw {
                law: &leg.struts[j],
                memory: s.pads[i].struts[j],
                stroke_m: l.kin.stroke_m[j],
                elastic: leg.struts[j].elastic_damping(l.slopes[j]),
                dt,
            });
        }
    }
    laws
}

/// The step's problem: the body's free motion (gravity and thrust: the
/// struts of free pads are rows) and each free pad's block.
fn build<'a>(
    model: &Model,
    s: &LandingState,
    ws: &Workspace,
    laws: &'a [[Option<StrutLoadLaw>; 3]; MAX_LEGS],
    inertia: nalgebra::Matrix3<f64>,
) -> Result<Problem<'a>, FailureStage> {
    let dt = model.sim.dt_s;
    let g = Vector3::new(0.0, 0.0, -model.gravity_mps2);
    let torque = (ws.thrust_point - s.pos).cross(&ws.thrust_force);
    let vel = s.vel + ws.thrust_force * (dt / s.props.mass_kg) + g * dt;
    let h = s.h + torque * dt;
    let omega = ws.rot * s.props.inertia_inv * ws.rot.transpose() * h;
    let free = Vector6::new(vel.x, vel.y, vel.z, omega.x, omega.y, omega.z);
    let mp = model.lander.pad_mass_kg;
    let mut problem = Problem::new(s.props.mass_kg, inertia, free);
    for (i, leg) in model.lander.legs.iter().enumerate() {
        let l = &ws.legs[i];
        let Some(PadGround {
            frame,
            depth_m,
            rock,
            soil,
        }) = ws.grounds[i].filter(|_| l.active)
        else {
            continue;
        };
        let pad = &s.pads[i];
        let planar = frame.n == ws.surface.n && rock.is_none();
        let anchored = pad.contact.anchored && planar;
        let target_t = if anchored {
            (pad.contact.anchor_m - frame.xy(&pad.pos)) / dt
        } else {
            Vector2::zeros()
        };
        let passive = soil.passive_resistance(depth_m.max(0.0)) * dt;
        let mut struts = [StrutRow::default(); 3];
        for (j, row) in struts.iter_mut().enumerate() {
            *row = StrutRow {
                j_pad: -l.gradients[j],
                j_vel: -l.body_force_dir[j],
                j_omega: -l.body_moment_dir[j],
                offset: l.modal_rate_mps[j],
                bound: leg.struts[j].friction_n * dt,
                compliance: 0.0,
                load: laws[i][j].as_ref().map(|law| law as &dyn Law),
            };
        }
        problem.pads[i] = PadBlock {
            active: true,
            mass: Matrix3::identity() * mp,
            free: pad.vel + g * dt,
            struts,
            contact: Contact {
                n: frame.n,
                t: [frame.t1, frame.t2],
                normal: Normal::Rigid {
                    target: depth_m.min(0.0) / dt,
                },
                mu: soil.friction_coefficient,
                passive,
                target_t,
                compliance_n: 0.0,
                compliance_t: 0.0,
                // The first round's cone: last step's normal load.
                bound: soil.friction_coefficient * l.soil_normal_n.max(0.0) * dt + passive,
            },
        };
    }
    Ok(problem)
}

/// Leg `i`'s share of the solution: its pad's velocity, its struts'
/// end-of-step loads and friction with their work, its ground impulse and
/// work, and its pad's stick-slip memory.
fn write_leg(
    model: &Model,
    s: &LandingState,
    ws: &mut Workspace,
    i: usize,
    (problem, impulses, laws): (
        &Problem,
        &super::Impulses,
        &[[Option<StrutLoadLaw>; 3]; MAX_LEGS],
    ),
    (v_end, w_end): (Vector3<f64>, Vector3<f64>),
) {
    let dt = model.sim.dt_s;
    let leg = &model.lander.legs[i];
    let pad = &s.pads[i];
    let Some(PadGround {
        frame,
        depth_m,
        rock,
        soil,
    }) = ws.grounds[i]
    else {
        return;
    };
    let l = &mut ws.legs[i];
    let pad_vel = problem.pad_vel[i];
    l.pad_start_vel = pad.vel;
    l.pad_vel = pad_vel;
    for (j, load) in laws[i].iter().enumerate() {
        let rate = l.stroke_rate_at(j, &pad_vel, &v_end, &w_end) + l.modal_rate_mps[j];
        let (law, viscous, _) = load.as_ref().map_or((0.0, 0.0, 0.0), |k| k.parts(rate));
        // The friction impulse, compression positive (it opposes
        // the stroke rate).
        let friction = -impulses.strut[i][j];
        l.friction_impulse[j] = friction;
        l.friction_work_j[j] = friction * 0.5 * (rate + l.kin.rate_mps[j]);
        l.applied_law_n[j] = law;
        l.applied_rate_n[j] = viscous;
        l.applied_n[j] = law + viscous + friction / dt;
    }
    l.forces = gear::forces(leg, &l.kin, &l.applied_n);
    // The ground's impulse and its work (impulse times the pad's mean
    // velocity over the step).
    let impulse = impulses.ground[i];
    let normal = frame.n.dot(&impulse);
    let tangential = impulse - frame.n * normal;
    let mean = (pad_vel + pad.vel) * 0.5;
    l.ground_impulse = impulse;
    l.engage_impulse = Vector3::zeros();
    l.touch_inv_mass = 0.0;
    l.ground_work_j = (normal * frame.n.dot(&mean), tangential.dot(&mean));
    l.soil_normal_n = normal.max(0.0) / dt;
    l.soil_tangential_n = frame.xy(&tangential) / dt;
    l.ground = frame;
    l.on_rock = rock;
    l.depth_m = depth_m;
    l.hard_ground = true;
    let contact = &problem.pads[i].contact;
    l.cone = (contact.mu, contact.passive);
    l.penetration_m = depth_m - pad.crush_stroke_m;
    l.crush_stroke_m = pad.crush_stroke_m;
    l.pad_tilt_rad = soil.tilt_rad;
    l.surface_xy_m = ws.surface.xy(&pad.pos);
    // The pad's stick-slip memory, as a pad step leaves it.
    let mut next = PadMemory::of(pad);
    let planar = frame.n == ws.surface.n && rock.is_none();
    let slipping = normal > 0.0
        && tangential.norm()
            >= l.cone_impulse(normal.max(0.0))
                * (1.0 - crate::landing::internal_forces::CONE_ROUND_OFF);
    let end = frame.xy(&(pad.pos + pad_vel * dt));
    crate::landing::pad_step::advance_contact(
        &mut next.contact,
        (normal > 0.0, slipping),
        planar,
        (frame.xy(&pad.pos), end),
    );
    l.pad_next = next;
}
