//! Footpad–soil interaction: a normal law per soil model and a stick-slip
//! tangential law shared by all of them.
//!
//! Penetration `d` (m) is measured along the surface normal, positive into
//! the soil; the penetration rate `r` (m/s) is its time derivative.
//!
//! * **Pressure–cutoff** (paper, second method): the pressure rises
//!   linearly from zero to `cutoff_pressure_pa` at `cutoff_depth_m`, then
//!   stays constant; normal force = pressure × pad area (the pad stays
//!   parallel to the surface, so its projected area is its full area).
//!   Penetration is plastic: the crater depth is remembered and unloading or
//!   reloading below it follows a stiff elastic line.
//! * **Bearing capacity** (paper, first method; textbook forms): the static
//!   ultimate bearing pressure of a circular footing at depth `D`
//!   (Terzaghi's equation with Vesić's shape and Hansen's depth factors,
//!   e.g. Das, *Principles of Foundation Engineering*, ch. 3):
//!   `q = γ D N_q s_q d_q + ½ γ B N_γ s_γ`, `N_q = e^{π tan φ} tan²(45° + φ/2)`,
//!   `N_γ = 2 (N_q + 1) tan φ`, `s_q = 1 + tan φ`, `s_γ = 0.6`,
//!   `d_q = 1 + 2 tan φ (1 − sin φ)² min(D/B, 1)`, with `γ = ρ g_local`.
//!   Loose soil fails in local shear (Terzaghi): `φ* = atan(⅔ tan φ)` at
//!   relative density ≤ 0.35, `φ` at ≥ 0.65, linear in between. A dynamic
//!   term `½ C_d ρ r²` acts while the pad penetrates. The surface term makes
//!   the pressure jump at first contact; it is ramped in over
//!   `seating_depth_m` (pad seating, an assumption of this tool). Crater
//!   memory and unloading as for pressure–cutoff. The buried pad edge adds
//!   lateral passive resistance `½ γ D² K_p B`, `K_p = tan²(45° + φ/2)`
//!   (Rankine), to the sliding resistance. Optional cohesion `c` adds
//!   Vesić's `c N_c s_c d_c` (reduced to ⅔ c in local shear like `tan φ`),
//!   since the Viking sites' soils had 0.2 to 10 kPa (Moore et al., 1987).
//! * **Rigid**: a hard surface, no penetration and no memory (a unilateral
//!   constraint solved exactly within the step, [`crate::physics::footpad`]).
//!
//! Tangential: Coulomb friction `μ N` plus the passive resistance of the
//! buried pad edge, decided exactly within the step by the footpad's step
//! ([`crate::physics::footpad`]): the pad sticks to its anchor without a
//! spring, or slips on the cone opposite its slip.

use nalgebra::Vector2;

/// Normal law of one soil model (immutable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalLaw {
    /// Pressure rising linearly to a cutoff, plastic.
    PressureCutoff {
        /// Cutoff pressure, Pa.
        cutoff_pressure_pa: f64,
        /// Depth at which the cutoff is reached, m.
        cutoff_depth_m: f64,
    },
    /// Static bearing capacity plus dynamic term, plastic.
    BearingCapacity {
        /// Effective friction angle after the local-shear reduction, rad.
        friction_angle_rad: f64,
        /// Bulk density, kg/m³.
        density_kg_m3: f64,
        /// Unit weight γ = ρ g_local, N/m³.
        unit_weight_n_m3: f64,
        /// Dynamic (velocity-squared) coefficient C_d.
        drag_coefficient: f64,
        /// Effective cohesion after the local-shear reduction, Pa.
        cohesion_pa: f64,
        /// Precomputed factors of the friction angle (no transcendental
        /// functions in the step).
        factors: BearingFactors,
        /// Depth over which the surface term is ramped in, m.
        seating_depth_m: f64,
    },
    /// Rigid ground: a unilateral constraint, no penetration
    /// ([`crate::physics::footpad`]).
    Rigid,
}

/// Soil parameters of one contact (immutable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Soil {
    /// The normal law.
    pub normal: NormalLaw,
    /// Pad diameter B, m.
    pub pad_diameter_m: f64,
    /// Slope of elastic unloading and reloading below the crater depth, N/m.
    pub unloading_stiffness_n_per_m: f64,
    /// Coulomb friction coefficient μ.
    pub friction_coefficient: f64,
}

/// Memory of one pad's contact (per landing).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactState {
    /// Deepest penetration so far (crater depth), m.
    pub crater_depth_m: f64,
    /// Static normal force on the loading curve at the crater depth, N.
    pub crater_force_n: f64,
    /// Stick anchor in surface coordinates, m.
    pub anchor_m: Vector2<f64>,
    /// Whether the anchor has been set since the pad last left the soil.
    pub anchored: bool,
    /// Whether the pad slipped in the last evaluation.
    pub slipping: bool,
    /// Distance the anchor has slid, m.
    pub slide_m: f64,
}

