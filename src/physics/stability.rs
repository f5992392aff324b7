//! Support polygon, stability margins and static tip-over angles.
//!
//! The support polygon is the footpads in leg (azimuth) order, projected
//! along gravity. For each edge, the margin in metres is the horizontal
//! distance from the projected c.g. to the edge line (positive inside), and
//! the margin in degrees is `atan2(d, h)`, the rotation about that edge that
//! would bring the c.g. over it (`h`: c.g. height above the edge line). The
//! lander's margin is the least over the edges.
//!
//! Static tip-over angle: on a slope `θ` the c.g. projects along gravity onto
//! the footprint plane at `h tan θ` downhill of its own foot, so the lander
//! stands while `h tan θ < d`, `d` being the distance from the c.g. axis to
//! the footprint boundary along the downhill direction: `θ_tip = atan(d/h)`.
//!
//! Tip-over energy about an edge (see [`pivot`]): rotating about the edge
//! line (unit `ê`, from pad `a` to pad `b` in counter-clockwise order), the
//! c.g. moves on a circle of radius `r = |p|`, `p` its perpendicular offset
//! from the line. Its highest point on that circle is `r √(1 − ê_z²)` above
//! the line, so the potential energy still needed to bring the c.g. over
//! the edge is `U = m g (r √(1 − ê_z²) − p_z) ≥ 0` (zero at the tipping
//! point). A rotation `ω · ê > 0` carries the c.g. outward over the edge;
//! its kinetic energy about the edge is `T = ½ (êᵀ I ê + m r²) (ω · ê)²`.
//! For rigid pivoting `U − T` is conserved (`m g z + T` is), which makes it
//! the natural limit-state function of tip-over.

use nalgebra::{Matrix3, Vector2, Vector3};

/// Slack, a fraction of an edge, when a ray meets a support polygon's
/// edge at one of its ends (a vertex is on both edges).
const EDGE_ROUND_OFF: f64 = 1e-12;

/// The lander about its support polygon at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pivot {
    /// Least horizontal distance from the c.g. to an edge, m (negative
    /// outside).
    pub margin_m: f64,
    /// Least angular margin `atan2(d, h)` over the edges, rad (negative
    /// outside); its edge is the current pivot edge.
    pub margin_rad: f64,
    /// Least potential energy over the edges still needed to bring the c.g.
    /// over one, J (zero at a tipping point).
    pub potential_to_tip_j: f64,
    /// Rotational kinetic energy about the pivot edge, counted when the
    /// rotation carries the c.g. outward over it, J.
    pub tipping_kinetic_j: f64,
}

/// The mass, inertia and motion [`pivot`] weighs the geometry with.
#[derive(Debug, Clone, Copy)]
pub struct Inertial {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Inertia about the c.g., world axes, kg·m².
    pub inertia: Matrix3<f64>,
    /// Angular velocity, world, rad/s.
    pub omega: Vector3<f64>,
    /// Gravity, m/s².
    pub gravity_mps2: f64,
}

/// Margins and tip-over energies of the c.g. `cg` over the polygon of
/// `pads` (counter-clockwise seen from above), for a body `body`.
pub fn pivot(pads: &[Vector3<f64>], cg: &Vector3<f64>, body: &Inertial) -> Pivot {
    let n = pads.len();
    let mut out = Pivot {
        margin_m: f64::INFINITY,
        margin_rad: f64::INFINITY,
        potential_to_tip_j: f64::INFINITY,
        tipping_kinetic_j: 0.0,
    };
    let mg = body.mass_kg * body.gravity_mps2;
    // The least angle atan2(d, h), found by comparing (d, h) pairs so that
    // only one atan2 is evaluated (the comparison is exact for h > 0).
    let mut best: Option<(f64, f64)> = None;
    let less = |(d1, h1): (f64, f64), (d2, h2): (f64, f64)| {
        if h1 > 0.0 && h2 > 0.0 {
            d1 * h2 < d2 * h1
        } else {
            d1.atan2(h1) < d2.atan2(h2)
        }
    };
    for i in 0..n {
        let a = pads[i];
        let b = pads[(i + 1) % n];
        let ab = Vector2::new(b.x - a.x, b.y - a.y);
        let len = ab.norm();
        if len < MIN_EDGE_M {
            continue;
        }
        let e = ab / len;
        let inward = Vector2::new(-e.y, e.x);
        let rel = Vector2::new(cg.x - a.x, cg.y - a.y);
        let d = rel.dot(&inward);
        let t = rel.dot(&e) / len;
        let h = cg.z - (a.z + (b.z - a.z) * t);
        out.margin_m = out.margin_m.min(d);
        // Energies about the 3-D edge line.
        let e3 = (b - a).normalize();
        let w = cg - a;
        let p = w - e3 * w.dot(&e3);
        let r = p.norm();
        let top = r * (1.0 - e3.z * e3.z).max(0.0).sqrt();
        let u = (mg * (top - p.z)).max(0.0);
        out.potential_to_tip_j = out.potential_to_tip_j.min(u);
        if best.is_none_or(|b| less((d, h), b)) {
            best = Some((d, h));
            let we = body.omega.dot(&e3).max(0.0);
            let ie = e3.dot(&(body.inertia * e3)) + body.mass_kg * r * r;
            out.tipping_kinetic_j = 0.5 * ie * we * we;
        }
    }
    out.margin_rad = best.map_or(f64::INFINITY, |(d, h)| d.atan2(h));
    out
}

/// Edges shorter than this are skipped (coincident pads), m.
const MIN_EDGE_M: f64 = 1e-9;

