//! One footpad's step on the ground, solved implicitly: the contact and
//! friction formulation of the landing step.
//!
//! The pad (mass `m`, the lightest body of the lander and the one the stiff
//! elements act on) is advanced by backward Euler with the center body's
//! motion held over the step (the body, hundreds of times heavier, is
//! advanced explicitly with the same strut forces, so momentum is exchanged
//! exactly). What is implicit, what is decided within the step:
//!
//! * **Struts**, linearly implicit: each strut load is taken at the end of
//!   the step, `F⁺ = F + κ (ṡ⁺ − ṡ)` with `κ = k_t dt + ∂F/∂ṡ` (the law's
//!   tangent slope, zero on a crush plateau, and the slope of the viscous,
//!   cubic and regularised friction terms), and `ṡ⁺ − ṡ = −g·(v⁺ − v)`
//!   with `g` the strut's length gradient at the pad ([`gear`]). The pad
//!   then obeys `A v⁺ = b + P`, `A = m I + dt Σ κ g gᵀ` (symmetric positive
//!   definite), `b = m v + dt (F_pad + m g) + dt Σ κ g gᵀ v`, with `P` the
//!   ground's impulse over the step.
//! * **Normal contact**, exact: on rigid ground the impulse `Pₙ ≥ 0` keeps
//!   the pad from passing the surface at the end of the step
//!   (`d⁺ = d − dt vₙ⁺ ≤ max(d, 0)`, complementary to `Pₙ`): a plastic
//!   impact, no rebound and no penalty spring. On soil the impulse is the
//!   soil law at the end of the step, `Pₙ = dt N(d⁺, ṙ⁺)`, a scalar root
//!   (the law falls as `Pₙ` lifts the pad, so the root is unique).
//! * **Friction**, exact Coulomb within the step: the pad sticks to its
//!   anchor (`v_t⁺ = (a − x)/dt`: no stick spring, no scrub) while the impulse
//!   that holds it lies in the cone `|P_t| ≤ μ Pₙ + dt R_passive`; outside
//!   it slips, with the friction impulse on the cone exactly opposite its
//!   slip velocity at the end of the step, `P_t = −cap v_t⁺/|v_t⁺|` (in the
//!   pad's Delassus metric `W = A⁻¹` a one-dimensional root, see
//!   [`slip_impulse`]), and the anchor moves to where the pad ends the step.
//!
//! Normal and tangential rows are coupled through `W` (inclined struts).
//! Sticking is decided directly (the normal row is then scalar); a slip
//! alternates the normal row and the slip impulse (block Gauss–Seidel,
//! relaxed when strong friction coupling makes it overshoot), and falls
//! back to a scan over slip directions when that does not settle. A solve that does not converge is reported, and the
//! landing becomes a `numerical_failure` rather than take a guessed force.
//!
//! [`gear`]: crate::physics::gear

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

/// The ground under one pad over one step.
#[derive(Debug, Clone, Copy)]
pub struct Ground {
    /// Unit surface normal (world, out of the ground).
    pub n: Vector3<f64>,
    /// In-plane axes (world).
    pub t: [Vector3<f64>; 2],
    /// Penetration at the start of the step, m (positive into the ground).
    pub depth_m: f64,
    /// In-plane position of the pad, m.
    pub xy_m: Vector2<f64>,
    /// The stick anchor, if the pad is anchored.
    pub anchor_m: Option<Vector2<f64>>,
    /// Friction coefficient μ.
    pub friction_coefficient: f64,
    /// Lateral passive resistance of the buried pad, N (added to the cone).
    pub passive_n: f64,
}

/// How the ground resists along its normal.
pub enum Normal<F: FnMut(f64, f64) -> f64> {
    /// Rigid: a unilateral constraint on the end-of-step penetration.
    Hard,
    /// Soil: the force `N(depth⁺, rate⁺)` at the end of the step, N.
    Law(F),
}

