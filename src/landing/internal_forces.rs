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
//! least-norm least-squares solution: the held struts and the contact rows
//! of the pads touching rigid ground (the normal, and the in-plane axes of
//! a pad stuck in its cone, or one row `n + μ f̂` for a pad sliding on it),
//! with an active set on the bounds (a strut past its cap slides, a touch
//! that would pull lets go, a stuck touch past its cone slides).
//! Gauss–Seidel converges slowly where a light pad sits between the heavy
//! body and its struts, may diverge where a sliding pad's response is far
//! from symmetric (the sweeps then call this at once), and does not
//! converge where the rows are inconsistent (two anchored pads on locked
//! legs whose anchors disagree with the body's rigid geometry by a drift
//! of round-off size). What the least squares leaves is that
//! inconsistency, and the friction solve accepts it up to a bound
//! (`stages`); [`residual`] measures it.
//!
//! Held to: `tests/contact.rs`, the two-pad oblique impact against its
//! impulse-level reference, and the four-legged drop that comes to rest
//! with no contact change after each pad's first.

use nalgebra::{SMatrix, SVector, Vector3};

use super::state::{BodyMotion, LegScratch, PadResponse, Workspace};
use crate::model::{Model, MAX_LEGS};

/// Relative slack, dimensionless, of the friction cone: an impulse within
/// round-off of the cone's surface counts as on it (neither outside nor
/// strictly inside).
pub(super) const CONE_ROUND_OFF: f64 = 1e-9;

/// Rows of a direct solve: the held struts, and the touching pads' ground
/// contact rows, compacted (a four-legged lander uses at most 24).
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
    normal < 0.0
        || (p - l.ground.n * normal).norm() > l.cone_impulse(normal) * (1.0 + CONE_ROUND_OFF)
}

/// A touching pad's normal velocity past what the rigid ground allows,
/// `nᵀv − min(d, 0)/dt` (negative: it would end the step inside), m/s.
fn touch_gap_rate(model: &Model, l: &LegScratch) -> f64 {
    l.ground.n.dot(&l.pad_vel) - l.depth_m.min(0.0) / model.sim.dt_s
}

/// The struts `(leg, strut)` held by their friction: on an active leg,
/// with friction, the impulse inside its cap `F dt`.
fn held_struts<'a>(
    model: &'a Model,
    ws: &'a Workspace,
) -> impl Iterator<Item = (usize, usize)> + 'a {
    let dt = model.sim.dt_s;
    model
        .lander
        .legs
        .iter()
        .enumerate()
        .flat_map(move |(i, leg)| {
            (0..3).filter_map(move |j| {
                let cap = leg.struts[j].friction_n * dt;
                let l = &ws.legs[i];
                (l.active && cap > 0.0 && l.friction_impulse[j].abs() < cap).then_some((i, j))
            })
        })
}

/// How far the step's impulses are from a solution, m/s: the largest
/// stroke rate of a strut held inside its cap, and for each pad touching
/// rigid ground its normal velocity past the ground (either way while it
/// carries an impulse, into the ground when not) and, stuck inside its
/// cone, its slip.
pub(crate) fn residual(model: &Model, ws: &Workspace, body: &BodyMotion) -> f64 {
    let mut worst: f64 = 0.0;
    for (i, j) in held_struts(model, ws) {
        worst = worst.max(ws.legs[i].stroke_rate(j, &body.vel, &body.omega).abs());
    }
    for l in ws.legs.iter().filter(|l| l.active) {
        if l.touch_inv_mass > 0.0 {
            let n = l.ground.n;
            let normal = n.dot(&l.engage_impulse);
            let gap = touch_gap_rate(model, l);
            if normal > 0.0 {
                worst = worst.max(gap.abs());
                let tangential = l.engage_impulse - n * normal;
                if tangential.norm() < l.cone_impulse(normal) * (1.0 - CONE_ROUND_OFF) {
                    worst = worst.max((l.pad_vel - n * n.dot(&l.pad_vel)).norm());
                }
            } else {
                worst = worst.max(-gap);
            }
        }
    }
    worst
}

