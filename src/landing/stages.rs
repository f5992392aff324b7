//! The stages of one step, each `inputs ⇒ outputs`, in the order
//! [`forces`] calls them, then the integrator and the state guards.
//!
//! Energy bookkeeping uses the trapezoid rule on realised displacements,
//! `W += ½ (F_{n−1} + F_n) · (x_n − x_{n−1})`, which for symplectic Euler
//! matches the kinetic-energy change of a point mass exactly up to boundary
//! terms, so the balance residual measures the integration error only.

use nalgebra::{Matrix2, Matrix3, Matrix3x2, UnitQuaternion, Vector2, Vector3};

use super::state::{
    book_struts, mechanical_energy, omega_of, BodyMotion, LandingState, PadGround, PadMemory,
    PadResponse, Surface, Workspace,
};
use crate::model::{Model, PadDynamics, MAX_LEGS};
use crate::landing::outcome::{Energy, StrutStats};
use crate::physics::body::{composite, MassProps};
use crate::physics::footpad::{self, Ground, Normal};
use crate::physics::gear::{self, LegPoints};
use crate::physics::soil::{ContactState, NormalLaw, Soil};
use crate::physics::strut::StrutLoad;

/// Stage 1: pad penetration ⇒ attached set and composite mass properties.
///
/// An unloaded pad moving away from the soil re-attaches once it moves with
/// its body point (relative speed below [`ATTACH_SPEED_MPS`]) or has risen
/// [`LIFT_GAP_M`] above the crater floor, so that the momentary unloading
/// of a pad vibrating on its struts is not mistaken for a lift-off, and a
/// pad that has lifted does not vibrate on in flight. Kinetic energy lost in the merge is booked as damping, and the
/// last half step of the leg's strut work (the trapezoid's open end) as
/// strut work.
///
/// (Long: the detach and the attach branch of one stage, each keeping
/// momentum and booking its energy.)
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
                // Close the strut work trapezoid at the current strokes.
                let leg = &model.lander.legs[i];
                let at = |b: &Vector3<f64>| origin + rot * b;
                let vel = |p: Vector3<f64>| s.vel + omega.cross(&(p - s.pos));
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
                ws.free_grounds[i] = None;
            }
        }
    }
    ws.omega = omega;
}

