//! The rows of the joint solve ([`super`]): a strut's load law and
//! friction, a pad's normal law and ground friction, each pad's block, and
//! the Huber impulses of the near-rigid rows.

use nalgebra::{Matrix3, SMatrix, Vector2, Vector3};

/// A strut's load law over the step: at the end-of-step stroke rate `ṡ`,
/// the impulse of its load `dt F(ṡ)` (compression positive) and its slope
/// `dt dF/dṡ ≥ 0`, N·s and kg. A strut whose load rises with its stroke
/// rate (its elastic law at `s + dt ṡ` and its damping, each
/// non-decreasing) has a convex cost `∫ dt F`, and the solve takes it
/// exactly, with no linearisation.
pub type StrutLoad<'a> = &'a dyn Law;

/// A monotone law of a row: at the row's end-of-step velocity, its impulse
/// over the step and that impulse's slope in the velocity.
pub trait Law {
    /// `(impulse, d impulse / d velocity)`, N·s and kg.
    fn at(&self, velocity: f64) -> (f64, f64);
}

impl<F: Fn(f64) -> (f64, f64)> Law for F {
    fn at(&self, velocity: f64) -> (f64, f64) {
        self(velocity)
    }
}

/// A strut row: its stroke rate `ṡ = j_pad·v_p + j_vel·v + j_omega·ω +
/// offset`, its friction bound `F dt` and its load law, if any.
#[derive(Clone, Copy, Default)]
pub struct StrutRow<'a> {
    /// Stroke rate per unit pad velocity.
    pub j_pad: Vector3<f64>,
    /// Stroke rate per unit body velocity.
    pub j_vel: Vector3<f64>,
    /// Stroke rate per unit body angular velocity, m.
    pub j_omega: Vector3<f64>,
    /// What the modes add to the stroke rate, m/s.
    pub offset: f64,
    /// The friction impulse's bound `F dt`, N·s (0: no row).
    pub bound: f64,
    /// Its diagonal Delassus entry `w`, s/kg (set by [`Problem::prepare`]):
    /// its compliance is `R = ε w`.
    pub compliance: f64,
    /// Its load law over the step (none: the load is in the pad's block).
    pub load: Option<StrutLoad<'a>>,
}

impl StrutRow<'_> {
    /// Whether the row takes part in the solve.
    pub(super) fn is_row(&self) -> bool {
        self.bound > 0.0 || self.load.is_some()
    }

    /// The stroke rate per unit body velocity and angular velocity.
    pub(super) fn j_body(&self) -> nalgebra::Vector6<f64> {
        let (v, w) = (self.j_vel, self.j_omega);
        nalgebra::Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }
}

/// The normal law of a pad's contact.
#[derive(Clone, Copy)]
pub enum Normal<'a> {
    /// No ground under the pad this step.
    None,
    /// Rigid ground: the velocity that ends the step at the surface, m/s.
    Rigid {
        /// `v̂ₙ`, m/s.
        target: f64,
    },
    /// A soil law: the normal impulse over the step and its slope in the
    /// end-of-step normal velocity, `(γₙ, dγₙ/dvₙ ≤ 0)`, N·s and kg.
    Law(&'a dyn Law),
}

/// A pad's ground contact.
#[derive(Clone, Copy)]
pub struct Contact<'a> {
    /// Ground normal (world).
    pub n: Vector3<f64>,
    /// Ground tangents (world).
    pub t: [Vector3<f64>; 2],
    /// The normal law.
    pub normal: Normal<'a>,
    /// Friction coefficient.
    pub mu: f64,
    /// The passive resistance's impulse over the step, N·s.
    pub passive: f64,
    /// The stick target: the in-plane velocity that keeps the pad at its
    /// anchor, m/s.
    pub target_t: Vector2<f64>,
    /// Normal diagonal Delassus entry, s/kg (set by [`Problem::prepare`]):
    /// the rigid normal's compliance is `ε` times it.
    pub compliance_n: f64,
    /// Tangential diagonal Delassus entry (mean of the two axes), s/kg:
    /// the friction's compliance is `ε` times it.
    pub compliance_t: f64,
    /// The friction bound of this round, N·s.
    pub bound: f64,
}

impl Contact<'_> {
    /// A velocity's in-plane part on the ground axes, m/s.
    pub(super) fn in_plane(&self, v: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(self.t[0].dot(v), self.t[1].dot(v))
    }

    /// A pad velocity's slip from the stick target, `w = v_t − v̂_t`, m/s.
    pub(super) fn slip(&self, v: &Vector3<f64>) -> Vector2<f64> {
        self.in_plane(v) - self.target_t
    }
}

impl Default for Contact<'_> {
    fn default() -> Self {
        Contact {
            n: Vector3::z(),
            t: [Vector3::x(), Vector3::y()],
            normal: Normal::None,
            mu: 0.0,
            passive: 0.0,
            target_t: Vector2::zeros(),
            compliance_n: 0.0,
            compliance_t: 0.0,
            bound: 0.0,
        }
    }
}

/// One free pad's block.
#[derive(Clone, Copy)]
pub struct PadBlock<'a> {
    /// Whether the pad is free this step (else the rest is ignored).
    pub active: bool,
    /// Its step matrix `A`, kg.
    pub mass: Matrix3<f64>,
    /// Its velocity without ground or friction impulses, m/s.
    pub free: Vector3<f64>,
    /// Its struts' rows (main, drag, drag).
    pub struts: [StrutRow<'a>; 3],
    /// Its ground contact.
    pub contact: Contact<'a>,
}

impl Default for PadBlock<'_> {
    fn default() -> Self {
        PadBlock {
            active: false,
            mass: Matrix3::identity(),
            free: Vector3::zeros(),
            struts: [StrutRow::default(); 3],
            contact: Contact::default(),
        }
    }
}

/// Huber cost's impulse and curvature for a scalar row: `γ = −clamp(v/R,
/// −b, b)`, `G = −dγ/dv`.
pub(super) fn huber(v: f64, compliance: f64, bound: f64) -> (f64, f64) {
    let y = -v / compliance;
    if y.abs() <= bound {
        (y, 1.0 / compliance)
    } else {
        (bound.copysign(y), 0.0)
    }
}

/// The disk's impulse and curvature for a slip `w`: `γ = −P_b(w/R)`.
pub(super) fn huber_disk(
    w: Vector2<f64>,
    compliance: f64,
    bound: f64,
) -> (Vector2<f64>, SMatrix<f64, 2, 2>) {
    let y = -w / compliance;
    let norm = y.norm();
    if norm <= bound {
        (y, SMatrix::<f64, 2, 2>::identity() / compliance)
    } else {
        let dir = y / norm;
        let wn = w.norm();
        let g = (SMatrix::<f64, 2, 2>::identity() - dir * dir.transpose()) * (bound / wn);
        (dir * bound, g)
    }
}
