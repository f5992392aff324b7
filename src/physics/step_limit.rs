//! The explicit-stability limit of the landing step.
//!
//! The step integrates the footpads, the lightest masses of the lander, by
//! symplectic Euler. A free pad of mass `m` sits on its struts (stiffness
//! matrix `K_s = Σ k_j g_j g_jᵀ`, `g_j = ∂L_j/∂P` the strut's length
//! gradient at the pad, which for a cantilever passes through the junction
//! lever), on the soil (normal stiffness `k_n`, the steeper of its loading
//! and unloading slopes) and on its stick spring `k_t` in the surface plane.
//! By Weyl's inequality the largest stiffness it meets in any direction is
//! at most `K = λ_max(K_s) + max(k_n, k_t)`, and the explicit linear dampers
//! on it (strut viscous terms, rigid-soil damping) at most `C`. Symplectic
//! Euler on `m ẍ = −K x − C ẋ` is stable while
//!
//! ```text
//! (K/m) dt² + 2 (C/m) dt < 4
//! ```
//!
//! (trace and determinant of its one-step matrix; `ω dt < 2` undamped).
//! The stick spring's damper is linearly implicit and the flexible modes
//! are advanced exactly, so neither limits the step; the center body on its
//! gear is hundreds of times heavier than a pad and stable at any step the
//! pads allow. Strut friction below its regularisation speed is a damper
//! whose force is capped at the friction load, so a step too coarse for it
//! chatters at a bounded speed rather than diverging;
//! [`crate::config::model::stabilise_friction`] keeps it from chattering. The strut
//! stops beyond the available stroke are left out: a strut there has
//! already failed, and if the stop blows the step up the energy check makes
//! the landing a `numerical_failure`.

use nalgebra::{Matrix3, Vector3};

use super::lander::Lander;
use crate::physics::gear::{self, LegPoints};
use crate::physics::soil::{NormalLaw, Soil};

/// The largest stable step of a lander on a soil, and what sets it.
#[derive(Debug, Clone, PartialEq)]
pub struct StepLimit {
    /// Largest stable step, s.
    pub dt_max_s: f64,
    /// The config key of the stiffest element in the bound.
    pub dominant_key: String,
    /// The leg whose pad sets the limit (the first of equal ones).
    pub leg: usize,
    /// Bound on the strut stiffness at a pad, N/m.
    pub strut_stiffness_n_per_m: f64,
    /// Soil normal stiffness, N/m.
    pub soil_stiffness_n_per_m: f64,
    /// Stick spring stiffness, N/m.
    pub stick_stiffness_n_per_m: f64,
    /// Explicit damping at the limit step, N·s/m.
    pub damping_n_s_per_m: f64,
    /// Footpad mass, kg.
    pub pad_mass_kg: f64,
}

impl StepLimit {
    /// What the refusal of a step `dt` says.
    pub fn refusal(&self, dt: f64) -> String {
        format!(
            "{dt:e} s is above the explicit-stability limit {:.3e} s of the {} kg footpad on its \
             stiff elements (struts up to {:.3e} N/m, soil {:.3e} N/m, stick spring {:.3e} N/m, \
             explicit damping {:.3e} N s/m; `{}` dominates, leg {}): use dt_s <= {:.3e}",
            self.dt_max_s,
            self.pad_mass_kg,
            self.strut_stiffness_n_per_m,
            self.soil_stiffness_n_per_m,
            self.stick_stiffness_n_per_m,
            self.damping_n_s_per_m,
            self.dominant_key,
            self.leg,
            self.dt_max_s
        )
    }
}