/// Factors of the bearing-capacity law that depend on φ (and c) only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BearingFactors {
    /// γ-independent depth term: `N_q s_q`.
    pub nq_sq: f64,
    /// Depth factor slope: `2 tan φ (1 − sin φ)²`.
    pub dq_slope: f64,
    /// Surface term per unit γ B: `½ N_γ s_γ`.
    pub surface: f64,
    /// Cohesion term per unit c: `N_c s_c`.
    pub nc_sc: f64,
    /// Rankine passive coefficient `K_p`.
    pub kp: f64,
}

impl BearingFactors {
    /// Factors for friction angle `phi` (rad).
    pub fn new(phi: f64) -> Self {
        let (nq, ng) = bearing_factors(phi);
        let nc = (nq - 1.0) / phi.tan();
        let t = (std::f64::consts::FRAC_PI_4 + 0.5 * phi).tan();
        BearingFactors {
            nq_sq: nq * (1.0 + phi.tan()),
            dq_slope: 2.0 * phi.tan() * (1.0 - phi.sin()).powi(2),
            surface: 0.5 * ng * 0.6,
            nc_sc: nc * (1.0 + nq / nc),
            kp: t * t,
        }
    }
}

/// Terzaghi's bearing capacity factors `(N_q, N_γ)` for friction angle `phi`
/// (rad), with `N_γ = 2 (N_q + 1) tan φ` (Vesić).
pub fn bearing_factors(phi: f64) -> (f64, f64) {
    let t = (std::f64::consts::FRAC_PI_4 + 0.5 * phi).tan();
    let nq = (std::f64::consts::PI * phi.tan()).exp() * t * t;
    (nq, 2.0 * (nq + 1.0) * phi.tan())
}

/// Friction angle after the local-shear reduction for loose soil (rad):
/// `atan(⅔ tan φ)` at relative density ≤ 0.35, `φ` at ≥ 0.65, linear between.
pub fn effective_friction_angle(phi: f64, relative_density: f64) -> f64 {
    let local = (2.0 / 3.0 * phi.tan()).atan();
    let w = ((relative_density - 0.35) / 0.30).clamp(0.0, 1.0);
    local + w * (phi - local)
}

impl Soil {
    /// Pad area, m².
    pub fn pad_area_m2(&self) -> f64 {
        0.25 * std::f64::consts::PI * self.pad_diameter_m * self.pad_diameter_m
    }

    /// Static normal force on the virgin loading curve at penetration `d`, N.
    pub fn loading_force(&self, d: f64) -> f64 {
        if d <= 0.0 {
            return 0.0;
        }
        let area = self.pad_area_m2();
        match self.normal {
            NormalLaw::PressureCutoff {
                cutoff_pressure_pa,
                cutoff_depth_m,
            } => area * cutoff_pressure_pa * (d / cutoff_depth_m).min(1.0),
            NormalLaw::BearingCapacity {
                unit_weight_n_m3: gamma,
                seating_depth_m,
                cohesion_pa: c,
                factors: f,
                ..
            } => {
                let b = self.pad_diameter_m;
                let depth_ratio = (d / b).min(1.0);
                let dq = 1.0 + f.dq_slope * depth_ratio;
                // Cohesion term (Vesić): N_c = (N_q − 1) cot φ,
                // s_c = 1 + N_q/N_c, d_c = 1 + 0.4 min(D/B, 1).
                let cohesion = c * f.nc_sc * (1.0 + 0.4 * depth_ratio);
                let ramp = (d / seating_depth_m).min(1.0);
                let surface = (gamma * b * f.surface + cohesion) * ramp;
                area * (gamma * d * f.nq_sq * dq + surface)
            }
            NormalLaw::Rigid => 0.0,
        }
    }

    /// Normal force at penetration `d` and rate `r`, updating the crater
    /// memory. Returns `(force, static part)`; the force is never negative.
    pub fn normal_force(&self, st: &mut ContactState, d: f64, r: f64) -> f64 {
        match self.normal {
            // The constraint's force is the footpad step's impulse.
            NormalLaw::Rigid => 0.0,
            _ => {
                let static_force = if d >= st.crater_depth_m {
                    st.crater_depth_m = d;
                    st.crater_force_n = self.loading_force(d);
                    st.crater_force_n
                } else {
                    (st.crater_force_n - self.unloading_stiffness_n_per_m * (st.crater_depth_m - d))
                        .max(0.0)
                };
                let dynamic = match self.normal {
                    NormalLaw::BearingCapacity {
                        density_kg_m3,
                        drag_coefficient,
                        ..
                    } if d > 0.0 && r > 0.0 && d >= st.crater_depth_m - 1e-12 => {
                        0.5 * drag_coefficient * density_kg_m3 * r * r * self.pad_area_m2()
                    }
                    _ => 0.0,
                };
                static_force + dynamic
            }
        }
    }

