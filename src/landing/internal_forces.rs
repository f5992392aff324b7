//! The strut friction's internal forces: which of the many friction
//! solutions a statically indeterminate support takes.
//!
//! With two or more pads held on the ground and their struts held by
//! friction, the friction impulses that keep every held strut still are
//! not unique. A body on two locked tripods keeps one motion (a roll about
//! the line through the pads) and has one internal force (the pads pulling
//! on each other through the body) that moves nothing; four held legs have
//! six. The rows' Delassus matrix `G` (a held strut's stroke rate per unit
//! friction impulse of another) is singular, and its null space is these
//! internal modes.
//!
//! Projected Gauss–Seidel leaves the null-space part where its warm start
//! had it. After an impact that is the impact's internal force, which the
//! pads then carry into the steps after it with a normal load a hundred
//! times smaller: the cone is violated for no physical reason, the pad is
//! released, and the contact set never stands.
//!
//! [`relax`] chooses, among the solutions, the one whose held pads' ground
//! impulses are least: `δλ = Z c` over a basis `Z` of the null space, `c`
//! the least-squares solution of `min Σ |P_i + B_i Z c|²` (`P_i` a held
//! pad's ground impulse, `B_i = (A_i D_i − I) g` how it answers the
//! friction impulses). That takes out an internal pull between two pads
//! and evens the normal loads of a four-legged lander rocking on its
//! diagonals, the two ways the warm start leaves a held pad pulling or
//! outside its cone. Being in the
//! null space, `δλ` changes no velocity: the body's and the pads' motion
//! and every held strut's rate are as the Gauss–Seidel left them. It is a
//! selection among the rigid model's solutions, not a regularisation: no
//! constraint is softened, and the step's physics is unchanged where the
//! solution was unique.
//!
//! [`solve_held`] solves the held rows at once, `G δλ = −ṡ`, by the
//! least-norm least-squares solution: Gauss–Seidel converges slowly where
//! a light pad sits between the heavy body and its struts, and not at all
//! where the rows are inconsistent (two anchored pads on locked legs whose
//! anchors disagree with the body's rigid geometry by a drift of round-off
//! size). What the least squares leaves is that inconsistency, and the
//! friction solve accepts it up to a bound (`stages`).
//!
//! Held to: `tests/contact.rs`, the two-pad oblique impact against its
//! impulse-level reference, and the four-legged drop that comes to rest
//! with no contact change after each pad's first.

use nalgebra::{SMatrix, SVector, Vector3};

use super::state::{BodyMotion, PadResponse, Workspace};
use crate::config::model::{Model, MAX_LEGS};

/// Friction rows: three struts a leg.
const ROWS: usize = 3 * MAX_LEGS;

type Square = SMatrix<f64, ROWS, ROWS>;

/// Eigenvalues of `GᵀG` below this fraction of the largest span the null
/// space (the internal modes are exactly singular; round-off leaves them
/// near 1e-16 of the largest).
const NULL_FRACTION: f64 = 1e-10;

/// Whether a held pad's ground impulse lies outside its friction cone (or
/// pulls).
fn outside_cone(l: &super::state::LegScratch) -> bool {
    let p = l.ground_impulse_with_friction();
    let normal = l.ground.n.dot(&p);
    normal < 0.0 || (p - l.ground.n * normal).norm() > l.cone_impulse(normal) * (1.0 + 1e-9)
}

/// The held friction rows of a step and how they answer their impulses.
struct Rows {
    /// A strut with friction whose impulse is inside its cap.
    held: [bool; ROWS],
    /// The caps `F dt`, N·s.
    caps: [f64; ROWS],
    /// `G`: each held row's stroke-rate change per unit impulse of each
    /// held row, m/s per N·s.
    g: Square,
    /// The pad's velocity change per unit impulse of each row.
    pad_moves: [Vector3<f64>; ROWS],
    /// The body's (velocity, angular velocity) change per unit impulse.
    body_moves: [(Vector3<f64>, Vector3<f64>); ROWS],
    /// Rows in use (three a leg).
    used: usize,
}

