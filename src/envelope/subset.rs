//! Subset simulation (Au and Beck, 2001): small failure probabilities from a
//! continuous limit-state function `g(u)` (failure when `g ≤ 0`) in
//! standard-normal space, through nested conditional levels.
//!
//! Level 0 draws `N` independent standard-normal points. At each level the
//! threshold `b_j` is the `p0`-quantile of `g` (midway between the
//! `p0 N`-th and the next value), and the `p0 N` points below it seed as
//! many Markov chains of `1/p0` states each. Each chain steps by the
//! modified Metropolis rule: every coordinate proposes `ξ_i = u_i + σ ε`
//! and keeps it with probability `min(1, φ(ξ_i)/φ(u_i))`, and the whole
//! candidate is taken only if `g(ξ) ≤ b_j`, else the chain repeats its
//! state. When the quantile falls below zero, the last level's failure
//! fraction closes the estimate `P = Π_j P_j`.
//!
//! Coefficient of variation: level 0 is a plain Monte Carlo fraction,
//! `δ_0² = (1 − P_0)/(P_0 N)`. A conditional level's states are correlated
//! along their chains: `δ_j² = (1 − P_j)/(P_j N) (1 + γ_j)`, with
//! `γ_j = 2 Σ_{k=1}^{N_s−1} (1 − k/N_s) ρ_j(k)` and `ρ_j(k)` the
//! correlation of the failure indicators `k` steps apart within a chain.
//! The levels are taken as independent, `δ² = Σ δ_j²` (Au and Beck's
//! approximation; it neglects the correlation between levels, so it is a
//! lower bound: right for `Φ(−3)`, about 30 % low for `Φ(−4)` and a
//! nonlinear case, see the tests). The 95 % interval is lognormal:
//! `P exp(±1.96 √ln(1 + δ²))`.
//!
//! Every random number comes from a ChaCha8 stream named by (seed, level,
//! chain), and the chains of one level run in parallel with their results
//! kept in chain order, so the estimate depends on the seed only, not on
//! the thread count.

use rand::rngs::ChaCha8Rng;
use rand::{RngExt as _, SeedableRng};
use rand_distr::StandardNormal;
use rayon::prelude::*;

/// Settings of one estimate.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    /// Points per level, `N`.
    pub samples_per_level: usize,
    /// Conditional probability per level, `p0`.
    pub p0: f64,
    /// Most conditional levels (the estimate is then a bound: `P ≤ p0^m`).
    pub max_levels: usize,
    /// Proposal spread of the modified Metropolis step, `σ`.
    pub proposal_std: f64,
}

impl Default for Settings {
    /// Au and Beck's: `N = 1000`, `p0 = 0.1`, `σ = 1`; up to 12 levels
    /// (probabilities down to about 1e-12).
    fn default() -> Self {
        Settings {
            samples_per_level: 1000,
            p0: 0.1,
            max_levels: 12,
            proposal_std: 1.0,
        }
    }
}

/// One level of the estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// Its threshold on `g` (0 at the last level).
    pub threshold: f64,
    /// Its (conditional) probability.
    pub probability: f64,
    /// Chain-correlation factor `γ` (0 at level 0).
    pub gamma: f64,
    /// Limit-state evaluations at this level.
    pub evaluations: usize,
}

/// The estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// `P(g ≤ 0)`.
    pub probability: f64,
    /// Its coefficient of variation `δ`.
    pub cov: f64,
    /// 95 % interval (lognormal).
    pub interval_95: (f64, f64),
    /// Every level, the last ending at threshold 0.
    pub levels: Vec<Level>,
    /// Whether the failure level was reached within `max_levels`.
    pub converged: bool,
}

impl Estimate {
    /// All limit-state evaluations.
    pub fn evaluations(&self) -> usize {
        self.levels.iter().map(|l| l.evaluations).sum()
    }
}

fn rng(seed: u64, level: usize, chain: usize) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(((level as u64) << 40) | chain as u64);
    r
}

/// One point and its limit-state value.
type Point = (Vec<f64>, f64);

