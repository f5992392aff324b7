//! Dispersions: one distribution per dispersed config key, sampled either
//! directly (pseudo-random sampler, through `rand_distr`) or through its
//! inverse CDF (Latin hypercube, Sobol, grid levels; the normal's from
//! [`crate::stats::normal`]).

use rand::Rng;
use rand_distr::{Distribution as _, LogNormal, Normal};

use crate::config::error::{ConfigError, ConfigResult};
use crate::config::{DistributionKind, RawDispersion};
use crate::stats::normal::{normal_cdf, normal_quantile};

/// Least distance of a unit quantile from 0 and from 1, dimensionless: an
/// unbounded distribution's inverse cdf stays finite.
const QUANTILE_EDGE: f64 = 1e-12;

/// A distribution of one dispersed value.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Always `value`.
    Fixed(f64),
    /// Uniform on `[min, max]`.
    Uniform {
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// Normal.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        std: f64,
    },
    /// Normal truncated to `[min, max]`.
    TruncatedNormal {
        /// Mean of the parent normal.
        mean: f64,
        /// Standard deviation of the parent normal.
        std: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// Log-normal: `ln x ~ N(mu, sigma)`.
    LogNormal {
        /// Mean of `ln x`.
        mu: f64,
        /// Standard deviation of `ln x`.
        sigma: f64,
    },
    /// Discrete values with weights.
    Choice {
        /// Values.
        values: Vec<f64>,
        /// Cumulative normalised weights (last is 1).
        cumulative: Vec<f64>,
    },
}

impl std::fmt::Display for Distribution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Distribution::Fixed(v) => write!(f, "fixed {v}"),
            Distribution::Uniform { min, max } => write!(f, "uniform [{min}, {max}]"),
            Distribution::Normal { mean, std } => write!(f, "normal mean {mean}, std {std}"),
            Distribution::TruncatedNormal {
                mean,
                std,
                min,
                max,
            } => write!(
                f,
                "normal mean {mean}, std {std}, truncated to [{min}, {max}]"
            ),
            Distribution::LogNormal { mu, sigma } => write!(f, "log-normal mu {mu}, sigma {sigma}"),
            Distribution::Choice { values, .. } => write!(f, "choice of {values:?}"),
        }
    }
}

/// One dispersed key.
#[derive(Debug, Clone, PartialEq)]
pub struct Dispersion {
    /// Config key path, also the Parquet column name.
    pub key: String,
    /// The distribution.
    pub distribution: Distribution,
    /// The sample multiplies the key's configured value (tolerances).
    pub relative: bool,
    /// Grid levels (grid sampler), if given.
    pub levels: Option<Vec<f64>>,
}

/// The CDF of the parent normal at the truncation bounds.
fn truncation(mean: f64, std: f64, min: f64, max: f64) -> (f64, f64) {
    (
        normal_cdf((min - mean) / std),
        normal_cdf((max - mean) / std),
    )
}

/// The fields each distribution reads (besides `relative`, `levels` and
/// `unit`, which every one takes).
fn own_fields(kind: DistributionKind) -> &'static [&'static str] {
    match kind {
        DistributionKind::Fixed => &["value"],
        DistributionKind::Uniform => &["min", "max"],
        DistributionKind::Normal => &["mean", "std"],
        DistributionKind::TruncatedNormal => &["mean", "std", "min", "max"],
        DistributionKind::Lognormal => &["mu", "sigma"],
        DistributionKind::Choice => &["values", "weights"],
    }
}

