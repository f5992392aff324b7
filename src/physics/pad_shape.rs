//! A footpad's shape as the soil meets it: the underside's profile of a
//! flat, dished or spherical pad, and the area of the outline of a tilted
//! pad below the undisturbed surface, by one radial integral evaluated
//! with Gauss–Legendre in a cosine map (`tilted_area`).

use super::soil::PadShape;

/// Least `sqrt(R^2 - rho^2)`, a fraction of the sphere's radius `R`, the
/// spherical pad's slope divides by: at the rim the slope is vertical.
const RIM_FRACTION: f64 = 1e-12;

/// The underside's height above its lowest point at radius `ρ` from the
/// axis, and its slope `dz/dρ`, of a pad of rim radius `rim`.
fn profile(shape: PadShape, rim: f64, rho: f64) -> (f64, f64) {
    match shape {
        PadShape::Flat => (0.0, 0.0),
        PadShape::Dished {
            base_radius_m: rb,
            crown_height_m: h,
        } => {
            let slope = h / (rim - rb);
            if rho <= rb {
                (0.0, 0.0)
            } else {
                (slope * (rho - rb), slope)
            }
        }
        PadShape::Spherical {
            sphere_radius_m: rs,
        } => {
            let q = (rs * rs - rho * rho).max(0.0).sqrt();
            (rs - q, rho / q.max(RIM_FRACTION * rs))
        }
    }
}

/// Bearing area of a pad of rim radius `rim` tilted `τ > 0` from the
/// surface normal with its lowest point `d` deep, m².
///
/// In the pad's axes (`ρ`, `ψ` about its axis, `ψ = 0` towards the low
/// side) the underside is `z = f(ρ)` ([`profile`]); its height over the
/// surface is `Z = f cos τ − ρ cos ψ sin τ`, least (`Z₀`, [`lowest`]) at
/// the lowest point. The part below the surface, `Z ≤ Z₀ + d`, is on the
/// ring of radius `ρ` the arc `|ψ| ≤ ψ₀(ρ)`, `cos ψ₀ = (f cos τ − Z₀ −
/// d)/(ρ sin τ)` clamped to `[−1, 1]`, and the surface coordinate along
/// the tilt is `X = ρ cos ψ cos τ + f sin τ`, so the projection on the
/// surface has the area element `(cos τ + f′ cos ψ sin τ) ρ dψ dρ`:
///
/// `A = ∫₀^R 2ρ (ψ₀ cos τ + f′ sin τ sin ψ₀) dρ`,
///
/// one integral over the radius (the underside a graph over the surface,
/// `τ < 90° −` the steepest wall). For a flat disc it is the circular
/// segment of height `d / sin τ` foreshortened by `cos τ`; a sphere's cap
/// below the surface, while within the rim, projects to the circle of
/// radius `√(2 ρ_s d − d²)` whatever the tilt (both tests). Gauss–Legendre,
/// six points in `θ`, `ρ = a + (b − a)(1 − cos θ)/2`, on each piece
/// `[a, b]` between the radii where `f′` jumps (the dish's base edge) and
/// where a ring starts or ends being wholly above or below the surface
/// (`cos ψ₀ = ±1`); a piece wholly below is its annulus in closed form.
pub(crate) fn tilted_area(shape: PadShape, rim: f64, tau: f64, d: f64) -> f64 {
    // Gauss–Legendre in θ on [0, π] (six points), with the map's
    // `(1 − cos θ)/2` and `(π/4) sin θ` precomputed.
    const NODES: [(f64, f64, f64); 6] = gauss_in_theta();
    let (sin, cos) = tau.sin_cos();
    let level = lowest(shape, rim, sin, cos) + d;
    // cos ψ₀ on the ring of radius ρ, clamped, and the underside's slope.
    let arc = |rho: f64| -> (f64, f64) {
        let (f, slope) = profile(shape, rim, rho);
        let along = rho * sin;
        let k = if along > 0.0 {
            ((f * cos - level) / along).clamp(-1.0, 1.0)
        } else if f * cos <= level {
            -1.0
        } else {
            1.0
        };
        (k, slope)
    };
    let ring = |rho: f64| -> f64 {
        let (k, slope) = arc(rho);
        // sin ψ₀ = √(1 − cos² ψ₀).
        2.0 * rho * (k.acos() * cos + slope * sin * (1.0 - k * k).sqrt())
    };
    // The pieces' ends: at most the axis, the rim, the dish's base edge
    // and two crossings of each of `cos ψ₀ = ±1` per smooth piece.
    let mut ends = [0.0; 10];
    let mut n = 0;
    let mut add = |r: f64| {
        if r > 0.0 && r < rim && n < ends.len() {
            ends[n] = r;
            n += 1;
        }
    };
    for sign in [1.0, -1.0] {
        // f cos τ − sign ρ sin τ = level on each piece.
        match shape {
            PadShape::Flat => add(-sign * level / sin),
            PadShape::Dished {
                base_radius_m: rb,
                crown_height_m: h,
            } => {
                add(rb);
                if -sign * level / sin <= rb {
                    add(-sign * level / sin);
                }
                let sc = h / (rim - rb) * cos;
                let denom = sc - sign * sin;
                if denom != 0.0 {
                    let r = (level + sc * rb) / denom;
                    if r >= rb {
                        add(r);
                    }
                }
            }
            PadShape::Spherical {
                sphere_radius_m: rs,
            } => {
                // √(ρ_s² − ρ²) = u − sign ρ t, u = ρ_s − level/cos τ.
                let (u, t) = (rs - level / cos, sin / cos);
                let (qa, qb, qc) = (1.0 + t * t, -2.0 * sign * u * t, u * u - rs * rs);
                let disc = qb * qb - 4.0 * qa * qc;
                if disc >= 0.0 {
                    for root in [
                        (-qb - disc.sqrt()) / (2.0 * qa),
                        (-qb + disc.sqrt()) / (2.0 * qa),
                    ] {
                        if u - sign * root * t >= 0.0 {
                            add(root);
                        }
                    }
                }
            }
        }
    }
    let ends = &mut ends[..n];
    ends.sort_by(f64::total_cmp);
    // Each piece in `ρ = a + (b − a)(1 − cos θ)/2`: the arc's `ψ₀` has a
    // square-root end where a ring starts or stops crossing the surface,
    // smooth in `θ`.
    let mut area = 0.0;
    let mut from = 0.0;
    for &to in ends.iter().chain(std::iter::once(&rim)) {
        if to > from {
            let span = to - from;
            // A piece wholly below the surface (every ring whole, ψ₀ = π)
            // is the annulus `π cos τ (b² − a²)`; wholly above, nothing.
            let k = [arc(from).0, arc(0.5 * (from + to)).0, arc(to).0];
            if k.iter().all(|&k| k <= -1.0) {
                area += std::f64::consts::PI * cos * (to * to - from * from);
            } else if k.iter().any(|&k| k < 1.0) {
                for (u, w, jac) in NODES {
                    area += w * jac * span * ring(from + span * u);
                }
            }
        }
        from = to;
    }
    area
}