/// The pad's end-of-step velocity and the ground's forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadStep {
    /// Pad velocity at the end of the step (world), m/s.
    pub vel: Vector3<f64>,
    /// Mean normal force over the step, N.
    pub normal_n: f64,
    /// Mean friction force over the step (surface axes), N.
    pub tangential_n: Vector2<f64>,
    /// Whether the pad slips.
    pub slipping: bool,
    /// In-plane position at the end of the step, m.
    pub end_xy_m: Vector2<f64>,
    /// The pad's Delassus matrix `W = A⁻¹` (world), 1/kg.
    pub delassus: Matrix3<f64>,
}

/// Most block Gauss–Seidel sweeps before the solve is declared failed.
pub const MAX_SWEEPS: usize = 200;

/// Most root-finding iterations on a soil law.
const MAX_ROOT_ITERATIONS: usize = 100;

/// Relative tolerance of the impulses.
const TOLERANCE: f64 = 1e-12;

/// Solve one pad's step: `A v⁺ = b + P` with the ground impulse `P` as the
/// module doc states. `None` when `A` is not positive definite or the
/// solve does not converge.
pub fn solve<F: FnMut(f64, f64) -> f64>(
    a: &Matrix3<f64>,
    b: &Vector3<f64>,
    dt: f64,
    g: &Ground,
    mut normal: Normal<F>,
) -> Option<PadStep> {
    let w = a.cholesky()?.inverse();
    let v_free = w * b;
    // Contact frame: rows t1, t2, n.
    let r = Matrix3::from_rows(&[g.t[0].transpose(), g.t[1].transpose(), g.n.transpose()]);
    let wc = r * w * r.transpose();
    let vc = r * v_free;
    let w_tt = Matrix2::new(wc[(0, 0)], wc[(0, 1)], wc[(1, 0)], wc[(1, 1)]);
    let w_tn = Vector2::new(wc[(0, 2)], wc[(1, 2)]);
    let w_nn = wc[(2, 2)];
    let target_t = g.anchor_m.map_or(Vector2::zeros(), |a| (a - g.xy_m) / dt);
    let f = Frame {
        w_tt,
        w_tt_inv: w_tt.try_inverse()?,
        w_tn,
        w_nn,
        v_t: Vector2::new(vc.x, vc.y) - target_t,
        v_n: vc.z,
    };
    // Most steps: no contact, or a pad that sticks.
    let (p_n, p_t, slipping) = match stick(&f, dt, g, &mut normal)? {
        Ok((p_n, p_t)) => (p_n, p_t, false),
        Err(stick_n) => {
            let (p_n, p_t) = match slide(&f, dt, g, &mut normal, stick_n) {
                Some(p) => p,
                None => slip_scan(&f, dt, g, &mut normal)?,
            };
            (p_n, p_t, true)
        }
    };
    let impulse = g.t[0] * p_t.x + g.t[1] * p_t.y + g.n * p_n;
    let vel = v_free + w * impulse;
    let v_t = Vector2::new(g.t[0].dot(&vel), g.t[1].dot(&vel));
    Some(PadStep {
        vel,
        normal_n: p_n / dt,
        tangential_n: p_t / dt,
        slipping,
        end_xy_m: g.xy_m + v_t * dt,
        delassus: w,
    })
}

/// The normal impulse when the normal velocity is `alpha + beta pₙ`
/// (`beta > 0`; else `None`, the Painlevé case of friction that would
/// press the pad in faster than the ground pushes it out).
fn normal_impulse<F: FnMut(f64, f64) -> f64>(
    normal: &mut Normal<F>,
    g: &Ground,
    dt: f64,
    alpha: f64,
    beta: f64,
) -> Option<f64> {
    if beta <= 0.0 {
        return None;
    }
    match normal {
        Normal::Hard => Some(((g.depth_m.min(0.0) / dt - alpha) / beta).max(0.0)),
        Normal::Law(law) => {
            let vn = |p: f64| alpha + beta * p;
            let hi = dt * law(g.depth_m - dt * vn(0.0), -vn(0.0));
            root(|p| p - dt * law(g.depth_m - dt * vn(p), -vn(p)), hi)
        }
    }
}