/// A field that does not belong to the distribution would be ignored (a
/// `normal` with `min` and `max` would run untruncated): refuse it, naming
/// the distribution's own fields.
fn refuse_foreign_fields(path: &str, name: &str, raw: &RawDispersion) -> ConfigResult<()> {
    let present = [
        ("value", raw.value.is_some()),
        ("min", raw.min.is_some()),
        ("max", raw.max.is_some()),
        ("mean", raw.mean.is_some()),
        ("std", raw.std.is_some()),
        ("mu", raw.mu.is_some()),
        ("sigma", raw.sigma.is_some()),
        ("values", raw.values.is_some()),
        ("weights", raw.weights.is_some()),
    ];
    let own = own_fields(raw.distribution);
    let Some((field, _)) = present.iter().find(|(f, set)| *set && !own.contains(f)) else {
        return Ok(());
    };
    let hint = match (raw.distribution, *field) {
        (DistributionKind::Normal, "min" | "max") => {
            ": a normal bounded by min and max is distribution = \"truncated_normal\""
        }
        _ => "",
    };
    Err(ConfigError::new(
        format!("{path}.{field}"),
        format!(
            "not a field of distribution = \"{name}\" (its fields: {}){hint}",
            own.join(", ")
        ),
    ))
}

/// The quantile `u` of the normal (`mean`, `std`) truncated to
/// `[min, max]`: `Φ⁻¹(Φ(α) + u (Φ(β) − Φ(α)))` with `α`, `β` the window's
/// ends in standard units. A window above the mean (`α > 0`) is taken by
/// its mirror, `−Φ⁻¹(Φ(−α) − u (Φ(−α) − Φ(−β)))`: `Φ(α)` rounds to 1
/// past about 8.3 sigma, where `Φ(−α)` (through `erfc`) keeps its digits
/// to about 37 sigma.
fn truncated_quantile(mean: f64, std: f64, min: f64, max: f64, u: f64) -> f64 {
    let (alpha, beta) = ((min - mean) / std, (max - mean) / std);
    let z = if alpha > 0.0 {
        let (ta, tb) = (normal_cdf(-alpha), normal_cdf(-beta));
        -normal_quantile(ta - u * (ta - tb))
    } else {
        let (a, b) = (normal_cdf(alpha), normal_cdf(beta));
        normal_quantile(a + u * (b - a))
    };
    (mean + std * z).clamp(min, max)
}

/// The distribution of `[dispersions."key"]` (at `path`), each kind
/// reading and checking its own keys.
fn distribution(path: &str, raw: &RawDispersion) -> ConfigResult<Distribution> {
    let path = path.to_owned();
    let dist = raw.distribution;
    let name = match dist {
        DistributionKind::Fixed => "fixed",
        DistributionKind::Uniform => "uniform",
        DistributionKind::Normal => "normal",
        DistributionKind::TruncatedNormal => "truncated_normal",
        DistributionKind::Lognormal => "lognormal",
        DistributionKind::Choice => "choice",
    };
    let need = |field: &str, v: Option<f64>| -> ConfigResult<f64> {
        let v = v.ok_or_else(|| {
            ConfigError::new(
                format!("{path}.{field}"),
                format!("required by distribution = \"{name}\""),
            )
        })?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(ConfigError::new(
                format!("{path}.{field}"),
                format!("must be a finite number, got {v}"),
            ))
        }
    };
    let positive = |field: &str, v: f64| {
        if v > 0.0 {
            Ok(v)
        } else {
            Err(ConfigError::new(
                format!("{path}.{field}"),
                format!("must be positive, got {v}"),
            ))
        }
    };
    let ordered = |min: f64, max: f64| {
        if min <= max {
            Ok(())
        } else {
            Err(ConfigError::new(
                format!("{path}.min"),
                format!("min {min} is greater than max {max}"),
            ))
        }
    };
    refuse_foreign_fields(&path, name, raw)?;
    let d = match dist {
        DistributionKind::Fixed => Distribution::Fixed(need("value", raw.value)?),
        DistributionKind::Uniform => {
            let (min, max) = (need("min", raw.min)?, need("max", raw.max)?);
            ordered(min, max)?;
            Distribution::Uniform { min, max }
        }
        DistributionKind::Normal => Distribution::Normal {
            mean: need("mean", raw.mean)?,
            std: positive("std", need("std", raw.std)?)?,
        },
        DistributionKind::TruncatedNormal => {
            let (min, max) = (need("min", raw.min)?, need("max", raw.max)?);
            ordered(min, max)?;
            Distribution::TruncatedNormal {
                mean: need("mean", raw.mean)?,
                std: positive("std", need("std", raw.std)?)?,
                min,
                max,
            }
        }
        DistributionKind::Lognormal => Distribution::LogNormal {
            mu: need("mu", raw.mu)?,
            sigma: positive("sigma", need("sigma", raw.sigma)?)?,
        },
        DistributionKind::Choice => choice(
            &path,
            finite_list(&path, "values", &raw.values)?,
            finite_list(&path, "weights", &raw.weights)?,
        )?,
    };
    Ok(d)
}

