//! The joint solve's line search ([`super`]): along a Newton direction
//! `d`, the directional derivative `φ′(α)` of `ℓ` and its slope, the kinks
//! of the near-rigid rows along `d`, and the step to `φ′`'s root.

use nalgebra::{Vector3, Vector6};

use super::{Normal, Problem, LINE_SEARCH_CURVATURE, LINE_SEARCH_STEPS};
use crate::model::MAX_LEGS;

impl Problem<'_> {
    /// The directional derivative of `ℓ` along `d` at `u + α d` and its
    /// derivative in `α`: `dᵀ M (u − u*) − Σ (J_r d) γ_r` and `dᵀ M d +
    /// Σ (J_r d)ᵀ G_r (J_r d)`, row by row (no blocks assembled).
    pub(super) fn slope_along(
        &self,
        alpha: f64,
        d: &(Vector6<f64>, [Vector3<f64>; MAX_LEGS]),
    ) -> (f64, f64) {
        let body = self.body + d.0 * alpha;
        let (dv, dw) = (
            d.0.fixed_rows::<3>(0).into_owned(),
            d.0.fixed_rows::<3>(3).into_owned(),
        );
        let dbody = body - self.body_free;
        let mut s = self.body_mass * dbody.fixed_rows::<3>(0).dot(&dv)
            + (self.body_inertia * dbody.fixed_rows::<3>(3).into_owned()).dot(&dw);
        let mut curv = self.body_mass * dv.norm_squared() + (self.body_inertia * dw).dot(&dw);
        for (i, p) in self.pads.iter().enumerate().filter(|(_, p)| p.active) {
            let dp = d.1[i];
            let v = self.pad_vel[i] + dp * alpha;
            s += (p.mass * (v - p.free)).dot(&dp);
            curv += (p.mass * dp).dot(&dp);
            for r in p.struts.iter().filter(|r| r.is_row()) {
                let along = r.j_pad.dot(&dp) + r.j_vel.dot(&dv) + r.j_omega.dot(&dw);
                let (g, c) = self.strut_row(r, Self::stroke_rate(r, &body, &v));
                s -= along * g;
                curv += along * along * c;
            }
            let c = &p.contact;
            let Some((gn, cn)) = self.normal_row(c, &v) else {
                continue;
            };
            let (gt, g2) = self.friction_row(c, &v);
            let (an, at) = (c.n.dot(&dp), c.in_plane(&dp));
            s -= an * gn + at.dot(&gt);
            curv += an * an * cn + at.dot(&(g2 * at));
        }
        (s, curv)
    }

    /// Where the near-rigid rows change regime along `d` inside `(0, 1)`:
    /// a strut friction's rate `±R b`, a rigid normal's touch, a pad's slip
    /// circle `|w| = R b` (the rows on which `φ′` is piecewise linear; a
    /// strut's load law is smooth between its own rare kinks). At most
    /// six per pad; written to `out`, their count returned.
    pub(super) fn kinks_along(
        &self,
        d: &(Vector6<f64>, [Vector3<f64>; MAX_LEGS]),
        out: &mut [f64; 6 * MAX_LEGS],
    ) -> usize {
        let mut n = 0;
        let mut push = |alpha: f64| {
            if alpha > 0.0 && alpha < 1.0 {
                out[n] = alpha;
                n += 1;
            }
        };
        let (dv, dw) = (
            d.0.fixed_rows::<3>(0).into_owned(),
            d.0.fixed_rows::<3>(3).into_owned(),
        );
        for (i, p) in self.pads.iter().enumerate().filter(|(_, p)| p.active) {
            let (v, dp) = (self.pad_vel[i], d.1[i]);
            for r in p.struts.iter().filter(|r| r.bound > 0.0) {
                let along = r.j_pad.dot(&dp) + r.j_vel.dot(&dv) + r.j_omega.dot(&dw);
                if along != 0.0 {
                    let rate = Self::stroke_rate(r, &self.body, &v);
                    let edge = self.eps * r.compliance * r.bound;
                    push((edge - rate) / along);
                    push((-edge - rate) / along);
                }
            }
            let c = &p.contact;
            if let Normal::Rigid { target } = c.normal {
                let along = c.n.dot(&dp);
                if along != 0.0 {
                    push((target - c.n.dot(&v)) / along);
                }
            }
            if c.bound > 0.0 && !matches!(c.normal, Normal::None) {
                // |w₀ + α w_d|² = (R b)²: a quadratic in α.
                let (w0, wd) = (c.slip(&v), c.in_plane(&dp));
                let edge = self.eps * c.compliance_t * c.bound;
                let (qa, qb, qc) = (
                    wd.norm_squared(),
                    w0.dot(&wd),
                    w0.norm_squared() - edge * edge,
                );
                let disc = qb * qb - qa * qc;
                if qa > 0.0 && disc >= 0.0 {
                    let root = disc.sqrt();
                    push((-qb - root) / qa);
                    push((-qb + root) / qa);
                }
            }
        }
        n
    }

    /// The line search, where the full step overshoots (`∇ℓ(u + d)·d =
    /// at_one > 0`): the step `α` at which the directional derivative has
    /// risen to within [`LINE_SEARCH_CURVATURE`] of its start from below.
    /// `φ′` is monotone (ℓ convex) and piecewise linear between the
    /// near-rigid rows' kinks ([`Problem::kinks_along`]): a bisection over
    /// the sorted kinks finds the piece holding the root, the secant
    /// through the piece's ends lands on it (exactly where the piece is
    /// linear), and regula falsi (Illinois) inside the piece finishes
    /// where a strut's load law or a slipping pad's disk bends it.
    pub(super) fn line_search(
        &self,
        d: &(Vector6<f64>, [Vector3<f64>; MAX_LEGS]),
        start: f64,
        at_one: f64,
    ) -> f64 {
        let mut kinks = [0.0; 6 * MAX_LEGS];
        let n = self.kinks_along(d, &mut kinks);
        let kinks = &mut kinks[..n];
        kinks.sort_unstable_by(f64::total_cmp);
        let tolerance = LINE_SEARCH_CURVATURE * start.abs();
        let (mut lo, mut hi, mut f_lo, mut f_hi) = (0.0, 1.0, start, at_one);
        // The piece: kinks (lo_k, hi_k] bisected until adjacent.
        let (mut a, mut b) = (0, n);
        while a < b {
            let m = (a + b) / 2;
            let f = self.slope_along(kinks[m], d).0;
            if f.abs() <= tolerance {
                return kinks[m];
            }
            if f < 0.0 {
                (lo, f_lo, a) = (kinks[m], f, m + 1);
            } else {
                (hi, f_hi, b) = (kinks[m], f, m);
            }
        }
        let mut alpha = lo;
        for _ in 0..LINE_SEARCH_STEPS {
            alpha = lo - f_lo * (hi - lo) / (f_hi - f_lo);
            let f = self.slope_along(alpha, d).0;
            if f.abs() <= tolerance {
                break;
            }
            if f < 0.0 {
                (lo, f_lo) = (alpha, f);
                f_hi *= 0.5;
            } else {
                (hi, f_hi) = (alpha, f);
                f_lo *= 0.5;
            }
        }
        alpha
    }
}