/// The pad in contact frame: Delassus blocks and free velocity.
struct Frame {
    w_tt: Matrix2<f64>,
    w_tt_inv: Matrix2<f64>,
    w_tn: Vector2<f64>,
    w_nn: f64,
    /// Free tangential velocity relative to the stick target.
    v_t: Vector2<f64>,
    v_n: f64,
}

/// **Stick**, decided directly: the tangential rows hold the pad at its
/// target, so `p_t = W_tt⁻¹ (−c − W_tn pₙ)` is linear in `pₙ` and the
/// normal row is a scalar equation in `pₙ` alone (slope the Schur
/// complement `W_nn − W_ntᵀ W_tt⁻¹ W_tn > 0`). `Ok((pₙ, p_t))` when it
/// holds inside the cone (`pₙ = 0`: no contact), `Err(pₙ)` when it leaves
/// it (the stick normal impulse, where a slide starts).
#[allow(clippy::type_complexity)]
fn stick<F: FnMut(f64, f64) -> f64>(
    f: &Frame,
    dt: f64,
    g: &Ground,
    normal: &mut Normal<F>,
) -> Option<Result<(f64, Vector2<f64>), f64>> {
    let k = -(f.w_tt_inv * f.v_t);
    let kn = f.w_tt_inv * f.w_tn;
    let p_n = normal_impulse(
        normal,
        g,
        dt,
        f.v_n + f.w_tn.dot(&k),
        f.w_nn - f.w_tn.dot(&kn),
    )?;
    if p_n <= 0.0 {
        return Some(Ok((0.0, Vector2::zeros())));
    }
    let p_t = k - kn * p_n;
    let cap = g.friction_coefficient * p_n + dt * g.passive_n;
    Some(if p_t.norm() <= cap {
        Ok((p_n, p_t))
    } else {
        Err(p_n)
    })
}

/// **Slip** along a unit direction `s`: `p_t = −(μ pₙ + R dt) s`, the
/// normal row scalar in `pₙ`; the direction is the root of
/// `s × v_t(s) = 0` with `s · v_t ≥ 0` (the slip opposite the friction),
/// found by scanning the circle and bisecting a sign change. The fallback
/// when the alternation of normal and tangential rows does not settle
/// (strong friction coupling near the stick-slip boundary).
fn slip_scan<F: FnMut(f64, f64) -> f64>(
    f: &Frame,
    dt: f64,
    g: &Ground,
    normal: &mut Normal<F>,
) -> Option<(f64, Vector2<f64>)> {
    let (mu, passive) = (g.friction_coefficient, dt * g.passive_n);
    let mut at = |theta: f64| -> Option<(f64, f64, f64, Vector2<f64>)> {
        let sd = Vector2::new(theta.cos(), theta.sin());
        let p_n = normal_impulse(
            normal,
            g,
            dt,
            f.v_n - passive * f.w_tn.dot(&sd),
            f.w_nn - mu * f.w_tn.dot(&sd),
        )?;
        let p_t = -sd * (mu * p_n + passive);
        let v_t = f.v_t + f.w_tn * p_n + f.w_tt * p_t;
        Some((sd.perp(&v_t), sd.dot(&v_t), p_n, p_t))
    };
    const SCAN: usize = 72;
    let step = std::f64::consts::TAU / SCAN as f64;
    let mut prev: Option<(f64, f64)> = None;
    for i in 0..=SCAN {
        let theta = i as f64 * step;
        let Some((fv, along, _, _)) = at(theta) else {
            prev = None;
            continue;
        };
        if let Some((theta0, f0)) = prev {
            if f0.signum() != fv.signum() && along >= 0.0 {
                let (mut lo, mut hi, mut flo) = (theta0, theta, f0);
                for _ in 0..80 {
                    let mid = 0.5 * (lo + hi);
                    let (fm, _, _, _) = at(mid)?;
                    if fm.signum() == flo.signum() {
                        lo = mid;
                        flo = fm;
                    } else {
                        hi = mid;
                    }
                }
                let (_, along, p_n, p_t) = at(0.5 * (lo + hi))?;
                if along >= 0.0 {
                    return Some((p_n, p_t));
                }
            }
        }
        prev = Some((theta, fv));
    }
    None
}

