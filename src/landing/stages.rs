//! The stages of one step, each `inputs ⇒ outputs`, in the order
//! `forces` calls them, then the integrator and the state guards.
//!
//! Energy bookkeeping uses the trapezoid rule on realised displacements,
//! `W += ½ (F_{n−1} + F_n) · (x_n − x_{n−1})`, which for symplectic Euler
//! matches the kinetic-energy change of a point mass exactly up to boundary
//! terms, so the balance residual measures the integration error only.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::friction::*;
use super::pad_step::*;
use super::state::{
    book_struts, mechanical_energy, omega_of, LandingState, PadGround, Surface, Workspace,
};
use crate::landing::outcome::FailureStage;
use crate::landing::outcome::{Energy, StrutStats};
use crate::model::{Model, PadDynamics, MAX_LEGS};
use crate::physics::body::{composite, MassProps};
use crate::physics::footpad::{self};
use crate::physics::gear::{self, LegPoints};
use crate::physics::soil::{ContactState, NormalLaw, Soil};
use crate::physics::strut::StrutLoad;

/// Largest move of the c.g., m, that re-expressing the body about a new
/// origin may show (round-off only; checked in debug builds).
const REORIGIN_ROUND_OFF_M: f64 = 1e-9;

/// Stage 0: (q, h) ⇒ rotation, angular velocity, body reference point.
fn body_frame(s: &LandingState, ws: &mut Workspace) {
    ws.rot = s.q.to_rotation_matrix().into_inner();
    ws.omega = omega_of(s, &ws.rot);
    ws.origin = s.pos - ws.rot * s.props.cg_m;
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
            let v = s.vel + omega.cross(&(p - s.pos));
            // Detach when the pad would pass the soil's floor within this
            // step, so that a rigid ground meets it at the surface.
            let (_, ground, rock) = ground_at(model, surface, &(p + v * model.sim.dt_s));
            let depth = ground - pad.crush_stroke_m;
            if depth > floor_under(model, i, rock, &pad.contact) {
                // Detach: the pad leaves the composite with the velocity of
                // its body point; momentum is unchanged.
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
            let (frame, ground, rock) = ground_at(model, surface, &pad.pos);
            // The pad step meets the same ground unless the pad attaches.
            ws.free_grounds[i] = Some((frame, ground, rock));
            let depth = ground - pad.crush_stroke_m;
            let rate = -frame.n.dot(&pad.vel);
            let unloaded = ws.legs[i].soil_normal_n <= 0.0;
            let relative = (pad.vel - s.vel - omega.cross(&(pad.pos - s.pos))).norm();
            let floor = floor_under(model, i, rock, &pad.contact);
            let lifted = depth < floor - LIFT_GAP_M || relative < ATTACH_SPEED_MPS;
            // Off the floor, not merely touching it unloaded: a pad resting
            // or sliding on rigid ground with no load stays a free pad.
            let off = depth < floor - OFF_FLOOR_M;
            if unloaded && rate < 0.0 && off && lifted {
                let books = (
                    &mut *energy,
                    strut_stats.as_deref_mut().map(|st| &mut st[i]),
                );
                attach(model, s, ws, i, (&rot, origin), &mut omega, books);
            }
        }
    }
    ws.omega = omega;
}

