//! Stage 4 of the step: each free pad's implicit step on the ground
//! ([`crate::physics::footpad`]) under its struts' loads, and the footpad
//! honeycomb in series with the soil.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::stages::*;
use super::state::{
    LandingState, LegScratch, Pad, PadGround, PadMemory, PadResponse, Surface, Workspace,
};
use crate::landing::outcome::FailureStage;
use crate::model::Model;
use crate::physics::footpad::{self, Ground, Normal};
use crate::physics::gear::{self, LegKinematics};
use crate::physics::soil::{ContactState, NormalLaw, Soil};
use crate::physics::strut::StrutLaw;

/// Margin, m, above the floor depth at which the crush bisection's upper
/// end starts, so its bracket holds a root that lies on the floor.
const CRUSH_BRACKET_M: f64 = 1e-9;

/// Bracket width, m, at which the crush-stroke bisection stops (the
/// round-off of strokes of metres).
const CRUSH_BISECTION_M: f64 = 1e-12;

/// Relative change of the struts' secant slopes, beyond their round-off,
/// at which the pad's secant rounds stop.
const SECANT_CONVERGED: f64 = 1e-9;

/// Least stroke-rate change, m/s, a secant is differenced over; below it
/// the tangents stand in (and the noise estimate divides by it).
const MIN_SECANT_RATE_MPS: f64 = 1e-9;

/// Stage 4: strut loads and slopes, pad points ⇒ each free pad's step
/// (`physics::footpad`): its end-of-step velocity, the ground's normal and
/// friction forces over the step, and the strut loads at the end of the
/// step, which pad and body both receive.
pub(super) fn pad_steps(
    model: &Model,
    s: &mut LandingState,
    ws: &mut Workspace,
    surface: &Surface,
    reuse: &[bool],
) -> Result<(), FailureStage> {
    let dt = model.sim.dt_s;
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
            let ground = ws.free_grounds[i].unwrap_or_else(|| ground_at(model, surface, &pad.pos));
            ground_under(model, i, ground, (&ws.rot, &ws.legs[i].kin))
        });
        let scratch = &mut ws.legs[i];
        // The step works on a copy of the pad's memories; `commit_pads`
        // keeps it.
        let mut next = PadMemory::of(pad);
        let planar = rock.is_none() && frame.n == surface.n;
        let rate = -frame.n.dot(&pad.vel);
        let xy = frame.xy(&pad.pos);
        let mut ground = ground_of(
            &frame,
            depth,
            soil,
            &next,
            planar,
            (rate, xy),
            scratch.pad_hint,
        );
        // The honeycomb in series with the soil is held over the step.
        let crush_force = model.lander.pad_crush.as_ref().map(|law| {
            let (force, base) = honeycomb_on_soil(model, soil, law, &mut next, depth, rate);
            ground.passive_n = soil.passive_resistance(base.max(0.0));
            force
        });
        let (step, law_slopes, rate_slopes, pad_matrix) = pad_rounds(
            model,
            i,
            pad,
            scratch,
            &mut ground,
            soil,
            (crush_force, &next.contact),
        )?;
        scratch.pad_contact_start = (
            next.contact.slide_m,
            (next.contact.anchored && planar).then_some(next.contact.anchor_m),
        );
        let held = (step.normal_n > 0.0, step.slipping);
        advance_contact(&mut next.contact, held, planar, (xy, step.end_xy_m));
        end_of_step_loads(
            model,
            i,
            scratch,
            step.vel - pad.vel,
            (law_slopes, rate_slopes),
        );
        scratch.pad_start_vel = pad.vel;
        scratch.ground_impulse = (frame.n * step.normal_n + frame.world(&step.tangential_n)) * dt;
        scratch.ground = frame;
        scratch.on_rock = rock;
        scratch.pad_matrix = pad_matrix;
        scratch.pad_vel = step.vel;
        scratch.pad_solved_vel = step.vel;
        scratch.pad_w = step.delassus;
        scratch.pad_delassus = Matrix3::zeros();
        scratch.pad_response = PadResponse::after(&step);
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
pub(super) const RATE_ITERATIONS: usize = 40;

/// The rigid ground's normal law: a constraint.
pub(super) const HARD: Normal<fn(f64, f64) -> f64> = Normal::Hard;