/// What one row of a direct solve is.
#[derive(Debug, Clone, Copy)]
enum Row {
    /// Strut `j` of leg `i`, held by its friction (impulse inside its cap).
    Strut(usize, usize),
    /// Leg `i`'s pad touching rigid ground (`stages::friction_locks`' touch
    /// row): an impulse along the first vector holding its velocity along
    /// the second. Stuck: the normal and the in-plane axes, each along
    /// itself. Sliding on the cone: one row, the normal impulse with its
    /// friction `n + μ f̂` (`f̂` the friction's direction), holding the
    /// normal velocity.
    Touch(usize, Vector3<f64>, Vector3<f64>),
}

impl Row {
    fn leg(&self) -> usize {
        match *self {
            Row::Strut(i, _) | Row::Touch(i, _, _) => i,
        }
    }
}

/// The held rows of a step and how they answer their impulses.
struct Rows {
    /// The rows in use, `0..used`.
    rows: [Option<Row>; ROWS],
    used: usize,
    /// `G`: each row's velocity change per unit impulse of each row, m/s
    /// per N·s.
    g: Square,
    /// The pad's velocity change per unit impulse of each row.
    pad_moves: [Vector3<f64>; ROWS],
    /// The body's (velocity, angular velocity) change per unit impulse.
    body_moves: [(Vector3<f64>, Vector3<f64>); ROWS],
}

impl Rows {
    /// The held strut rows, and with `touch` the rows of each pad touching
    /// rigid ground with a normal impulse (the in-plane ones too where its
    /// friction lies inside the cone).
    fn of(model: &Model, ws: &Workspace, body: &BodyMotion, touch: bool) -> Rows {
        let dt = model.sim.dt_s;
        let mut rows = Rows {
            rows: [None; ROWS],
            used: 0,
            g: Square::zeros(),
            pad_moves: [Vector3::zeros(); ROWS],
            body_moves: [(Vector3::zeros(), Vector3::zeros()); ROWS],
        };
        let mut push = |row: Row| {
            if rows.used < ROWS {
                rows.rows[rows.used] = Some(row);
                rows.used += 1;
            }
        };
        for (i, j) in held_struts(model, ws) {
            push(Row::Strut(i, j));
        }
        if touch {
            for l_i in (0..model.lander.legs.len()).filter(|&i| ws.legs[i].active) {
                let l = &ws.legs[l_i];
                if l.touch_inv_mass <= 0.0 {
                    continue;
                }
                // Touching (or about to pass into the ground): held on it,
                // and stuck unless its friction is on the cone.
                let normal = l.ground.n.dot(&l.engage_impulse);
                let closing = touch_gap_rate(model, l) < 0.0;
                if normal <= 0.0 && !closing {
                    continue;
                }
                let n = l.ground.n;
                let tangential = l.engage_impulse - n * normal;
                if normal <= 0.0
                    || tangential.norm() < l.cone_impulse(normal) * (1.0 - CONE_ROUND_OFF)
                {
                    push(Row::Touch(l_i, n, n));
                    push(Row::Touch(l_i, l.ground.t1, l.ground.t1));
                    push(Row::Touch(l_i, l.ground.t2, l.ground.t2));
                } else {
                    push(Row::Touch(l_i, n + tangential / normal, n));
                }
            }
        }
        for c in 0..rows.used {
            let row = rows.rows[c].expect("in use");
            let l = &ws.legs[row.leg()];
            let (dv, (f, t)) = match row {
                Row::Strut(_, j) => {
                    let dv = l.pad_delassus * l.gradients[j];
                    (dv, l.body_impulse(j, 1.0, &dv, dt))
                }
                Row::Touch(_, e, _) => {
                    let dv = l.pad_w * e;
                    (dv, l.body_impulse(0, 0.0, &dv, dt))
                }
            };
            let (dvel, dom) = (f * body.inv_mass, body.inv_inertia * t);
            rows.pad_moves[c] = dv;
            rows.body_moves[c] = (dvel, dom);
            for r in 0..rows.used {
                let other = rows.rows[r].expect("in use");
                let pad = if other.leg() == row.leg() {
                    dv
                } else {
                    Vector3::zeros()
                };
                rows.g[(r, c)] = match other {
                    Row::Strut(k, m) => ws.legs[k].stroke_rate_at(m, &pad, &dvel, &dom),
                    Row::Touch(_, _, e) => e.dot(&pad),
                };
            }
        }
        rows
    }

