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

use nalgebra::{Vector2, Vector3};

/// Least margins over the polygon edges: `(metres, radians)`.
pub fn margins(pads: &[Vector3<f64>], cg: &Vector3<f64>) -> (f64, f64) {
    let n = pads.len();
    let mut min_m = f64::INFINITY;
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
        if len < 1e-9 {
            continue;
        }
        let e = ab / len;
        let inward = Vector2::new(-e.y, e.x);
        let rel = Vector2::new(cg.x - a.x, cg.y - a.y);
        let d = rel.dot(&inward);
        let t = rel.dot(&e) / len;
        let h = cg.z - (a.z + (b.z - a.z) * t);
        min_m = min_m.min(d);
        if best.is_none_or(|b| less((d, h), b)) {
            best = Some((d, h));
        }
    }
    (min_m, best.map_or(f64::INFINITY, |(d, h)| d.atan2(h)))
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
        if t > 0.0 && (-1e-12..=1.0 + 1e-12).contains(&s) {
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