/// The footpad honeycomb in series with the soil: the massless base between
/// them carries the same force, `F_h(c) = F_soil(d − c, ḋ − ċ)`, with `d`
/// the pad's depth, `c` the honeycomb stroke and `ċ = (c − c_prev)/dt`
/// (implicit). `F_h` rises with `c` and `F_soil` falls with it, so the root
/// is unique: bisection between the honeycomb's plastic set (no load) and the
/// stroke that lifts the base to the crater floor (no soil load). Commits
/// both memories; returns the force and the base's depth.
pub(super) fn honeycomb_on_soil(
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
    let hi0 = depth - soil.floor_depth(&pad.contact) + CRUSH_BRACKET_M;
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
            if hi - lo < CRUSH_BISECTION_M {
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

/// The pad's ground for its step: the frame, depth and soil under it, its
/// anchor on plane ground (on a rock's or a crater's curved face the pad
/// sticks at velocity level: its tangent frame turns as it moves), its
/// friction and passive resistance, and the soil law's kinks.
fn ground_of(
    frame: &Surface,
    depth: f64,
    soil: &Soil,
    next: &PadMemory,
    planar: bool,
    (rate, xy): (f64, Vector2<f64>),
    hint: footpad::Hint,
) -> Ground {
    Ground {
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
        hint,
        kink_depths_m: if soil.normal == NormalLaw::Rigid {
            [None; 2]
        } else {
            [
                Some(next.contact.last_depth_m),
                Some(next.contact.crater_depth_m),
            ]
        },
    }
}

/// A pad step's end: the step, the law and rate slopes it ended on and the
/// pad's matrix `A`.
type PadRounds = (footpad::PadStep, [f64; 3], [f64; 3], Matrix3<f64>);

/// The pad's implicit step in rounds: the strut loads' slopes in the pad's
/// stroke rate, tangents at the start, then secants to the end of the
/// step until they agree, so that the applied load is the law's at the
/// end of the step (a tangent extrapolated across a crush load or a stop
/// would overshoot it at a pad's impact). Returns the step, the law and
/// rate slopes it ended on and the pad's matrix `A`.
fn pad_rounds(
    model: &Model,
    i: usize,
    pad: &Pad,
    scratch: &LegScratch,
    ground: &mut Ground,
    soil: &Soil,
    (crush_force, contact): (Option<f64>, &ContactState),
) -> Result<PadRounds, FailureStage> {
    let gravity = Vector3::new(0.0, 0.0, -model.gravity_mps2);
    let (mp, dt) = (model.lander.pad_mass_kg, model.sim.dt_s);
    let leg = &model.lander.legs[i];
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
            (Some(force), _) => footpad::solve(&a, &b, dt, ground, Normal::Law(|_, _| force)),
            (None, NormalLaw::Rigid) => footpad::solve(&a, &b, dt, ground, HARD),
            (None, _) => {
                let law = |d: f64, r: f64| soil.normal_force_at(contact, d, r);
                footpad::solve(&a, &b, dt, ground, Normal::Law(law))
            }
        }
        .ok_or(FailureStage::Footpad)?;
        ground.hint = solved.hint;
        let dv = solved.vel - pad.vel;
        let mut change = 0.0_f64;
        for j in 0..3 {
            let strut = &leg.struts[j];
            let dr = -scratch.gradients[j].dot(&dv);
            let (law, rate) = strut_secant(strut, pad, scratch, j, dr, dt);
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
            let noise = secant_noise(scratch, j, (law_slopes[j], rate_slopes[j]), dr, dt);
            let beyond_noise = ((next - before).abs() - noise).max(0.0);
            change = change.max(beyond_noise / next.abs().max(1.0));
            law_slopes[j] = law;
            rate_slopes[j] = rate;
        }
        step = Some(solved);
        if change < SECANT_CONVERGED {
            break;
        }
    }
    let step = step.ok_or(FailureStage::Footpad)?;
    Ok((step, law_slopes, rate_slopes, pad_matrix))
}