impl Rows {
    fn of(model: &Model, ws: &Workspace, body: &BodyMotion) -> Rows {
        let dt = model.sim.dt_s;
        let used = 3 * model.lander.legs.len();
        let mut rows = Rows {
            held: [false; ROWS],
            caps: [0.0; ROWS],
            g: Square::zeros(),
            pad_moves: [Vector3::zeros(); ROWS],
            body_moves: [(Vector3::zeros(), Vector3::zeros()); ROWS],
            used,
        };
        for (i, leg) in model.lander.legs.iter().enumerate() {
            let l = &ws.legs[i];
            if !l.active {
                continue;
            }
            for j in 0..3 {
                let cap = leg.struts[j].friction_n * dt;
                rows.caps[3 * i + j] = cap;
                rows.held[3 * i + j] = cap > 0.0 && l.friction_impulse[j].abs() < cap;
            }
        }
        for c in (0..used).filter(|&c| rows.held[c]) {
            let (i, j) = (c / 3, c % 3);
            let l = &ws.legs[i];
            let dv = l.pad_delassus * l.gradients[j];
            let (f, t) = l.body_impulse(j, 1.0, &dv, dt);
            let (dvel, dom) = (f * body.inv_mass, body.inv_inertia * t);
            rows.pad_moves[c] = dv;
            rows.body_moves[c] = (dvel, dom);
            for r in (0..used).filter(|&r| rows.held[r]) {
                let (k, m) = (r / 3, r % 3);
                let pad = if k == i { dv } else { Vector3::zeros() };
                rows.g[(r, c)] = ws.legs[k].stroke_rate_at(m, &pad, &dvel, &dom);
            }
        }
        rows
    }

    /// Add `delta` to the held rows' impulses, with the motion it gives.
    fn apply(&self, ws: &mut Workspace, delta: &SVector<f64, ROWS>, body: &mut BodyMotion) {
        for r in (0..self.used).filter(|&r| self.held[r]) {
            let (i, j) = (r / 3, r % 3);
            let d = delta[r];
            ws.legs[i].friction_impulse[j] += d;
            ws.legs[i].pad_vel += self.pad_moves[r] * d;
            body.vel += self.body_moves[r].0 * d;
            body.omega += self.body_moves[r].1 * d;
        }
    }
}

/// Solve the held rows at once: the impulses `δλ` that bring every held
/// strut's stroke rate to zero, `G δλ = −ṡ` (the rows are linear in their
/// impulses, so this is exact), the least-norm solution where `G` is
/// singular; then each impulse clipped to its cap. The projected
/// Gauss–Seidel converges slowly where a light pad sits between the body
/// and its struts' rows; this takes it to the held set's solution in one
/// step, and the sweeps go on from there. Returns the largest held
/// stroke rate left, m/s: the part of the rates no impulse can reach (the
/// rows are inconsistent there, as when two anchored pads on locked legs
/// disagree with the body's rigid geometry by a round-off's drift), and
/// what clipping a cap moved; a clipped strut slides and is not counted.
pub(crate) fn solve_held(model: &Model, ws: &mut Workspace, body: &mut BodyMotion) -> f64 {
    let rows = Rows::of(model, ws, body);
    let mut rate = SVector::<f64, ROWS>::zeros();
    for r in (0..rows.used).filter(|&r| rows.held[r]) {
        let (i, j) = (r / 3, r % 3);
        rate[r] = ws.legs[i].stroke_rate(j, &body.vel, &body.omega);
    }
    if rate.norm() == 0.0 {
        return 0.0;
    }
    let svd = rows.g.svd(true, true);
    let tolerance = NULL_FRACTION.sqrt() * svd.singular_values.max();
    let Ok(mut delta) = svd.solve(&(-rate), tolerance) else {
        return rate.amax();
    };
    for r in (0..rows.used).filter(|&r| rows.held[r]) {
        let lambda = ws.legs[r / 3].friction_impulse[r % 3];
        delta[r] = (lambda + delta[r]).clamp(-rows.caps[r], rows.caps[r]) - lambda;
    }
    rows.apply(ws, &delta, body);
    let mut residual: f64 = 0.0;
    for r in (0..rows.used).filter(|&r| rows.held[r]) {
        let (i, j) = (r / 3, r % 3);
        let l = &ws.legs[i];
        if l.friction_impulse[j].abs() >= rows.caps[r] {
            // Clipped: the strut slides at its friction load.
            continue;
        }
        residual = residual.max(l.stroke_rate(j, &body.vel, &body.omega).abs());
    }
    residual
}

