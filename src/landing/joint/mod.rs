//! The step's joint solve of pad contact and strut friction (issue 40):
//! one convex problem over the body's and the free pads' end-of-step
//! velocities, with a unique solution and a convergence guarantee.
//!
//! **Formulation.** With `u = (v, ω, v_p1, …)` the body's velocity and
//! angular velocity and each free pad's velocity, `M` the step's mass
//! matrix (the body's mass and world inertia; each pad's step matrix
//! `A = m I + dt Σ κ g gᵀ`, its struts' implicit slopes included) and `u*`
//! the velocities every other load gives, the step's velocities minimise
//!
//! `ℓ(u) = ½ (u − u*)ᵀ M (u − u*) + Σ_rows ℓ_r(J_r u)`,
//!
//! whose optimality condition `M (u − u*) = Σ J_rᵀ γ_r(J_r u)` is the
//! momentum balance with each row's impulse `γ_r = −ℓ_r′`. The rows:
//!
//! * a strut's load law on its stroke rate (optional; else its implicit
//!   slopes sit in the pad's block): the impulse `dt F(ṡ)` of its elastic
//!   law at `s + dt ṡ` and its damping at `ṡ`, non-decreasing in `ṡ`, with
//!   the convex cost `∫ dt F`: backward Euler at both ends of the strut,
//!   exact, with no secant rounds;
//! * a strut's Coulomb friction on its stroke rate `ṡ = J u + ṡ_modes`:
//!   `γ = −clamp(ṡ / R, −F dt, F dt)`, the Moreau envelope (a Huber cost)
//!   of `F dt |ṡ|`: a strut slides at its friction `F` against its stroke,
//!   or holds with `|γ| < F dt` and creeps at `ṡ = −R γ`, at most
//!   `R F dt`;
//! * a pad's normal contact on its normal velocity `vₙ`: on rigid ground
//!   the unilateral row `γₙ = max(0, −(vₙ − v̂ₙ) / R)` (`v̂ₙ` the velocity
//!   that ends the step at the surface); on soil the soil law's impulse
//!   over the step at the end-of-step velocity, `γₙ(vₙ) ≥ 0`,
//!   non-increasing in `vₙ` (deeper and faster into the soil, more load),
//!   whose cost `∫ γₙ` is convex with no regularisation at all;
//! * a pad's ground friction on its slip `w = v_t − v̂_t` (`v̂_t` the stick
//!   target: back to its anchor on plane ground): the disk of radius
//!   `b = μ γₙ + P dt` (passive resistance `P`) with the same Huber cost.
//!
//! `M ≻ 0` and every row cost is convex and C¹ with a bounded, piecewise
//! continuous Hessian, so `ℓ` is strictly convex: the velocities are
//! unique, and with `R > 0` so are the impulses (they are functions of
//! the velocities). **Selection rule**: the limit of vanishing compliance,
//! approximated at the near-rigid `R = ε w` of each rigid row, `w` its
//! diagonal Delassus entry (its velocity change per unit impulse) and
//! [`RIGID_FRACTION`] `ε = 1e-6`: a held strut or a stuck pad creeps at
//! `ε` times the velocity change its impulse makes over the step (a
//! parked lander's `g dt` gives nanometres per second; an impact's
//! metres per second, micrometres per second for that one step).
//! On an indeterminate support (four held legs) this picks, among the
//! rigid model's impulses, the one of least `Σ R γ²`.
//!
//! **Solver.** Newton's method on `ℓ`, each direction from the Schur
//! complement of the pads' 3×3 blocks onto the body's 6×6 (rows couple
//! the body with one pad only), and a line search to the root of the
//! directional derivative (exact to [`LINE_SEARCH_CURVATURE`], the strong
//! Wolfe condition; over the kinks of the near-rigid rows along the step,
//! [`Problem::kinks_along`]): on a strictly convex C¹ function with Lipschitz
//! gradient this converges globally, and on a piecewise quadratic one it
//! ends in finitely many steps once the rows' regimes are found. It stops
//! when the momentum balance holds to [`TOLERANCE_MPS`] (the velocity the
//! unbalanced impulse would give the body or any pad alone);
//! past [`MAX_ITERATIONS`] the solve has failed (an honest
//! `numerical_failure`).
//!
//! The Coulomb cone bound `b = μ γₙ` makes the friction depend on the
//! normal impulse, which no convex cost reproduces exactly (the convex
//! cone of Anitescu lifts a sliding pad off the ground). The solve takes
//! `b` as known (Tresca friction, a convex problem), then moves each pad's
//! `b` towards the root of its residual `μ γₙ(b) + P dt − b`: doubling
//! steps until the root is bracketed, then the bracketed secant
//! (Illinois), until every residual is within the same tolerance as
//! the velocities (the slip velocity the residual would make,
//! `w_t |Δb| ≤` [`TOLERANCE_MPS`]), at most [`MAX_BOUND_ROUNDS`] rounds,
//! each solve warm-started from the last.

use nalgebra::{Matrix3, Matrix6, SMatrix, Vector2, Vector3, Vector6};

use crate::model::MAX_LEGS;

mod cone;
mod rows;
mod search;
pub mod step;