    /// Each row's velocity now: a strut's stroke rate, a touch row's pad
    /// velocity along it past what the ground allows (`min(d, 0)/dt` along
    /// the normal, zero in the plane).
    fn rates(&self, model: &Model, ws: &Workspace, body: &BodyMotion) -> SVector<f64, ROWS> {
        let mut rate = SVector::<f64, ROWS>::zeros();
        for r in 0..self.used {
            rate[r] = match self.rows[r].expect("in use") {
                Row::Strut(i, j) => ws.legs[i].stroke_rate(j, &body.vel, &body.omega),
                Row::Touch(i, _, e) => {
                    let l = &ws.legs[i];
                    if e == l.ground.n {
                        touch_gap_rate(model, l)
                    } else {
                        e.dot(&l.pad_vel)
                    }
                }
            };
        }
        rate
    }

    /// Add `delta` to the rows' impulses, with the motion it gives.
    fn apply(&self, ws: &mut Workspace, delta: &SVector<f64, ROWS>, body: &mut BodyMotion) {
        for r in 0..self.used {
            let d = delta[r];
            let row = self.rows[r].expect("in use");
            let l = &mut ws.legs[row.leg()];
            match row {
                Row::Strut(_, j) => l.friction_impulse[j] += d,
                Row::Touch(_, e, _) => l.engage_impulse += e * d,
            }
            l.pad_vel += self.pad_moves[r] * d;
            body.vel += self.body_moves[r].0 * d;
            body.omega += self.body_moves[r].1 * d;
        }
    }
}

