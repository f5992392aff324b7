//! Second-order Butterworth low-pass filter on the acceleration channels,
//! as the paper's test data were filtered at 300 Hz.
//!
//! The landing's accelerations are held over each step (the forces are), so
//! the filter is the continuous Butterworth `ẍ + 2ζω ẋ + ω² x = ω² u`
//! (`ζ = 1/√2`, `ω = 2π f_c`) driven by that piecewise-constant input and
//! solved exactly over the step (zero-order-hold discretisation): with
//! `z = (x − u, ẋ)`, `z⁺ = Φ z`, `Φ = e^{−σh} [[c + σ/ω_d s, s/ω_d],
//! [−ω²/ω_d s, c − σ/ω_d s]]`, `σ = ζω`, `ω_d = ω√(1 − ζ²)`, `c, s =
//! cos, sin(ω_d h)`. The output at every step is the continuous filter's,
//! whatever the step: the cutoff stays 300 Hz even with fewer than 600
//! samples a second, and the filter never limits `dt_s`.

/// The filter with its state.
#[derive(Debug, Clone, Copy)]
pub struct LowPass {
    /// Transition matrix over one step, row-major.
    phi: [[f64; 2]; 2],
    /// Output and its rate.
    x: f64,
    v: f64,
    primed: bool,
    pass_through: bool,
}

impl LowPass {
    /// A filter with cutoff `hz` at sample step `dt`; `hz = 0` passes the
    /// signal through unchanged.
    pub fn new(hz: f64, dt: f64) -> Self {
        let mut lp = LowPass {
            phi: [[1.0, 0.0], [0.0, 1.0]],
            x: 0.0,
            v: 0.0,
            primed: false,
            pass_through: hz <= 0.0,
        };
        if lp.pass_through {
            return lp;
        }
        let omega = 2.0 * std::f64::consts::PI * hz;
        let zeta = std::f64::consts::FRAC_1_SQRT_2;
        let sigma = zeta * omega;
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let (s, c) = (wd * dt).sin_cos();
        let e = (-sigma * dt).exp();
        lp.phi = [
            [e * (c + sigma / wd * s), e * s / wd],
            [-e * omega * omega / wd * s, e * (c - sigma / wd * s)],
        ];
        lp
    }

    /// Filter one sample (the input held over the step that ends here).
    pub fn step(&mut self, u: f64) -> f64 {
        if self.pass_through {
            return u;
        }
        if !self.primed {
            // Start from steady state at the first value (no start-up step).
            self.x = u;
            self.v = 0.0;
            self.primed = true;
            return u;
        }
        let (z0, z1) = (self.x - u, self.v);
        let p = &self.phi;
        self.x = u + p[0][0] * z0 + p[0][1] * z1;
        self.v = p[1][0] * z0 + p[1][1] * z1;
        self.x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gain at DC is 1, at the cutoff 1/√2 (−3 dB), far above it small.
    #[test]
    fn butterworth_gain() {
        let dt = 1e-4;
        let gain = |f: f64| {
            let mut lp = LowPass::new(300.0, dt);
            let mut peak: f64 = 0.0;
            for i in 0..200_000 {
                let t = i as f64 * dt;
                let y = lp.step((2.0 * std::f64::consts::PI * f * t).sin());
                if t > 10.0 {
                    peak = peak.max(y.abs());
                }
            }
            peak
        };
        assert!((gain(1.0) - 1.0).abs() < 1e-3);
        assert!((gain(300.0) - std::f64::consts::FRAC_1_SQRT_2).abs() < 5e-3);
        assert!(gain(3000.0) < 0.02);
    }

    /// At any step, even one coarser than the cutoff's Nyquist rate, the
    /// sampled output is the continuous filter's step response
    /// `1 − e^{−σt} (cos ω_d t + σ/ω_d sin ω_d t)`.
    #[test]
    fn exact_step_response_at_any_step() {
        let hz = 300.0;
        let omega = 2.0 * std::f64::consts::PI * hz;
        let sigma = omega * std::f64::consts::FRAC_1_SQRT_2;
        let wd = sigma;
        for dt in [1e-4, 8.3e-4, 2e-3, 5e-3] {
            let mut lp = LowPass::new(hz, dt);
            lp.step(0.0);
            for n in 1..40 {
                let t = n as f64 * dt;
                let exact = 1.0 - (-sigma * t).exp() * ((wd * t).cos() + (wd * t).sin());
                let y = lp.step(1.0);
                assert!(
                    (y - exact).abs() < 1e-12,
                    "dt {dt} step {n}: {y} vs {exact}"
                );
            }
        }
    }
}