/// A free pad off the floor and moving with its body point attaches: the
/// strut work trapezoid closed at the current strokes (and the ground's and
/// the friction's last work), then a plastic impact of the pad with its
/// body point, its kinetic-energy loss booked as damping.
fn attach(
    model: &Model,
    s: &mut LandingState,
    ws: &mut Workspace,
    i: usize,
    (rot, origin): (&Matrix3<f64>, Vector3<f64>),
    omega: &mut Vector3<f64>,
    (energy, strut_stats): (&mut Energy, Option<&mut [StrutStats; 3]>),
) {
    let pad = s.pads[i];
    let rot = *rot;
    let omega_now = *omega;
    // Close the strut work trapezoid at the current strokes.
    let leg = &model.lander.legs[i];
    let at = |b: &Vector3<f64>| origin + rot * b;
    let vel = |p: Vector3<f64>| s.vel + omega_now.cross(&(p - s.pos));
    let (main, drag) = (
        at(&leg.main_upper_m),
        [at(&leg.drag_upper_m[0]), at(&leg.drag_upper_m[1])],
    );
    let points = LegPoints {
        main,
        drag,
        pad: pad.pos,
        main_v: vel(main),
        drag_v: [vel(drag[0]), vel(drag[1])],
        pad_v: pad.vel,
    };
    let kin = gear::kinematics(leg, &points);
    let hist = &mut ws.history[i];
    if hist.valid {
        // The ground's and the strut friction's work over the
        // last step (see book_work).
        energy.soil_j -= hist.ground_work_j.0;
        energy.friction_j -= hist.ground_work_j.1;
        energy.damping_j += hist.friction_work_j.iter().sum::<f64>();
        let work = hist.strut_work(&kin.rate_mps, model.sim.dt_s);
        book_struts(&work, energy, strut_stats);
    }
    hist.valid = false;
    // Attach: a plastic impact of the pad with its body point.
    let (ke0, _) = mechanical_energy(model, s, &omega_now);
    let mp = model.lander.pad_mass_kg;
    let m0 = s.props.mass_kg;
    let m1 = m0 + mp;
    let pos1 = (s.pos * m0 + pad.pos * mp) / m1;
    let vel1 = (s.vel * m0 + pad.vel * mp) / m1;
    let h1 = s.h + (s.pos - pos1).cross(&(s.vel * m0)) + (pad.pos - pos1).cross(&(pad.vel * mp));
    s.pads[i].attached = true;
    s.pads[i].rel_b = rot.transpose() * (pad.pos - origin);
    s.props = props_of(model, s);
    s.pos = origin + rot * s.props.cg_m;
    debug_assert!((s.pos - pos1).norm() < REORIGIN_ROUND_OFF_M);
    s.vel = vel1;
    s.h = h1;
    *omega = omega_of(s, &rot);
    let (ke1, _) = mechanical_energy(model, s, omega);
    energy.damping_j += ke0 - ke1;
    ws.legs[i].active = false;
    ws.free_grounds[i] = None;
}

/// The ground under a pad at `p`: the soil (the plane, or a crater's bowl
/// or rim) or a rock (rigid), with its frame (the plane's, or the local
/// tangent plane) and the pad's penetration into it along the local
/// normal, m (negative: its gap).
pub(super) fn ground_at(
    model: &Model,
    surface: &Surface,
    p: &Vector3<f64>,
) -> (Surface, f64, Option<usize>) {
    let terrain = &model.terrain;
    if terrain.rocks.is_empty() && terrain.craters.is_empty() {
        return (*surface, -surface.height(p), None);
    }
    let (xy, z) = (surface.xy(p), surface.height(p));
    // The frame of a local normal given in plane coordinates.
    let frame = |local: Vector3<f64>| {
        let n = surface.t1 * local.x + surface.t2 * local.y + surface.n * local.z;
        let t1 = (surface.t1 - n * n.dot(&surface.t1)).normalize();
        Surface {
            n,
            t1,
            t2: n.cross(&t1),
        }
    };
    let (soil, soil_depth) = if terrain.craters.is_empty() {
        (*surface, -z)
    } else {
        // The soil's surface, locally planar: depth along its normal.
        let (height, grad) = terrain.soil_surface(&xy);
        let scale = 1.0 / (1.0 + grad.norm_squared()).sqrt();
        let local = Vector3::new(-grad.x, -grad.y, 1.0) * scale;
        (frame(local), (height - z) * scale)
    };
    match terrain.rock_contact(&xy, z, soil_depth) {
        None => (soil, soil_depth, None),
        Some((k, depth, local)) => (frame(local), depth, Some(k)),
    }
}

/// The soil law a pad meets on the ground `frame`: its own soil on that
/// inclination ([`Soil::on_incline`]) under the pad tilted `tilt_rad`
/// ([`Soil::tilted`]), or rigid ground with the rock's friction on a rock.
pub(super) fn soil_under(
    model: &Model,
    i: usize,
    rock: Option<usize>,
    frame: &Surface,
    tilt_rad: f64,
) -> Soil {
    match rock {
        None => model.soil(i).on_incline(frame.n.z).tilted(tilt_rad),
        Some(_) => Soil {
            normal: NormalLaw::Rigid,
            friction_coefficient: model.terrain.rock_friction_coefficient,
            ..*model.soil(i)
        },
    }
}