/// A non-empty list of finite numbers at `path.field`, if given.
fn finite_list(path: &str, field: &str, v: &Option<Vec<f64>>) -> ConfigResult<Option<Vec<f64>>> {
    match v {
        None => Ok(None),
        Some(l) if !l.is_empty() && l.iter().all(|x| x.is_finite()) => Ok(Some(l.clone())),
        Some(_) => Err(ConfigError::new(
            format!("{path}.{field}"),
            "expected a non-empty list of finite numbers",
        )),
    }
}

/// A `choice` distribution of `values` with `weights` (default equal):
/// cumulative normalised weights, the last exactly 1.
fn choice(
    path: &str,
    values: Option<Vec<f64>>,
    weights: Option<Vec<f64>>,
) -> ConfigResult<Distribution> {
    let values = values.ok_or_else(|| {
        ConfigError::new(
            format!("{path}.values"),
            "required by distribution = \"choice\"",
        )
    })?;
    let weights = weights.unwrap_or_else(|| vec![1.0; values.len()]);
    if weights.len() != values.len()
        || weights.iter().any(|w| *w < 0.0)
        || weights.iter().sum::<f64>() <= 0.0
    {
        return Err(ConfigError::new(
            format!("{path}.weights"),
            "one non-negative weight per value, not all zero",
        ));
    }
    let total: f64 = weights.iter().sum();
    let mut acc = 0.0;
    let mut cumulative: Vec<f64> = weights
        .iter()
        .map(|w| {
            acc += w / total;
            acc
        })
        .collect();
    if let Some(last) = cumulative.last_mut() {
        *last = 1.0;
    }
    Ok(Distribution::Choice { values, cumulative })
}

impl Dispersion {
    /// Type and validate one `[dispersions."key"]` table.
    pub fn parse(key: &str, value: &toml::Value) -> ConfigResult<Dispersion> {
        let raw: RawDispersion =
            crate::config::from_value(value.clone(), &format!("dispersions.\"{key}\""))?;
        Dispersion::from_raw(key, &raw)
    }

    /// Validate `[dispersions."key"]`.
    pub fn from_raw(key: &str, raw: &RawDispersion) -> ConfigResult<Dispersion> {
        let path = format!("dispersions.\"{key}\"");
        Ok(Dispersion {
            key: key.to_owned(),
            distribution: distribution(&path, raw)?,
            relative: raw.relative,
            levels: finite_list(&path, "levels", &raw.levels)?,
        })
    }

    /// Value at unit quantile `u` in (0, 1) (inverse CDF).
    pub fn quantile(&self, u: f64) -> f64 {
        let u = u.clamp(QUANTILE_EDGE, 1.0 - QUANTILE_EDGE);
        match &self.distribution {
            Distribution::Fixed(v) => *v,
            Distribution::Uniform { min, max } => min + u * (max - min),
            Distribution::Normal { mean, std } => mean + std * normal_quantile(u),
            Distribution::TruncatedNormal {
                mean,
                std,
                min,
                max,
            } => truncated_quantile(*mean, *std, *min, *max, u),
            Distribution::LogNormal { mu, sigma } => (mu + sigma * normal_quantile(u)).exp(),
            Distribution::Choice { values, cumulative } => {
                let k = cumulative
                    .iter()
                    .position(|c| u <= *c)
                    .unwrap_or(values.len() - 1);
                values[k]
            }
        }
    }