use rows::{huber, huber_disk};
pub use rows::{Contact, Law, Normal, PadBlock, StrutLoad, StrutRow};

/// Near-rigid compliance of a rigid row, as a fraction of its diagonal
/// Delassus entry: a held row creeps at this fraction of the velocity
/// change its impulse makes over the step.
pub const RIGID_FRACTION: f64 = 1e-6;

/// The solve's one tolerance: the momentum balance's residual, as the
/// largest velocity the unbalanced impulse would give the body or a pad,
/// m/s (a thousandth of the 1e-6 m/s a held strut may creep).
pub const TOLERANCE_MPS: f64 = 1e-9;

/// Most Newton iterations of one stage of the continuation.
pub const MAX_ITERATIONS: usize = 60;

/// Newton iterations on the near-rigid rows before the continuation takes
/// over (a warm start near the solution needs a few).
const DIRECT_ITERATIONS: usize = 12;

/// The line search stops where the directional derivative is at most this
/// fraction of its start (the strong Wolfe curvature condition).
pub const LINE_SEARCH_CURVATURE: f64 = 0.1;

/// Most evaluations of one line search inside its piece (after the
/// bisection over the kinks, at most `log₂(6 MAX_LEGS) + 1` more).
const LINE_SEARCH_STEPS: usize = 40;

/// Factor between the compliances of two stages of the continuation.
pub const CONTINUATION: f64 = 10.0;

/// Stages of the continuation above the near-rigid compliance.
const CONTINUATION_STAGES: i32 = 4;

/// Most Tresca rounds (solves with updated friction bounds).
pub const MAX_BOUND_ROUNDS: usize = 60;

/// The step's problem and, after [`Problem::solve`], its solution.
#[derive(Clone, Copy)]
pub struct Problem<'a> {
    /// Body mass, kg.
    pub body_mass: f64,
    /// Body world inertia about the c.g., kg·m².
    pub body_inertia: Matrix3<f64>,
    /// Body velocity and angular velocity without the rows' impulses.
    pub body_free: Vector6<f64>,
    /// The pads.
    pub pads: [PadBlock<'a>; MAX_LEGS],
    /// Solution: body velocity and angular velocity.
    pub body: Vector6<f64>,
    /// Solution: pad velocities.
    pub pad_vel: [Vector3<f64>; MAX_LEGS],
    /// The compliance fraction `ε` of the solve under way.
    eps: f64,
    /// The body's inverse world inertia (set by [`Problem::prepare`]).
    inv_inertia: Matrix3<f64>,
    /// Each pad's inverse mass matrix (set by [`Problem::prepare`]).
    pad_inv: [Matrix3<f64>; MAX_LEGS],
    /// Each pad's normal impulse at the last converged Newton solve, N·s.
    normals: [f64; MAX_LEGS],
}

/// The rows' impulses at a solution.
#[derive(Debug, Clone, Copy, Default)]
pub struct Impulses {
    /// Each strut's friction impulse, N·s, along its stroke rate's
    /// gradient (compression positive when the stroke rate is compression).
    pub strut: [[f64; 3]; MAX_LEGS],
    /// Each pad's ground impulse (world), N·s.
    pub ground: [Vector3<f64>; MAX_LEGS],
}

/// How a solve went.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Report {
    /// Newton iterations over all rounds.
    pub iterations: usize,
    /// Tresca rounds.
    pub rounds: usize,
    /// The momentum balance's residual at the end, m/s ([`TOLERANCE_MPS`]).
    pub residual_mps: f64,
}

/// Why a solve failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Failure {
    /// Newton did not reach [`TOLERANCE_MPS`] in [`MAX_ITERATIONS`].
    Newton,
    /// The friction bounds did not settle in [`MAX_BOUND_ROUNDS`].
    Bounds,
    /// A block lost positive definiteness (non-finite input).
    Singular,
}

/// What one evaluation gives: the gradient blocks and (optionally) the
/// Hessian blocks.
struct Eval {
    grad_b: Vector6<f64>,
    grad_p: [Vector3<f64>; MAX_LEGS],
    h_bb: Matrix6<f64>,
    h_bp: [SMatrix<f64, 6, 3>; MAX_LEGS],
    h_pp: [Matrix3<f64>; MAX_LEGS],
    /// Each pad's normal impulse, N·s.
    normal: [f64; MAX_LEGS],
    /// Each strut row's curvature.
    curv_strut: [[f64; 3]; MAX_LEGS],
    /// Each pad's normal curvature (none off the ground).
    curv_normal: [Option<f64>; MAX_LEGS],
    /// Each pad's friction curvature (none without a cone).
    curv_friction: [Option<SMatrix<f64, 2, 2>>; MAX_LEGS],
}

impl Eval {
    /// All blocks zero (an inactive pad's stay so).
    fn zeros() -> Eval {
        Eval {
            grad_b: Vector6::zeros(),
            grad_p: [Vector3::zeros(); MAX_LEGS],
            h_bb: Matrix6::zeros(),
            h_bp: [SMatrix::<f64, 6, 3>::zeros(); MAX_LEGS],
            h_pp: [Matrix3::zeros(); MAX_LEGS],
            normal: [0.0; MAX_LEGS],
            curv_strut: [[0.0; 3]; MAX_LEGS],
            curv_normal: [None; MAX_LEGS],
            curv_friction: [None; MAX_LEGS],
        }
    }
}