/// The ground under a pad at `p`: the soil (the plane, or a crater's bowl
/// or rim) or a rock (rigid), with its frame (the plane's, or the local
/// tangent plane) and the pad's penetration into it along the local
/// normal, m (negative: its gap).
fn ground_at(model: &Model, surface: &Surface, p: &Vector3<f64>) -> (Surface, f64, Option<usize>) {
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
fn soil_under(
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
fn floor_under(model: &Model, i: usize, rock: Option<usize>, contact: &ContactState) -> f64 {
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

/// Stage 4: strut loads and slopes, pad points ⇒ each free pad's step
/// (`physics::footpad`): its end-of-step velocity, the ground's normal and
/// friction forces over the step, and the strut loads at the end of the
/// step, which pad and body both receive.
fn pad_steps(
    model: &Model,
    s: &mut LandingState,
    ws: &mut Workspace,
    surface: &Surface,
    reuse: &[bool],
) -> Result<(), &'static str> {
    let gravity = Vector3::new(0.0, 0.0, -model.gravity_mps2);
    let (mp, dt) = (model.lander.pad_mass_kg, model.sim.dt_s);
    for (i, &same) in reuse.iter().enumerate() {
        if !ws.legs[i].active {
            continue;
        }
        if same {
            // Same inputs as its last pad step: the same step (the strut
            // friction's warm start is kept).
            let friction = ws.legs[i].friction_impulse;
            ws.legs[i] = ws.pad_solved[i];
            ws.legs[i].friction_impulse = friction;
            continue;
        }
        let pad = &s.pads[i];
        let PadGround {
            frame,
            depth_m: depth,
            rock,
            ref soil,
        } = *ws.grounds[i].get_or_insert_with(|| {
            let (frame, depth_m, rock) =
                ws.free_grounds[i].unwrap_or_else(|| ground_at(model, surface, &pad.pos));
            let tilt = model.lander.pad_tilt_limit_rad.map_or(0.0, |limit| {
                let axis = ws.legs[i].kin.main_axis();
                gear::pad_tilt(&model.lander.legs[i], limit, &ws.rot, &axis, &frame.n)
            });
            let soil = soil_under(model, i, rock, &frame, tilt);
            PadGround {
                frame,
                depth_m,
                rock,
                soil,
            }
        });
        let scratch = &mut ws.legs[i];
        // The step works on a copy of the pad's memories; `commit_pads`
        // keeps it.
        let mut next = PadMemory::of(pad);
        let planar = rock.is_none() && frame.n == surface.n;
        let rate = -frame.n.dot(&pad.vel);
        let xy = frame.xy(&pad.pos);
        let mut ground = Ground {
            n: frame.n,
            t: [frame.t1, frame.t2],
            depth_m: depth,
            normal_velocity_mps: -rate,
            xy_m: xy,
            // On a rock's or a crater's curved face the pad sticks at
            // velocity level (its tangent frame turns as it moves).
            anchor_m: (next.contact.anchored && planar).then_some(next.contact.anchor_m),
            friction_coefficient: soil.friction_coefficient,
            passive_n: soil.passive_resistance(depth.max(0.0)),
            hint: scratch.pad_hint,
            kink_depths_m: if soil.normal == NormalLaw::Rigid {
                [None; 2]
            } else {
                [
                    Some(next.contact.last_depth_m),
                    Some(next.contact.crater_depth_m),
                ]
            },
        };
        // The honeycomb in series with the soil is held over the step.
        let crush_force = match &model.lander.pad_crush {
            Some(law) => {
                let (force, base) = honeycomb_on_soil(model, soil, law, &mut next, depth, rate);
                ground.passive_n = soil.passive_resistance(base.max(0.0));
                Some(force)
            }
            None => None,
        };
        let leg = &model.lander.legs[i];
        let rates = scratch.kin.rate_mps;
        // The strut loads' slopes in the pad's stroke rate: tangents at the
        // start, then secants to the end of the step until they agree, so
        // that the applied load is the law's at the end of the step (a
        // tangent extrapolated across a crush load or a stop would
        // overshoot it at a pad's impact).
        let mut law_slopes = scratch.slopes;
        let mut rate_slopes = scratch.rate_slopes;
        let mut step = None;
        let mut pad_matrix = Matrix3::zeros();
        for round in 0..RATE_ITERATIONS {
            // A = m I + dt Σ κ g gᵀ, b = m v + dt (F_pad + m g) + dt Σ κ g gᵀ v.
            let mut a = Matrix3::identity() * mp;
            for j in 0..3 {
                let g = scratch.gradients[j];
                a += g * g.transpose() * (dt * (law_slopes[j] + rate_slopes[j]));
            }
            let mut pad_force = scratch.pad_force_base;
            for j in 0..3 {
                pad_force += scratch.gradients[j] * (scratch.pad_known_friction[j] / dt);
            }
            let b = a * pad.vel + (pad_force + gravity * mp) * dt;
            pad_matrix = a;
            let solved = match (crush_force, soil.normal) {
                (Some(force), _) => footpad::solve(&a, &b, dt, &ground, Normal::Law(|_, _| force)),
                (None, NormalLaw::Rigid) => footpad::solve(&a, &b, dt, &ground, HARD),
                (None, _) => {
                    let contact = next.contact;
                    let law = |d: f64, r: f64| soil.normal_force_at(&contact, d, r);
                    footpad::solve(&a, &b, dt, &ground, Normal::Law(law))
                }
            }
            .ok_or("footpad")?;
            ground.hint = solved.hint;
            let dv = solved.vel - pad.vel;
            let mut change = 0.0_f64;
            for j in 0..3 {
                let strut = &leg.struts[j];
                let dr = -scratch.gradients[j].dot(&dv);
                let (law, rate) = if dr.abs() > 1e-9 {
                    // The law at the stroke the pad's own motion reaches
                    // (on a copy of its memory) and the viscous terms at
                    // the end-of-step rate.
                    let mut memory = pad.struts[j];
                    let law = strut.law_load(&mut memory, scratch.kin.stroke_m[j] + dt * dr)
                        - scratch.loads[j].law_n;
                    let viscous = strut.rate_load(rates[j] + dr) - strut.rate_load(rates[j]);
                    let elastic = strut.elastic_damping(scratch.slopes[j]);
                    (law / dr, viscous / dr + elastic)
                } else {
                    (scratch.slopes[j], scratch.rate_slopes[j])
                };
                // At a kink of the law (a stage end, a stop) the secant
                // can cycle between the two sides: past the second round
                // each update is averaged with the last, which converges
                // on the kink like a bisection.
                let keep = if round >= 2 { 0.5 } else { 0.0 };
                let (law, rate) = (
                    keep * law_slopes[j] + (1.0 - keep) * law,
                    keep * rate_slopes[j] + (1.0 - keep) * rate,
                );
                let next = law + rate;
                let before = law_slopes[j] + rate_slopes[j];
                // The secants difference loads at strokes and rates that
                // differ by `dt dr` and `dr`, each rounded to `ε` of its
                // size: the law's and the viscous secant carry
                // `ε (|F| + κ |s| / dt + κ_v |ṡ|) / |dr|`. A change below that
                // is round-off, not a kink (without this floor a strut at
                // rest ran all the rounds on noise).
                let load = &scratch.loads[j];
                let noise = 4.0
                    * f64::EPSILON
                    * (load.law_n.abs()
                        + load.rate_n.abs()
                        + law_slopes[j].abs() * scratch.kin.stroke_m[j].abs() / dt
                        + rate_slopes[j].abs() * rates[j].abs())
                    / dr.abs().max(1e-9);
                let beyond_noise = ((next - before).abs() - noise).max(0.0);
                change = change.max(beyond_noise / next.abs().max(1.0));
                law_slopes[j] = law;
                rate_slopes[j] = rate;
            }
            step = Some(solved);
            if change < 1e-9 {
                break;
            }
        }
        let step = step.ok_or("footpad")?;
        scratch.pad_contact_start = (
            next.contact.slide_m,
            (next.contact.anchored && planar).then_some(next.contact.anchor_m),
        );
        let c = &mut next.contact;
        if !planar {
            c.anchored = false;
            c.slipping = step.slipping;
        } else if step.normal_n > 0.0 {
            if !c.anchored {
                c.anchor_m = xy;
                c.anchored = true;
            }
            if step.slipping {
                c.slide_m += (step.end_xy_m - c.anchor_m).norm();
                c.anchor_m = step.end_xy_m;
            }
            c.slipping = step.slipping;
        } else {
            c.anchored = false;
            c.slipping = false;
        }
        // The strut loads at the end of the step: F⁺ = F − κ g·(v⁺ − v).
        let dv = step.vel - pad.vel;
        for j in 0..3 {
            let dr = -scratch.gradients[j].dot(&dv);
            scratch.applied_law_n[j] = scratch.loads[j].law_n + law_slopes[j] * dr;
            scratch.applied_rate_n[j] = scratch.loads[j].rate_n + rate_slopes[j] * dr;
            scratch.applied_slopes[j] = (law_slopes[j], rate_slopes[j]);
            scratch.applied_n[j] = scratch.applied_law_n[j] + scratch.applied_rate_n[j];
        }
        scratch.forces = gear::forces(&model.lander.legs[i], &scratch.kin, &scratch.applied_n);
        scratch.pad_start_vel = pad.vel;
        scratch.ground_impulse = (frame.n * step.normal_n + frame.world(&step.tangential_n)) * dt;
        scratch.ground = frame;
        scratch.on_rock = rock;
        scratch.pad_matrix = pad_matrix;
        scratch.pad_vel = step.vel;
        scratch.pad_solved_vel = step.vel;
        scratch.pad_w = step.delassus;
        scratch.pad_delassus = Matrix3::zeros();
        scratch.pad_response = if step.normal_n <= 0.0 {
            PadResponse::Free
        } else if step.slipping {
            PadResponse::Sliding
        } else {
            PadResponse::Stuck
        };
        scratch.depth_m = depth;
        scratch.hard_ground = crush_force.is_none() && soil.normal == NormalLaw::Rigid;
        scratch.cone = (soil.friction_coefficient, ground.passive_n * dt);
        scratch.crush_stroke_m = next.crush_stroke_m;
        scratch.penetration_m = depth - next.crush_stroke_m;
        scratch.pad_tilt_rad = soil.tilt_rad;
        scratch.soil_normal_n = step.normal_n;
        scratch.soil_tangential_n = step.tangential_n;
        scratch.surface_xy_m = surface.xy(&pad.pos);
        scratch.pad_next = next;
        scratch.pad_hint = step.hint;
        scratch.pad_soil_slope = step.normal_slope;
        ws.pad_solved[i] = *scratch;
    }
    Ok(())
}

/// Most re-linearisations of the strut rate terms in one pad step.
const RATE_ITERATIONS: usize = 40;

/// The rigid ground's normal law: a constraint.
const HARD: Normal<fn(f64, f64) -> f64> = Normal::Hard;

/// The footpad honeycomb in series with the soil: the massless base between
/// them carries the same force, `F_h(c) = F_soil(d − c, ḋ − ċ)`, with `d`
/// the pad's depth, `c` the honeycomb stroke and `ċ = (c − c_prev)/dt`
/// (implicit). `F_h` rises with `c` and `F_soil` falls with it, so the root
/// is unique: bisection between the honeycomb's plastic set (no load) and the
/// stroke that lifts the base to the crater floor (no soil load). Commits
/// both memories; returns the force and the base's depth.
fn honeycomb_on_soil(
    model: &Model,
    soil: &Soil,
    law: &crate::physics::strut::StrutLaw,
    pad: &mut PadMemory,
    depth: f64,
    rate: f64,
) -> (f64, f64) {
    let dt = model.sim.dt_s;
    let c_prev = pad.crush_stroke_m;
    let lo0 = pad.crush.crushed_compression_m;
    let hi0 = depth - soil.floor_depth(&pad.contact) + 1e-9;
    let eval = |c: f64| {
        let (mut h, mut contact) = (pad.crush, pad.contact);
        let fh = law.law_load(&mut h, c);
        let fs = soil.normal_force(&mut contact, depth - c, rate - (c - c_prev) / dt);
        (fh - fs, h, contact, fs)
    };
    let c = if soil.normal == NormalLaw::Rigid {
        // The base cannot enter rigid ground: the honeycomb takes the
        // whole penetration.
        let c = depth.max(lo0);
        let mut h = pad.crush;
        let force = law.law_load(&mut h, c).max(0.0);
        pad.crush = h;
        pad.crush_stroke_m = c;
        return (force, depth - c);
    } else if hi0 <= lo0 {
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
    let (gap, h, contact, fs) = eval(c);
    pad.crush = h;
    pad.contact = contact;
    pad.crush_stroke_m = c;
    // Where the soil's dynamic term switches on the root is a jump, and
    // the series force is the honeycomb's (inside the soil's jump).
    (fs + gap.min(0.0), depth - c)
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

/// Stage 6: the strut friction, exact Coulomb: every strut with friction
/// `F` either holds (its stroke rate at the end of the step is zero, with
/// any friction load up to `F`) or slides at `F` against its stroke. The
/// friction impulses `λ ∈ [−F dt, F dt]` act on the body (mass and world
/// inertia) and on the pad (its Delassus matrix in its ground contact:
/// none when it sticks); they are found by projected Gauss–Seidel over the
/// struts, warm-started from the last step, until no stroke rate moves by
/// more than [`FRICTION_RATE_TOLERANCE_MPS`] in a sweep; sweeps that have
/// not converged are helped by a direct solve of the held rows every
/// [`DIRECT_SOLVE_EVERY`] sweeps, and an indeterminate support takes its
/// least-ground-impulse solution ([`super::internal_forces`]). A pad the
/// contact set releases gives back its step's ground impulse. A pad free
/// or sliding on rigid ground touches it within the sweeps, a contact row
/// of their own: a normal impulse `λₙ ≥ 0`, zero or ending the step at the
/// surface, and a friction impulse that sticks the pad within the cone or
/// slides it on the cone exactly opposite the slip it leaves
/// ([`slip_on_cone`]); the direct solve takes these rows with the held
/// struts. So the set does not cycle between a free pad the friction
/// pushes in and a held one the ground would have to pull, and a rigid
/// impact shared between steps (its impulse above the struts' caps `F dt`)
/// keeps the struts' and the ground's impulses consistent. The friction's
/// work (impulse times the mean stroke rate) is booked as damping with the
/// next step's work. The pad step took the last step's friction as a known
/// load, so that the ground carries it.
fn friction_locks(model: &Model, s: &LandingState, ws: &mut Workspace) -> Result<(), &'static str> {
    let dt = model.sim.dt_s;
    let inv_inertia = ws.rot * s.props.inertia_inv * ws.rot.transpose();
    let mut body = BodyMotion {
        inv_mass: 1.0 / s.props.mass_kg,
        inv_inertia,
        vel: ws.body_vel,
        omega: inv_inertia * ws.body_h,
    };
    let any = model
        .lander
        .legs
        .iter()
        .enumerate()
        .any(|(i, leg)| ws.legs[i].active && leg.struts.iter().any(|s| s.friction_n > 0.0));
    for l in ws.legs.iter_mut() {
        if !l.active {
            l.friction_impulse = [0.0; 3];
            l.friction_work_j = [0.0; 3];
        }
    }
    // Active set on the pads' ground contact: solve the struts with each
    // pad stuck, sliding or free as its step left it, then release a stuck
    // or sliding pad whose ground would have to pull, and hold a free or
    // sliding one the friction would push into the ground; repeat until the
    // set stands.
    for pass in 0..if any { CONTACT_PASSES } else { 0 } {
        body.vel = ws.body_vel;
        body.omega = body.inv_inertia * ws.body_h;
        for (i, leg) in model.lander.legs.iter().enumerate() {
            let l = &mut ws.legs[i];
            if !l.active {
                continue;
            }
            l.pad_vel = l.pad_solved_vel;
            l.engage_impulse = Vector3::zeros();
            l.touch_inv_mass = 0.0;
            // A pad sliding on rigid ground touches it in the sweeps
            // (below) like a free one, its step's impulse their warm start.
            let touching = l.hard_ground && l.pad_response == PadResponse::Sliding;
            if touching {
                l.pad_response = PadResponse::Free;
                l.engage_impulse = l.ground_impulse;
            }
            // The direction the sliding pad's ground impulse grows along.
            let n = l.ground.n;
            let normal = n.dot(&l.ground_impulse);
            let friction = l.ground_impulse - n * normal;
            let slide = if friction.norm() > 0.0 {
                n + friction.normalize() * l.cone.0
            } else {
                n
            };
            l.pad_delassus =
                l.pad_response
                    .matrix(&l.pad_w, &l.ground, l.hard_ground, &slide, l.pad_soil_slope);
            if !touching && l.pad_response == PadResponse::Free {
                // A pad the set released gives back its step's ground
                // impulse: it moves as a free pad, and the body takes what
                // its struts answer to that.
                let release = -(l.pad_w * l.ground_impulse);
                body.take(l.body_impulse(0, 0.0, &release, dt));
                l.pad_vel += release;
            }
            if l.pad_response == PadResponse::Free && l.hard_ground {
                // A free pad on rigid ground: the sweeps hold it at the
                // surface with a ground impulse of its own, a contact row
                // (complementary: no impulse, or no penetration; the
                // friction sticks it within the cone or slips on it).
                let t = Matrix3x2::from_columns(&[l.ground.t1, l.ground.t2]);
                let wnn = n.dot(&(l.pad_w * n));
                let tangent = (t.transpose() * l.pad_w * t).try_inverse();
                if let (true, Some(tangent)) = (wnn > 0.0, tangent) {
                    l.touch_inv_mass = wnn;
                    l.touch_tangent_mass = tangent;
                    l.touch_tangent_w = t.transpose() * l.pad_w * t;
                }
            }
            for j in 0..3 {
                let cap = leg.struts[j].friction_n * dt;
                if cap <= 0.0 {
                    l.friction_impulse[j] = 0.0;
                    continue;
                }
                let gp = l.gradients[j];
                let dv = l.pad_delassus * gp;
                let (f, t) = l.body_impulse(j, 1.0, &dv, dt);
                l.row_inverse_mass[j] = gp.dot(&dv)
                    + l.body_force_dir[j].dot(&f) * body.inv_mass
                    + l.body_moment_dir[j].dot(&(body.inv_inertia * t));
                let lambda = l.friction_impulse[j].clamp(-cap, cap);
                l.friction_impulse[j] = lambda;
                // The body takes λ; the pad the change from what its step
                // knew, and the body what the pad's struts answer to it.
                let moved = dv * (lambda - l.pad_known_friction[j]);
                body.take(l.body_impulse(j, lambda, &moved, dt));
                l.pad_vel += moved;
            }
        }
        let mut converged = false;
        let mut last_sweep_change = 0.0;
        // Sweeps whose correction grows past `DIVERGING` times the least
        // one since the last direct solve are diverging (a sliding pad's
        // response far from symmetric): the direct solve takes over.
        let (mut least, mut last_direct) = (f64::INFINITY, 0);
        for sweep in 0..FRICTION_SWEEPS {
            let diverging = last_sweep_change > DIVERGING * least && sweep >= last_direct + 3;
            if sweep > 0 && (sweep % DIRECT_SOLVE_EVERY == 0 || diverging) {
                let _ = super::internal_forces::solve_held(model, ws, &mut body);
                (least, last_direct) = (f64::INFINITY, sweep);
            }
            // The largest stroke-rate correction of the sweep, m/s.
            let mut change = 0.0_f64;
            for (i, leg) in model.lander.legs.iter().enumerate() {
                let l = &mut ws.legs[i];
                if !l.active {
                    continue;
                }
                if l.touch_inv_mass > 0.0 {
                    // The touch row. Normal: the end-of-step depth at most
                    // `max(d, 0)`, i.e. `nᵀv ≥ min(d, 0)/dt`, `λₙ ≥ 0`.
                    // Tangential: the impulse that stops the pad's slip if
                    // it lies in the cone `|P_t| ≤ μ λₙ`, else the one on
                    // the cone opposite the slip it leaves.
                    let n = l.ground.n;
                    let t = Matrix3x2::from_columns(&[l.ground.t1, l.ground.t2]);
                    let short = l.depth_m.min(0.0) / dt - n.dot(&l.pad_vel);
                    let old_n = n.dot(&l.engage_impulse);
                    let new_n = (old_n + short / l.touch_inv_mass).max(0.0);
                    let slip = t.transpose() * (l.pad_vel + l.pad_w * n * (new_n - old_n));
                    let old_t = t.transpose() * l.engage_impulse;
                    let stick = old_t - l.touch_tangent_mass * slip;
                    let cone = l.cone_impulse(new_n);
                    let new_t = if stick.norm() > cone {
                        // The slip without friction, and the impulse on
                        // the cone exactly opposite the slip it leaves.
                        let w = l.touch_tangent_w;
                        slip_on_cone(&w, &(slip - w * old_t), cone)
                    } else {
                        stick
                    };
                    let d = n * (new_n - old_n) + t * (new_t - old_t);
                    if d != Vector3::zeros() {
                        let dv = l.pad_w * d;
                        body.take(l.body_impulse(0, 0.0, &dv, dt));
                        l.pad_vel += dv;
                        l.engage_impulse += d;
                        change = change.max(dv.norm());
                    }
                }
                for j in 0..3 {
                    let cap = leg.struts[j].friction_n * dt;
                    if cap <= 0.0 {
                        continue;
                    }
                    let rate = l.stroke_rate(j, &body.vel, &body.omega);
                    let old = l.friction_impulse[j];
                    let new = (old + rate / l.row_inverse_mass[j]).clamp(-cap, cap);
                    let d = new - old;
                    if d != 0.0 {
                        l.friction_impulse[j] = new;
                        let dv = l.pad_delassus * l.gradients[j] * d;
                        body.take(l.body_impulse(j, d, &dv, dt));
                        l.pad_vel += dv;
                    }
                    change = change.max(d.abs() * l.row_inverse_mass[j]);
                }
            }
            last_sweep_change = change;
            least = least.min(change);
            if change <= FRICTION_RATE_TOLERANCE_MPS {
                converged = true;
                break;
            }
        }
        super::internal_forces::relax(model, ws, &mut body);
        // Indeterminate supports (four legs held) converge slowly along
        // their redundant mode: what a held strut may creep bounds what is
        // accepted.
        if !converged && last_sweep_change > FRICTION_RATE_ACCEPTED_MPS {
            // What no impulse can reach is left: accepted while it is a
            // round-off's disagreement of the held rows.
            let left = super::internal_forces::solve_held(model, ws, &mut body);
            if left > FRICTION_INCONSISTENCY_ACCEPTED_MPS {
                return Err("strut_friction");
            }
        }
        // Does the set stand? (After the last pass the set solved for is
        // kept: a change now would leave no pass to solve it.)
        if pass + 1 == CONTACT_PASSES {
            break;
        }
        let mut changed = false;
        for l in ws.legs.iter_mut().filter(|l| l.active) {
            let impulse = l.ground_impulse_with_friction();
            let n = l.ground.n;
            let normal = n.dot(&impulse);
            let next = match l.pad_response {
                PadResponse::Stuck | PadResponse::Sliding if normal < 0.0 => PadResponse::Free,
                PadResponse::Stuck if (impulse - n * normal).norm() > l.cone_impulse(normal) => {
                    PadResponse::Sliding
                }
                // (A free pad on rigid ground has its touch row: `W` is
                // positive definite; a sliding one became one.)
                same => same,
            };
            if next != l.pad_response {
                l.pad_response = next;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    // The friction's share of the strut loads, its work, and the body's
    // end-of-step motion.
    for (i, leg) in model.lander.legs.iter().enumerate() {
        let l = &mut ws.legs[i];
        if !l.active {
            continue;
        }
        // The struts' implicit loads answer the pad's velocity change.
        let dv = l.pad_vel - l.pad_solved_vel;
        for k in 0..3 {
            let dr = -l.gradients[k].dot(&dv);
            l.applied_law_n[k] += l.applied_slopes[k].0 * dr;
            l.applied_rate_n[k] += l.applied_slopes[k].1 * dr;
            l.applied_n[k] = l.applied_law_n[k] + l.applied_rate_n[k];
            ws.body_force +=
                l.body_force_dir[k] * (l.applied_slopes[k].0 + l.applied_slopes[k].1) * dr;
        }
        l.friction_work_j = [0.0; 3];
        for j in 0..3 {
            let lambda = l.friction_impulse[j];
            if lambda == 0.0 {
                continue;
            }
            let rate = l.stroke_rate(j, &body.vel, &body.omega);
            // Impulse times the mean stroke rate over the step (as the
            // ground's work): a strut that locks books its stop.
            l.friction_work_j[j] = lambda * 0.5 * (rate + l.kin.rate_mps[j]);
            l.applied_n[j] += lambda / dt;
            ws.body_force += l.body_force_dir[j] * (lambda / dt);
        }
        l.forces = gear::forces(leg, &l.kin, &l.applied_n);
        // The ground's impulse, with what it took of the friction's change
        // from the known load (`A Δv = g Δλ + ΔP`), and its work: impulse
        // times the pad's mean velocity over the step (the pad's kinetic-
        // energy change is exactly the sum of its impulses times that
        // velocity), which books a plastic impact's loss as the ground's.
        let impulse = l.ground_impulse_with_friction();
        let n = l.ground.n;
        let mean = (l.pad_vel + l.pad_start_vel) * 0.5;
        let normal = n.dot(&impulse);
        let tangential = impulse - n * normal;
        l.ground_work_j = (normal * n.dot(&mean), tangential.dot(&mean));
        // (A pad the set engaged on rigid ground carries its impulse too.)
        if l.soil_normal_n > 0.0 || l.engage_impulse != Vector3::zeros() {
            l.soil_normal_n = normal.max(0.0) / dt;
            l.soil_tangential_n = l.ground.xy(&tangential) / dt;
        }
    }
    ws.body_vel = body.vel;
    // The angular momentum of the solved rate (impulses included).
    ws.body_h = ws.rot * s.props.inertia * ws.rot.transpose() * body.omega;
    Ok(())
}

/// Most projected Gauss–Seidel sweeps of the strut friction.
const FRICTION_SWEEPS: usize = 500;

/// Sweeps between direct solves of the held rows
/// ([`super::internal_forces::solve_held`]) while the sweeps have not
/// converged.
const DIRECT_SOLVE_EVERY: usize = 25;

/// The friction impulse of a pad sliding on the cone: with `a` its slip
/// velocity under no friction and `W` its in-plane Delassus matrix, the
/// impulse `P = −s v` exactly opposite the slip `v = a + W P` it leaves,
/// on the cone `|P| = cap` (maximum dissipation). `v = (I + s W)⁻¹ a`, and
/// `s |v|` rises from at most `cap` at `s = cap/|a|` to `|W⁻¹ a|` (above
/// `cap`: the stick impulse left the cone) as `s` grows: the root by
/// bisection. (A radial projection of the stick impulse on the cone leaves
/// a slip not opposite the friction where `W` is anisotropic: a lander
/// released just below its friction angle then slid on.)
fn slip_on_cone(w: &Matrix2<f64>, a: &Vector2<f64>, cap: f64) -> Vector2<f64> {
    if cap <= 0.0 || a.norm() == 0.0 {
        return Vector2::zeros();
    }
    let slip = |s: f64| {
        (Matrix2::identity() + w * s)
            .try_inverse()
            .map_or(Vector2::zeros(), |m| m * a)
    };
    let on = |s: f64| s * slip(s).norm() - cap;
    let mut lo = cap / a.norm();
    let mut hi = 2.0 * lo;
    for _ in 0..200 {
        if on(hi) >= 0.0 {
            break;
        }
        (lo, hi) = (hi, 2.0 * hi);
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if on(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-14 * hi {
            break;
        }
    }
    let s = 0.5 * (lo + hi);
    let v = slip(s);
    // On the cone exactly (the bisection leaves `|P|` within 1e-14).
    let p = -v * s;
    if p.norm() > 0.0 {
        p * (cap / p.norm())
    } else {
        p
    }
}

/// Growth of the sweeps' correction over its least since the last direct
/// solve that calls the direct solve at once.
const DIVERGING: f64 = 10.0;

/// The strut friction solve's tolerance on the stroke rates, m/s: a
/// thousandth of the creep a held strut is allowed (1e-6 m/s).
const FRICTION_RATE_TOLERANCE_MPS: f64 = 1e-9;

/// The largest stroke-rate correction of a last sweep that is still
/// accepted, m/s: the creep a held strut is allowed.
const FRICTION_RATE_ACCEPTED_MPS: f64 = 1e-6;

/// The largest held stroke rate the held rows' least-squares solution may
/// leave, m/s: their inconsistency, which comes from the anchored pads'
/// position targets on locked legs (a drift of 5e-8 m over a 5e-4 s step
/// at this bound), never from a strut the friction fails to hold (the
/// least squares has taken out every rate an impulse can reach). Looser
/// than the 1e-6 m/s a converged sweep is held to, because it bounds a
/// different thing: the two-pad impact test leaves up to 3.4e-5 m/s on
/// 11 steps.
const FRICTION_INCONSISTENCY_ACCEPTED_MPS: f64 = 1e-4;

/// How far past rigid ground a pad may end a step, m. The footpad step
/// keeps it at the surface exactly; the strut friction's linearised
/// sliding response lets a sliding pad drift a few micrometres (3.4 µm in
/// the two-pad impact test); a pad released into the ground by a contact
/// set that did not stand goes a tenth of a millimetre and more.
const RIGID_PENETRATION_M: f64 = 1e-5;

/// Most passes of the pads' contact set under the strut friction.
const CONTACT_PASSES: usize = 6;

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
pub(crate) fn check_loads(ws: &Workspace) -> Option<&'static str> {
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
) -> Result<(), &'static str> {
    let surface = ws.surface;
    body_frame(s, ws);
    ws.free_grounds.fill(None);
    contact_transitions(model, s, ws, &surface, energy, strut_stats);
    body_kinematics(model, s, ws);
    strut_loads(model, s, ws);
    ws.grounds.fill(None);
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
            return Err("contact_set");
        }
    }
    commit_pads(model, s, ws);
    Ok(())
}

/// Whether a pad on soil answers the friction its struts found through its
/// linear response as its own step would. The friction solve moved it
/// along its Delassus matrix with the soil law's slope on the normal row
/// ([`PadResponse::matrix`]): held at its anchor if stuck (exact
/// tangentially), or sliding with its friction growing along the
/// direction it had. What that misses, the law's curvature over the
/// normal velocity change and, sliding, the turn of the slip, is
/// measured: the law's impulse at the pad's end-of-step normal velocity
/// (taken at its moved depth, [`footpad::law_depth`]) against the normal
/// impulse the response gives and, sliding, the friction impulse on the
/// cone exactly opposite the end-of-step slip against the one it gives.
/// Within `tolerance` (the struts' friction agreement, N s) the pad's
/// step is not taken again. (At a strut's seal friction the agreement is a
/// thousandth of a newton second: without this the step was taken again
/// for most pads on soil after each change of the struts' friction, for a
/// correction within the same tolerance.)
fn linear_response_holds(
    model: &Model,
    l: &super::LegScratch,
    ground: Option<&PadGround>,
    tolerance: f64,
) -> bool {
    let Some(ground) = ground else {
        return false;
    };
    // (A footpad honeycomb in series with the soil, rigid ground and a
    // free pad are stepped again as before.)
    if !l.active
        || l.hard_ground
        || l.pad_response == PadResponse::Free
        || model.lander.pad_crush.is_some()
        || !tolerance.is_finite()
    {
        return false;
    }
    let dt = model.sim.dt_s;
    let n = l.ground.n;
    let vn = n.dot(&l.pad_vel);
    let law = end_of_step_law(l, &ground.soil, dt);
    let impulse = l.ground_impulse_with_friction();
    let normal = n.dot(&impulse);
    if (law - normal).abs() > tolerance {
        return false;
    }
    if l.pad_response == PadResponse::Stuck {
        return true;
    }
    // Sliding: the slip relative to the stick target (the anchor the step
    // started from, if any), and the friction on the cone opposite it.
    let target = l.pad_contact_start.1.map_or(Vector3::zeros(), |a| {
        l.ground.world(&((a - l.surface_xy_m) / dt))
    });
    let slip = l.pad_vel - n * vn - target;
    if slip.norm() == 0.0 {
        return false;
    }
    let cap = l.cone.0 * law + l.cone.1;
    let on_cone = -slip.normalize() * cap;
    (impulse - n * normal - on_cone).norm() <= tolerance
}

/// The soil law's impulse over the step at the pad's end-of-step normal
/// velocity, taken at its moved depth ([`footpad::law_depth`]) on the
/// memory the step started from, N s.
fn end_of_step_law(l: &super::LegScratch, soil: &Soil, dt: f64) -> f64 {
    let n = l.ground.n;
    let vn = n.dot(&l.pad_vel);
    let depth = footpad::law_depth(l.depth_m, n.dot(&l.pad_start_vel), dt, vn);
    dt * soil.normal_force_at(&l.pad_next.contact, depth, -vn)
}

/// Most rounds of the pads' steps and the strut friction solve in a step.
const FRICTION_ITERATIONS: usize = 4;

/// The friction impulses the pads' steps took agree with the solved ones
/// within this fraction of `F dt`.
const FRICTION_AGREEMENT: f64 = 1e-2;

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
                c.slipping = friction >= l.cone_impulse(normal) * (1.0 - 1e-9);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The touch row's slip on the cone: on the cone, and exactly opposite
    /// the slip it leaves, for an anisotropic in-plane Delassus matrix;
    /// for an isotropic one, the closed form `P = −cap â`.
    #[test]
    fn a_touch_sliding_on_the_cone_opposes_the_slip_it_leaves() {
        let w = Matrix2::new(0.3, 0.12, 0.12, 0.05);
        let a = Vector2::new(0.8, -0.3);
        let cap = 0.5;
        // The stick impulse is outside the cone: the case slips.
        assert!((w.try_inverse().unwrap() * a).norm() > cap);
        let p = slip_on_cone(&w, &a, cap);
        assert!((p.norm() - cap).abs() < 1e-12);
        let v = a + w * p;
        let cross = p.x * v.y - p.y * v.x;
        assert!(cross.abs() < 1e-9 * p.norm() * v.norm(), "{p} {v}");
        assert!(p.dot(&v) < 0.0);
        // A radial projection of the stick impulse is not opposite its slip.
        let stick = -(w.try_inverse().unwrap() * a);
        let radial = stick * (cap / stick.norm());
        let u = a + w * radial;
        assert!((radial.x * u.y - radial.y * u.x).abs() > 1e-3 * cap * u.norm());
        // Isotropic: opposite the free slip.
        let p = slip_on_cone(&(Matrix2::identity() * 0.2), &a, cap);
        assert!((p + a.normalize() * cap).norm() < 1e-12);
    }

    /// A pad on soil ends its step with the normal impulse of its soil law
    /// at its end-of-step velocity and, sliding, the friction on its cone
    /// opposite its slip, within the struts' friction agreement, whether
    /// its step was taken again for the friction its struts found or its
    /// linear response answered it ([`linear_response_holds`]): the `mars`
    /// lander on a 12° slope at 0.5 m/s, its struts at their seal friction,
    /// over its first 1.5 s. Only steps whose [`FRICTION_ITERATIONS`]
    /// rounds all end in disagreement, or whose pad the contact set turned
    /// from stuck to sliding (its friction along the stick impulse, not yet
    /// opposite its slip), keep an unchecked response: stuck, 1 of 1334
    /// steps here, missing by 1.5x the agreement; sliding, 15 of 1394.
    /// (Taking every disagreeing pad's step again, as before the response
    /// was checked: 8 stuck steps, missing by up to 13x, and 15 sliding.)
    #[test]
    fn a_pad_on_soil_ends_its_step_on_its_law_and_its_cone() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/mars.toml");
        let sets = [
            "terrain.slope_deg=12".to_string(),
            "touchdown.horizontal_velocity_mps=0.5".to_string(),
        ];
        let (_, model) = crate::load_model(&path, &sets).unwrap();
        let mut s = crate::landing::initial_state(&model);
        let mut ws = Workspace::for_model(&model);
        let dt = model.sim.dt_s;
        let tolerance = FRICTION_AGREEMENT * 100.0 * dt;
        assert_eq!(model.lander.legs[0].struts[0].friction_n, 100.0);
        let (mut checked, mut over, mut worst) = ([0; 2], [0; 2], [0.0_f64; 2]);
        for _ in 0..(1.5 / dt) as usize {
            forces(&model, &mut s, &mut ws, &mut Energy::default(), None).unwrap();
            for (l, ground) in ws.legs.iter().zip(&ws.grounds) {
                let Some(ground) = ground else { continue };
                if !l.active || l.pad_response == PadResponse::Free || l.hard_ground {
                    continue;
                }
                let law = end_of_step_law(l, &ground.soil, dt);
                // The normal impulse the step applied and booked.
                let mut miss = (law - l.soil_normal_n * dt).abs();
                if l.pad_response == PadResponse::Sliding {
                    // The booked friction against the cone's, opposite
                    // the slip from the anchor the step started at.
                    let v = Vector2::new(l.ground.t1.dot(&l.pad_vel), l.ground.t2.dot(&l.pad_vel));
                    let target = l
                        .pad_contact_start
                        .1
                        .map_or(Vector2::zeros(), |a| (a - l.surface_xy_m) / dt);
                    let slip = v - target;
                    let cone = -slip.normalize() * (l.cone.0 * law + l.cone.1);
                    miss = miss.max((l.soil_tangential_n * dt - cone).norm());
                }
                let k = usize::from(l.pad_response == PadResponse::Sliding);
                over[k] += usize::from(miss > tolerance);
                worst[k] = worst[k].max(miss);
                checked[k] += 1;
            }
            integrate(&model, &mut s, &mut ws);
        }
        assert!(
            checked[0] > 1000 && checked[1] > 1000,
            "{checked:?} stuck, sliding steps"
        );
        let [stuck, sliding] = [0, 1].map(|k| (over[k], checked[k], worst[k]));
        assert!(
            stuck.0 * 500 <= stuck.1 && stuck.2 <= 2.0 * tolerance,
            "{stuck:?}: stuck pad steps missing their law by more than {tolerance:.1e} N s, of all, \
             the worst miss"
        );
        assert!(
            sliding.0 * 50 <= sliding.1,
            "{sliding:?}: sliding pad steps missing their law or cone by more than {tolerance:.1e} \
             N s, of all, the worst miss"
        );
    }
}
