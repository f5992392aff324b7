//! `[campaign.subset]` ⇒ the subset campaign's plan: its settings and modes.

use super::*;

/// The validated `[campaign.subset]`.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The estimator's settings.
    pub settings: Settings,
    /// The modes, each estimated in turn.
    /// (`any_failure`, or a mode with a margin.)
    pub modes: Vec<Criterion>,
}

/// Validate `[campaign.subset]` (the keys named in every message).
pub fn plan(raw: &RawSubset, sampler: &str, dims: usize) -> ConfigResult<Plan> {
    let key = |k: &str| format!("campaign.subset.{k}");
    if dims == 0 {
        return Err(ConfigError::new(
            "campaign.method",
            "subset simulation needs at least one [dispersions] entry to sample",
        ));
    }
    if sampler == "grid" {
        return Err(ConfigError::new(
            "campaign.sampler",
            "a grid has no level-0 points for subset simulation: use random, lhs or sobol",
        ));
    }
    if !(raw.p0 > 0.0 && raw.p0 <= 0.5) {
        return Err(ConfigError::new(
            key("p0"),
            format!(
                "{}: the fraction of a level that seeds the next must be in (0, 0.5] (0.1 is usual)",
                raw.p0
            ),
        ));
    }
    let n = raw.samples_per_level;
    let seeds = (raw.p0 * n as f64).round() as u64;
    if !(100..=1_000_000).contains(&n) || seeds < 10 || !n.is_multiple_of(seeds) {
        return Err(ConfigError::new(
            key("samples_per_level"),
            format!(
                "{n}: needs 100 to 1,000,000 landings a level, with p0 x N (here {seeds}) at least \
                 10 chains dividing N (e.g. 1000 with p0 = 0.1)"
            ),
        ));
    }
    if !(1..=20).contains(&raw.max_levels) {
        return Err(ConfigError::new(
            key("max_levels"),
            format!("{}: 1 to 20 conditional levels", raw.max_levels),
        ));
    }
    let mut modes = Vec::new();
    for (i, name) in raw.modes.iter().enumerate() {
        let mode = if name == "any_failure" {
            Criterion::AnyFailure
        } else {
            match Outcome::FAILURES
                .iter()
                .find(|m| m.name() == name && m.margin_column().is_some())
            {
                Some(m) => Criterion::Mode(*m),
                None => {
                    return Err(ConfigError::new(
                        format!("campaign.subset.modes.{i}"),
                        format!(
                            "`{name}`: any_failure, or a mode with a margin (tip_over, \
                             stroke_exceedance, body_contact, over_g, sliding)"
                        ),
                    ))
                }
            }
        };
        if modes.contains(&mode) {
            return Err(ConfigError::new(
                format!("campaign.subset.modes.{i}"),
                format!("`{name}` is listed twice"),
            ));
        }
        modes.push(mode);
    }
    if modes.is_empty() {
        return Err(ConfigError::new(
            key("modes"),
            "list at least one mode, e.g. [\"any_failure\"]",
        ));
    }
    Ok(Plan {
        settings: Settings {
            samples_per_level: n as usize,
            p0: raw.p0,
            max_levels: raw.max_levels as usize,
            proposal_std: 1.0,
            proposal: match raw.proposal {
                SubsetProposal::AdaptiveConditional => Proposal::AdaptiveConditional,
                SubsetProposal::ModifiedMetropolis => Proposal::ModifiedMetropolis,
            },
        },
        modes,
    })
}