impl<'a> Problem<'a> {
    /// An empty problem for a body.
    pub fn new(body_mass: f64, body_inertia: Matrix3<f64>, body_free: Vector6<f64>) -> Self {
        Problem {
            body_mass,
            body_inertia,
            body_free,
            pads: [PadBlock::default(); MAX_LEGS],
            body: body_free,
            pad_vel: [Vector3::zeros(); MAX_LEGS],
            eps: RIGID_FRACTION,
            inv_inertia: Matrix3::zeros(),
            pad_inv: [Matrix3::zeros(); MAX_LEGS],
            normals: [0.0; MAX_LEGS],
        }
    }

    /// The body's mass matrix.
    fn body_matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.body_mass));
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.body_inertia);
        m
    }

    /// Each rigid row's near-rigid compliance from its diagonal Delassus
    /// entry ([`RIGID_FRACTION`]).
    pub fn prepare(&mut self) -> Result<(), Failure> {
        let inv_mass = 1.0 / self.body_mass;
        let inv_inertia = self.body_inertia.try_inverse().ok_or(Failure::Singular)?;
        self.inv_inertia = inv_inertia;
        for (p, inv) in self.pads.iter_mut().zip(self.pad_inv.iter_mut()) {
            if !p.active {
                continue;
            }
            let w = p.mass.try_inverse().ok_or(Failure::Singular)?;
            *inv = w;
            for r in p.struts.iter_mut().filter(|r| r.bound > 0.0) {
                let delassus = r.j_pad.dot(&(w * r.j_pad))
                    + r.j_vel.norm_squared() * inv_mass
                    + r.j_omega.dot(&(inv_inertia * r.j_omega));
                r.compliance = delassus;
            }
            let c = &mut p.contact;
            let wn = c.n.dot(&(w * c.n));
            let wt = 0.5 * (c.t[0].dot(&(w * c.t[0])) + c.t[1].dot(&(w * c.t[1])));
            c.compliance_n = wn;
            c.compliance_t = wt;
        }
        Ok(())
    }

    /// Start the solution from `body` and `pads` (a warm start) or, with
    /// `None`, from the free velocities.
    pub fn start(&mut self, warm: Option<(Vector6<f64>, [Vector3<f64>; MAX_LEGS])>) {
        match warm {
            Some((b, p)) => {
                self.body = b;
                self.pad_vel = p;
            }
            None => {
                self.body = self.body_free;
                for (v, p) in self.pad_vel.iter_mut().zip(&self.pads) {
                    *v = p.free;
                }
            }
        }
    }

    /// A strut row's stroke rate at `(body, pad)`.
    fn stroke_rate(r: &StrutRow, body: &Vector6<f64>, pad: &Vector3<f64>) -> f64 {
        r.j_pad.dot(pad)
            + r.j_vel.dot(&body.fixed_rows::<3>(0).into_owned())
            + r.j_omega.dot(&body.fixed_rows::<3>(3).into_owned())
            + r.offset
    }

    /// A strut row's friction impulse (opposing its stroke rate) and
    /// curvature at stroke rate `rate` (none without friction).
    fn strut_friction(&self, r: &StrutRow, rate: f64) -> (f64, f64) {
        if r.bound > 0.0 {
            huber(rate, self.eps * r.compliance, r.bound)
        } else {
            (0.0, 0.0)
        }
    }

    /// A strut row's whole impulse (friction and load) and curvature at
    /// stroke rate `rate`.
    fn strut_row(&self, r: &StrutRow, rate: f64) -> (f64, f64) {
        let (mut g, mut curv) = self.strut_friction(r, rate);
        if let Some(law) = r.load {
            let (impulse, slope) = law.at(rate);
            g -= impulse;
            curv += slope.max(0.0);
        }
        (g, curv)
    }

    /// A contact's normal impulse and curvature at the pad velocity `v`;
    /// `None` off the ground.
    fn normal_row(&self, c: &Contact, v: &Vector3<f64>) -> Option<(f64, f64)> {
        match c.normal {
            Normal::None => None,
            Normal::Rigid { target } => {
                let r = self.eps * c.compliance_n;
                let y = -(c.n.dot(v) - target) / r;
                Some(if y > 0.0 { (y, 1.0 / r) } else { (0.0, 0.0) })
            }
            Normal::Law(law) => {
                let (g, slope) = law.at(c.n.dot(v));
                Some(if g > 0.0 {
                    (g, (-slope).max(0.0))
                } else {
                    (0.0, 0.0)
                })
            }
        }
    }

    /// A contact's friction impulse (ground axes) and curvature at the pad
    /// velocity `v` (none without a cone).
    fn friction_row(&self, c: &Contact, v: &Vector3<f64>) -> (Vector2<f64>, SMatrix<f64, 2, 2>) {
        if c.bound > 0.0 {
            let w = c.slip(v);
            huber_disk(w, self.eps * c.compliance_t, c.bound)
        } else {
            (Vector2::zeros(), SMatrix::<f64, 2, 2>::zeros())
        }
    }

    /// The impulses at `(body, pads)`.
    fn impulses_at(&self, body: &Vector6<f64>, pads: &[Vector3<f64>; MAX_LEGS]) -> Impulses {
        let mut out = Impulses::default();
        for (i, p) in self.pads.iter().enumerate().filter(|(_, p)| p.active) {
            let v = pads[i];
            for (j, r) in p.struts.iter().enumerate() {
                out.strut[i][j] = self.strut_friction(r, Self::stroke_rate(r, body, &v)).0;
            }
            let c = &p.contact;
            let Some((normal, _)) = self.normal_row(c, &v) else {
                continue;
            };
            let (gt, _) = self.friction_row(c, &v);
            out.ground[i] = c.n * normal + c.t[0] * gt.x + c.t[1] * gt.y;
        }
        out
    }

    /// Each strut's load impulse `dt F(ṡ)` at the solution, N·s.
    pub fn load_impulses(&self) -> [[f64; 3]; MAX_LEGS] {
        let mut out = [[0.0; 3]; MAX_LEGS];
        for (i, p) in self.pads.iter().enumerate().filter(|(_, p)| p.active) {
            for (j, r) in p.struts.iter().enumerate() {
                if let Some(law) = r.load {
                    out[i][j] = law.at(Self::stroke_rate(r, &self.body, &self.pad_vel[i])).0;
                }
            }
        }
        out
    }

    /// The gradient and the Hessian blocks of `ℓ` at `(body, pads)`.
    fn evaluate(&self, body: &Vector6<f64>, pads: &[Vector3<f64>; MAX_LEGS], e: &mut Eval) {
        let mb = self.body_matrix();
        e.grad_b = mb * (body - self.body_free);
        for (i, p) in self.pads.iter().enumerate().filter(|(_, p)| p.active) {
            let v = pads[i];
            e.grad_p[i] = p.mass * (v - p.free);
            for (j, r) in p.struts.iter().enumerate().filter(|(_, r)| r.is_row()) {
                let (g, curv) = self.strut_row(r, Self::stroke_rate(r, body, &v));
                e.grad_b -= r.j_body() * g;
                e.grad_p[i] -= r.j_pad * g;
                e.curv_strut[i][j] = curv;
            }
            let c = &p.contact;
            let Some((gn, curv_n)) = self.normal_row(c, &v) else {
                e.normal[i] = 0.0;
                e.curv_normal[i] = None;
                continue;
            };
            e.normal[i] = gn;
            e.grad_p[i] -= c.n * gn;
            e.curv_normal[i] = Some(curv_n);
            e.curv_friction[i] = None;
            if c.bound > 0.0 {
                let (gt, g2) = self.friction_row(c, &v);
                let t = SMatrix::<f64, 3, 2>::from_columns(&c.t);
                e.grad_p[i] -= t * gt;
                e.curv_friction[i] = Some(g2);
            }
        }
    }

    /// The Hessian blocks of an evaluation, from the rows' curvatures it
    /// kept (assembled only where Newton takes a step from it).
    fn hessian(&self, e: &mut Eval) {
        e.h_bb = self.body_matrix();
        for (i, p) in self.pads.iter().enumerate().filter(|(_, p)| p.active) {
            e.h_pp[i] = p.mass;
            e.h_bp[i] = SMatrix::<f64, 6, 3>::zeros();
            for (j, r) in p.struts.iter().enumerate().filter(|(_, r)| r.is_row()) {
                let curv = e.curv_strut[i][j];
                if curv > 0.0 {
                    let jb = r.j_body();
                    e.h_bb += jb * jb.transpose() * curv;
                    e.h_bp[i] += jb * r.j_pad.transpose() * curv;
                    e.h_pp[i] += r.j_pad * r.j_pad.transpose() * curv;
                }
            }
            let c = &p.contact;
            let Some(curv_n) = e.curv_normal[i] else {
                continue;
            };
            if curv_n > 0.0 {
                e.h_pp[i] += c.n * c.n.transpose() * curv_n;
            }
            if let Some(g2) = e.curv_friction[i] {
                let t = SMatrix::<f64, 3, 2>::from_columns(&c.t);
                e.h_pp[i] += t * g2 * t.transpose();
            }
        }
    }

    /// The Newton direction from the Hessian blocks (Schur complement of
    /// the pads onto the body).
    fn direction(&self, e: &Eval) -> Result<(Vector6<f64>, [Vector3<f64>; MAX_LEGS]), Failure> {
        let mut s = e.h_bb;
        let mut rhs = -e.grad_b;
        let mut inv = [Matrix3::zeros(); MAX_LEGS];
        for (i, p) in self.pads.iter().enumerate() {
            if !p.active {
                continue;
            }
            inv[i] = e.h_pp[i].cholesky().ok_or(Failure::Singular)?.inverse();
            let k = e.h_bp[i] * inv[i];
            s -= k * e.h_bp[i].transpose();
            rhs += k * e.grad_p[i];
        }
        let db = s.cholesky().ok_or(Failure::Singular)?.solve(&rhs);
        let mut dp = [Vector3::zeros(); MAX_LEGS];
        for (i, p) in self.pads.iter().enumerate() {
            if p.active {
                dp[i] = inv[i] * (-e.grad_p[i] - e.h_bp[i].transpose() * db);
            }
        }
        Ok((db, dp))
    }

    /// The momentum balance's residual in velocity: the largest velocity
    /// the unbalanced impulse `∇ℓ` would give the body or a pad alone,
    /// `M⁻¹ ∇ℓ` block by block, m/s.
    fn momentum_residual(&self, e: &Eval) -> Result<f64, Failure> {
        let linear = e.grad_b.fixed_rows::<3>(0).into_owned() / self.body_mass;
        let angular = self.inv_inertia * e.grad_b.fixed_rows::<3>(3).into_owned();
        let mut worst = linear.amax().max(angular.amax());
        for (i, _) in self.pads.iter().enumerate().filter(|(_, p)| p.active) {
            worst = worst.max((self.pad_inv[i] * e.grad_p[i]).amax());
        }
        if worst.is_finite() {
            Ok(worst)
        } else {
            Err(Failure::Singular)
        }
    }

    /// Newton from the current solution with the bounds as they are. The
    /// full step's evaluation is both the line search's first trial (its
    /// directional derivative is `∇ℓ(u + d)·d`) and, where it is taken,
    /// the next iteration's gradient and Hessian.
    fn newton(
        &mut self,
        report: &mut Report,
        iterations: usize,
        evals: &mut [Eval; 2],
    ) -> Result<(), Failure> {
        let mut here = 0;
        self.evaluate(&self.body, &self.pad_vel, &mut evals[here]);
        for _ in 0..iterations {
            let e = &evals[here];
            let residual = self.momentum_residual(e)?;
            report.residual_mps = residual;
            if residual <= TOLERANCE_MPS {
                // The normal impulses the bounds' rounds take.
                self.normals = e.normal;
                return Ok(());
            }
            report.iterations += 1;
            self.hessian(&mut evals[here]);
            let e = &evals[here];
            let d = self.direction(e)?;
            let start = Self::along(e, &d);
            let (body, pads) = self.moved(&d, 1.0);
            let next = 1 - here;
            self.evaluate(&body, &pads, &mut evals[next]);
            let at_one = Self::along(&evals[next], &d);
            if at_one <= 0.0
                || at_one.abs() <= LINE_SEARCH_CURVATURE * start.abs()
                || self.momentum_residual(&evals[next])? <= TOLERANCE_MPS
            {
                (self.body, self.pad_vel) = (body, pads);
                here = next;
                continue;
            }
            let alpha = self.line_search(&d, start, at_one);
            (self.body, self.pad_vel) = self.moved(&d, alpha);
            self.evaluate(&self.body, &self.pad_vel, &mut evals[here]);
        }
        Err(Failure::Newton)
    }

    /// The directional derivative `∇ℓ·d` of an evaluation along `d`.
    fn along(e: &Eval, d: &(Vector6<f64>, [Vector3<f64>; MAX_LEGS])) -> f64 {
        let mut s = e.grad_b.dot(&d.0);
        for (g, dp) in e.grad_p.iter().zip(&d.1) {
            s += g.dot(dp);
        }
        s
    }

    /// The solution moved by `α d`.
    fn moved(
        &self,
        d: &(Vector6<f64>, [Vector3<f64>; MAX_LEGS]),
        alpha: f64,
    ) -> (Vector6<f64>, [Vector3<f64>; MAX_LEGS]) {
        let mut pads = self.pad_vel;
        for (v, dv) in pads.iter_mut().zip(&d.1) {
            *v += dv * alpha;
        }
        (self.body + d.0 * alpha, pads)
    }

    /// Newton from a compliant start down to the near-rigid one: where the
    /// warm start is far from the solution, Newton on the near-rigid rows
    /// crosses one of their kinks at a time; on rows [`CONTINUATION`]
    /// times more compliant it converges in a few steps, and each stage
    /// starts the next within its quadratic reach.
    fn continuation(&mut self, report: &mut Report, evals: &mut [Eval; 2]) -> Result<(), Failure> {
        let mut eps = RIGID_FRACTION * CONTINUATION.powi(CONTINUATION_STAGES);
        for _ in 0..=CONTINUATION_STAGES {
            self.eps = eps.max(RIGID_FRACTION);
            self.newton(report, MAX_ITERATIONS, evals)?;
            eps /= CONTINUATION;
        }
        self.eps = RIGID_FRACTION;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-3;
    const G: f64 = 9.81;

    /// A heavy body (nearly immobile) with one pad on rigid ground: the pad
    /// alone answers its contact.
    fn pad_on_ground(mass: f64, free: Vector3<f64>, mu: f64) -> Problem<'static> {
        pad_of_matrix_on_ground(Matrix3::identity() * mass, free, mu)
    }

    /// [`pad_on_ground`] with the pad's step matrix `mass`.
    fn pad_of_matrix_on_ground(
        mass: Matrix3<f64>,
        free: Vector3<f64>,
        mu: f64,
    ) -> Problem<'static> {
        let mut p = Problem::new(1e12, Matrix3::identity() * 1e12, Vector6::zeros());
        p.pads[0] = PadBlock {
            active: true,
            mass,
            free,
            struts: [StrutRow::default(); 3],
            contact: Contact {
                normal: Normal::Rigid { target: 0.0 },
                mu,
                ..Contact::default()
            },
        };
        p.prepare().unwrap();
        p.start(None);
        p
    }

    /// A point mass pressed onto rigid ground with a tangential velocity:
    /// the normal impulse stops its normal velocity, `γₙ = −m vₙ*`; it
    /// sticks when `m |v_t*| ≤ μ γₙ`, else slides with `v_t = v_t* − μ γₙ
    /// / m` (Coulomb exactly, no lift-off), at both sides of the threshold.
    #[test]
    fn a_point_mass_sticks_or_slides_on_coulomb_exactly() {
        let (m, mu, vn) = (5.0, 0.5, -2.0);
        for vt in [0.3, 0.9, 0.999, 1.001, 1.5, 4.0] {
            let mut p = pad_on_ground(m, Vector3::new(vt, 0.0, vn), mu);
            p.pads[0].contact.bound = 0.0;
            let (imp, report) = p.solve().unwrap();
            let gn = imp.ground[0].z;
            assert!((gn + m * vn).abs() < 1e-6 * m * vn.abs(), "{gn}");
            let v = p.pad_vel[0];
            // The near-rigid rows give way by ε of the velocity they stop.
            let give = 2.0 * RIGID_FRACTION;
            assert!(v.z.abs() <= give * vn.abs(), "normal velocity {}", v.z);
            let slide = vt - mu * gn / m;
            if slide > 0.0 {
                assert!(
                    (v.x - slide).abs() < 1e-6,
                    "vt {vt}: {} against {slide}",
                    v.x
                );
            } else {
                assert!(v.x.abs() <= give * vt, "vt {vt}: creep {}", v.x);
            }
            assert!(report.residual_mps <= TOLERANCE_MPS, "{report:?}");
        }
    }

    /// A pad whose step matrix couples its normal with its slip (a strut's
    /// implicit slope `κ` along `g = (x̂ + ẑ)/√2`, `A = m I + κ g gᵀ`),
    /// pressed into rigid ground while sliding along `x̂`: the friction
    /// `−μ γₙ x̂` changes the normal impulse, so the bound's rounds depend
    /// on it. With `W = A⁻¹` and the pad ending the step on the ground,
    /// `0 = v*ₙ + ẑ·W (ẑ − μ x̂) γₙ`, so `γₙ = −v*ₙ / (ẑ·W (ẑ − μ x̂))`. From a
    /// cold bound the rounds meet it in three: the first solve, the plain
    /// update that overshoots the root, and the secant through the two
    /// (exact: `γₙ` is linear in `b` while the pad slides), which the third
    /// solve checks; the plain update `b ← μ γₙ(b)` alone would take some
    /// forty-five (it contracts by `μ |ẑ·W x̂| / ẑ·W ẑ = 0.64` per round).
    #[test]
    fn a_sliding_pad_s_bound_meets_coulomb_in_three_rounds() {
        let (m, kappa, mu) = (5.0, 40.0, 0.8);
        let g = Vector3::new(1.0, 0.0, 1.0) / 2f64.sqrt();
        let mass = Matrix3::identity() * m + g * g.transpose() * kappa;
        let free = Vector3::new(3.0, 0.0, -2.0);
        let mut p = pad_of_matrix_on_ground(mass, free, mu);
        let (imp, report) = p.solve().unwrap();
        let w = mass.try_inverse().unwrap();
        let gn = -free.z / (Vector3::z().dot(&(w * (Vector3::z() - Vector3::x() * mu))));
        let got = imp.ground[0];
        assert!((got.z - gn).abs() < 1e-6 * gn, "{} against {gn}", got.z);
        assert!(
            (got.x + mu * got.z).abs() < 1e-6 * gn,
            "friction {} against −μ γₙ {}",
            got.x,
            -mu * got.z
        );
        assert!(p.pad_vel[0].x > 0.1, "it slides: {}", p.pad_vel[0].x);
        assert!(report.rounds <= 3, "{report:?}");
    }

    /// A body of mass `m` moving at `vz` over a pad fixed to the ground
    /// (heavy, stuck) below it, joined by a strut of friction bound
    /// `bound` and no load law: the strut's stroke rate is the body's
    /// downward speed.
    fn strut_on_a_stuck_pad(m: f64, vz: f64, bound: f64) -> Problem<'static> {
        let strut = StrutRow {
            bound,
            ..StrutRow::default()
        };
        body_over_a_fixed_pad(m, vz, 1e9, strut)
    }

    /// A body of mass `m` moving at `vz` over a pad of mass `pad_mass`
    /// (heavy: fixed) below it, joined by `strut` along the vertical (its
    /// stroke rate the body's downward speed).
    fn body_over_a_fixed_pad(m: f64, vz: f64, pad_mass: f64, strut: StrutRow) -> Problem {
        let mut p = Problem::new(
            m,
            Matrix3::identity() * 10.0,
            Vector6::new(0.0, 0.0, vz, 0.0, 0.0, 0.0),
        );
        p.pads[0] = PadBlock {
            active: true,
            mass: Matrix3::identity() * pad_mass,
            free: Vector3::zeros(),
            struts: [
                StrutRow {
                    j_pad: Vector3::new(0.0, 0.0, 1.0),
                    j_vel: Vector3::new(0.0, 0.0, -1.0),
                    ..strut
                },
                StrutRow::default(),
                StrutRow::default(),
            ],
            contact: Contact::default(),
        };
        p
    }

    /// A strut row's exact Coulomb friction on a body: held while the
    /// impulse needed is within `F dt`, else sliding at `F`; a held row
    /// creeps less than 1e-6 m/s.
    #[test]
    fn a_strut_holds_within_its_friction_and_slides_past_it() {
        let m = 100.0;
        let bound = 8000.0 * DT;
        for v0 in [0.01, 0.05, 0.079, 0.081, 0.2, 1.0] {
            let mut p = strut_on_a_stuck_pad(m, -v0, bound);
            p.prepare().unwrap();
            p.start(None);
            let (imp, _) = p.solve().unwrap();
            let v = p.body[2];
            let slide = -(v0 - bound / m);
            if m * v0 <= bound {
                assert!(v.abs() <= 2.0 * RIGID_FRACTION * v0, "v0 {v0}: creep {v}");
                assert!((imp.strut[0][0].abs() - m * v0).abs() < 1e-5 * m * v0);
            } else {
                assert!((v - slide).abs() < 1e-9, "v0 {v0}: {v} against {slide}");
                assert!((imp.strut[0][0].abs() - bound).abs() < 1e-12);
            }
        }
    }

    /// The line search across a near-rigid kink: a body sliding on a strut
    /// at its friction, whose full Newton step (the row's slope zero while
    /// it slides) overshoots through the held band `|ṡ| ≤ R b` to the other
    /// side. The kinks found along the step bracket the band, and the step
    /// taken lands inside it with the directional derivative within the
    /// curvature condition, so that the next iteration holds the strut.
    #[test]
    fn the_line_search_lands_in_a_held_band() {
        let m = 100.0;
        let bound = 8000.0 * DT;
        let mut p = strut_on_a_stuck_pad(m, -0.05, bound);
        p.prepare().unwrap();
        // Start sliding upward at 1 m/s (stroke rate −1): the friction
        // pushes down at its bound, and the free motion (−0.05 m/s) is
        // the other way, inside what the friction holds (m v = 5 N·s <
        // 8 N·s): the solution is held.
        p.start(Some((
            Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
            [Vector3::zeros(); MAX_LEGS],
        )));
        let mut e = Eval::zeros();
        p.evaluate(&p.body, &p.pad_vel, &mut e);
        p.hessian(&mut e);
        let d = p.direction(&e).unwrap();
        let start = Problem::along(&e, &d);
        let (at_one, _) = p.slope_along(1.0, &d);
        assert!(start < 0.0 && at_one > 0.0, "the full step overshoots");
        let mut kinks = [0.0; 6 * MAX_LEGS];
        assert_eq!(p.kinks_along(&d, &mut kinks), 2, "the band's two edges");
        let alpha = p.line_search(&d, start, at_one);
        let (f, _) = p.slope_along(alpha, &d);
        assert!(
            f.abs() <= LINE_SEARCH_CURVATURE * start.abs(),
            "φ′ {f} of {start}"
        );
        let rate = p.body[2] + d.0[2] * alpha;
        let band = RIGID_FRACTION * p.pads[0].struts[0].compliance * bound;
        assert!(rate.abs() <= band, "rate {rate} outside ±{band}");
    }

    /// A rigid body standing on four held legs (an indeterminate support:
    /// twelve pad rows and four strut rows on a six-DOF body): the
    /// velocities are unique, every held row creeps below 1e-6 m/s, and the
    /// impulses are the same from any warm start.
    #[test]
    fn four_held_legs_give_one_answer_from_any_warm_start() {
        let m = 600.0;
        let inertia = Matrix3::from_diagonal(&Vector3::new(400.0, 400.0, 600.0));
        let free = Vector6::new(0.0, 0.0, -G * DT, 0.0, 0.0, 0.0);
        let build = || {
            let mut p = Problem::new(m, inertia, free);
            for (i, az) in [45.0f64, 135.0, 225.0, 315.0].iter().enumerate() {
                let (s, c) = az.to_radians().sin_cos();
                let r = Vector3::new(1.5 * c, 1.5 * s, -1.0);
                // The strut along the leg from body point r0 to the pad.
                let r0 = Vector3::new(0.8 * c, 0.8 * s, 0.25);
                let axis = (r - r0).normalize();
                p.pads[i] = PadBlock {
                    active: true,
                    mass: Matrix3::identity() * 5.0,
                    free: Vector3::new(0.0, 0.0, -G * DT),
                    struts: [
                        StrutRow {
                            // ṡ = axis·(v_body + ω×r0 − v_pad) (compression).
                            j_pad: -axis,
                            j_vel: axis,
                            j_omega: r0.cross(&axis),
                            bound: 8000.0 * DT,
                            ..StrutRow::default()
                        },
                        StrutRow::default(),
                        StrutRow::default(),
                    ],
                    contact: Contact {
                        normal: Normal::Rigid { target: 0.0 },
                        mu: 1.0,
                        ..Contact::default()
                    },
                };
            }
            p.prepare().unwrap();
            p
        };
        let mut answers = Vec::new();
        for warm in 0..3 {
            let mut p = build();
            match warm {
                0 => p.start(None),
                w => {
                    let b = Vector6::new(0.3 * w as f64, -0.2, 0.5, 0.1, -0.3, 0.2);
                    let mut pads = [Vector3::zeros(); MAX_LEGS];
                    for (k, v) in pads.iter_mut().enumerate().take(4) {
                        *v = Vector3::new(0.1 * k as f64, -0.4, 0.7 * w as f64);
                    }
                    p.start(Some((b, pads)));
                }
            }
            for pad in p.pads.iter_mut().take(4) {
                pad.contact.bound = [0.0, 10.0, 0.1][warm];
            }
            let (imp, report) = p.solve().unwrap();
            assert!(p.body.amax() < 1e-6, "body creeps {}", p.body);
            for k in 0..4 {
                assert!(
                    p.pad_vel[k].amax() < 1e-6,
                    "pad {k} creeps {}",
                    p.pad_vel[k]
                );
            }
            assert!(report.iterations < 200, "{report:?}");
            answers.push(imp);
        }
        // The ground carries the weight but for what the held rows creep
        // (below 1e-6 m/s, checked above).
        let weight = (m + 20.0) * G * DT;
        let total: f64 = answers[0].ground.iter().map(|g| g.z).sum();
        assert!(
            (total - weight).abs() < (m + 20.0) * 1e-6,
            "{total} vs {weight}"
        );
        for a in &answers[1..] {
            for k in 0..4 {
                assert!((a.ground[k] - answers[0].ground[k]).norm() < 1e-6 * weight);
                assert!((a.strut[k][0] - answers[0].strut[k][0]).abs() < 1e-6 * weight);
            }
        }
        // Symmetric: each pad carries a quarter.
        for k in 0..4 {
            assert!((answers[0].ground[k].z - total / 4.0).abs() < 1e-9 * weight);
        }
    }

    /// A strut's load law is solved exactly, with the body's end of it
    /// implicit too: a body on a spring-damper strut to a fixed pad ends
    /// the step where `m (v − v*) = dt (k (s₀ + dt ṡ) + c ṡ)`, `ṡ = −v`
    /// (backward Euler, closed form); with a crush plateau (a load that
    /// stops rising) as well.
    #[test]
    fn a_strut_load_law_is_solved_exactly_at_both_ends() {
        let (m, k, c, s0, vs) = (100.0, 2e5, 1000.0, 0.01, -2.0);
        let linear = |rate: f64| (DT * (k * (s0 + DT * rate) + c * rate), DT * (k * DT + c));
        let plateau = 1500.0;
        let crush = |rate: f64| {
            let f = k * (s0 + DT * rate) + c * rate;
            if f < plateau {
                (DT * f, DT * (k * DT + c))
            } else {
                (DT * plateau, 0.0)
            }
        };
        for (law, expect) in [
            (
                &linear as StrutLoad,
                (m * vs + DT * k * s0) / (m + DT * DT * k + DT * c),
            ),
            (&crush as StrutLoad, vs + DT * plateau / m),
        ] {
            let strut = StrutRow {
                load: Some(law),
                ..StrutRow::default()
            };
            let mut p = body_over_a_fixed_pad(m, vs, 1e12, strut);
            p.prepare().unwrap();
            p.start(None);
            let (_, report) = p.solve().unwrap();
            assert!(
                (p.body[2] - expect).abs() < 1e-9,
                "{} vs {expect}",
                p.body[2]
            );
            assert!((p.load_impulses()[0][0] - m * (p.body[2] - vs)).abs() < 1e-6);
            assert!(report.iterations <= 3, "{report:?}");
        }
    }

    /// A soil law row needs no regularisation: a pad driven into a linear
    /// soil `γₙ = dt k max(0, d₀ − dt vₙ)` ends where the momentum balance
    /// `m (vₙ − vₙ*) = γₙ(vₙ)` holds (closed form).
    #[test]
    fn a_soil_law_row_meets_its_closed_form() {
        let (m, k, d0, vs) = (5.0, 1e6, 0.01, -1.0);
        let law = |vn: f64| {
            let depth = d0 - DT * vn;
            if depth > 0.0 {
                (DT * k * depth, -DT * DT * k)
            } else {
                (0.0, 0.0)
            }
        };
        let mut p = pad_on_ground(m, Vector3::new(0.0, 0.0, vs), 0.0);
        p.pads[0].contact.normal = Normal::Law(&law);
        p.prepare().unwrap();
        p.start(None);
        p.solve().unwrap();
        // m (v − vs) = dt k (d0 − dt v)  ⇒  v = (m vs + dt k d0) / (m + dt² k).
        let expect = (m * vs + DT * k * d0) / (m + DT * DT * k);
        assert!(
            (p.pad_vel[0].z - expect).abs() < 1e-9,
            "{} vs {expect}",
            p.pad_vel[0].z
        );
    }
}
