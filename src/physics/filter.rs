//! Second-order Butterworth low-pass filter (bilinear transform with
//! frequency pre-warping), run sample by sample on the acceleration
//! channels, as the paper's test data were filtered at 300 Hz.

/// One biquad section with its two-sample memory.
#[derive(Debug, Clone, Copy)]
pub struct LowPass {
    b: [f64; 3],
    a: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
    primed: bool,
    pass_through: bool,
}

impl LowPass {
    /// A filter with cutoff `hz` at sample step `dt`; `hz = 0` passes the
    /// signal through unchanged.
    pub fn new(hz: f64, dt: f64) -> Self {
        if hz <= 0.0 {
            return LowPass {
                b: [1.0, 0.0, 0.0],
                a: [0.0, 0.0],
                x: [0.0; 2],
                y: [0.0; 2],
                primed: true,
                pass_through: true,
            };
        }
        let k = (std::f64::consts::PI * hz * dt).tan();
        let q = std::f64::consts::FRAC_1_SQRT_2;
        let norm = 1.0 / (1.0 + k / q + k * k);
        let b0 = k * k * norm;
        LowPass {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
            x: [0.0; 2],
            y: [0.0; 2],
            primed: false,
            pass_through: false,
        }
    }

    /// Filter one sample.
    pub fn step(&mut self, x: f64) -> f64 {
        if self.pass_through {
            return x;
        }
        if !self.primed {
            // Start from steady state at the first value (no start-up step).
            self.x = [x; 2];
            self.y = [x; 2];
            self.primed = true;
        }
        let y = self.b[0] * x + self.b[1] * self.x[0] + self.b[2] * self.x[1]
            - self.a[0] * self.y[0]
            - self.a[1] * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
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
}