/// Move the friction impulses along the internal modes to the solution
/// whose held pads' ground impulses are least, when a held pad's ground impulse is
/// outside its cone. `body` is the body's solved motion (it takes the
/// round-off of the move). Returns whether the impulses moved.
pub(crate) fn relax(model: &Model, ws: &mut Workspace, body: &mut BodyMotion) -> bool {
    let legs = model.lander.legs.len();
    let held_pad = |ws: &Workspace, i: usize| {
        ws.legs[i].active && ws.legs[i].pad_response == PadResponse::Stuck
    };
    if !(0..legs).any(|i| held_pad(ws, i) && outside_cone(&ws.legs[i])) {
        return false;
    }
    let rows = Rows::of(model, ws, body);
    // How the held pads' ground impulses answer each row.
    let mut b = Square::zeros();
    let mut r0 = SVector::<f64, ROWS>::zeros();
    for i in (0..legs).filter(|&i| held_pad(ws, i)) {
        let l = &ws.legs[i];
        r0.fixed_rows_mut::<3>(3 * i)
            .copy_from(&l.ground_impulse_with_friction());
        for j in (0..3).filter(|&j| rows.held[3 * i + j]) {
            let change = l.pad_matrix * rows.pad_moves[3 * i + j] - l.gradients[j];
            b.fixed_view_mut::<3, 1>(3 * i, 3 * i + j)
                .copy_from(&change);
        }
    }
    // The null space of G among the held rows (the others are given a unit
    // diagonal so that they are not in it).
    let mut h = rows.g.transpose() * rows.g;
    let scale = h.diagonal().max().max(f64::MIN_POSITIVE);
    for r in (0..ROWS).filter(|&r| !rows.held[r]) {
        h[(r, r)] = scale;
    }
    let eigen = h.symmetric_eigen();
    let largest = eigen.eigenvalues.max();
    let mut z = Square::zeros();
    let mut modes = 0;
    for k in 0..ROWS {
        if eigen.eigenvalues[k] < NULL_FRACTION * largest {
            z.set_column(k, &eigen.eigenvectors.column(k));
            modes += 1;
        }
    }
    if modes == 0 {
        return false;
    }
    // Least squares over the modes: (BZ)ᵀ(BZ) c = −(BZ)ᵀ r0, by the
    // pseudo-inverse (a mode that moves no held pad's impulse stays).
    let y = b * z;
    let q = y.transpose() * y;
    let rhs = -(y.transpose() * r0);
    let qe = q.symmetric_eigen();
    let top = qe.eigenvalues.max();
    if top <= 0.0 {
        return false;
    }
    let mut c = SVector::<f64, ROWS>::zeros();
    for k in 0..ROWS {
        let e = qe.eigenvalues[k];
        if e > NULL_FRACTION * top {
            let v = qe.eigenvectors.column(k);
            c += v * (v.dot(&rhs) / e);
        }
    }
    let mut delta = z * c;
    // Stay inside the caps: the largest share of the move that does.
    let mut share: f64 = 1.0;
    for r in (0..ROWS).filter(|&r| rows.held[r] && delta[r] != 0.0) {
        let lambda = ws.legs[r / 3].friction_impulse[r % 3];
        let bound = rows.caps[r] * delta[r].signum();
        share = share.min(((bound - lambda) / delta[r]).max(0.0));
    }
    delta *= share;
    if delta.norm() == 0.0 {
        return false;
    }
    rows.apply(ws, &delta, body);
    true
}