/// The nodes of `tilted_area`'s rule: `((1 − cos θ)/2, w, (π/4) sin θ)`
/// at the six Gauss–Legendre points of `θ ∈ [0, π]` (abscissae
/// `±0.238619…`, `±0.661209…`, `±0.932470…` on `[−1, 1]`), so that a piece
/// `[a, b]` sums `w jac (b − a) ring(a + (b − a) u)`.
const fn gauss_in_theta() -> [(f64, f64, f64); 6] {
    // cos and sin of θ = (π/2)(1 ∓ x) are written out (a const fn cannot
    // call them), checked by the test of this rule.
    const W: [f64; 3] = [
        0.467_913_934_572_691,
        0.360_761_573_048_138_6,
        0.171_324_492_379_170_4,
    ];
    const COS_SIN: [(f64, f64); 6] = [
        (0.366_107_024_140_609_9, 0.930_572_752_059_132),
        (-0.366_107_024_140_609_8, 0.930_572_752_059_132_1),
        (0.861_707_499_159_594_3, 0.507_405_346_731_898_1),
        (-0.861_707_499_159_594_2, 0.507_405_346_731_898_3),
        (0.994_379_146_897_270_9, 0.105_877_817_392_764_83),
        (-0.994_379_146_897_270_9, 0.105_877_817_392_764_93),
    ];
    let q = std::f64::consts::FRAC_PI_4;
    let mut out = [(0.0, 0.0, 0.0); 6];
    let mut k = 0;
    while k < 6 {
        out[k] = (0.5 * (1.0 - COS_SIN[k].0), W[k / 2], q * COS_SIN[k].1);
        k += 1;
    }
    out
}