/// The depth of the crater floor under a pad ([`Soil::floor_depth`]; the
/// ground's inclination does not move it): the rock's surface on a rock.
pub(super) fn floor_under(
    model: &Model,
    i: usize,
    rock: Option<usize>,
    contact: &ContactState,
) -> f64 {
    match rock {
        None => model.soil(i).floor_depth(contact),
        Some(_) => 0.0,
    }
}

/// Relative speed below which an unloaded pad re-attaches to the body, m/s.
pub const ATTACH_SPEED_MPS: f64 = 0.05;

/// Height above the soil's floor below which an unloaded pad still touches
/// it (and stays free rather than re-attaching), m: a tenth of a micron,
/// far above round-off and far below any stroke.
pub const OFF_FLOOR_M: f64 = 1e-7;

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
                ws.legs[i].modal_attach_v = u.map(|(_, du)| ws.rot * du);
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
    let dt = model.sim.dt_s;
    for (i, leg) in model.lander.legs.iter().enumerate() {
        let Some(points) = ws.legs[i].points else {
            ws.legs[i].active = false;
            continue;
        };
        let kin = gear::kinematics(leg, &points);
        let mut totals = [0.0; 3];
        let mut loads = [StrutLoad::default(); 3];
        let mut slopes = [0.0; 3];
        let mut rate_slopes = [0.0; 3];
        for j in 0..3 {
            let (load, k, c) = leg.struts[j].load_slopes(
                &mut s.pads[i].struts[j],
                kin.stroke_m[j],
                kin.rate_mps[j],
            );
            loads[j] = load;
            slopes[j] = k * dt;
            rate_slopes[j] = c;
            totals[j] = load.total();
        }
        let scratch = &mut ws.legs[i];
        scratch.kin = kin;
        scratch.loads = loads;
        scratch.slopes = slopes;
        scratch.rate_slopes = rate_slopes;
        scratch.gradients = gear::pad_gradients(leg, &kin);
        scratch.body_force_dir = scratch.gradients.map(|g| -g);
        scratch.body_moment_dir = gear::body_moments(leg, &kin, &points, &s.pos);
        // The strut friction holds the whole stroke rate: the rigid body's
        // part and what the modes add at the attach points (the rates are
        // linear in the points' velocities).
        scratch.modal_rate_mps = match model.lander.flexible {
            Some(_) => {
                let [main_v, d0, d1] = scratch.modal_attach_v;
                let modal = LegPoints {
                    main_v,
                    drag_v: [d0, d1],
                    pad_v: Vector3::zeros(),
                    ..points
                };
                gear::kinematics(leg, &modal).rate_mps
            }
            None => [0.0; 3],
        };
        // The pad's step starts from the friction the struts held last
        // step (see `forces`).
        scratch.pad_known_friction = scratch.friction_impulse;
        scratch.forces = gear::forces(leg, &kin, &totals);
        scratch.pad_force_base = scratch.forces.pad;
        scratch.active = true;
    }
}

/// Stage 5: every load but the strut friction ⇒ the body's velocity and
/// angular momentum at the end of the step (explicit).
fn body_velocity(model: &Model, s: &LandingState, ws: &mut Workspace) {
    let dt = model.sim.dt_s;
    let g = Vector3::new(0.0, 0.0, -model.gravity_mps2);
    let mut force = ws.thrust_force;
    let mut torque = (ws.thrust_point - s.pos).cross(&ws.thrust_force);
    for scratch in ws.legs.iter().filter(|l| l.active) {
        let (Some(points), f) = (scratch.points, scratch.forces) else {
            continue;
        };
        force += f.main + f.drag[0] + f.drag[1];
        torque += (points.main - s.pos).cross(&f.main)
            + (points.drag[0] - s.pos).cross(&f.drag[0])
            + (points.drag[1] - s.pos).cross(&f.drag[1]);
    }
    ws.body_force = force;
    ws.body_vel = s.vel + force * (dt / s.props.mass_kg) + g * dt;
    ws.body_h = s.h + torque * dt;
}

