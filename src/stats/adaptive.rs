//! Adaptive boundary sampling: the boundary between safe and failed landings
//! in two inputs, found by landing where a classifier of failure (a local
//! logistic regression with a Gaussian prior) is least sure of the side.
//! The classifier, the contour and its band, where to land next, the start
//! and the stop are in `docs/physics/adaptive.md`; the sequence of landings
//! depends only on their outcomes, so the design is the same on any number
//! of threads.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

/// Kernel weight, dimensionless, below which a landing is left out of a
/// local fit (it would add round-off only).
const NEGLIGIBLE_WEIGHT: f64 = 1e-12;

/// Landings whose distance sets the kernel bandwidth.
pub const NEIGHBOURS: usize = 3;
/// Prior standard deviation of the intercept (log-odds).
pub const TAU_A: f64 = 4.0;
/// Prior standard deviation of the slope (log-odds per bandwidth).
pub const TAU_B: f64 = 8.0;
/// Points of the scan of `y` per column.
pub const SCAN: usize = 201;
/// Least bandwidth (unit square).
const H_MIN: f64 = 1e-4;

/// One landing of the design: its point in the unit square and whether it
/// failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landed {
    /// Scaled (x, y).
    pub z: [f64; 2],
    /// The column it was landed on (None: the space-filling start).
    pub column: Option<usize>,
    /// The criterion failed.
    pub failed: bool,
}

/// The classifier at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// Log-odds of failure.
    pub logit: f64,
    /// Its standard error.
    pub se: f64,
}

/// The local logistic fit of `design` at `q` (module doc).
pub fn fit(design: &[Landed], q: [f64; 2], neighbours: usize) -> Fit {
    let d2 = |l: &Landed| (l.z[0] - q[0]).powi(2) + (l.z[1] - q[1]).powi(2);
    // The smallest circle around q holding a landing of each outcome and
    // at least `neighbours` landings.
    let nearest = |failed: bool| {
        design
            .iter()
            .filter(|l| l.failed == failed)
            .map(d2)
            .fold(f64::INFINITY, f64::min)
    };
    let mut dist: Vec<f64> = design.iter().map(d2).collect();
    let k = neighbours.min(dist.len()).max(1);
    let kth = if dist.is_empty() {
        1.0
    } else {
        *dist.select_nth_unstable_by(k - 1, f64::total_cmp).1
    };
    let both = nearest(true).max(nearest(false));
    let h = if both.is_finite() { both.max(kth) } else { kth }
        .sqrt()
        .max(H_MIN);
    // Features and weights, dropping landings with no weight.
    let rows: Vec<(Vector3<f64>, f64, f64)> = design
        .iter()
        .filter_map(|l| {
            let w = (-0.5 * d2(l) / (h * h)).exp();
            (w > NEGLIGIBLE_WEIGHT).then(|| {
                let phi = Vector3::new(1.0, (l.z[0] - q[0]) / h, (l.z[1] - q[1]) / h);
                (phi, w, if l.failed { 1.0 } else { 0.0 })
            })
        })
        .collect();
    let prior = Vector3::new(TAU_A.powi(-2), TAU_B.powi(-2), TAU_B.powi(-2));
    let objective = |b: &Vector3<f64>| -> f64 {
        let mut f = 0.5 * b.component_mul(b).dot(&prior);
        for (phi, w, y) in &rows {
            let eta = phi.dot(b);
            // log(1 + e^η) − y η, stably.
            f += w * (eta.max(0.0) + (-eta.abs()).exp().ln_1p() - y * eta);
        }
        f
    };
    let hessian = |b: &Vector3<f64>| -> (Matrix3<f64>, Vector3<f64>) {
        let mut hm = Matrix3::from_diagonal(&prior);
        let mut g = prior.component_mul(b);
        for (phi, w, y) in &rows {
            let p = 1.0 / (1.0 + (-phi.dot(b)).exp());
            g += *phi * (w * (p - y));
            hm += *phi * phi.transpose() * (w * p * (1.0 - p));
        }
        (hm, g)
    };
    let mut beta = Vector3::zeros();
    let mut f = objective(&beta);
    for _ in 0..100 {
        let (hm, g) = hessian(&beta);
        let Some(step) = hm.cholesky().map(|c| c.solve(&g)) else {
            break;
        };
        let mut t = 1.0;
        let mut next = beta - step * t;
        let mut fn_ = objective(&next);
        while fn_ > f && t > 1e-6 {
            t *= 0.5;
            next = beta - step * t;
            fn_ = objective(&next);
        }
        let moved = (next - beta).norm();
        beta = next;
        f = fn_;
        if moved < 1e-10 {
            break;
        }
    }
    let (hm, _) = hessian(&beta);
    let se = hm
        .try_inverse()
        .map_or(TAU_A, |inv| inv[(0, 0)].max(0.0).sqrt());
    Fit { logit: beta[0], se }
}

