//! Binomial confidence intervals for failure probabilities.
//!
//! * Wilson score interval (two-sided), `z = Φ⁻¹(1 − α/2)`:
//!   `(p̂ + z²/2n ± z √(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n)`.
//! * Clopper–Pearson (exact): the bounds are Beta quantiles,
//!   lower `B⁻¹(α/2; k, n−k+1)`, upper `B⁻¹(1−α/2; k+1, n−k)`; the one-sided
//!   upper bound at confidence `1−α` is `B⁻¹(1−α; k+1, n−k)`, which for
//!   `k = 0` is `1 − α^{1/n}`. Beta quantiles come from `statrs`.

use statrs::distribution::{Beta, ContinuousCDF};

use super::normal::normal_quantile;

/// Wilson score interval for `k` failures in `n` trials at two-sided
/// confidence `1 − alpha`.
pub fn wilson(k: u64, n: u64, alpha: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = normal_quantile(1.0 - alpha / 2.0);
    let trials = n;
    let (n, p) = (n as f64, k as f64 / n as f64);
    let denom = 1.0 + z * z / n;
    let center = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    // At k = 0 (k = n) the bound is exactly 0 (1); avoid round-off there.
    let lo = if k == 0 {
        0.0
    } else {
        (center - half).max(0.0)
    };
    let hi = if k == trials {
        1.0
    } else {
        (center + half).min(1.0)
    };
    (lo, hi)
}

fn beta_quantile(p: f64, a: f64, b: f64) -> f64 {
    Beta::new(a, b)
        .map(|d| d.inverse_cdf(p))
        .unwrap_or(f64::NAN)
}

/// Clopper–Pearson two-sided interval at confidence `1 − alpha`.
pub fn clopper_pearson(k: u64, n: u64, alpha: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (kf, nf) = (k as f64, n as f64);
    let lo = if k == 0 {
        0.0
    } else {
        beta_quantile(alpha / 2.0, kf, nf - kf + 1.0)
    };
    let hi = if k == n {
        1.0
    } else {
        beta_quantile(1.0 - alpha / 2.0, kf + 1.0, nf - kf)
    };
    (lo, hi)
}

/// One-sided Clopper–Pearson upper bound on the failure probability at
/// confidence `1 − alpha`.
pub fn clopper_pearson_upper(k: u64, n: u64, alpha: f64) -> f64 {
    if n == 0 {
        return 1.0;
    }
    if k == 0 {
        return 1.0 - alpha.powf(1.0 / n as f64);
    }
    if k == n {
        return 1.0;
    }
    beta_quantile(1.0 - alpha, k as f64 + 1.0, (n - k) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clopper_pearson_known_values() {
        // 0 failures in 299: the "rule of three" 1.00 %.
        assert!((clopper_pearson_upper(0, 299, 0.05) - 0.0099692).abs() < 1e-6);
        // 3 in 100: one-sided 95 % upper bound 7.57 %.
        assert!((clopper_pearson_upper(3, 100, 0.05) - 0.0757).abs() < 5e-5);
        // 3 in 100: two-sided 95 % interval [0.62 %, 8.52 %].
        let (lo, hi) = clopper_pearson(3, 100, 0.05);
        assert!((hi - 0.0852).abs() < 5e-5, "{hi}");
        assert!((lo - 0.0062).abs() < 5e-5, "{lo}");
        // k = 0 closed form agrees with the Beta quantile.
        assert!((clopper_pearson_upper(0, 50, 0.05) - beta_quantile(0.95, 1.0, 50.0)).abs() < 1e-9);
    }

    #[test]
    fn wilson_known_values() {
        // 3 in 100 at 95 %: [1.03 %, 8.45 %] (Newcombe 1998, method 3).
        let (lo, hi) = wilson(3, 100, 0.05);
        assert!(
            (lo - 0.0103).abs() < 1e-4 && (hi - 0.0845).abs() < 1e-4,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson(0, 10, 0.05);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.2775).abs() < 1e-4, "{hi}");
    }
}
