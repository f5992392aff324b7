//! Flexible center body by the normal-mode method (paper, Landing Dynamics
//! Analysis): a few free-free vibration modes superposed on the
//! large-displacement rigid-body motion.
//!
//! Mode `i` has natural frequency `ωᵢ`, damping ratio `ζᵢ` and a
//! mass-normalised shape `φᵢ` (`φᵀ M φ = 1`, so `φ` is in 1/√kg and the
//! modal coordinate `qᵢ` in √kg·m) known at every gear attach point and
//! output point, in body axes. With `F(p)` the strut loads on the body at
//! the attach points (body axes):
//!
//! ```text
//! q̈ᵢ + 2 ζᵢ ωᵢ q̇ᵢ + ωᵢ² qᵢ = Σₚ φᵢ(p) · F(p)
//! ```
//!
//! Attach points move by `u(p) = Σᵢ φᵢ(p) qᵢ` in body axes, so strut lengths,
//! strokes and loads see the elastic motion; an output point's acceleration
//! is the rigid-body acceleration there plus `Σᵢ φᵢ(p) q̈ᵢ`. Free-free modes
//! are orthogonal to the rigid-body modes, so the rigid body keeps its six
//! equations under the same loads.
//!
//! Each step holds the modal force constant (zero-order hold) and advances
//! every mode by its exact transition matrix, so a mode of any frequency is
//! stable at the landing's step and a suddenly applied force gives the exact
//! oscillation about `Fφ/ω²`. The energy of mode `i` is
//! `½ q̇ᵢ² + ½ ωᵢ² qᵢ²`; the modal force's work over a step is `f Δq`, and
//! what it does not add to the modal energy was dissipated by the modal
//! damping.

use nalgebra::Vector3;

/// Most modes a body may have (fixed-size modal state).
pub const MAX_MODES: usize = 8;

/// Most output points a body may have.
pub const MAX_POINTS: usize = 8;

/// A named output point.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputPoint {
    /// Column-name stem.
    pub name: String,
    /// Position in body axes, m.
    pub position_m: Vector3<f64>,
    /// Whether `over_g` is judged here.
    pub over_g: bool,
}

/// One mode with its exact one-step transition.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Natural frequency, rad/s.
    pub omega_radps: f64,
    /// Damping ratio.
    pub damping_ratio: f64,
    /// Shape at each leg's main-strut attach point, body axes, 1/√kg.
    pub main: Vec<Vector3<f64>>,
    /// Shape at each leg's drag-strut attach points.
    pub drag: Vec<[Vector3<f64>; 2]>,
    /// Shape at each output point.
    pub outputs: Vec<Vector3<f64>>,
    /// Transition over one step: `[q, q̇] ← Φ [q, q̇] + Γ f`.
    pub phi: [[f64; 2]; 2],
    /// Response of `[q, q̇]` to a unit modal force held over one step.
    pub gamma: [f64; 2],
}

/// The flexible body's modes.
#[derive(Debug, Clone, PartialEq)]
pub struct Flexible {
    /// Modes (at most [`MAX_MODES`]).
    pub modes: Vec<Mode>,
}

impl Mode {
    /// A mode of `omega` (rad/s) and `zeta` < 1 with its transition over
    /// `dt`: for `ω_d = ω √(1 − ζ²)`, `e = exp(−ζ ω dt)`,
    /// `Φ = e [[c + ζω/ω_d s, s/ω_d], [−ω²/ω_d s, c − ζω/ω_d s]]`
    /// (`c`, `s` the cosine and sine of `ω_d dt`) and, from the particular
    /// solution `q = f/ω²`, `Γ = [(1 − Φ₁₁)/ω², −Φ₂₁/ω²]`.
    pub fn new(omega: f64, zeta: f64, dt: f64) -> Mode {
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let e = (-zeta * omega * dt).exp();
        let (s, c) = (wd * dt).sin_cos();
        let k = zeta * omega / wd;
        let phi = [
            [e * (c + k * s), e * s / wd],
            [-e * omega * omega / wd * s, e * (c - k * s)],
        ];
        let w2 = omega * omega;
        Mode {
            omega_radps: omega,
            damping_ratio: zeta,
            main: Vec::new(),
            drag: Vec::new(),
            outputs: Vec::new(),
            gamma: [(1.0 - phi[0][0]) / w2, -phi[1][0] / w2],
            phi,
        }
    }