/// Stage 7: the solved velocities ⇒ the positions (semi-implicit Euler).
pub(crate) fn integrate(model: &Model, s: &mut LandingState, ws: &mut Workspace) {
    let dt = model.sim.dt_s;
    for i in 0..s.pads.len() {
        let scratch = &ws.legs[i];
        if !scratch.active {
            continue;
        }
        let pad = &mut s.pads[i];
        pad.vel = scratch.pad_vel;
        pad.pos += pad.vel * dt;
    }
    s.vel = ws.body_vel;
    s.pos += s.vel * dt;
    s.h = ws.body_h;
    let omega = omega_of(s, &ws.rot);
    ws.alpha = (omega - ws.omega) / dt;
    if let Some(f) = &model.lander.flexible {
        integrate_modes(f, dt, s, ws);
    }
    // The attitude turns at the angular velocity of the half-turned body
    // (implicit midpoint on the attitude, one correction): with `h` held
    // over the step, the rotational energy of a torque-free body drifts at
    // second order in dt rather than first.
    let half = UnitQuaternion::from_scaled_axis(omega * (0.5 * dt)) * s.q;
    let r_half = half.to_rotation_matrix().into_inner();
    let omega_half = omega_of(s, &r_half);
    s.q = UnitQuaternion::new_normalize(
        (UnitQuaternion::from_scaled_axis(omega_half * dt) * s.q).into_inner(),
    );
    s.t += dt;
}

