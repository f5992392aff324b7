//! Stage 6 of the step: the struts' exact Coulomb friction, solved with
//! the pads' linear response (projected Gauss–Seidel, a direct solve of
//! the held rows, the least-ground-impulse relaxation of
//! [`super::internal_forces`]), and the rounds between it and the pads'
//! steps ([`linear_response_holds`]).

use nalgebra::{Matrix2, Matrix3x2, Vector2, Vector3};

use super::state::{BodyMotion, LandingState, PadGround, PadResponse, Workspace};
use crate::landing::outcome::FailureStage;
use crate::model::Model;
use crate::physics::footpad::{self};
use crate::physics::gear::{self};
use crate::physics::soil::Soil;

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
pub(super) fn friction_locks(
    model: &Model,
    s: &LandingState,
    ws: &mut Workspace,
) -> Result<(), FailureStage> {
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
        start_pass(model, ws, &mut body, dt);
        let (converged, last_sweep_change) = sweep_rows(model, ws, &mut body, dt);
        super::internal_forces::relax(model, ws, &mut body);
        // Indeterminate supports (four legs held) converge slowly along
        // their redundant mode: what a held strut may creep bounds what is
        // accepted.
        if !converged && last_sweep_change > FRICTION_RATE_ACCEPTED_MPS {
            // What no impulse can reach is left: accepted while it is a
            // round-off's disagreement of the held rows.
            let left = super::internal_forces::solve_held(model, ws, &mut body);
            if left > FRICTION_INCONSISTENCY_ACCEPTED_MPS {
                return Err(FailureStage::StrutFriction);
            }
        }
        // Does the set stand? (After the last pass the set solved for is
        // kept: a change now would leave no pass to solve it.)
        if pass + 1 == CONTACT_PASSES || !contact_set_changed(ws) {
            break;
        }
    }
    book_friction(model, ws, &body, dt);
    ws.body_vel = body.vel;
    // The angular momentum of the solved rate (impulses included).
    ws.body_h = ws.rot * s.props.inertia * ws.rot.transpose() * body.omega;
    Ok(())
}

/// One pass's start: each active pad's response in its contact (its
/// Delassus matrix; a released pad's ground impulse given back; a free pad
/// on rigid ground's touch row), and each strut row's inverse mass and
/// warm start, the body and pad moved by it.
fn start_pass(model: &Model, ws: &mut Workspace, body: &mut BodyMotion, dt: f64) {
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
}