/// **Slip** by alternating the normal row and the slip impulse on the
/// cone (block Gauss–Seidel, the normal update relaxed when strong
/// friction coupling makes it overshoot) to a relative tolerance of 1e-12;
/// `None` if it does not settle.
fn slide<F: FnMut(f64, f64) -> f64>(
    f: &Frame,
    dt: f64,
    g: &Ground,
    normal: &mut Normal<F>,
    start_n: f64,
) -> Option<(f64, Vector2<f64>)> {
    // From the stick normal impulse, with its slip impulse on the cone.
    let mut p_n = start_n;
    let cap0 = g.friction_coefficient * p_n + dt * g.passive_n;
    let mut p_t = slip_impulse(&f.w_tt, &(f.v_t + f.w_tn * p_n), cap0)?;
    let (mut relax, mut last_change) = (1.0_f64, f64::INFINITY);
    for _ in 0..MAX_SWEEPS {
        let p_n_new = normal_impulse(normal, g, dt, f.v_n + f.w_tn.dot(&p_t), f.w_nn)?;
        let residual = (p_n_new - p_n).abs();
        let p_n_next = p_n + relax * (p_n_new - p_n);
        let cap = g.friction_coefficient * p_n_next + dt * g.passive_n;
        let c_t = f.v_t + f.w_tn * p_n_next;
        let p_t_next = if cap <= 0.0 {
            Vector2::zeros()
        } else {
            slip_impulse(&f.w_tt, &c_t, cap)?
        };
        let change = residual + (p_t_next - p_t).norm();
        p_n = p_n_next;
        p_t = p_t_next;
        if change <= TOLERANCE * (p_n.abs() + p_t.norm()).max(1e-300) {
            return Some((p_n, p_t));
        }
        if change > 0.9 * last_change {
            relax = (relax * 0.5).max(1.0 / 64.0);
        }
        last_change = change;
    }
    None
}

/// The slip impulse: `p = −(W + σ I)⁻¹ c` on the cone `|p| = cap`, so that
/// the end-of-step slip `v = c + W p = −σ p` is exactly opposite it (the
/// maximum-dissipation impulse, a trust-region problem on the disc). `|p|`
/// falls monotonically in `σ ≥ 0` from `|W⁻¹ c| > cap` (the stick impulse
/// left the cone) to at most `cap` at `σ = |c|/cap`: a bracketed root.
fn slip_impulse(w_tt: &Matrix2<f64>, c: &Vector2<f64>, cap: f64) -> Option<Vector2<f64>> {
    // In the eigenbasis of W (λ₁, λ₂ > 0): |p(σ)|² = Σ cᵢ²/(λᵢ + σ)², so
    // φ(σ) = 1/|p(σ)| − 1/cap is increasing and nearly linear in σ:
    // Newton from σ = 0 converges monotonically (Moré and Sorensen's
    // secular equation of the trust-region problem).
    let (l, q) = eigen2(w_tt);
    if l.min() <= 0.0 {
        return None;
    }
    let cq = q.transpose() * c;
    let norm = |sigma: f64| -> (f64, f64) {
        let (a, b) = (cq.x / (l.x + sigma), cq.y / (l.y + sigma));
        let n2 = a * a + b * b;
        // d|p|²/dσ = −2 Σ cᵢ²/(λᵢ + σ)³
        let d = -2.0 * (a * a / (l.x + sigma) + b * b / (l.y + sigma));
        (n2, d)
    };
    let mut sigma = 0.0_f64;
    for _ in 0..MAX_ROOT_ITERATIONS {
        let (n2, d) = norm(sigma);
        let n = n2.sqrt();
        let phi = 1.0 / n - 1.0 / cap;
        // dφ/dσ = −½ |p|⁻³ d|p|²/dσ
        let dphi = -0.5 * d / (n2 * n);
        let next = (sigma - phi / dphi).max(0.0);
        if (next - sigma).abs() <= TOLERANCE * (sigma + l.max()) {
            sigma = next;
            let p = -(q * Vector2::new(cq.x / (l.x + sigma), cq.y / (l.y + sigma)));
            // On the cone exactly (the root is to round-off).
            return Some(p * (cap / p.norm()));
        }
        sigma = next;
    }
    None
}