/// Least margins over the polygon edges: `(metres, radians)`.
pub fn margins(pads: &[Vector3<f64>], cg: &Vector3<f64>) -> (f64, f64) {
    let still = Inertial {
        mass_kg: 0.0,
        inertia: Matrix3::zeros(),
        omega: Vector3::zeros(),
        gravity_mps2: 0.0,
    };
    let p = pivot(pads, cg, &still);
    (p.margin_m, p.margin_rad)
}

/// Distance from `origin` along unit `dir` to the boundary of the convex
/// polygon `poly` (counter-clockwise), or `None` if the ray misses.
pub fn ray_to_boundary(
    poly: &[Vector2<f64>],
    origin: Vector2<f64>,
    dir: Vector2<f64>,
) -> Option<f64> {
    let n = poly.len();
    let mut best: Option<f64> = None;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let e = b - a;
        let denom = dir.x * e.y - dir.y * e.x;
        if denom.abs() < 1e-14 {
            continue;
        }
        let w = a - origin;
        let t = (w.x * e.y - w.y * e.x) / denom;
        let s = (w.x * dir.y - w.y * dir.x) / denom;
        if t > 0.0 && (-EDGE_ROUND_OFF..=1.0 + EDGE_ROUND_OFF).contains(&s) {
            best = Some(best.map_or(t, |b: f64| b.min(t)));
        }
    }
    best
}

/// Static tip angle (rad) for downhill direction `azimuth` (rad, body
/// axes): footprint `pads` in body axes (their plane is taken as the
/// footprint plane, normal body z), c.g. `cg` in body axes.
pub fn static_tip_angle(pads: &[Vector3<f64>], cg: &Vector3<f64>, azimuth: f64) -> Option<f64> {
    let plane_z = pads.iter().map(|p| p.z).sum::<f64>() / pads.len() as f64;
    let h = cg.z - plane_z;
    let poly: Vec<Vector2<f64>> = pads.iter().map(|p| Vector2::new(p.x, p.y)).collect();
    let d = ray_to_boundary(
        &poly,
        Vector2::new(cg.x, cg.y),
        Vector2::new(azimuth.cos(), azimuth.sin()),
    )?;
    Some(d.atan2(h))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Vec<Vector3<f64>> {
        (0..4)
            .map(|i| {
                let a = std::f64::consts::FRAC_PI_2 * i as f64 + std::f64::consts::FRAC_PI_4;
                Vector3::new(a.cos(), a.sin(), 0.0)
            })
            .collect()
    }

    #[test]
    fn margins_of_a_centered_cg() {
        let pads = square();
        let (m, a) = margins(&pads, &Vector3::new(0.0, 0.0, 1.0));
        let d = std::f64::consts::FRAC_1_SQRT_2;
        assert!((m - d).abs() < 1e-12);
        assert!((a - d.atan2(1.0)).abs() < 1e-12);
        // Outside: negative.
        let (m, a) = margins(&pads, &Vector3::new(1.0, 0.0, 1.0));
        assert!(m < 0.0 && a < 0.0);
    }

    /// A square footprint of half-width `a` (edge distance) under a c.g.
    /// `h` high: `U = m g (√(a² + h²) − h)` about the nearest edges, and
    /// the kinetic energy of a rotation about an edge counts only when it
    /// carries the c.g. outward over it.
    #[test]
    fn tip_energy_over_an_edge_matches_the_closed_form() {
        let pads = square();
        let a = std::f64::consts::FRAC_1_SQRT_2;
        let h = 0.5;
        let body = |w: Vector3<f64>| Inertial {
            mass_kg: 10.0,
            inertia: Matrix3::identity() * 2.0,
            omega: w,
            gravity_mps2: 3.0,
        };
        let p = pivot(&pads, &Vector3::new(0.0, 0.0, h), &body(Vector3::zeros()));
        let u = 10.0 * 3.0 * ((a * a + h * h).sqrt() - h);
        assert!((p.potential_to_tip_j - u).abs() < 1e-12, "{p:?}");
        assert_eq!(p.tipping_kinetic_j, 0.0);
        // Shift the c.g. towards −y: the edge at y = −a (from pad 2 at
        // (−a, −a) to pad 3 at (a, −a), direction +x) is the pivot edge; a
        // rotation about +x tips over it, about −x does not.
        let cg = Vector3::new(0.0, -0.3, h);
        let w = 0.7;
        let r2 = (a - 0.3) * (a - 0.3) + h * h;
        let tipping = pivot(&pads, &cg, &body(Vector3::new(w, 0.0, 0.0)));
        assert!((tipping.tipping_kinetic_j - 0.5 * (2.0 + 10.0 * r2) * w * w).abs() < 1e-12);
        let back = pivot(&pads, &cg, &body(Vector3::new(-w, 0.0, 0.0)));
        assert_eq!(back.tipping_kinetic_j, 0.0);
        // At the tipping point the potential still needed is zero.
        let over = pivot(&pads, &Vector3::new(0.0, -a, h), &body(Vector3::zeros()));
        assert!(over.potential_to_tip_j.abs() < 1e-12 && over.margin_m.abs() < 1e-12);
    }

    #[test]
    fn static_angles_leg_and_edge() {
        let pads = square();
        let cg = Vector3::new(0.0, 0.0, 0.5);
        let leg = static_tip_angle(&pads, &cg, std::f64::consts::FRAC_PI_4).unwrap();
        let edge = static_tip_angle(&pads, &cg, 0.0).unwrap();
        assert!((leg - 2f64.atan()).abs() < 1e-12);
        assert!((edge - (std::f64::consts::FRAC_1_SQRT_2 / 0.5).atan()).abs() < 1e-12);
    }
}