    /// Depth of the crater floor: where the unloading line reaches zero
    /// force, m. A pad above it is off the soil.
    pub fn floor_depth(&self, st: &ContactState) -> f64 {
        match self.normal {
            NormalLaw::Rigid => 0.0,
            _ => {
                if st.crater_force_n > 0.0 {
                    st.crater_depth_m - st.crater_force_n / self.unloading_stiffness_n_per_m
                } else {
                    st.crater_depth_m
                }
            }
        }
    }

    /// Lateral passive resistance of the buried pad edge at depth `d`, N.
    pub fn passive_resistance(&self, d: f64) -> f64 {
        match self.normal {
            NormalLaw::BearingCapacity {
                unit_weight_n_m3: gamma,
                factors,
                ..
            } if d > 0.0 => 0.5 * gamma * d * d * factors.kp * self.pad_diameter_m,
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cutoff() -> Soil {
        Soil {
            normal: NormalLaw::PressureCutoff {
                cutoff_pressure_pa: 1e5,
                cutoff_depth_m: 0.05,
            },
            pad_diameter_m: 0.3,
            unloading_stiffness_n_per_m: 1e7,
            friction_coefficient: 0.5,
        }
    }

    #[test]
    fn pressure_rises_then_cuts_off_and_crater_is_remembered() {
        let soil = cutoff();
        let a = soil.pad_area_m2();
        let mut st = ContactState::default();
        assert!((soil.normal_force(&mut st, 0.025, 0.1) - 0.5e5 * a).abs() < 1e-9);
        assert!((soil.normal_force(&mut st, 0.08, 0.1) - 1e5 * a).abs() < 1e-9);
        // Unload along the stiff line.
        let f = soil.normal_force(&mut st, 0.08 - 1e-4, -0.1);
        assert!((f - (1e5 * a - 1e3)).abs() < 1e-6);
        // Fully unloaded above the floor, and the crater stays.
        assert_eq!(soil.normal_force(&mut st, 0.0, -0.1), 0.0);
        assert!((st.crater_depth_m - 0.08).abs() < 1e-15);
        assert!((soil.floor_depth(&st) - (0.08 - 1e5 * a / 1e7)).abs() < 1e-12);
        // Reload elastically back to the cutoff force at the crater depth.
        assert!((soil.normal_force(&mut st, 0.08, 0.1) - 1e5 * a).abs() < 1e-9);
    }

    #[test]
    fn bearing_factors_match_tables() {
        // Vesić's table at φ = 30°: N_q = 18.40, N_γ = 22.40.
        let (nq, ng) = bearing_factors(30f64.to_radians());
        assert!((nq - 18.40).abs() < 0.01, "{nq}");
        assert!((ng - 22.40).abs() < 0.01, "{ng}");
        // Loose soil: local shear.
        let phi = 36f64.to_radians();
        let loose = effective_friction_angle(phi, 0.2);
        assert!((loose.tan() - 2.0 / 3.0 * phi.tan()).abs() < 1e-12);
        assert_eq!(effective_friction_angle(phi, 0.9), phi);
        let mid = effective_friction_angle(phi, 0.5);
        assert!((mid - 0.5 * (loose + phi)).abs() < 1e-12);
    }

    #[test]
    fn bearing_capacity_closed_form_at_one_depth() {
        let phi = 35f64.to_radians();
        let gamma = 1500.0 * 3.71;
        let soil = Soil {
            normal: NormalLaw::BearingCapacity {
                friction_angle_rad: phi,
                density_kg_m3: 1500.0,
                unit_weight_n_m3: gamma,
                drag_coefficient: 2.0,
                cohesion_pa: 0.0,
                factors: BearingFactors::new(phi),
                seating_depth_m: 0.002,
            },
            ..cutoff()
        };
        let (b, d) = (0.3, 0.06);
        let (nq, ng) = bearing_factors(phi);
        let dq = 1.0 + 2.0 * phi.tan() * (1.0 - phi.sin()).powi(2) * d / b;
        let q = gamma * d * nq * (1.0 + phi.tan()) * dq + 0.5 * gamma * b * ng * 0.6;
        let mut st = ContactState::default();
        let f = soil.normal_force(&mut st, d, 0.0);
        assert!((f - q * soil.pad_area_m2()).abs() < 1e-9 * f);
        // The dynamic term adds ½ C_d ρ v² A while penetrating.
        let f2 = soil.normal_force(&mut st, d, 2.0);
        assert!((f2 - f - 0.5 * 2.0 * 1500.0 * 4.0 * soil.pad_area_m2()).abs() < 1e-9 * f);
        assert!(soil.passive_resistance(d) > 0.0);
    }
}