/// The pad's stick-slip memory after its step: anchored where it sticks
/// on plane ground, its slide booked as it slips, released off the
/// ground; on a curved face only its slipping. `loaded`: whether the
/// ground carried it; `end_xy`: where the step leaves it in plane.
pub(super) fn advance_contact(
    c: &mut ContactState,
    (loaded, slipping): (bool, bool),
    planar: bool,
    (xy, end_xy): (Vector2<f64>, Vector2<f64>),
) {
    if !planar {
        c.anchored = false;
        c.slipping = slipping;
    } else if loaded {
        if !c.anchored {
            c.anchor_m = xy;
            c.anchored = true;
        }
        if slipping {
            c.slide_m += (end_xy - c.anchor_m).norm();
            c.anchor_m = end_xy;
        }
        c.slipping = slipping;
    } else {
        c.anchored = false;
        c.slipping = false;
    }
}

/// The pad's ground, soil and tilt (its joint's limit against the ground
/// normal) at the ground (frame, depth, rock) under it.
pub(super) fn ground_under(
    model: &Model,
    i: usize,
    (frame, depth_m, rock): (Surface, f64, Option<usize>),
    (rot, kin): (&Matrix3<f64>, &LegKinematics),
) -> PadGround {
    let tilt = model.lander.pad_tilt_limit_rad.map_or(0.0, |limit| {
        let axis = kin.main_axis();
        gear::pad_tilt(&model.lander.legs[i], limit, rot, &axis, &frame.n)
    });
    let soil = soil_under(model, i, rock, &frame, tilt);
    PadGround {
        frame,
        depth_m,
        rock,
        soil,
    }
}

/// The strut loads at the end of the step, `F⁺ = F − κ g·(v⁺ − v)` for the
/// pad's velocity change `dv`, and the leg's forces from them.
fn end_of_step_loads(
    model: &Model,
    i: usize,
    scratch: &mut LegScratch,
    dv: Vector3<f64>,
    (law_slopes, rate_slopes): ([f64; 3], [f64; 3]),
) {
    for j in 0..3 {
        let dr = -scratch.gradients[j].dot(&dv);
        scratch.applied_law_n[j] = scratch.loads[j].law_n + law_slopes[j] * dr;
        scratch.applied_rate_n[j] = scratch.loads[j].rate_n + rate_slopes[j] * dr;
        scratch.applied_slopes[j] = (law_slopes[j], rate_slopes[j]);
        scratch.applied_n[j] = scratch.applied_law_n[j] + scratch.applied_rate_n[j];
    }
    scratch.forces = gear::forces(&model.lander.legs[i], &scratch.kin, &scratch.applied_n);
}

/// Strut `j`'s law and rate slopes over the pad's stroke-rate change `dr`:
/// the law at the stroke the pad's own motion reaches (on a copy of its
/// memory) and the viscous terms at the end-of-step rate, as secants; the
/// tangents when `dr` is too small to difference.
fn strut_secant(
    strut: &StrutLaw,
    pad: &Pad,
    scratch: &LegScratch,
    j: usize,
    dr: f64,
    dt: f64,
) -> (f64, f64) {
    let rates = scratch.kin.rate_mps;
    if dr.abs() > MIN_SECANT_RATE_MPS {
        let mut memory = pad.struts[j];
        let law =
            strut.law_load(&mut memory, scratch.kin.stroke_m[j] + dt * dr) - scratch.loads[j].law_n;
        let viscous = strut.rate_load(rates[j] + dr) - strut.rate_load(rates[j]);
        let elastic = strut.elastic_damping(scratch.slopes[j]);
        (law / dr, viscous / dr + elastic)
    } else {
        (scratch.slopes[j], scratch.rate_slopes[j])
    }
}

/// The round-off of strut `j`'s secants at slopes `(law, rate)`: they
/// difference loads at strokes and rates that differ by `dt dr` and `dr`,
/// each rounded to `ε` of its size, so they carry
/// `ε (|F| + κ |s| / dt + κ_v |ṡ|) / |dr|`.
fn secant_noise(scratch: &LegScratch, j: usize, (law, rate): (f64, f64), dr: f64, dt: f64) -> f64 {
    let load = &scratch.loads[j];
    4.0 * f64::EPSILON
        * (load.law_n.abs()
            + load.rate_n.abs()
            + law.abs() * scratch.kin.stroke_m[j].abs() / dt
            + rate.abs() * scratch.kin.rate_mps[j].abs())
        / dr.abs().max(MIN_SECANT_RATE_MPS)
}