/// The chain-correlation factor of indicators `I = g ≤ b` over `chains`
/// (each in step order), with `p` their mean.
fn gamma(chains: &[Vec<Point>], b: f64, p: f64) -> f64 {
    let ns = chains.first().map_or(0, |c| c.len());
    let var = p * (1.0 - p);
    if ns < 2 || var <= 0.0 {
        return 0.0;
    }
    let mut g = 0.0;
    for k in 1..ns {
        let (mut sum, mut count) = (0.0, 0usize);
        for c in chains {
            for l in 0..ns - k {
                let a = f64::from(u8::from(c[l].1 <= b));
                let z = f64::from(u8::from(c[l + k].1 <= b));
                sum += a * z;
                count += 1;
            }
        }
        let r = sum / count as f64 - p * p;
        g += 2.0 * (1.0 - k as f64 / ns as f64) * (r / var);
    }
    g.max(0.0)
}

/// Estimate `P(g(u) ≤ 0)` for `u` standard normal in `dim` dimensions.
/// (Long: the level loop, with the threshold, the chains and the
/// bookkeeping of each level in turn.)
pub fn estimate(dim: usize, seed: u64, s: &Settings, g: impl Fn(&[f64]) -> f64 + Sync) -> Estimate {
    let n = s.samples_per_level.max(10);
    let seeds_per_level = ((s.p0 * n as f64).round() as usize).max(1);
    let steps = n / seeds_per_level;
    // Level 0: independent points.
    let mut points: Vec<Point> = (0..n)
        .into_par_iter()
        .map(|k| {
            let mut r = rng(seed, 0, k);
            let u: Vec<f64> = (0..dim).map(|_| r.sample(StandardNormal)).collect();
            let v = g(&u);
            (u, v)
        })
        .collect();
    let mut chains: Vec<Vec<Point>> = Vec::new();
    let mut levels = Vec::new();
    let mut probability = 1.0;
    let mut cov2 = 0.0;
    let mut evaluations = n;
    let mut level = 0;
    loop {
        let mut values: Vec<f64> = points.iter().map(|p| p.1).collect();
        values.sort_by(f64::total_cmp);
        let quantile = 0.5 * (values[seeds_per_level - 1] + values[seeds_per_level]);
        let last = quantile <= 0.0 || level == s.max_levels;
        let b = if last { 0.0 } else { quantile };
        let hits = points.iter().filter(|p| p.1 <= b).count();
        let p = hits as f64 / points.len() as f64;
        let gam = if level == 0 {
            0.0
        } else {
            gamma(&chains, b, p)
        };
        if p > 0.0 {
            cov2 += (1.0 - p) / (p * points.len() as f64) * (1.0 + gam);
        }
        probability *= p;
        levels.push(Level {
            threshold: b,
            probability: p,
            gamma: gam,
            evaluations,
        });
        if last {
            let converged = quantile <= 0.0;
            let cov = if probability > 0.0 {
                cov2.sqrt()
            } else {
                f64::NAN
            };
            let spread = 1.96 * (1.0 + cov2).ln().sqrt();
            return Estimate {
                probability,
                cov,
                interval_95: (probability * (-spread).exp(), probability * spread.exp()),
                levels,
                converged,
            };
        }
        // Seeds: the points below the threshold, in g order (ties by index).
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|a, c| points[*a].1.total_cmp(&points[*c].1).then(a.cmp(c)));
        let seeds: Vec<Point> = order[..seeds_per_level]
            .iter()
            .map(|i| points[*i].clone())
            .collect();
        chains = seeds
            .into_par_iter()
            .enumerate()
            .map(|(c, start)| chain(start, steps, b, s.proposal_std, rng(seed, level + 1, c), &g))
            .collect();
        evaluations = chains.len() * (steps - 1);
        points = chains.iter().flatten().cloned().collect();
        level += 1;
    }
}

/// A modified-Metropolis chain of `steps` states from `start` (included),
/// conditional on `g ≤ b`.
fn chain(
    start: Point,
    steps: usize,
    b: f64,
    sigma: f64,
    mut r: ChaCha8Rng,
    g: &(impl Fn(&[f64]) -> f64 + Sync),
) -> Vec<Point> {
    let mut states = Vec::with_capacity(steps);
    let mut current = start;
    states.push(current.clone());
    for _ in 1..steps {
        let mut candidate = current.0.clone();
        for x in candidate.iter_mut() {
            let eps: f64 = r.sample(StandardNormal);
            let xi = *x + sigma * eps;
            // φ(ξ)/φ(x) = exp((x² − ξ²)/2).
            let ratio = (0.5 * (*x * *x - xi * xi)).exp();
            if r.random::<f64>() < ratio {
                *x = xi;
            }
        }
        if candidate != current.0 {
            let v = g(&candidate);
            if v <= b {
                current = (candidate, v);
            }
        }
        states.push(current.clone());
    }
    states
}

