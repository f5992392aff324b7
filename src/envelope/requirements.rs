//! `[requirements]`: what a campaign must show, judged on its overall row
//! at the end; a requirement not met is named in the summary and makes the
//! command exit 1 (the run finished, an assertion the user asked for
//! failed).

use super::BinRow;
use crate::config::error::{ConfigError, ConfigResult};
use crate::config::RawRequirements;
use crate::landing::outcome::Outcome;
use crate::stats::interval;

/// One requirement, validated.
#[derive(Debug, Clone, PartialEq)]
pub enum Requirement {
    /// The one-sided 95 % lower bound on P(safe) at least this.
    PSafeLower95(f64),
    /// The failure probability of a mode (its flag) at most this.
    MaxFailureProbability(Outcome, f64),
}

/// A requirement against the campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The config key of the requirement.
    pub key: String,
    /// The required value.
    pub required: f64,
    /// What the campaign showed.
    pub achieved: f64,
    /// Landings with no verdict on the requirement's mode (numerical
    /// failures; 0 for P(safe), where they are failures and
    /// `numerical_failure`'s own bound): `met` holds only with them counted
    /// as failures of the mode.
    pub numerical_failures: u64,
    /// Whether it is met.
    pub met: bool,
}

fn probability(key: &str, v: f64) -> ConfigResult<f64> {
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(ConfigError::new(
            key,
            format!("must be a probability in [0, 1], got {v}"),
        ))
    }
}

/// Validate `[requirements]` (before any landing runs).
pub fn parse(raw: &RawRequirements) -> ConfigResult<Vec<Requirement>> {
    let mut out = Vec::new();
    if let Some(v) = raw.p_safe_lower_95_min {
        out.push(Requirement::PSafeLower95(probability(
            "requirements.p_safe_lower_95_min",
            v,
        )?));
    }
    for (mode, v) in &raw.max_failure_probability {
        let key = format!("requirements.max_failure_probability.{mode}");
        let m = Outcome::from_name(mode)
            .filter(|m| *m != Outcome::Stable)
            .ok_or_else(|| {
                let names: Vec<&str> = Outcome::FAILURES.iter().map(|m| m.name()).collect();
                ConfigError::new(
                    &key,
                    format!("not a failure mode; expected one of {}", names.join(", ")),
                )
            })?;
        out.push(Requirement::MaxFailureProbability(
            m,
            probability(&key, *v)?,
        ));
    }
    Ok(out)
}

/// Judge each requirement on the campaign's overall row.
pub fn judge(requirements: &[Requirement], overall: &BinRow) -> Vec<Verdict> {
    requirements
        .iter()
        .map(|r| match r {
            Requirement::PSafeLower95(min) => {
                let bound = 1.0
                    - interval::clopper_pearson_upper(overall.failures, overall.n, super::ALPHA);
                Verdict {
                    key: "requirements.p_safe_lower_95_min".into(),
                    required: *min,
                    achieved: bound,
                    numerical_failures: 0,
                    met: bound >= *min,
                }
            }
            Requirement::MaxFailureProbability(m, max) => {
                let undecided = match m {
                    Outcome::NumericalFailure => 0,
                    _ => overall.per_mode[Outcome::NumericalFailure],
                };
                let fraction = |k: u64| {
                    if overall.n == 0 {
                        f64::NAN
                    } else {
                        k as f64 / overall.n as f64
                    }
                };
                let flagged = overall.per_mode[*m];
                Verdict {
                    key: format!("requirements.max_failure_probability.{}", m.name()),
                    required: *max,
                    achieved: fraction(flagged),
                    numerical_failures: undecided,
                    // Whatever the undecided landings would have shown.
                    met: fraction(flagged + undecided) <= *max,
                }
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::landing::outcome::PerMode;

    fn overall(n: u64, failures: u64, tips: u64) -> BinRow {
        let mut per_mode = PerMode::default();
        per_mode[Outcome::TipOver] = tips;
        BinRow {
            n,
            failures,
            per_mode,
            ..BinRow::overall()
        }
    }

    #[test]
    fn requirements_are_judged_on_the_overall_row() {
        let mut raw = RawRequirements {
            p_safe_lower_95_min: Some(0.99),
            ..Default::default()
        };
        raw.max_failure_probability.insert("tip_over".into(), 0.01);
        let req = parse(&raw).unwrap();
        // 0 failures in 1000: the bound is 1 - 0.003 = 0.997 (rule of three).
        let v = judge(&req, &overall(1000, 0, 0));
        assert!(v.iter().all(|v| v.met), "{v:?}");
        assert!((v[0].achieved - 0.05f64.powf(1e-3)).abs() < 1e-9);
        // 5 tip-overs in 100 fail both.
        let v = judge(&req, &overall(100, 5, 5));
        assert!(v.iter().all(|v| !v.met), "{v:?}");
        // No tip-over in 1000, but 20 landings that failed numerically
        // could have been tip-overs: the mode's requirement is not met.
        let mut row = overall(1000, 20, 0);
        row.per_mode[Outcome::NumericalFailure] = 20;
        let v = judge(&req, &row);
        assert_eq!((v[1].achieved, v[1].numerical_failures), (0.0, 20));
        assert!(!v[1].met, "{v:?}");
        row.per_mode[Outcome::NumericalFailure] = 5;
        let v = judge(&req, &row);
        assert!(v[1].met, "{v:?}");
        raw.max_failure_probability.insert("wobble".into(), 0.1);
        assert_eq!(
            parse(&raw).unwrap_err().key,
            "requirements.max_failure_probability.wobble"
        );
    }
}
