//! One footpad's step on the ground, solved implicitly: the struts linearly
//! implicit, the normal contact exact (a plastic impact on rigid ground, the
//! soil law linearly implicit), Coulomb friction exact within the step
//! (stick to an anchor inside the cone, slip on it opposite the slip), all
//! decided in one unknown through the Delassus matrix. The formulation,
//! its choices and the tests that hold it are in `docs/physics/footpad.md`.

use std::cell::Cell;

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
    /// The pad's velocity along `n` at the start of the step, m/s.
    pub normal_velocity_mps: f64,
    /// In-plane position of the pad, m.
    pub xy_m: Vector2<f64>,
    /// The stick anchor, if the pad is anchored.
    pub anchor_m: Option<Vector2<f64>>,
    /// Friction coefficient μ.
    pub friction_coefficient: f64,
    /// Lateral passive resistance of the buried pad, N (added to the cone).
    pub passive_n: f64,
    /// Where the roots start (the last solve's, or zero): the answer does
    /// not depend on it beyond the solve's tolerance.
    pub hint: Hint,
    /// Depths at which the soil law changes branch, m (law depths, see
    /// [`Ground::law_depth`]): a reversal of its hysteresis (the depth its
    /// memory was last moved to) and the crater
    /// depth (where the virgin curve and its rate and inertial terms take
    /// over, a jump while the pad moves). The normal root is bracketed
    /// there first, so that it is sought on one smooth branch.
    pub kink_depths_m: [Option<f64>; 2],
}

impl Ground {
    /// The depth at which a soil law's static part is taken when the pad
    /// ends the step at normal velocity `vn` ([`law_depth`]).
    pub fn law_depth(&self, dt: f64, vn: f64) -> f64 {
        law_depth(self.depth_m, self.normal_velocity_mps, dt, vn)
    }
}

/// The depth at which a soil law's static part is taken for a pad that
/// starts a step `depth_m` deep at normal velocity `start_vn` and ends it
/// at `vn`: the start-of-step depth moved by the step's change of
/// velocity, `d + dt (ṙ⁺ − ṙ)` with `ṙ = −vₙ` (module doc), m.
pub fn law_depth(depth_m: f64, start_vn: f64, dt: f64, vn: f64) -> f64 {
    depth_m - dt * (vn - start_vn)
}

/// The last solve's unknowns, where the next solve's roots start.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Hint {
    /// Normal impulse, N s.
    pub normal_ns: f64,
    /// Friction multiplier `σ` of a slip (0 when the pad stuck), 1/kg.
    pub sigma: f64,
}

/// How the ground resists along its normal.
pub enum Normal<F: FnMut(f64, f64) -> f64> {
    /// Rigid: a unilateral constraint on the end-of-step penetration.
    Hard,
    /// Soil: the force law `N(depth, rate)`, N, taken at
    /// [`Ground::law_depth`] and the end-of-step rate.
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
    /// The solve's unknowns, to start the next one from.
    pub hint: Hint,
    /// How the normal impulse answers the pad's end-of-step normal velocity
    /// on a soil law, `−∂Pₙ/∂vₙ⁺ = dt (dt ∂N/∂d + ∂N/∂ṙ)` (by a central
    /// difference of the law at the solution), N·s per m/s; zero on rigid
    /// ground (a constraint) and off the ground.
    pub normal_slope: f64,
}