    /// A pseudo-random draw (the `random` sampler), through `rand_distr`.
    pub fn draw<R: Rng>(&self, rng: &mut R) -> f64 {
        use rand::RngExt as _;
        match &self.distribution {
            Distribution::Fixed(v) => *v,
            Distribution::Uniform { min, max } => min + rng.random::<f64>() * (max - min),
            Distribution::Normal { mean, std } => Normal::new(*mean, *std)
                .map(|d| d.sample(rng))
                .unwrap_or(*mean),
            Distribution::TruncatedNormal {
                mean,
                std,
                min,
                max,
            } => {
                // Rejection from the parent normal while it accepts often;
                // the inverse CDF otherwise (far tails).
                let (a, b) = truncation(*mean, *std, *min, *max);
                if b - a > 0.05 {
                    if let Ok(n) = Normal::new(*mean, *std) {
                        for _ in 0..200 {
                            let x: f64 = n.sample(rng);
                            if (*min..=*max).contains(&x) {
                                return x;
                            }
                        }
                    }
                }
                self.quantile(rng.random::<f64>())
            }
            Distribution::LogNormal { mu, sigma } => LogNormal::new(*mu, *sigma)
                .map(|d| d.sample(rng))
                .unwrap_or(mu.exp()),
            Distribution::Choice { .. } => self.quantile(rng.random::<f64>()),
        }
    }

    /// Grid levels: `levels`, or the choice values, or the fixed value.
    pub fn grid_levels(&self) -> Option<Vec<f64>> {
        if let Some(l) = &self.levels {
            return Some(l.clone());
        }
        match &self.distribution {
            Distribution::Choice { values, .. } => Some(values.clone()),
            Distribution::Fixed(v) => Some(vec![*v]),
            _ => None,
        }
    }

    /// The largest value the distribution admits: its upper bound, or for
    /// an unbounded one (normal, log-normal) its 3-sigma quantile
    /// (probability 0.99865 below), the usual reading of a design limit.
    pub fn upper_limit(&self) -> f64 {
        match &self.distribution {
            Distribution::Fixed(v) => *v,
            Distribution::Uniform { max, .. } | Distribution::TruncatedNormal { max, .. } => *max,
            Distribution::Normal { .. } | Distribution::LogNormal { .. } => {
                self.quantile(normal_cdf(3.0))
            }
            Distribution::Choice { values, .. } => {
                values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            }
        }
    }