/// The contour at one column (scaled units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Scaled x of the column.
    pub x: f64,
    /// First crossing of the level from below (0 when failing at the
    /// bottom; NaN when safe to the top).
    pub critical: f64,
    /// Bottom of the band: the classifier sure of safe below it, or the
    /// highest safe landing on the column.
    pub lower: f64,
    /// Top of the band: sure of failure above it, or the lowest failing
    /// landing on the column (1: the top).
    pub upper: f64,
    /// The level is crossed more than once on the column, or a landing on
    /// it is safe above a failing one.
    pub non_monotonic: bool,
    /// Fails at the bottom of the range.
    pub fails_at_min: bool,
    /// Safe to the top of the range.
    pub safe_at_max: bool,
    /// Where the next landing on this column goes.
    probe: f64,
}

impl Crossing {
    /// Width of the band (scaled y).
    pub fn width(&self) -> f64 {
        self.upper - self.lower
    }
}

/// What the column's own landings bracket, when they are monotonic (every
/// safe one below every failing one): the highest safe and the lowest
/// failing `y`, and whether the last two fell on the same side.
struct Bracket {
    safe: Option<f64>,
    fail: Option<f64>,
    monotonic: bool,
    same_side: bool,
    count: u64,
}

/// The base-2 radical inverse of `i`: 1/2, 1/4, 3/4, 1/8, ...
fn van_der_corput(mut i: u64) -> f64 {
    let (mut v, mut f) = (0.0, 0.5);
    while i > 0 {
        v += f * (i & 1) as f64;
        i >>= 1;
        f *= 0.5;
    }
    v
}

fn bracket(design: &[Landed], column: usize) -> Bracket {
    let on: Vec<&Landed> = design.iter().filter(|l| l.column == Some(column)).collect();
    let top = |failed: bool, pick: fn(f64, f64) -> f64, from: f64| {
        on.iter()
            .filter(|l| l.failed == failed)
            .map(|l| l.z[1])
            .fold(from, pick)
    };
    let (safe, fail) = (
        top(false, f64::max, f64::NEG_INFINITY),
        top(true, f64::min, f64::INFINITY),
    );
    let same_side = on.len() >= 2 && on[on.len() - 1].failed == on[on.len() - 2].failed;
    Bracket {
        safe: safe.is_finite().then_some(safe),
        fail: fail.is_finite().then_some(fail),
        monotonic: safe < fail,
        same_side,
        count: on.len() as u64,
    }
}