/// The least height `Z₀` of a tilted underside over the surface, relative
/// to its axis point at the base (`tilted_area`): `min f(ρ) cos τ − ρ sin
/// τ` over `ρ ≤ R`, m.
fn lowest(shape: PadShape, rim: f64, sin: f64, cos: f64) -> f64 {
    match shape {
        PadShape::Flat => -rim * sin,
        PadShape::Dished {
            base_radius_m: rb,
            crown_height_m: h,
        } => (-rb * sin).min(h * cos - rim * sin),
        PadShape::Spherical {
            sphere_radius_m: rs,
        } => {
            // Where the sphere's normal is the surface's, ρ = ρ_s sin τ.
            let at = (rs * sin).min(rim);
            profile(shape, rim, at).0 * cos - at * sin
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DISH: PadShape = PadShape::Dished {
        base_radius_m: 0.1,
        crown_height_m: 0.05,
    };
    const SPHERE: PadShape = PadShape::Spherical {
        sphere_radius_m: 0.4,
    };

    /// The rule's constants are the cos and sin of its nodes, and it
    /// integrates `∫₀¹ √x dx = 2/3` (a ring's square-root end) closely.
    #[test]
    fn the_area_rule_is_gauss_legendre_in_theta() {
        let x = [
            0.238_619_186_083_196_9f64,
            0.661_209_386_466_264_5,
            0.932_469_514_203_152,
        ];
        let nodes = gauss_in_theta();
        for (k, (u, _, jac)) in nodes.iter().enumerate() {
            let sign = if k % 2 == 0 { -1.0 } else { 1.0 };
            let theta = std::f64::consts::FRAC_PI_2 * (1.0 + sign * x[k / 2]);
            assert!((u - 0.5 * (1.0 - theta.cos())).abs() < 1e-15);
            assert!((jac - std::f64::consts::FRAC_PI_4 * theta.sin()).abs() < 1e-15);
        }
        let sqrt: f64 = nodes.iter().map(|(u, w, jac)| w * jac * u.sqrt()).sum();
        assert!((sqrt - 2.0 / 3.0).abs() < 1e-3, "{sqrt}");
    }

    /// A tilted flat disc bears on the circular segment of height
    /// `h = d / sin τ` below the surface, foreshortened by `cos τ`:
    /// `A = cos τ (R² acos((R − h)/R) − (R − h) √(2 R h − h²))`.
    #[test]
    fn a_tilted_disc_bears_on_a_segment() {
        let r = 0.21;
        for tau_deg in [2.0, 10.0, 25.0, 45.0] {
            let tau: f64 = f64::to_radians(tau_deg);
            for d in [1e-4, 0.003, 0.02, 0.05, 0.2] {
                let h = (d / tau.sin()).min(2.0 * r);
                let exact = tau.cos()
                    * (r * r * ((r - h) / r).acos() - (r - h) * (2.0 * r * h - h * h).sqrt());
                let got = tilted_area(PadShape::Flat, r, tau, d);
                assert!(
                    (got - exact).abs() <= 1e-4 * exact,
                    "τ {tau_deg}°, d {d}: {got} against {exact}"
                );
            }
        }
    }

    /// A spherical pad's cap below the surface, while inside the rim,
    /// projects to the circle of radius `√(2 ρ_s d − d²)` at any tilt; a
    /// buried pad of any shape projects to its rim's ellipse, `π R² cos τ`;
    /// at a vanishing tilt every shape bears as it does lying flat.
    #[test]
    fn tilted_shapes_meet_their_closed_forms() {
        let (r, rs) = (0.21, 0.4);
        for tau_deg in [3.0, 10.0, 20.0] {
            let tau: f64 = f64::to_radians(tau_deg);
            // The cap below the surface (angular radius acos(1 − d/ρ_s)
            // about the lowest point, τ from the axis) inside the rim.
            for d in [1e-3, 0.003, 0.005, 0.01f64] {
                if rs * (tau + (1.0 - d / rs).acos()).sin() > r {
                    continue;
                }
                let exact = std::f64::consts::PI * (2.0 * rs * d - d * d);
                let got = tilted_area(SPHERE, r, tau, d);
                assert!(
                    (got - exact).abs() <= 5e-4 * exact,
                    "τ {tau_deg}°, d {d}: {got} against {exact}"
                );
            }
            for shape in [PadShape::Flat, DISH, SPHERE] {
                let buried = std::f64::consts::PI * r * r * tau.cos();
                let got = tilted_area(shape, r, tau, 0.5);
                assert!(
                    (got - buried).abs() <= 1e-12 * buried,
                    "{shape:?} τ {tau_deg}°: {got} against {buried}"
                );
            }
        }
    }
}