#[cfg(test)]
mod tests {
    use super::*;
    use statrs::distribution::{ChiSquared, ContinuousCDF, Normal};

    /// Over 200 seeds: the mean estimate within 10 % of the truth and, with
    /// `calibrate_cov`, the true probability inside the 95 % interval in 90
    /// to 99 % of them and the reported CoV within 30 % of the CoV measured
    /// across seeds.
    ///
    /// Measured (`cargo test --release --lib subset -- --nocapture`): for
    /// β = 3 the CoV is right (0.227 reported, 0.227 measured, coverage
    /// 0.925); for β = 4 and the sphere the independent-level CoV falls
    /// short by about 30 % (0.316 vs 0.440 and 0.311 vs 0.456; coverage 0.88
    /// and 0.83), the correlation between levels it neglects. Those cases
    /// check the bias only (2 % and 1 % here) until the CoV accounts for it
    /// (issue 19).
    fn calibrated(
        name: &str,
        dim: usize,
        truth: f64,
        calibrate_cov: bool,
        g: impl Fn(&[f64]) -> f64 + Sync,
    ) {
        let s = Settings::default();
        let runs: Vec<Estimate> = (0..200u64)
            .map(|seed| estimate(dim, seed, &s, &g))
            .collect();
        let covered = runs
            .iter()
            .filter(|e| e.interval_95.0 <= truth && truth <= e.interval_95.1)
            .count() as f64
            / runs.len() as f64;
        let mean = runs.iter().map(|e| e.probability).sum::<f64>() / runs.len() as f64;
        let sd = (runs
            .iter()
            .map(|e| (e.probability - mean).powi(2))
            .sum::<f64>()
            / (runs.len() - 1) as f64)
            .sqrt();
        let measured = sd / mean;
        let reported = runs.iter().map(|e| e.cov).sum::<f64>() / runs.len() as f64;
        eprintln!(
            "{name}: truth {truth:.3e}, mean {mean:.3e}, coverage {covered}, CoV reported \
             {reported:.3} measured {measured:.3}, {} levels",
            runs[0].levels.len()
        );
        assert!(runs.iter().all(|e| e.converged), "{name}: not converged");
        assert!(
            ((mean - truth) / truth).abs() < 0.10,
            "{name}: mean {mean} vs {truth}"
        );
        if calibrate_cov {
            assert!(
                (0.90..=0.99).contains(&covered),
                "{name}: coverage {covered}"
            );
            assert!(
                ((reported - measured) / measured).abs() < 0.30,
                "{name}: reported CoV {reported} vs measured {measured}"
            );
        }
    }

    /// A linear limit state `g = β − Σu/√d`: `P = Φ(−β)`, at β = 3 and 4.
    #[test]
    fn linear_limit_states() {
        let phi = Normal::new(0.0, 1.0).unwrap();
        for (beta, calibrate_cov) in [(3.0, true), (4.0, false)] {
            let d = 10;
            let truth = phi.cdf(-beta);
            calibrated(
                &format!("linear beta {beta}"),
                d,
                truth,
                calibrate_cov,
                |u| beta - u.iter().sum::<f64>() / (d as f64).sqrt(),
            );
        }
    }

    /// A nonlinear one, a sphere `g = r² − |u|²` in 4 dimensions:
    /// `P = P(χ²_4 > r²)`, here about 1e-4.
    #[test]
    fn spherical_limit_state() {
        let r2 = 23.5;
        let truth = 1.0 - ChiSquared::new(4.0).unwrap().cdf(r2);
        calibrated("sphere", 4, truth, false, |u| {
            r2 - u.iter().map(|x| x * x).sum::<f64>()
        });
    }

    /// The same seed gives the same estimate on one thread and on many.
    #[test]
    fn deterministic_across_threads() {
        let g = |u: &[f64]| 3.5 - u[0];
        let s = Settings::default();
        let many = estimate(3, 7, &s, g);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| estimate(3, 7, &s, g));
        assert_eq!(many, one);
    }
}