/// Soil normal stiffness and damping that act explicitly on a pad, with the
/// key that sets the stiffness.
fn soil_terms(soil: &Soil) -> (f64, f64, &'static str) {
    let unloading = soil.unloading_stiffness_n_per_m;
    match soil.normal {
        NormalLaw::Rigid {
            stiffness_n_per_m,
            damping_n_s_per_m,
        } => (
            stiffness_n_per_m,
            damping_n_s_per_m,
            "soil.stiffness_n_per_m",
        ),
        NormalLaw::PressureCutoff { cutoff_depth_m, .. } => {
            let loading = soil.loading_force(cutoff_depth_m) / cutoff_depth_m;
            if loading >= unloading {
                (loading, 0.0, "soil.cutoff_pressure_pa")
            } else {
                (unloading, 0.0, "soil.unloading_stiffness_n_per_m")
            }
        }
        NormalLaw::BearingCapacity {
            seating_depth_m, ..
        } => {
            let loading = soil.loading_force(seating_depth_m) / seating_depth_m;
            if loading >= unloading {
                (loading, 0.0, "soil.seating_depth_m")
            } else {
                (unloading, 0.0, "soil.unloading_stiffness_n_per_m")
            }
        }
    }
}

/// The largest `dt` with `(k/m) dt² + 2 (c/m) dt < 4`: the positive root
/// of `k dt² + 2 c dt − 4 m = 0`, s (`2 √(m/k)` undamped).
fn largest_stable_step(k: f64, m: f64, c: f64) -> f64 {
    // The root in the form that stays accurate for small c.
    4.0 * m / (c + (c * c + 4.0 * k * m).sqrt())
}

const STRUT_KEYS: [&str; 3] = ["main_strut", "drag_strut", "drag_strut"];

/// The step limit of `lander` on `soil`.
pub fn explicit_limit(lander: &Lander, soil: &Soil) -> StepLimit {
    let m = lander.pad_mass_kg;
    let (k_n, c_n, soil_key) = soil_terms(soil);
    let k_t = soil.tangential_stiffness_n_per_m;
    let mut worst: Option<StepLimit> = None;
    for (i, leg) in lander.legs.iter().enumerate() {
        let points = LegPoints {
            main: leg.main_upper_m,
            drag: leg.drag_upper_m,
            pad: leg.pad_m,
            main_v: Vector3::zeros(),
            drag_v: [Vector3::zeros(); 2],
            pad_v: Vector3::zeros(),
        };
        let kin = gear::kinematics(leg, &points);
        let grads: [Vector3<f64>; 3] = std::array::from_fn(|j| {
            let mut unit = [0.0; 3];
            unit[j] = 1.0;
            gear::forces(leg, &kin, &unit).pad
        });
        let matrix = |w: &dyn Fn(usize) -> f64| -> f64 {
            let mut a = Matrix3::zeros();
            for (j, g) in grads.iter().enumerate() {
                a += g * g.transpose() * w(j);
            }
            a.symmetric_eigenvalues().max().max(0.0)
        };
        let k_s = matrix(&|j| leg.struts[j].stiffness_n_per_m);
        let k = k_s + k_n.max(k_t);
        let c = matrix(&|j| leg.struts[j].damping_n_s_per_m) + c_n;
        let lo = largest_stable_step(k, m, c);
        let strongest = (0..3)
            .max_by(|a, b| {
                let ka = leg.struts[*a].stiffness_n_per_m * grads[*a].norm_squared();
                let kb = leg.struts[*b].stiffness_n_per_m * grads[*b].norm_squared();
                ka.total_cmp(&kb)
            })
            .unwrap_or(0);
        let dominant_key = if k_s >= k_n.max(k_t) {
            format!("gear.leg.{}.stiffness_n_per_m", STRUT_KEYS[strongest])
        } else if k_n >= k_t {
            soil_key.to_owned()
        } else {
            "soil.tangential_stiffness_n_per_m".to_owned()
        };
        let limit = StepLimit {
            leg: i,
            dt_max_s: lo,
            dominant_key,
            strut_stiffness_n_per_m: k_s,
            soil_stiffness_n_per_m: k_n,
            stick_stiffness_n_per_m: k_t,
            damping_n_s_per_m: c,
            pad_mass_kg: m,
        };
        // Legs built alike differ only by round-off: keep the first.
        let tolerance = 1.0 - 1e-9;
        if worst
            .as_ref()
            .is_none_or(|w| limit.dt_max_s < w.dt_max_s * tolerance)
        {
            worst = Some(limit);
        }
    }
    worst.expect("a validated lander has at least three legs")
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
