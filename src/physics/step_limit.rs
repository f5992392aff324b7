//! The explicit-stability limit of the landing step.
//!
//! The footpads, the light masses the stiff elements act on, are advanced
//! implicitly ([`crate::physics::footpad`]): their struts, the soil and the
//! friction do not limit the step. What stays explicit is the center body
//! on its gear: it receives the strut loads its own motion changes, through
//! legs of stiffness matrix `K_s = Σ k_j g_j gᵀ_j` at each pad (`g_j` the
//! strut's length gradient at the pad, through the junction lever for a
//! cantilever) and damping `C_s = Σ c_j g_j gᵀ_j` (viscous terms; the
//! strut friction is exact and implicit). The smallest mass the
//! body shows at a pad in any direction is `m = 1/(1/M + r²/I_min)` (its
//! mass `M`, least principal inertia `I_min`, `r` the pad's distance from
//! the c.g.). By Weyl's inequality the stiffest mode of the body on all its
//! legs is at most `K = Σ λ_max(K_s)` over that mass, damped by at most
//! `C = Σ λ_max(C_s)`, and symplectic Euler on `m ẍ = −K x − C ẋ` is
//! stable while
//!
//! ```text
//! (K/m) dt² + 2 (C/m) dt < 4
//! ```
//!
//! (trace and determinant of its one-step matrix; `ω dt < 2` undamped).
//! The footpad honeycomb, in series with the soil, is held over the step on
//! its pad: it adds the same bound for the pad mass on the honeycomb's
//! elastic slope. The flexible modes are advanced exactly. The strut stops
//! beyond the available stroke are left out: a strut there has already
//! failed, and if the stop blows the step up the energy check makes the
//! landing a `numerical_failure`.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use super::lander::Lander;
use crate::physics::body::composite;
use crate::physics::gear::{self, LegPoints};

/// Relative difference, dimensionless, below which two struts' stiffnesses
/// are the same (legs built alike differ by round-off only).
const ALIKE_ROUND_OFF: f64 = 1e-9;

/// The largest stable step of a lander, and what sets it.
#[derive(Debug, Clone, PartialEq)]
pub struct StepLimit {
    /// Largest stable step, s.
    pub dt_max_s: f64,
    /// The config key of the stiffest element in the bound.
    pub dominant_key: String,
    /// The leg with the stiffest gear (the first of equal ones).
    pub leg: usize,
    /// Squared frequency of the body's stiffest mode on its gear, 1/s².
    pub omega2_per_s2: f64,
    /// Largest damping rate of the body on its gear, 1/s.
    pub damping_per_s: f64,
}

impl StepLimit {
    /// What the refusal of a step `dt` says.
    pub fn refusal(&self, dt: f64) -> String {
        format!(
            "{dt:e} s is above the explicit-stability limit {:.3e} s of the center body on its \
             gear (stiffest mode {:.0} rad/s, damping rate {:.0} 1/s; `{}` dominates, leg {}): \
             use dt_s <= {:.3e}",
            self.dt_max_s,
            self.omega2_per_s2.sqrt(),
            self.damping_per_s,
            self.dominant_key,
            self.leg,
            self.dt_max_s
        )
    }
}

/// The largest `dt` with `(k/m) dt² + 2 (c/m) dt < 4`: the positive root
/// of `k dt² + 2 c dt − 4 m = 0`, s (`2 √(m/k)` undamped).
fn largest_stable_step(k: f64, m: f64, c: f64) -> f64 {
    // The root in the form that stays accurate for small c.
    4.0 * m / (c + (c * c + 4.0 * k * m).sqrt())
}

const STRUT_KEYS: [&str; 3] = ["main_strut", "drag_strut", "drag_strut"];

/// Each strut's generalised load direction on the center body: the force
/// and the moment about the c.g. (body axes, at rest) of a unit compressive
/// load, `[main, drag, drag]` per leg.
fn body_directions(lander: &Lander) -> Vec<[Vector6<f64>; 3]> {
    let cg = composite(lander, std::iter::empty()).cg_m;
    lander
        .legs
        .iter()
        .map(|leg| {
            let points = LegPoints {
                main: leg.main_upper_m,
                drag: leg.drag_upper_m,
                pad: leg.pad_m,
                main_v: Vector3::zeros(),
                drag_v: [Vector3::zeros(); 2],
                pad_v: Vector3::zeros(),
            };
            let kin = gear::kinematics(leg, &points);
            std::array::from_fn(|j| {
                let mut unit = [0.0; 3];
                unit[j] = 1.0;
                let f = gear::forces(leg, &kin, &unit);
                let force = f.main + f.drag[0] + f.drag[1];
                let moment = (leg.main_upper_m - cg).cross(&f.main)
                    + (leg.drag_upper_m[0] - cg).cross(&f.drag[0])
                    + (leg.drag_upper_m[1] - cg).cross(&f.drag[1]);
                Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
            })
        })
        .collect()
}