    /// Values worth trying before a campaign runs (support ends and middle).
    pub fn probe_values(&self) -> Vec<f64> {
        let mut v: Vec<f64> = [1e-6, 0.5, 1.0 - 1e-6]
            .iter()
            .map(|u| self.quantile(*u))
            .collect();
        if let Some(l) = self.grid_levels() {
            v.extend(l);
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn parse(text: &str) -> Dispersion {
        let t: toml::Table = format!("d = {text}").parse().unwrap();
        Dispersion::parse("k", &t["d"]).unwrap()
    }

    #[test]
    fn draws_have_the_right_moments_and_bounds() {
        let n = 200_000;
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(7);
        let normal = parse("{ distribution = \"normal\", mean = 2.0, std = 0.5 }");
        let xs: Vec<f64> = (0..n).map(|_| normal.draw(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        assert!(
            (mean - 2.0).abs() < 0.005 && (sd - 0.5).abs() < 0.005,
            "{mean} {sd}"
        );
        // Truncated standard normal on [0, inf): mean sqrt(2/pi).
        let half = parse(
            "{ distribution = \"truncated_normal\", mean = 0.0, std = 1.0, min = 0.0, max = 50.0 }",
        );
        let xs: Vec<f64> = (0..n).map(|_| half.draw(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        assert!(
            (mean - (2.0 / std::f64::consts::PI).sqrt()).abs() < 0.01,
            "{mean}"
        );
        assert!(xs.iter().all(|x| (0.0..=50.0).contains(x)));
        // Inverse CDF of the same truncation stays inside and has the same mean.
        let q: Vec<f64> = (0..n)
            .map(|i| half.quantile((i as f64 + 0.5) / n as f64))
            .collect();
        let qmean = q.iter().sum::<f64>() / n as f64;
        assert!((qmean - (2.0 / std::f64::consts::PI).sqrt()).abs() < 1e-3);
        // Log-normal mean exp(mu + sigma^2/2).
        let ln = parse("{ distribution = \"lognormal\", mu = 0.1, sigma = 0.2 }");
        let xs: Vec<f64> = (0..n).map(|_| ln.draw(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        assert!((mean - (0.1f64 + 0.02).exp()).abs() < 0.003, "{mean}");
        // Choice frequencies follow the weights.
        let c = parse(
            "{ distribution = \"choice\", values = [1.0, 2.0, 3.0], weights = [1.0, 2.0, 1.0] }",
        );
        let twos = (0..n).filter(|_| c.draw(&mut rng) == 2.0).count() as f64 / n as f64;
        assert!((twos - 0.5).abs() < 0.01);
    }

    /// A window 10 to 11 sigma above the mean (and its mirror below):
    /// draws and quantiles have the closed-form mean
    /// `μ + σ (φ(α) − φ(β)) / (Φ(−α) − Φ(−β))`, about 10.098 sigma, and
    /// stay inside (they were all `max` when `Φ(α)` rounded to 1).
    #[test]
    fn truncated_normal_far_in_the_tail() {
        let phi = |z: f64| (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let (alpha, beta) = (10.0, 11.0);
        let z_mean = (phi(alpha) - phi(beta)) / (normal_cdf(-alpha) - normal_cdf(-beta));
        assert!((z_mean - 10.098).abs() < 1e-3, "{z_mean}");
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(3);
        for sign in [1.0, -1.0] {
            let (lo, hi) = if sign > 0.0 { (5.0, 5.5) } else { (-5.5, -5.0) };
            let d = parse(&format!(
                "{{ distribution = \"truncated_normal\", mean = 0.0, std = 0.5, min = {lo}, max = {hi} }}"
            ));
            let n = 20_000;
            let q: Vec<f64> = (0..n)
                .map(|i| d.quantile((i as f64 + 0.5) / n as f64))
                .collect();
            let x: Vec<f64> = (0..n).map(|_| d.draw(&mut rng)).collect();
            for v in [&q, &x] {
                assert!(v.iter().all(|x| (lo..=hi).contains(x)));
                let mean = v.iter().sum::<f64>() / n as f64;
                assert!((mean - sign * 0.5 * z_mean).abs() < 2e-3, "{sign}: {mean}");
            }
        }
    }

    /// A field of another distribution is refused naming it, and a normal
    /// with bounds points at `truncated_normal`.
    #[test]
    fn foreign_fields_are_refused() {
        let t: toml::Table = "n = { distribution = \"normal\", mean = 2.4, std = 0.4, min = 2.0, max = 2.8 }\n\
             u = { distribution = \"uniform\", min = 0.0, max = 1.0, mean = 0.5 }\n\
             l = { distribution = \"uniform\", min = 0.0, max = 1.0, levels = [0.5], relative = true, unit = \"m\" }"
            .parse()
            .unwrap();
        let e = Dispersion::parse("k", &t["n"]).unwrap_err();
        assert_eq!(e.key, "dispersions.\"k\".min");
        assert!(e.message.contains("truncated_normal"), "{e}");
        let e = Dispersion::parse("k", &t["u"]).unwrap_err();
        assert_eq!(e.key, "dispersions.\"k\".mean");
        assert!(e.message.contains("its fields: min, max"), "{e}");
        Dispersion::parse("k", &t["l"]).unwrap();
    }

    #[test]
    fn impossible_distributions_name_the_key() {
        let t: toml::Table = "d = { distribution = \"uniform\", min = 2.0, max = 1.0 }\ne = { distribution = \"normal\", mean = 0.0, std = -1.0 }\nf = { distribution = \"weird\" }".parse().unwrap();
        let e = Dispersion::parse("a.b", &t["d"]).unwrap_err();
        assert_eq!(e.key, "dispersions.\"a.b\".min");
        let e = Dispersion::parse("a.b", &t["e"]).unwrap_err();
        assert_eq!(e.key, "dispersions.\"a.b\".std");
        let e = Dispersion::parse("a.b", &t["f"]).unwrap_err();
        assert_eq!(e.key, "dispersions.\"a.b\".distribution");
    }
}