/// Solve the held rows at once: the impulses `δλ` that bring every held
/// strut's stroke rate to zero and hold every touching pad on the ground
/// (stuck where its friction is inside the cone), `G δλ = −ṡ` (the rows
/// are linear in their impulses, so this is exact), the least-norm
/// solution where `G` is singular. Then an active set on the bounds: a
/// strut the solve takes past its cap `F dt` slides at it, a touch that
/// would pull lets go, a touch friction past the cone slips on it, each
/// leaving the held rows, and the rows still held are solved again (at
/// most `ROWS` rounds: a touch let go whose pad still closes on the ground
/// is taken again). The projected Gauss–Seidel converges slowly where a
/// light pad sits between the body and its struts' rows, and may diverge
/// where a sliding pad's response is far from symmetric; this takes it to
/// the held set's solution, and the sweeps go on from there. Returns the
/// largest held rate left, m/s: the part no impulse can reach (the rows
/// are inconsistent there, as when two anchored pads on locked legs
/// disagree with the body's rigid geometry by a round-off's drift).
pub(crate) fn solve_held(model: &Model, ws: &mut Workspace, body: &mut BodyMotion) -> f64 {
    let dt = model.sim.dt_s;
    for _ in 0..ROWS {
        let rows = Rows::of(model, ws, body, true);
        let rate = rows.rates(model, ws, body);
        if rate.norm() == 0.0 {
            return 0.0;
        }
        let svd = rows.g.svd(true, true);
        let tolerance = NULL_FRACTION.sqrt() * svd.singular_values.max();
        let Ok(mut delta) = svd.solve(&(-rate), tolerance) else {
            return rate.amax();
        };
        let mut clipped = false;
        // Struts past their caps: exactly at the cap (the sum may round
        // below it), sliding.
        let mut at_cap = [None; ROWS];
        for r in 0..rows.used {
            if let Some(Row::Strut(i, j)) = rows.rows[r] {
                let lambda = ws.legs[i].friction_impulse[j];
                let cap = model.lander.legs[i].struts[j].friction_n * dt;
                if (lambda + delta[r]).abs() >= cap {
                    let bounded = cap.copysign(lambda + delta[r]);
                    delta[r] = bounded - lambda;
                    at_cap[r] = Some((i, j, bounded));
                }
            }
        }
        // Touches: the impulse each would end with, projected.
        for i in 0..model.lander.legs.len() {
            let mine: [bool; ROWS] = std::array::from_fn(
                |r| matches!(rows.rows[r], Some(Row::Touch(k, _, _)) if k == i),
            );
            if !mine.iter().any(|&m| m) {
                continue;
            }
            let l = &ws.legs[i];
            let n = l.ground.n;
            let mut end = l.engage_impulse;
            for r in (0..rows.used).filter(|&r| mine[r]) {
                if let Some(Row::Touch(_, e, _)) = rows.rows[r] {
                    end += e * delta[r];
                }
            }
            let normal = n.dot(&end);
            let tangential = end - n * normal;
            let cone = l.cone_impulse(normal.max(0.0));
            let sliding = (0..rows.used).filter(|&r| mine[r]).count() == 1;
            let projected = if normal <= 0.0 {
                Vector3::zeros()
            } else if !sliding && tangential.norm() > cone {
                n * normal + tangential * (cone / tangential.norm())
            } else {
                continue;
            };
            clipped = true;
            // The projected impulse replaces the rows' share (the stuck
            // rows' impulses are along orthonormal axes; a sliding row
            // that would pull lets go).
            for r in (0..rows.used).filter(|&r| mine[r]) {
                if let Some(Row::Touch(_, e, _)) = rows.rows[r] {
                    delta[r] = if sliding {
                        -n.dot(&l.engage_impulse)
                    } else {
                        e.dot(&(projected - l.engage_impulse))
                    };
                }
            }
        }
        rows.apply(ws, &delta, body);
        for &(i, j, bounded) in at_cap.iter().flatten() {
            ws.legs[i].friction_impulse[j] = bounded;
            clipped = true;
        }
        if !clipped {
            break;
        }
    }
    residual(model, ws, body)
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
    let rows = Rows::of(model, ws, body, false);
    // How the held pads' ground impulses answer each row.
    let mut b = Square::zeros();
    let mut r0 = SVector::<f64, ROWS>::zeros();
    for i in (0..legs).filter(|&i| held_pad(ws, i)) {
        r0.fixed_rows_mut::<3>(3 * i)
            .copy_from(&ws.legs[i].ground_impulse_with_friction());
    }
    for c in 0..rows.used {
        if let Some(Row::Strut(i, j)) = rows.rows[c] {
            if held_pad(ws, i) {
                let l = &ws.legs[i];
                let change = l.pad_matrix * rows.pad_moves[c] - l.gradients[j];
                b.fixed_view_mut::<3, 1>(3 * i, c).copy_from(&change);
            }
        }
    }
    // The null space of G among the held rows (the others are given a unit
    // diagonal so that they are not in it).
    let mut h = rows.g.transpose() * rows.g;
    let scale = h.diagonal().max().max(f64::MIN_POSITIVE);
    for r in rows.used..ROWS {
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
    for r in (0..rows.used).filter(|&r| delta[r] != 0.0) {
        if let Some(Row::Strut(i, j)) = rows.rows[r] {
            let lambda = ws.legs[i].friction_impulse[j];
            let bound =
                model.lander.legs[i].struts[j].friction_n * model.sim.dt_s * delta[r].signum();
            share = share.min(((bound - lambda) / delta[r]).max(0.0));
        }
    }
    delta *= share;
    if delta.norm() == 0.0 {
        return false;
    }
    rows.apply(ws, &delta, body);
    true
}