/// The contour of `design` at level `level` on each scaled column `xs`:
/// the classifier's crossing and band (module doc), the band narrowed to
/// the bracket of the column's own landings where they are monotonic (the
/// boundary is certainly between its highest safe and lowest failing one).
pub fn contour(design: &[Landed], xs: &[f64], level: f64, noisy: bool) -> Vec<Crossing> {
    let target = (level / (1.0 - level)).ln();
    let k = if noisy {
        NEIGHBOURS.max((design.len() as f64).powf(2.0 / 3.0).ceil() as usize)
    } else {
        NEIGHBOURS
    };
    xs.par_iter()
        .enumerate()
        .map(|(i, &x)| {
            let ys: Vec<f64> = (0..SCAN).map(|k| k as f64 / (SCAN - 1) as f64).collect();
            let fits: Vec<Fit> = ys.iter().map(|&y| fit(design, [x, y], k)).collect();
            let above: Vec<bool> = fits.iter().map(|f| f.logit > target).collect();
            let sure = |f: &Fit| (f.logit - target).abs() >= 1.96 * f.se;
            let crossings = above.windows(2).filter(|w| w[0] != w[1]).count();
            let first = above.iter().position(|a| *a);
            let (mut critical, at) = match first {
                None => (f64::NAN, SCAN - 1),
                Some(0) => (0.0, 0),
                Some(j) => {
                    let (f0, f1) = (fits[j - 1].logit - target, fits[j].logit - target);
                    let t = f0 / (f0 - f1);
                    (ys[j - 1] + t * (ys[j] - ys[j - 1]), j)
                }
            };
            // From the crossing down to the first sure point, and up to the
            // first sure failing one.
            let mut lower = (0..at)
                .rev()
                .find(|&j| sure(&fits[j]))
                .map_or(0.0, |j| ys[j]);
            let mut upper = match first {
                None => 1.0,
                Some(_) => (at..SCAN)
                    .find(|&j| sure(&fits[j]) && above[j])
                    .map_or(1.0, |j| ys[j]),
            };
            let mut fails_at_min = first == Some(0);
            let mut safe_at_max = first.is_none();
            let b = bracket(design, i);
            if b.monotonic && !noisy {
                let (lo, hi) = (b.safe.unwrap_or(0.0), b.fail.unwrap_or(1.0));
                lower = lower.max(lo);
                upper = upper.min(hi);
                if lower > upper {
                    (lower, upper) = (lo, hi);
                }
                // The column's landings overrule the classifier's side.
                if b.fail.is_some() && safe_at_max || b.safe.is_some() && fails_at_min {
                    (safe_at_max, fails_at_min) = (false, false);
                    critical = 0.5 * (lo + hi);
                }
                if critical.is_finite() {
                    critical = critical.clamp(lo, hi);
                }
                // Confirmed ends close the band.
                if safe_at_max && b.safe == Some(1.0) {
                    lower = 1.0;
                }
                if fails_at_min && b.fail == Some(0.0) {
                    upper = 0.0;
                }
            }
            // The next landing: an unconfirmed end, else the crossing kept
            // an eighth of the band from its ends (a bisection when the
            // column's last two landings fell on one side), so that every
            // landing narrows the band.
            let w = upper - lower;
            let probe = if safe_at_max {
                1.0
            } else if fails_at_min {
                0.0
            } else if noisy {
                // Spread over the band (the column's van der Corput
                // sequence): repeated landings at one point tell its
                // probability but not the slope that turns a probability
                // error into a distance.
                lower + van_der_corput(b.count + 1) * w
            } else if b.same_side || !critical.is_finite() {
                0.5 * (lower + upper)
            } else {
                critical.clamp(lower + w / 8.0, upper - w / 8.0)
            };
            Crossing {
                x,
                critical,
                lower,
                upper,
                non_monotonic: crossings > 1
                    || (first == Some(0) && crossings > 0)
                    || (!b.monotonic && !noisy),
                fails_at_min,
                safe_at_max,
                probe,
            }
        })
        .collect()
}

/// A landing to make: its scaled point and the column it is for (None:
/// the space-filling start).
type Probe = ([f64; 2], Option<usize>);

/// The design's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Landings of the space-filling start.
    pub initial: usize,
    /// Most landings in all.
    pub budget: usize,
    /// Landings per round.
    pub batch: usize,
    /// Widest band accepted, fraction of the y range.
    pub tolerance: f64,
    /// Failure-probability levels of the contour.
    pub levels: Vec<f64>,
    /// Scrambling seed of the start.
    pub seed: u64,
    /// The other inputs are dispersed: outcomes are draws of a probability.
    pub noisy: bool,
}

