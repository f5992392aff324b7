//! The bearing-capacity factors of the paper's empirical footpad model
//! (Terzaghi's equation with Vesić's shape, depth, ground-inclination and
//! base-tilt factors; `docs/physics/soil.md`).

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
    /// `N_q`, for the cohesion term's inclination factors.
    pub nq: f64,
    /// `tan φ`.
    pub tan_phi: f64,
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
            nq,
            tan_phi: phi.tan(),
        }
    }

    /// The factors on ground inclined `β` from the horizontal (`cos β` =
    /// `cos_beta`), the footing's base parallel to it and loaded along its
    /// normal (a pad on its ball joint), by Vesić's (1975, in Winterkorn &
    /// Fang, *Foundation Engineering Handbook*, ch. 3; Bowles, *Foundation
    /// Analysis and Design*, 5th ed., table 4-5) ground-inclination and
    /// base-tilt factors:
    ///
    /// * `g_q = g_γ = (1 − tan β)²` (the soil's weight pulls the failure
    ///   wedge downhill and the free surface on the downhill side is lower);
    /// * `b_q = b_γ = (1 − β tan φ)²`, `β` in radians (the base tilted by
    ///   the same angle);
    /// * the cohesion term's by Caquot's corresponding states (cohesion is an
    ///   overburden `c cot φ` on the surface and the base):
    ///   `x_c = x_q − (1 − x_q)/(N_c tan φ) = (x_q N_q − 1)/(N_q − 1)` for
    ///   each of `g` and `b`, at least zero.
    ///
    /// They hold for `β ≤ φ` (a cohesionless face steeper than `φ` does not
    /// stand); on a steeper face, a crater's wall, the factors at `β = φ`
    /// are used. On level ground every factor is 1 and `self` is returned
    /// unchanged.
    pub fn on_incline(&self, phi: f64, cos_beta: f64) -> BearingFactors {
        if cos_beta >= 1.0 {
            return *self;
        }
        let beta = cos_beta.clamp(-1.0, 1.0).acos().min(phi);
        let tan_beta = if beta < phi {
            (1.0 - cos_beta * cos_beta).sqrt() / cos_beta
        } else {
            self.tan_phi
        };
        let g = (1.0 - tan_beta).powi(2);
        let b = (1.0 - beta * self.tan_phi).powi(2);
        let cohesion = |x: f64| ((x * self.nq - 1.0) / (self.nq - 1.0)).max(0.0);
        let xq = g * b;
        BearingFactors {
            nq_sq: self.nq_sq * xq,
            surface: self.surface * xq,
            nc_sc: self.nc_sc * cohesion(g) * cohesion(b),
            ..*self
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
