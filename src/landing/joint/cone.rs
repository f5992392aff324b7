//! The joint solve's Tresca rounds ([`super`]): each pad's Coulomb bound
//! `b = μ γₙ + P dt` found as the root of its residual
//! `r(b) = μ γₙ(b) + P dt − b`, one convex solve per round, each warm
//! started from the last.
//!
//! After each round's solve the bounds move:
//!
//! * a stuck pad (its friction inside its disk) whose friction is also
//!   inside the cone it carries takes that cone's bound exactly and needs no
//!   further round: the Huber disk gives the same impulse at this solution
//!   for any bound at or above it, so the solution is the one with that
//!   bound too;
//! * each other pad's bound moves inside a bracket of its root (`r > 0`
//!   below it, `r ≤ 0` above): until both ends are known by steps that
//!   double while the residual keeps its sign (the first is the plain
//!   update `b ← b + r`; where the normal impulse follows the bound
//!   closely, the plain update crawls), then by the secant through the
//!   ends, kept inside them (Illinois), which neither two-cycles where the
//!   round map is steeper than −1 nor runs off where it rises faster than
//!   one. A Newton step on the residuals (with `∂γₙ/∂b` from the factored
//!   Hessian) halves the rounds but picks other roots where the conditions
//!   have more than one: `docs/physics/joint.md`.
//!
//! They stop when every residual is within the solve's tolerance as the
//! slip velocity it would make (`w_t |r| ≤` [`TOLERANCE_MPS`]) or its
//! bracket has closed to it; past [`MAX_BOUND_ROUNDS`] the solve has
//! failed.

use super::{
    Eval, Failure, Impulses, Normal, Problem, Report, DIRECT_ITERATIONS, MAX_BOUND_ROUNDS,
    RIGID_FRACTION, TOLERANCE_MPS,
};
use crate::model::MAX_LEGS;

/// One pad's bracket of its residual's root, and the fallback's state.
#[derive(Clone, Copy)]
struct Bracket {
    /// A bound with `r > 0` and its residual.
    below: Option<(f64, f64)>,
    /// A bound with `r ≤ 0` and its residual.
    above: Option<(f64, f64)>,
    /// The doubling step's factor while one end is known.
    growth: f64,
    /// Which end the last round replaced (`true`: below).
    last_side: Option<bool>,
}

impl Bracket {
    const OPEN: Bracket = Bracket {
        below: None,
        above: None,
        growth: 0.5,
        last_side: None,
    };

    /// Whether both ends are known and within the tolerance of each other
    /// (as the slip velocity, `w_t` the pad's tangential compliance): the
    /// round map jumps there (a near-rigid row changing regime).
    fn closed(&self, w_t: f64) -> bool {
        match (self.below, self.above) {
            (Some((lo, _)), Some((hi, _))) => (hi - lo).abs() * w_t <= TOLERANCE_MPS,
            _ => false,
        }
    }

    /// Record residual `r` at bound `b`; the next bound: the bracketed
    /// secant, or with one end known a step that doubles.
    fn next(&mut self, b: f64, r: f64) -> f64 {
        // Illinois: where the same end is replaced twice running, the kept
        // end's residual is halved, so that the secant does not stall on
        // it; where the ends alternate the plain secant is left alone.
        let side = r > 0.0;
        let (end, other) = if side {
            (&mut self.below, &mut self.above)
        } else {
            (&mut self.above, &mut self.below)
        };
        if end.is_some() && self.last_side == Some(side) {
            if let Some((_, r)) = other.as_mut() {
                *r *= 0.5;
            }
        }
        self.last_side = Some(side);
        *end = Some((b, r));
        match (self.below, self.above) {
            (Some((lo, r_lo)), Some((hi, r_hi))) => lo - r_lo * (hi - lo) / (r_hi - r_lo),
            // One end only: steps that double while the residual keeps its
            // sign find the other in a few rounds (where the normal impulse
            // follows the bound closely, the plain update crawls).
            _ => {
                self.growth *= 2.0;
                (b + r * self.growth).max(0.0)
            }
        }
    }
}

impl Problem<'_> {
    /// Solve: Newton in Tresca rounds until the friction bounds `μ γₙ + P
    /// dt` settle. Call [`Problem::prepare`] and [`Problem::start`] first;
    /// the contacts' `bound` is their first round's (the warm start's
    /// normal impulse).
    pub fn solve(&mut self) -> Result<(Impulses, Report), Failure> {
        let mut report = Report::default();
        // The Newton iterations' two evaluations (this point and the
        // trial), kept across the rounds.
        let mut evals = [Eval::zeros(), Eval::zeros()];
        let mut brackets = [Bracket::OPEN; MAX_LEGS];
        for round in 0..MAX_BOUND_ROUNDS {
            report.rounds = round + 1;
            self.eps = RIGID_FRACTION;
            if self
                .newton(&mut report, DIRECT_ITERATIONS, &mut evals)
                .is_err()
            {
                self.continuation(&mut report, &mut evals)?;
            }
            let residuals = self.residuals(&brackets);
            if residuals.iter().all(Option::is_none) {
                return Ok((self.impulses_at(&self.body, &self.pad_vel), report));
            }
            for (i, r) in residuals.iter().enumerate() {
                if let Some(r) = *r {
                    let c = &mut self.pads[i].contact;
                    c.bound = brackets[i].next(c.bound, r);
                }
            }
        }
        Err(Failure::Bounds)
    }

    /// Each pad's residual `r = μ γₙ + P dt − b` where its bound must
    /// still move (`None` where it has settled); a stuck pad inside the
    /// cone it carries takes that bound here (module doc).
    fn residuals(&mut self, brackets: &[Bracket; MAX_LEGS]) -> [Option<f64>; MAX_LEGS] {
        let mut out = [None; MAX_LEGS];
        for i in 0..MAX_LEGS {
            let (p, c) = (&self.pads[i], &self.pads[i].contact);
            if !p.active || matches!(c.normal, Normal::None) {
                continue;
            }
            let target = c.mu * self.normals[i].max(0.0) + c.passive;
            if self.stuck_friction(i).is_some_and(|f| f <= target) {
                self.pads[i].contact.bound = target;
                continue;
            }
            let residual = target - c.bound;
            if residual.abs() * c.compliance_t <= TOLERANCE_MPS
                || brackets[i].closed(c.compliance_t)
            {
                continue;
            }
            out[i] = Some(residual);
        }
        out
    }

    /// Pad `i`'s friction impulse's size at the solution where it sticks
    /// (its slip `|w| ≤ R b`: the impulse `|w| / R` inside its disk);
    /// `None` where it slides or has no cone.
    fn stuck_friction(&self, i: usize) -> Option<f64> {
        let c = &self.pads[i].contact;
        let y = c.slip(&self.pad_vel[i]).norm() / (self.eps * c.compliance_t);
        (c.bound > 0.0 && y <= c.bound).then_some(y)
    }
}