/// Most iterations of a root (a soil law's normal impulse, a slip's
/// friction multiplier).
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
    // Positive definite by its leading minors (Sylvester), inverted in
    // closed form.
    let minor2 = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    if !(a[(0, 0)] > 0.0 && minor2 > 0.0 && a.determinant() > 0.0) {
        return None;
    }
    let w = a.try_inverse()?;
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
        kinks: Default::default(),
        w_tt,
        w_tn,
        w_nn,
        v_t: Vector2::new(vc.x, vc.y) - target_t,
        v_n: vc.z,
    };
    let (p_n, p_t, sigma) = coulomb(&f, dt, g, &mut normal)?;
    let slipping = sigma > 0.0;
    let impulse = g.t[0] * p_t.x + g.t[1] * p_t.y + g.n * p_n;
    let vel = v_free + w * impulse;
    let v_t = Vector2::new(g.t[0].dot(&vel), g.t[1].dot(&vel));
    let normal_slope = match &mut normal {
        Normal::Law(law) if p_n > 0.0 => {
            let vn = g.n.dot(&vel);
            let h = 1e-6 * vn.abs().max(1e-3);
            let at = |law: &mut F, v: f64| dt * law(g.law_depth(dt, v), -v);
            ((at(law, vn - h) - at(law, vn + h)) / (2.0 * h)).max(0.0)
        }
        _ => 0.0,
    };
    Some(PadStep {
        vel,
        normal_n: p_n / dt,
        tangential_n: p_t / dt,
        slipping,
        end_xy_m: g.xy_m + v_t * dt,
        delassus: w,
        hint: Hint {
            normal_ns: p_n,
            sigma: if sigma.is_finite() { sigma } else { 0.0 },
        },
        normal_slope,
    })
}

/// The normal impulse when the normal velocity is `alpha + beta pₙ`
/// (`beta > 0`, the Schur complement of the normal row).
fn normal_impulse<F: FnMut(f64, f64) -> f64>(
    normal: &mut Normal<F>,
    g: &Ground,
    dt: f64,
    (alpha, beta): (f64, f64),
    kinks: &KinkLaw,
) -> Option<f64> {
    if beta <= 0.0 {
        return None;
    }
    match normal {
        Normal::Hard => Some(((g.depth_m.min(0.0) / dt - alpha) / beta).max(0.0)),
        Normal::Law(law) => {
            // φ(p) = p − dt N(d + dt (ṙ⁺(p) − ṙ), ṙ⁺(p)), ṙ⁺ = −vₙ(p),
            // rises from −hi at 0 (N falls as p lifts the pad) to ≥ 0 at hi.
            let vn = |p: f64| alpha + beta * p;
            let hi = dt * law(g.law_depth(dt, vn(0.0)), -vn(0.0));
            if hi <= 0.0 {
                return Some(0.0);
            }
            let (mut lo, mut top) = ((0.0, -hi), hi);
            for (kink, known) in g.kink_depths_m.into_iter().zip(kinks) {
                let Some(kink) = kink else { continue };
                // The impulse that takes the law to the kink's depth.
                let at = g.normal_velocity_mps + (g.depth_m - kink) / dt;
                let p = (at - alpha) / beta;
                if p > lo.0 && p < top {
                    // The law there is the same for every `α`, `β` of
                    // this step: taken once.
                    let at_kink = known.get().unwrap_or_else(|| {
                        let v = dt * law(kink, -at);
                        known.set(Some(v));
                        v
                    });
                    let f = p - at_kink;
                    if f.abs() <= TOLERANCE * hi {
                        return Some(p);
                    }
                    if f < 0.0 {
                        lo = (p, f);
                    } else {
                        top = p;
                    }
                }
            }
            let start = if g.hint.normal_ns > lo.0 && g.hint.normal_ns < top {
                g.hint.normal_ns
            } else {
                0.5 * (lo.0 + top)
            };
            let phi = |p: f64| p - dt * law(g.law_depth(dt, vn(p)), -vn(p));
            secant(phi, lo, top, start, TOLERANCE * hi)
        }
    }
}

/// `dt N` at each of [`Ground::kink_depths_m`] (the law taken there, at
/// the rate that takes it there over the step), once taken.
type KinkLaw = [Cell<Option<f64>>; 2];

/// The pad in contact frame: Delassus blocks and free velocity.
struct Frame {
    kinks: KinkLaw,
    w_tt: Matrix2<f64>,
    w_tn: Vector2<f64>,
    w_nn: f64,
    /// Free tangential velocity relative to the stick target.
    v_t: Vector2<f64>,
    v_n: f64,
}