/// `M^{-1/2}` of the center body (mass and principal inertia, body axes).
fn inverse_root_mass(lander: &Lander) -> Matrix6<f64> {
    let props = composite(lander, std::iter::empty());
    let eig = props.inertia.symmetric_eigen();
    let root = eig.eigenvectors
        * Matrix3::from_diagonal(&eig.eigenvalues.map(|x| 1.0 / x.sqrt()))
        * eig.eigenvectors.transpose();
    let mut m = Matrix6::zeros();
    let t = 1.0 / props.mass_kg.sqrt();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * t));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&root);
    m
}

/// The mass the center body shows to each strut's load, kg:
/// `1/(Gᵀ M⁻¹ G)`, `[main, drag, drag]` per leg.
pub fn strut_body_masses(lander: &Lander) -> Vec<[f64; 3]> {
    let w = inverse_root_mass(lander);
    body_directions(lander)
        .iter()
        .map(|g| std::array::from_fn(|j| 1.0 / (w * g[j]).norm_squared()))
        .collect()
}

/// The step limit of `lander`: the center body's stiffest mode on its gear
/// (pads held), `λ_max(M^{-1/2} K M^{-1/2})` with `K = Σ k_j G_j G_jᵀ`,
/// and its damping likewise.
pub fn explicit_limit(lander: &Lander) -> StepLimit {
    let w = inverse_root_mass(lander);
    let (mut k, mut c) = (Matrix6::zeros(), Matrix6::zeros());
    let mut stiffest = (0, 0, 0.0);
    for (i, (leg, dirs)) in lander.legs.iter().zip(body_directions(lander)).enumerate() {
        for (j, g) in dirs.iter().enumerate() {
            let s = &leg.struts[j];
            let wg = w * g;
            let outer = wg * wg.transpose();
            k += outer * s.stiffness_n_per_m;
            c += outer * (s.damping_n_s_per_m + s.elastic_damping_n_s_per_m);
            let kj = s.stiffness_n_per_m * wg.norm_squared();
            // Legs built alike differ only by round-off: keep the first.
            if kj > stiffest.2 * (1.0 + ALIKE_ROUND_OFF) {
                stiffest = (i, j, kj);
            }
        }
    }
    // Per unit mass: λ_max(M⁻¹K) and λ_max(M⁻¹C).
    let omega2 = k.symmetric_eigenvalues().max().max(0.0);
    let damping = c.symmetric_eigenvalues().max().max(0.0);
    let mut limit = StepLimit {
        dt_max_s: largest_stable_step(omega2, 1.0, damping),
        dominant_key: format!("gear.leg.{}.stiffness_n_per_m", STRUT_KEYS[stiffest.1]),
        leg: stiffest.0,
        omega2_per_s2: omega2,
        damping_per_s: damping,
    };
    if let Some(crush) = &lander.pad_crush {
        let m = lander.pad_mass_kg;
        let dt = largest_stable_step(crush.stiffness_n_per_m / m, 1.0, 0.0);
        if dt < limit.dt_max_s {
            limit = StepLimit {
                dt_max_s: dt,
                dominant_key: "footpad.crush.stiffness_n_per_m".to_owned(),
                leg: 0,
                omega2_per_s2: crush.stiffness_n_per_m / m,
                damping_per_s: 0.0,
            };
        }
    }
    limit
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Undamped, the limit is `2/ω = 2 √(m/k)`; with a constant damper `c`
    /// it is the positive root of `k dt² + 2 c dt − 4 m = 0`.
    #[test]
    fn stable_step_matches_the_closed_forms() {
        let (k, m) = (4e6, 2.0);
        let undamped = largest_stable_step(k, m, 0.0);
        assert!((undamped - 2.0 * (m / k).sqrt()).abs() < 1e-15);
        let c = 1500.0;
        let damped = largest_stable_step(k, m, c);
        let root = (-c + (c * c + 4.0 * k * m).sqrt()) / k;
        // The step is stable just below the root and not just above it.
        let grows = |dt: f64| (k / m) * dt * dt + 2.0 * c / m * dt >= 4.0;
        assert!(!grows(0.999 * root) && grows(1.001 * root));
        assert!(((damped - root) / root).abs() < 1e-12, "{damped} vs {root}");
        assert!(damped < undamped);
    }
}