/// The modal forces `Σ φ · F` of this step's strut loads on the body
/// (body axes), held over the step: exact transition of each mode.
fn integrate_modes(
    f: &crate::physics::flexible::Flexible,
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
pub(crate) fn check_loads(ws: &Workspace) -> Option<FailureStage> {
    for l in ws.legs.iter().filter(|l| l.active) {
        if !l.loads.iter().all(|x| x.total().is_finite()) {
            return Some(FailureStage::StrutLoads);
        }
        if !(l.soil_normal_n.is_finite()
            && l.soil_tangential_n.x.is_finite()
            && l.soil_tangential_n.y.is_finite())
        {
            return Some(FailureStage::SoilLoads);
        }
    }
    None
}

/// Largest c.g. or footpad distance from the touchdown point a landing can
/// reach before its state is called absurd, m: ten kilometres, far beyond
/// any slide in `max_time_s`.
pub const ABSURD_DISTANCE_M: f64 = 1e4;

/// Largest speed a landing can reach before its state is called absurd,
/// m/s: a kilometre a second, two orders above any touchdown speed.
pub const ABSURD_SPEED_MPS: f64 = 1e3;

/// Largest angular momentum before the state is called absurd, kg·m²/s: a
/// ton-class lander spinning at thousands of rad/s.
pub const ABSURD_ANGULAR_MOMENTUM: f64 = 1e12;

/// Guard after integration: a non-finite or absurd state.
pub(crate) fn check_state(s: &LandingState) -> bool {
    let absurd = |v: &Vector3<f64>, lim: f64| !finite3(v) || v.norm() > lim;
    let body_ok = !(absurd(&s.pos, ABSURD_DISTANCE_M)
        || absurd(&s.vel, ABSURD_SPEED_MPS)
        || absurd(&s.h, ABSURD_ANGULAR_MOMENTUM))
        && s.modal_q.iter().chain(&s.modal_v).all(|x| x.is_finite());
    body_ok
        && !s.pads.iter().any(|p| {
            !p.attached && (absurd(&p.pos, ABSURD_DISTANCE_M) || absurd(&p.vel, ABSURD_SPEED_MPS))
        })
}

/// Stages 0 to 4: state ⇒ every force of this step (and the bookkeeping of
/// contact transitions); the stage whose solve failed, if one did.
pub(crate) fn forces(
    model: &Model,
    s: &mut LandingState,
    ws: &mut Workspace,
    energy: &mut Energy,
    strut_stats: Option<&mut [[StrutStats; 3]]>,
) -> Result<(), FailureStage> {
    let surface = ws.surface;
    body_frame(s, ws);
    ws.free_grounds.fill(None);
    contact_transitions(model, s, ws, &surface, energy, strut_stats);
    body_kinematics(model, s, ws);
    strut_loads(model, s, ws);
    ws.grounds.fill(None);
    ws.joint_report = Default::default();
    if super::joint::step::applies(model, s, ws, &surface) {
        super::joint::step::solve(model, s, ws)?;
        commit_pads(model, s, ws);
        return Ok(());
    }
    // The pads' steps take the strut friction as a known load and the
    // friction solve then finds it; repeated with the found friction until
    // the two agree, so that each pad sticks, slides or lifts under the
    // friction its struts really carry. A pad on soil whose linear
    // response to the found friction meets its soil law (and, sliding, its
    // cone opposite the slip) within the same agreement is not stepped
    // again (`linear_response_holds`).
    // A leg whose friction agreed keeps its pad step in the next round.
    let mut reuse = [false; MAX_LEGS];
    let reuse = &mut reuse[..s.pads.len()];
    for _ in 0..FRICTION_ITERATIONS {
        pad_steps(model, s, ws, &surface, reuse)?;
        body_velocity(model, s, ws);
        friction_locks(model, s, ws)?;
        let mut agree = true;
        for (((l, leg), same), ground) in ws
            .legs
            .iter_mut()
            .zip(&model.lander.legs)
            .zip(reuse.iter_mut())
            .zip(&ws.grounds)
        {
            *same = true;
            let mut least = f64::INFINITY;
            for j in 0..3 {
                let tolerance = FRICTION_AGREEMENT * leg.struts[j].friction_n * model.sim.dt_s;
                if tolerance > 0.0 {
                    least = least.min(tolerance);
                }
                if (l.friction_impulse[j] - l.pad_known_friction[j]).abs() > tolerance {
                    *same = false;
                }
            }
            if !*same {
                *same = linear_response_holds(model, l, ground.as_ref(), least);
            }
            agree &= *same;
            if !*same {
                l.pad_known_friction = l.friction_impulse;
            }
        }
        if agree {
            break;
        }
    }
    // A pad on rigid ground that the contact set leaves passing into it
    // (a set that did not stand) is a failed solve, not a landing.
    let dt = model.sim.dt_s;
    for l in ws.legs.iter().filter(|l| l.active && l.hard_ground) {
        let end = l.depth_m - dt * l.ground.n.dot(&l.pad_vel);
        if end > l.depth_m.max(0.0) + RIGID_PENETRATION_M {
            return Err(FailureStage::ContactSet);
        }
    }
    commit_pads(model, s, ws);
    Ok(())
}

/// Keep what the pads' steps did to their memories (anchor, honeycomb),
/// and commit the soil's crater memory at the depth its law is taken at
/// with the pad's end-of-step velocity (after the strut friction), the
/// start-of-step depth moved by the change of rate ([`footpad::law_depth`]);
/// positions and velocities move in `integrate`.
fn commit_pads(model: &Model, s: &mut LandingState, ws: &Workspace) {
    let dt = model.sim.dt_s;
    for ((pad, l), ground) in s.pads.iter_mut().zip(&ws.legs).zip(&ws.grounds) {
        if !l.active {
            continue;
        }
        l.pad_next.commit(pad);
        if l.touch_inv_mass > 0.0 && l.ground.n == ws.surface.n && l.on_rock.is_none() {
            // Touched rigid ground in the sweeps: anchored where it ends
            // the step (stuck or sliding there), free if it carried nothing.
            let c = &mut pad.contact;
            let end = l.ground.xy(&(pad.pos + l.pad_vel * dt));
            let (slide, anchor) = l.pad_contact_start;
            let normal = l.ground.n.dot(&l.engage_impulse);
            if normal > 0.0 {
                let friction = (l.engage_impulse - l.ground.n * normal).norm();
                c.slide_m = slide + anchor.map_or(0.0, |a| (end - a).norm());
                c.anchor_m = end;
                c.anchored = true;
                c.slipping = friction
                    >= l.cone_impulse(normal) * (1.0 - super::internal_forces::CONE_ROUND_OFF);
            } else {
                c.slide_m = slide;
                c.anchored = false;
                c.slipping = false;
            }
        }
        if l.on_rock.is_some() {
            // On rock: the soil under the pad keeps its memory.
            continue;
        }
        // The law the pad's step solved with.
        let Some(PadGround { soil, .. }) = ground else {
            continue;
        };
        let (start_vn, vn) = (l.ground.n.dot(&l.pad_start_vel), l.ground.n.dot(&l.pad_vel));
        let depth = footpad::law_depth(l.depth_m, start_vn, dt, vn);
        let rate = -vn;
        if model.lander.pad_crush.is_none() {
            soil.normal_force(&mut pad.contact, depth, rate);
        }
        let end = ws.surface.xy(&(pad.pos + l.pad_vel * dt));
        let base = depth - pad.crush_stroke_m;
        soil.move_pad(&mut pad.contact, &mut pad.ground, end, base);
    }
}