/// The contact impulse `(pₙ, p_t)` at a friction multiplier `σ ≥ 0`: the
/// tangential rows read `v_t⁺ = −σ p_t` (the slip exactly opposite the
/// friction; `σ = 0` holds the pad at its target), so
/// `p_t = −(W_tt + σ I)⁻¹ (c_t + W_tn pₙ)` is linear in `pₙ` and the normal
/// row is a scalar equation in `pₙ` alone, with slope the Schur complement
/// `W_nn − W_tnᵀ (W_tt + σ I)⁻¹ W_tn > 0` (W is positive definite).
fn at_multiplier<F: FnMut(f64, f64) -> f64>(
    f: &Frame,
    dt: f64,
    g: &Ground,
    normal: &mut Normal<F>,
    sigma: f64,
) -> Option<(f64, Vector2<f64>)> {
    let m = (f.w_tt + Matrix2::identity() * sigma).try_inverse()?;
    let k = -(m * f.v_t);
    let kn = m * f.w_tn;
    let row = (f.v_n + f.w_tn.dot(&k), f.w_nn - f.w_tn.dot(&kn));
    let p_n = normal_impulse(normal, g, dt, row, &f.kinks)?;
    Some((p_n, k - kn * p_n))
}

/// **Coulomb friction**, decided in one scalar unknown. At `σ = 0` the pad
/// sticks; that holds when the impulse lies in the cone
/// `|p_t| ≤ cap = μ pₙ + dt R` (or there is no contact, `pₙ = 0`).
/// Otherwise the pad slips, and the slip impulse is the root of
/// `h(σ) = cap(σ) / |p_t(σ)| − 1` on `σ > 0` (the maximum-dissipation
/// impulse: a trust-region problem on the disc, Moré and Sorensen's secular
/// equation with the normal row eliminated). `h(0) < 0` (the stick impulse
/// left the cone) and `h → +∞` as `σ` grows (`p_t → 0`), so a root exists;
/// for an isotropic `W_tt` and no normal coupling `h` is linear in `σ`, so
/// the secant from the last step's `σ` needs few steps. Returns
/// `(pₙ, p_t, σ)`, `σ = 0` for a stuck or free pad and `∞` for a pad whose
/// cone closes as it slides (it leaves the ground).
fn coulomb<F: FnMut(f64, f64) -> f64>(
    f: &Frame,
    dt: f64,
    g: &Ground,
    normal: &mut Normal<F>,
) -> Option<(f64, Vector2<f64>, f64)> {
    let (mu, passive) = (g.friction_coefficient, dt * g.passive_n);
    let (p_n, p_t) = at_multiplier(f, dt, g, normal, 0.0)?;
    // No normal impulse under the stick impulse: the pad is off the
    // ground only if it is so without friction too. (With `W_tn ≠ 0` the
    // stick impulse can lift a pad whose free velocity passes into the
    // ground; that pad slips, and the root below finds how.)
    if p_n <= 0.0 && normal_impulse(normal, g, dt, (f.v_n, f.w_nn), &f.kinks)? <= 0.0 {
        return Some((0.0, Vector2::zeros(), 0.0));
    }
    let cap = mu * p_n + passive;
    if p_t.norm() <= cap {
        return Some((p_n, p_t, 0.0));
    }
    let h0 = cap / p_t.norm() - 1.0;
    // Failures inside the root are carried out by `failed`.
    let failed = Cell::new(false);
    let mut hint = *g;
    // The last impulse taken, `(σ, pₙ, p_t)`: the root is usually the
    // last point the secant took.
    let mut last = None;
    let mut h = |sigma: f64, hint: &mut Ground, normal: &mut Normal<F>| -> f64 {
        match at_multiplier(f, dt, hint, normal, sigma) {
            Some((p_n, p_t)) => {
                hint.hint.normal_ns = p_n;
                last = Some((sigma, p_n, p_t));
                (mu * p_n + passive) / p_t.norm().max(1e-300) - 1.0
            }
            None => {
                failed.set(true);
                0.0
            }
        }
    };
    let start = if g.hint.sigma > 0.0 {
        g.hint.sigma
    } else {
        f.w_tt.trace()
    };
    let sigma = secant(
        |sigma| h(sigma, &mut hint, normal),
        (0.0, h0),
        f64::INFINITY,
        start,
        TOLERANCE,
    );
    if failed.get() {
        return None;
    }
    let Some(sigma) = sigma else {
        // No slip fits the cone: it closes as the pad slides (the pad
        // leaves the ground).
        return Some((0.0, Vector2::zeros(), f64::INFINITY));
    };
    let (p_n, p_t) = match last {
        Some((at, p_n, p_t)) if at == sigma => (p_n, p_t),
        _ => at_multiplier(f, dt, &hint, normal, sigma)?,
    };
    let cap = mu * p_n + passive;
    let norm = p_t.norm();
    // On the cone exactly (the root is to round-off).
    let p_t = if norm > 0.0 { p_t * (cap / norm) } else { p_t };
    Some((p_n, p_t, sigma))
}