/// Eigenvalues and eigenvectors (columns) of a symmetric 2×2 matrix, in
/// closed form (a rotation by half the angle of its deviator).
fn eigen2(m: &Matrix2<f64>) -> (Vector2<f64>, Matrix2<f64>) {
    let (a, b, d) = (m[(0, 0)], 0.5 * (m[(0, 1)] + m[(1, 0)]), m[(1, 1)]);
    let mean = 0.5 * (a + d);
    let radius = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let theta = 0.5 * (2.0 * b).atan2(a - d);
    let (sn, cs) = theta.sin_cos();
    (
        Vector2::new(mean + radius, mean - radius),
        Matrix2::new(cs, -sn, sn, cs),
    )
}

/// The root of `f` between `a` and `b`, where `f` changes sign (Illinois
/// regula falsi) to `|f| <= ftol`; an end where `f` vanishes is returned
/// as it is.
fn bracketed(mut f: impl FnMut(f64) -> f64, mut a: f64, mut b: f64, ftol: f64) -> Option<f64> {
    let (mut fa, mut fb) = (f(a), f(b));
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 || fa.signum() == fb.signum() {
        return (fb == 0.0).then_some(b);
    }
    let width = (b - a).abs();
    let mut side = 0;
    for _ in 0..MAX_ROOT_ITERATIONS {
        let c = (a * fb - b * fa) / (fb - fa);
        let fc = f(c);
        if fc.abs() <= ftol || (b - a).abs() <= TOLERANCE * width {
            return Some(c);
        }
        if fc.signum() == fb.signum() {
            b = c;
            fb = fc;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            fa = fc;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
    }
    None
}

/// The root in `[0, hi]` of an increasing `φ` with `φ(0) = −hi ≤ 0`;
/// `0` when `hi ≤ 0`.
fn root(phi: impl FnMut(f64) -> f64, hi: f64) -> Option<f64> {
    if hi <= 0.0 {
        return Some(0.0);
    }
    bracketed(phi, 0.0, hi, TOLERANCE * hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level(depth: f64, anchor: Option<Vector2<f64>>, mu: f64) -> Ground {
        Ground {
            n: Vector3::z(),
            t: [Vector3::x(), Vector3::y()],
            depth_m: depth,
            xy_m: Vector2::zeros(),
            anchor_m: anchor,
            friction_coefficient: mu,
            passive_n: 0.0,
        }
    }

    const HARD: Normal<fn(f64, f64) -> f64> = Normal::Hard;

    /// A free pad falling onto rigid ground stops dead (plastic impact),
    /// and one above the ground by more than a step's travel flies on.
    #[test]
    fn hard_contact_is_plastic_and_unilateral() {
        let (m, dt) = (2.0, 1e-3);
        let a = Matrix3::identity() * m;
        let v = Vector3::new(0.0, 0.0, -2.4);
        let r = solve(&a, &(a * v), dt, &level(0.0, None, 0.0), HARD).unwrap();
        assert!(r.vel.norm() < 1e-12, "{}", r.vel);
        assert!((r.normal_n * dt - m * 2.4).abs() < 1e-9);
        // 1 cm up, 2.4 mm per step: no contact this step.
        let r = solve(&a, &(a * v), dt, &level(-0.01, None, 0.0), HARD).unwrap();
        assert!((r.vel - v).norm() < 1e-15);
        assert_eq!(r.normal_n, 0.0);
        // 1 mm up: lands exactly on the surface at the end of the step.
        let r = solve(&a, &(a * v), dt, &level(-0.001, None, 0.0), HARD).unwrap();
        assert!((-0.001 - dt * r.vel.z).abs() < 1e-15);
    }

    /// Friction sticks while the cone holds the pad and slips on the cone,
    /// exactly opposite the end-of-step slip, outside it; with inclined
    /// struts (anisotropic `A`) the slip direction is the fixed point.
    #[test]
    fn coulomb_sticks_inside_the_cone_and_slips_opposite_the_slip() {
        let (m, dt, mu) = (2.0, 1e-3, 0.5);
        let a = Matrix3::identity() * m;
        // Pressed down with 1000 N and pushed sideways with 300 N: sticks.
        let push = |fx: f64| a * Vector3::zeros() + Vector3::new(fx, 0.0, -1000.0) * dt;
        let g = level(0.0, Some(Vector2::zeros()), mu);
        let r = solve(&a, &push(300.0), dt, &g, HARD).unwrap();
        assert!(!r.slipping && r.vel.norm() < 1e-12);
        assert!((r.tangential_n.x + 300.0).abs() < 1e-9);
        // 800 N sideways: slips at μN = 500 N.
        let r = solve(&a, &push(800.0), dt, &g, HARD).unwrap();
        assert!(r.slipping);
        assert!((r.tangential_n.norm() - 500.0).abs() < 1e-9);
        assert!((r.vel.x - 300.0 * dt / m).abs() < 1e-12 && r.vel.z.abs() < 1e-12);
        // Anisotropic: friction opposite the end-of-step slip velocity.
        let k = Matrix3::new(3.0, 1.0, 0.5, 1.0, 2.0, 0.2, 0.5, 0.2, 4.0) * 1e3;
        let a = Matrix3::identity() * m + k * dt;
        let b = Vector3::new(2000.0, 900.0, -1000.0) * dt;
        let r = solve(&a, &b, dt, &g, HARD).unwrap();
        assert!(r.slipping && r.vel.z.abs() < 1e-12);
        let slip = Vector2::new(r.vel.x, r.vel.y);
        let cos = -r.tangential_n.dot(&slip) / (r.tangential_n.norm() * slip.norm());
        assert!((cos - 1.0).abs() < 1e-10, "{cos}");
        assert!((r.tangential_n.norm() - mu * r.normal_n).abs() < 1e-9);
        // The momentum balance holds: A v⁺ = b + P.
        let p = Vector3::new(r.tangential_n.x, r.tangential_n.y, r.normal_n) * dt;
        assert!((a * r.vel - b - p).norm() < 1e-12);
    }

    /// On a soil law the impulse is the law at the end of the step: a pad
    /// pressed into a linear soil `N = k d` by a load `L` ends the step
    /// with `N = k d⁺` and `d⁺ = d − dt v⁺`.
    #[test]
    fn soil_law_is_met_at_the_end_of_the_step() {
        let (m, dt, k) = (2.0, 1e-3, 1e6);
        let a = Matrix3::identity() * m;
        let b = Vector3::new(0.0, 0.0, -m * 1.0 - 3000.0 * dt);
        let g = level(0.002, None, 0.0);
        let law = |d: f64, _r: f64| k * d.max(0.0);
        let r = solve(&a, &b, dt, &g, Normal::Law(law)).unwrap();
        let d1 = 0.002 - dt * r.vel.z;
        assert!((r.normal_n - k * d1).abs() < 1e-6 * r.normal_n, "{r:?}");
        assert!((m * r.vel.z - b.z - r.normal_n * dt).abs() < 1e-9);
    }
}