/// What the design found.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    /// Every decided landing, in the order landed.
    pub design: Vec<Landed>,
    /// The landings with no verdict (a numerical failure judged on one
    /// mode): left out of the classifier, counted against the budget.
    pub undecided: Vec<([f64; 2], Option<usize>)>,
    /// Per level, the contour at each column.
    pub contours: Vec<(f64, Vec<Crossing>)>,
    /// Every band narrower than the tolerance.
    pub converged: bool,
}

/// Run the design over scaled columns `xs`: `land` takes a batch of scaled
/// points and returns, for each, whether it failed (`None`: no verdict,
/// left out of the classifier).
pub fn run<E>(
    s: &Settings,
    xs: &[f64],
    mut land: impl FnMut(&[[f64; 2]]) -> Result<Vec<Option<bool>>, E>,
) -> Result<Found, E> {
    let start: Vec<Probe> = (0..s.initial.min(s.budget))
        .map(|i| {
            let u = |d: u32| sobol_burley::sample(i as u32, d, s.seed as u32) as f64;
            ([u(0), u(1)], None)
        })
        .collect();
    let mut design: Vec<Landed> = Vec::with_capacity(s.budget);
    let mut undecided = Vec::new();
    let mut add = |design: &mut Vec<Landed>, undecided: &mut Vec<Probe>, pts: &[Probe]| {
        let z: Vec<[f64; 2]> = pts.iter().map(|p| p.0).collect();
        for (&(z, column), failed) in pts.iter().zip(land(&z)?) {
            match failed {
                Some(failed) => design.push(Landed { z, column, failed }),
                None => undecided.push((z, column)),
            }
        }
        Ok::<(), E>(())
    };
    add(&mut design, &mut undecided, &start)?;
    loop {
        let contours: Vec<(f64, Vec<Crossing>)> = s
            .levels
            .iter()
            .map(|&l| (l, contour(&design, xs, l, s.noisy)))
            .collect();
        // Per column, its widest band over the levels.
        let mut wide: Vec<(f64, Probe)> = Vec::new();
        for (_, cs) in &contours {
            for (i, c) in cs.iter().enumerate() {
                if c.width() <= s.tolerance {
                    continue;
                }
                match wide.iter_mut().find(|w| w.1 .1 == Some(i)) {
                    Some(w) if w.0 >= c.width() => {}
                    Some(w) => *w = (c.width(), ([c.x, c.probe], Some(i))),
                    None => wide.push((c.width(), ([c.x, c.probe], Some(i)))),
                }
            }
        }
        let room = s.budget - design.len() - undecided.len();
        if wide.is_empty() || room == 0 {
            return Ok(Found {
                converged: wide.is_empty(),
                design,
                undecided,
                contours,
            });
        }
        // Widest first; ties by column order (stable sort).
        wide.sort_by(|a, b| b.0.total_cmp(&a.0));
        let next: Vec<_> = wide.iter().map(|w| w.1).take(s.batch.min(room)).collect();
        add(&mut design, &mut undecided, &next)?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The full-factorial grid of `n × n` landings of `fails` on the unit
    /// square, its contour per column taken at the midpoint between the
    /// last safe and the first failing point, linearly interpolated to `xs`.
    fn grid_contour(n: usize, xs: &[f64], fails: &dyn Fn([f64; 2]) -> bool) -> Vec<f64> {
        let g: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
        let col: Vec<f64> = g
            .iter()
            .map(|&x| match g.iter().position(|&y| fails([x, y])) {
                None => 1.0,
                Some(0) => 0.0,
                Some(j) => 0.5 * (g[j - 1] + g[j]),
            })
            .collect();
        xs.iter()
            .map(|&x| {
                let j = ((x * (n - 1) as f64).floor() as usize).min(n - 2);
                let t = (x - g[j]) / (g[j + 1] - g[j]);
                col[j] + t * (col[j + 1] - col[j])
            })
            .collect()
    }

    fn mean_distance(ys: &[f64], xs: &[f64], truth: &dyn Fn(f64) -> f64) -> f64 {
        ys.iter()
            .zip(xs)
            .map(|(y, x)| (y - truth(*x)).abs())
            .sum::<f64>()
            / xs.len() as f64
    }

    /// On a known curved boundary the adaptive contour lies within the
    /// tolerance of it, its band covers it, and it takes at most a third of
    /// the landings of the smallest full-factorial grid that is as close.
    #[test]
    fn adaptive_contour_finds_a_known_boundary_with_a_third_of_a_grid() {
        let truth = |x: f64| 0.25 + 0.5 * x * x;
        let fails = |z: [f64; 2]| z[1] > truth(z[0]);
        let xs: Vec<f64> = (0..11).map(|k| k as f64 / 10.0).collect();
        for tolerance in [0.02, 0.01] {
            let s = Settings {
                initial: 16,
                budget: 400,
                batch: 4,
                tolerance,
                levels: vec![0.5],
                seed: 7,
                noisy: false,
            };
            let found = run(&s, &xs, |pts| {
                Ok::<_, std::convert::Infallible>(pts.iter().map(|z| Some(fails(*z))).collect())
            })
            .unwrap();
            let c = &found.contours[0].1;
            let ys: Vec<f64> = c.iter().map(|c| c.critical).collect();
            let d = mean_distance(&ys, &xs, &truth);
            let n = (2..200)
                .find(|&n| mean_distance(&grid_contour(n, &xs, &fails), &xs, &truth) <= d)
                .unwrap();
            let covered = c
                .iter()
                .filter(|c| c.lower <= truth(c.x) && truth(c.x) <= c.upper)
                .count();
            println!(
                "tolerance {tolerance}: {} landings, converged {}, mean distance {d:.4}, \
                 grid {n}x{n} = {}, band covers {covered}/{}",
                found.design.len(),
                found.converged,
                n * n,
                c.len()
            );
            assert!(found.converged, "{:?}", c);
            assert!(d <= tolerance, "mean distance {d}");
            assert!(3 * found.design.len() <= n * n);
        }
    }

    /// With the other inputs dispersed the outcome is a draw of
    /// `P(fail | x, y) = Φ((y − g(x))/σ)`: the contours at 0.5 and 0.1 lie on
    /// `g` and `g − 1.2816 σ` within a few hundredths of the range, and
    /// their bands hold them at most columns.
    #[test]
    fn noisy_outcomes_give_the_contours_of_their_probability() {
        use rand::{RngExt as _, SeedableRng};
        let g = |x: f64| 0.35 + 0.3 * x;
        let sigma = 0.08;
        let xs: Vec<f64> = (0..6).map(|k| k as f64 / 5.0).collect();
        let s = Settings {
            initial: 32,
            budget: 400,
            batch: 8,
            tolerance: 0.02,
            levels: vec![0.5, 0.1],
            seed: 3,
            noisy: true,
        };
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(11);
        let found = run(&s, &xs, |pts| {
            Ok::<_, std::convert::Infallible>(
                pts.iter()
                    .map(|z| {
                        let p = crate::stats::normal::normal_cdf((z[1] - g(z[0])) / sigma);
                        Some(rng.random::<f64>() < p)
                    })
                    .collect(),
            )
        })
        .unwrap();
        for (level, c) in &found.contours {
            let shift = crate::stats::normal::normal_quantile(*level) * sigma;
            let truth = |x: f64| g(x) + shift;
            let d = c
                .iter()
                .map(|c| (c.critical - truth(c.x)).abs())
                .sum::<f64>()
                / c.len() as f64;
            let covered = c
                .iter()
                .filter(|c| c.lower <= truth(c.x) && truth(c.x) <= c.upper)
                .count();
            let widest = c.iter().map(|c| c.width()).fold(0.0, f64::max);
            println!(
                "level {level}: {} landings, mean distance {d:.4}, widest band {widest:.3}, \
                 band covers {covered}/{}",
                found.design.len(),
                c.len()
            );
            assert!(d < 0.04, "level {level}: mean distance {d}");
            assert!(covered * 3 >= c.len() * 2, "level {level}: {covered}");
        }
    }
}