/// The root of an increasing `f` above `lo = (x, f(x) < 0)` and below
/// `hi` (`f(hi) ≥ 0`; `∞` when unknown), by the secant from `start`,
/// safeguarded: a step that leaves the bracket bisects it (or, with no
/// upper end yet, quadruples the last point), and once `|f|` has not
/// halved over three steps (a secant that ping-pongs about a kink or jump
/// of `f`) it bisects to the end. Converged at `|f| ≤ ftol` or a bracket of relative
/// width [`TOLERANCE`]; `None` when no root is found in
/// [`MAX_ROOT_ITERATIONS`] (an unbounded `f` that stays negative).
fn secant(
    mut f: impl FnMut(f64) -> f64,
    mut lo: (f64, f64),
    mut hi: f64,
    start: f64,
    ftol: f64,
) -> Option<f64> {
    let mut prev = lo;
    let mut x = start;
    let mut checked = f64::INFINITY;
    let mut bisecting = false;
    for i in 0..MAX_ROOT_ITERATIONS {
        let fx = f(x);
        if fx.abs() <= ftol {
            return Some(x);
        }
        if fx < 0.0 {
            lo = (x, fx);
        } else {
            hi = x;
        }
        if hi.is_finite() && hi - lo.0 <= TOLERANCE * hi.abs() {
            return Some(0.5 * (lo.0 + hi));
        }
        let step = x - fx * (x - prev.0) / (fx - prev.1);
        prev = (x, fx);
        // A secant that stalled once sits at a jump or kink of `f`:
        // bisect from then on.
        bisecting |= i % 3 == 2 && hi.is_finite() && fx.abs() > 0.5 * checked;
        if i % 3 == 2 {
            checked = fx.abs();
        }
        x = if step > lo.0 && step < hi && !bisecting {
            step
        } else if hi.is_finite() {
            0.5 * (lo.0 + hi)
        } else {
            4.0 * lo.0.max(x)
        };
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level(depth: f64, anchor: Option<Vector2<f64>>, mu: f64) -> Ground {
        Ground {
            n: Vector3::z(),
            t: [Vector3::x(), Vector3::y()],
            depth_m: depth,
            normal_velocity_mps: 0.0,
            xy_m: Vector2::zeros(),
            anchor_m: anchor,
            friction_coefficient: mu,
            passive_n: 0.0,
            hint: Hint::default(),
            kink_depths_m: [None; 2],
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

    /// A pad whose stick impulse would lift it (struts coupling its
    /// sliding and normal motion, `W_tn ≠ 0`) while its free velocity
    /// passes into rigid ground is not free: it slips on the cone and ends
    /// the step on the surface. (The solve once returned it free, and it
    /// went into the rock it slid on.)
    #[test]
    fn a_pad_lifted_by_its_stick_impulse_slips_and_stays_on_the_ground() {
        let (dt, mu) = (1e-3, 0.5);
        let a = Matrix3::new(12.0, 0.0, 10.0, 0.0, 2.0, 0.0, 10.0, 0.0, 12.0);
        let v = Vector3::new(1.0, 0.0, -0.1);
        let w = a.try_inverse().unwrap();
        // The stick impulse alone would lift it: v_n − W_nt v_t / W_tt > 0.
        assert!(v.z - w[(2, 0)] * v.x / w[(0, 0)] > 0.0);
        let r = solve(&a, &(a * v), dt, &level(0.0, None, mu), HARD).unwrap();
        assert!(r.normal_n > 0.0, "{r:?}");
        assert!(r.vel.z.abs() < 1e-12, "{}", r.vel);
        assert!(r.slipping);
        assert!((r.tangential_n.norm() - mu * r.normal_n).abs() < 1e-9 * r.normal_n);
        assert!(r.tangential_n.x * r.vel.x < 0.0);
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
        assert!(r.slipping && r.vel.z.abs() < 1e-12, "{r:?}");
        let slip = Vector2::new(r.vel.x, r.vel.y);
        let cos = -r.tangential_n.dot(&slip) / (r.tangential_n.norm() * slip.norm());
        assert!((cos - 1.0).abs() < 1e-10, "{cos}");
        assert!((r.tangential_n.norm() - mu * r.normal_n).abs() < 1e-9);
        // The momentum balance holds: A v⁺ = b + P.
        let p = Vector3::new(r.tangential_n.x, r.tangential_n.y, r.normal_n) * dt;
        assert!((a * r.vel - b - p).norm() < 1e-12);
    }

    /// On a soil law the impulse is the law at the start-of-step depth
    /// moved by the step's change of rate: a pad pressed into a linear soil
    /// `N = k d` by a load `L` ends the step with `N = k (d + dt (ṙ⁺ − ṙ))`.
    #[test]
    fn soil_law_is_met_at_the_depth_moved_by_the_rate_change() {
        let (m, dt, k) = (2.0, 1e-3, 1e6);
        let a = Matrix3::identity() * m;
        let v0 = -0.3;
        let b = Vector3::new(0.0, 0.0, m * v0 - 3000.0 * dt);
        let g = Ground {
            normal_velocity_mps: v0,
            ..level(0.002, None, 0.0)
        };
        let law = |d: f64, _r: f64| k * d.max(0.0);
        let r = solve(&a, &b, dt, &g, Normal::Law(law)).unwrap();
        let d = 0.002 - dt * (r.vel.z - v0);
        assert!((r.normal_n - k * d).abs() < 1e-6 * r.normal_n, "{r:?}");
        assert!((m * r.vel.z - b.z - r.normal_n * dt).abs() < 1e-9);
    }

    /// A pad bouncing on an elastic soil (`N = k d`, no damping) leaves at
    /// its impact speed: the law taken at the start-of-step depth moved by
    /// the rate change is symplectic Euler made linearly implicit, whose
    /// shadow energy `½ m̃ v² + ½ k d² + O(dt)·v d` is exact where `d = 0`,
    /// so lift-off keeps the impact's energy to `O(dt²)` with no numerical
    /// damping. Taken at the end-of-step depth (backward Euler) the law
    /// adds a damper `k dt`, a damping ratio `ω dt / 2`: at `ω dt = 0.22`
    /// the pad would leave at about 0.7 of its impact speed.
    #[test]
    fn an_elastic_soil_returns_the_impact_speed() {
        let (m, k, v_in) = (2.0, 1e5, -1.0);
        let law = |d: f64, _r: f64| k * d.max(0.0);
        // The restitution at step `dt`; `start_rate` false takes the law at
        // the end-of-step depth (backward Euler: the start velocity zero).
        let bounce = |dt: f64, start_rate: bool| {
            let a = Matrix3::identity() * m;
            let (mut depth, mut v) = (-0.5 * dt, v_in);
            let mut steps = 0;
            while depth > -0.01 && steps < 10_000 {
                let g = Ground {
                    normal_velocity_mps: if start_rate { v } else { 0.0 },
                    ..level(depth, None, 0.0)
                };
                let r = solve(&a, &(a * Vector3::z() * v), dt, &g, Normal::Law(law)).unwrap();
                v = r.vel.z;
                depth -= dt * v;
                steps += 1;
                if depth < 0.0 && v > 0.0 {
                    break;
                }
            }
            assert!(v > 0.0, "dt {dt}: still in the soil");
            v / -v_in
        };
        for dt in [1e-3, 5e-4] {
            let e = bounce(dt, true);
            eprintln!("dt {dt}: restitution {e}");
            assert!((e - 1.0).abs() < 0.02, "dt {dt}: restitution {e}");
        }
        let e = bounce(1e-3, false);
        eprintln!("backward Euler, dt 0.001: restitution {e}");
        assert!((e - 0.70).abs() < 0.05, "backward Euler: restitution {e}");
    }
}