    /// Advance `(q, q̇)` one step under the modal force `f`.
    pub fn advance(&self, q: f64, v: f64, f: f64) -> (f64, f64) {
        (
            self.phi[0][0] * q + self.phi[0][1] * v + self.gamma[0] * f,
            self.phi[1][0] * q + self.phi[1][1] * v + self.gamma[1] * f,
        )
    }

    /// Modal acceleration under `f`.
    pub fn acceleration(&self, q: f64, v: f64, f: f64) -> f64 {
        f - 2.0 * self.damping_ratio * self.omega_radps * v - self.omega_radps.powi(2) * q
    }

    /// Modal energy (kinetic + strain), J.
    pub fn energy(&self, q: f64, v: f64) -> f64 {
        0.5 * v * v + 0.5 * self.omega_radps.powi(2) * q * q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Time history of a mode from rest under a force applied at t = 0.
    fn history(omega: f64, zeta: f64, dt: f64, f: f64, steps: usize) -> Vec<f64> {
        let m = Mode::new(omega, zeta, dt);
        let (mut q, mut v) = (0.0, 0.0);
        let mut out = vec![0.0];
        for _ in 0..steps {
            (q, v) = m.advance(q, v, f);
            out.push(q);
        }
        out
    }

    #[test]
    fn step_force_oscillates_at_the_frequency_about_the_static_deflection() {
        // φ = 0.05 1/√kg at the loaded point, F = 200 N: modal force Fφ.
        let (freq, phi, force, dt) = (34.6, 0.05, 200.0, 2e-4);
        let omega = 2.0 * std::f64::consts::PI * freq;
        let f = force * phi;
        let q = history(omega, 0.0, dt, f, 20_000);
        // Upward crossings of the static deflection, interpolated.
        let stat = f / (omega * omega);
        let mut crossings = Vec::new();
        for (k, w) in q.windows(2).enumerate() {
            if w[0] < stat && w[1] >= stat {
                crossings.push((k as f64 + (stat - w[0]) / (w[1] - w[0])) * dt);
            }
        }
        let periods = (crossings.len() - 1) as f64;
        let measured = periods / (crossings[crossings.len() - 1] - crossings[0]);
        assert!((measured - freq).abs() < 0.01 * freq, "{measured} Hz");
        // Amplitude about the static deflection: Fφ/ω² (the point moves by
        // φ q, so its amplitude is F φ²/ω²).
        let max = q.iter().cloned().fold(f64::MIN, f64::max);
        let min = q.iter().cloned().fold(f64::MAX, f64::min);
        let amplitude = 0.5 * (max - min);
        assert!(
            (amplitude - stat).abs() < 0.01 * stat,
            "{amplitude} vs {stat}"
        );
        assert!((0.5 * (max + min) - stat).abs() < 0.01 * stat);
    }

    #[test]
    fn damped_mode_decays_at_zeta_omega() {
        let (omega, zeta, dt) = (2.0 * std::f64::consts::PI * 48.2, 0.03, 2e-4);
        let m = Mode::new(omega, zeta, dt);
        // Free vibration from an initial displacement.
        let (mut q, mut v) = (1.0, 0.0);
        let mut peaks = Vec::new();
        let mut prev = (q, 0.0f64);
        for k in 1..20_000 {
            let (q1, v1) = m.advance(q, v, 0.0);
            if v > 0.0 && v1 <= 0.0 {
                peaks.push((k as f64 * dt, q1.max(prev.0)));
            }
            prev = (q, v);
            (q, v) = (q1, v1);
        }
        let (t0, a0) = peaks[1];
        let (t1, a1) = peaks[peaks.len() - 2];
        let rate = (a0 / a1).ln() / (t1 - t0);
        assert!((rate - zeta * omega).abs() < 0.01 * zeta * omega, "{rate}");
    }

    #[test]
    fn transition_is_stable_for_any_frequency() {
        let m = Mode::new(1e6, 0.0, 2e-4);
        let (mut q, mut v) = (1e-3, 0.0);
        let e0 = m.energy(q, v);
        for _ in 0..1000 {
            (q, v) = m.advance(q, v, 0.0);
        }
        assert!((m.energy(q, v) - e0).abs() < 1e-9 * e0);
    }
}