/// The projected Gauss–Seidel sweeps over the touch rows and the strut
/// rows, with a direct solve of the held rows every
/// [`DIRECT_SOLVE_EVERY`] sweeps or on divergence: whether the sweeps
/// converged, and the last sweep's largest stroke-rate correction, m/s.
fn sweep_rows(model: &Model, ws: &mut Workspace, body: &mut BodyMotion, dt: f64) -> (bool, f64) {
    let mut converged = false;
    let mut last_sweep_change = 0.0;
    // Sweeps whose correction grows past `DIVERGING` times the least
    // one since the last direct solve are diverging (a sliding pad's
    // response far from symmetric): the direct solve takes over.
    let (mut least, mut last_direct) = (f64::INFINITY, 0);
    for sweep in 0..FRICTION_SWEEPS {
        let diverging = last_sweep_change > DIVERGING * least && sweep >= last_direct + 3;
        if sweep > 0 && (sweep % DIRECT_SOLVE_EVERY == 0 || diverging) {
            let _ = super::internal_forces::solve_held(model, ws, body);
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
                change = change.max(touch_row(l, body, dt));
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
    (converged, last_sweep_change)
}

/// A touch row of a pad on rigid ground: the velocity change of its
/// correction, m/s (0 when none).
fn touch_row(l: &mut super::LegScratch, body: &mut BodyMotion, dt: f64) -> f64 {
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
        return dv.norm();
    }
    0.0
}

/// Release a stuck or sliding pad whose ground would have to pull, and
/// let a stuck pad whose impulse left its cone slide: whether the set
/// changed.
fn contact_set_changed(ws: &mut Workspace) -> bool {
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
    changed
}

/// The friction's share of the strut loads and of the body's force, its
/// work, and the ground's impulse and work at the solved velocities.
fn book_friction(model: &Model, ws: &mut Workspace, body: &BodyMotion, dt: f64) {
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
}

/// Most projected Gauss–Seidel sweeps of the strut friction.
pub(super) const FRICTION_SWEEPS: usize = 500;

/// Sweeps between direct solves of the held rows
/// ([`super::internal_forces::solve_held`]) while the sweeps have not
/// converged.
pub(super) const DIRECT_SOLVE_EVERY: usize = 25;

/// The friction impulse of a pad sliding on the cone: with `a` its slip
/// velocity under no friction and `W` its in-plane Delassus matrix, the
/// impulse `P = −s v` exactly opposite the slip `v = a + W P` it leaves,
/// on the cone `|P| = cap` (maximum dissipation). `v = (I + s W)⁻¹ a`, and
/// `s |v|` rises from at most `cap` at `s = cap/|a|` to `|W⁻¹ a|` (above
/// `cap`: the stick impulse left the cone) as `s` grows: the root by
/// bisection. (A radial projection of the stick impulse on the cone leaves
/// a slip not opposite the friction where `W` is anisotropic: a lander
/// released just below its friction angle then slid on.)
pub(super) fn slip_on_cone(w: &Matrix2<f64>, a: &Vector2<f64>, cap: f64) -> Vector2<f64> {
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
pub(super) const DIVERGING: f64 = 10.0;

/// The strut friction solve's tolerance on the stroke rates, m/s: a
/// thousandth of the creep a held strut is allowed (1e-6 m/s).
pub(super) const FRICTION_RATE_TOLERANCE_MPS: f64 = 1e-9;

/// The largest stroke-rate correction of a last sweep that is still
/// accepted, m/s: the creep a held strut is allowed.
pub(super) const FRICTION_RATE_ACCEPTED_MPS: f64 = 1e-6;

/// The largest held stroke rate the held rows' least-squares solution may
/// leave, m/s: their inconsistency, which comes from the anchored pads'
/// position targets on locked legs (a drift of 5e-8 m over a 5e-4 s step
/// at this bound), never from a strut the friction fails to hold (the
/// least squares has taken out every rate an impulse can reach). Looser
/// than the 1e-6 m/s a converged sweep is held to, because it bounds a
/// different thing: the two-pad impact test leaves up to 3.4e-5 m/s on
/// 11 steps.
pub(super) const FRICTION_INCONSISTENCY_ACCEPTED_MPS: f64 = 1e-4;

/// How far past rigid ground a pad may end a step, m. The footpad step
/// keeps it at the surface exactly; the strut friction's linearised
/// sliding response lets a sliding pad drift a few micrometres (3.4 µm in
/// the two-pad impact test); a pad released into the ground by a contact
/// set that did not stand goes a tenth of a millimetre and more.
pub(super) const RIGID_PENETRATION_M: f64 = 1e-5;

/// Most passes of the pads' contact set under the strut friction.
pub(super) const CONTACT_PASSES: usize = 6;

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
pub(super) fn linear_response_holds(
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
pub(super) fn end_of_step_law(l: &super::LegScratch, soil: &Soil, dt: f64) -> f64 {
    let n = l.ground.n;
    let vn = n.dot(&l.pad_vel);
    let depth = footpad::law_depth(l.depth_m, n.dot(&l.pad_start_vel), dt, vn);
    dt * soil.normal_force_at(&l.pad_next.contact, depth, -vn)
}

/// Most rounds of the pads' steps and the strut friction solve in a step.
pub(super) const FRICTION_ITERATIONS: usize = 4;

/// The friction impulses the pads' steps took agree with the solved ones
/// within this fraction of `F dt`.
pub(super) const FRICTION_AGREEMENT: f64 = 1e-2;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::landing::outcome::Energy;
    use crate::landing::stages::{forces, integrate};
    use crate::landing::state::PadResponse;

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
