//! Sensitivities: which inputs drive each margin and each failure mode.
//!
//! * Spearman rank correlation of every dispersed input with every margin
//!   metric (Pearson correlation of the ranks, ties averaged).
//! * A multivariate logistic regression per failure mode on the
//!   standardised inputs (Newton–IRLS, the posterior mode under a Gaussian
//!   prior of standard deviation [`PRIOR_SD`] on each coefficient, so that
//!   a mode the inputs (nearly) separate gets bounded coefficients rather
//!   than ones that grow without limit); the coefficient is the change in
//!   log-odds per standard deviation of the input. It is cause-specific:
//!   a landing that another terminal mode stopped before this one was
//!   flagged is censored and left out ([`super::runs::Runs::censored`]),
//!   so that a mode's drivers are not those of the mode that pre-empts it
//!   (on steep slopes deep pads end many landings in body contact, and
//!   counted as "no tip-over" they made vertical velocity look like a
//!   cure for tip-over). `n` is then the landings at risk of the mode.
//!
//! The inputs are the dispersed keys and the derived inputs of
//! [`super::derived`] (cosines and sines of azimuths, downhill relative to
//! the nearest leg, velocity relative to downhill). `value` is a rank
//! correlation in `[-1, 1]` for `method = "spearman"` and a change of
//! log-odds per standard deviation for `method = "logistic"`.
//!
//! At most [`MAX_ROWS`] landings are used (every k-th sample id), and the
//! number used is reported.

use std::path::Path;
use std::sync::Arc;

use arrow::array::{ArrayRef, BooleanArray, Float64Array, StringArray, UInt64Array};
use arrow::datatypes::{DataType, Field, Schema};
use nalgebra::{DMatrix, DVector};

use super::derived::Geometry;
use super::{scan, Criterion};
use crate::landing::outcome::Outcome;

/// Least weight `p (1 - p)`, dimensionless, of the logistic fit's
/// iteratively reweighted steps: a separated sample keeps an invertible
/// Hessian.
const MIN_IRLS_WEIGHT: f64 = 1e-12;

/// Most landings a sensitivity analysis reads.
pub const MAX_ROWS: u64 = 20_000;

/// Metrics correlated with the inputs: the mode margins (the limit-state
/// functions), then physical extremes.
pub const TARGETS: [&str; 11] = [
    "margin_any",
    "margin_tip_over",
    "margin_stroke_exceedance",
    "margin_body_contact",
    "margin_over_g",
    "margin_sliding",
    "min_stability_margin_m",
    "min_stability_margin_deg",
    "max_stroke_fraction",
    "peak_cg_accel_g",
    "min_body_clearance_m",
];

/// One row of `sensitivity.parquet`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Dispersed input.
    pub input: String,
    /// Margin metric or failure mode.
    pub target: String,
    /// `spearman` or `logistic`.
    pub method: &'static str,
    /// Rank correlation, or log-odds change per input standard deviation.
    pub value: f64,
    /// Landings used (logistic: those at risk of the mode).
    pub n: u64,
    /// Failures of the mode (logistic), else 0.
    pub events: u64,
    /// Whether the regression converged (always true for correlations).
    pub converged: bool,
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let avg = 0.5 * (i + j) as f64;
        for k in i..=j {
            r[idx[k]] = avg;
        }
        i = j + 1;
    }
    r
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa == 0.0 || sbb == 0.0 {
        f64::NAN
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// Spearman rank correlation.
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    pearson(&ranks(a), &ranks(b))
}

/// Prior standard deviation of each coefficient, log-odds per standard
/// deviation of its input: a weakly informative default, the scale Gelman,
/// Jakulin, Pittau and Su (2008, Ann. Appl. Stat. 2(4), "A weakly
/// informative default prior distribution for logistic and other regression
/// models") propose, here as a Gaussian on inputs of unit standard
/// deviation (theirs is a Cauchy on inputs scaled to 0.5, the tighter).
/// An input that moves a failure from 10 % to 90 % over two standard
/// deviations has a coefficient of 2.2, well inside it; with hundreds of
/// failures the data outweigh it (21 tip-overs in 300 `mars` landings gave
/// +66 log-odds per standard deviation of slope without it).
pub const PRIOR_SD: f64 = 2.5;

/// Logistic regression of `y` on the columns `x` (standardised inside):
/// the posterior mode under a Gaussian prior of standard deviation
/// [`PRIOR_SD`] on each coefficient (the intercept nearly flat); returns
/// the coefficients (no intercept) and whether Newton converged.
pub fn logistic(x: &[Vec<f64>], y: &[bool]) -> (Vec<f64>, bool) {
    let (n, d) = (y.len(), x.len());
    let mut m = DMatrix::<f64>::zeros(n, d + 1);
    for i in 0..n {
        m[(i, 0)] = 1.0;
    }
    for (j, col) in x.iter().enumerate() {
        let mean = col.iter().sum::<f64>() / n as f64;
        let sd = (col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        for i in 0..n {
            m[(i, j + 1)] = if sd > 0.0 { (col[i] - mean) / sd } else { 0.0 };
        }
    }
    let yv = DVector::from_iterator(n, y.iter().map(|b| if *b { 1.0 } else { 0.0 }));
    let mut beta = DVector::<f64>::zeros(d + 1);
    // The prior's precision per coefficient; the intercept's nearly flat.
    let mut precision = DVector::from_element(d + 1, 1.0 / (PRIOR_SD * PRIOR_SD));
    precision[0] = 1e-6 * n as f64;
    let mut converged = false;
    for _ in 0..50 {
        let eta = &m * &beta;
        let p = eta.map(|e| 1.0 / (1.0 + (-e).exp()));
        let w = p.map(|q| (q * (1.0 - q)).max(MIN_IRLS_WEIGHT));
        let grad = m.transpose() * (&yv - &p) - beta.component_mul(&precision);
        // Mᵀ W M without forming the n × n diagonal.
        let mut wm = m.clone();
        for (i, wi) in w.iter().enumerate() {
            wm.row_mut(i).scale_mut(*wi);
        }
        let mut h = m.transpose() * wm;
        for k in 0..=d {
            h[(k, k)] += precision[k];
        }
        let Some(step) = h.cholesky().map(|c| c.solve(&grad)) else {
            break;
        };
        beta += &step;
        if step.amax() < 1e-8 {
            converged = true;
            break;
        }
    }
    (beta.iter().skip(1).copied().collect(), converged)
}

/// Compute every sensitivity from `runs.parquet`.
pub fn analyse(
    runs_path: &Path,
    dispersed: &[String],
    geometry: &Geometry,
    rows_total: u64,
) -> crate::Result<Vec<Row>> {
    let stride = rows_total.div_ceil(MAX_ROWS).max(1);
    let mut columns: Vec<String> = dispersed.to_vec();
    columns.extend(TARGETS.iter().map(|s| s.to_string()));
    let derived = geometry.inputs();
    let names: Vec<String> = dispersed
        .iter()
        .cloned()
        .chain(derived.iter().map(|d| d.name.clone()))
        .collect();
    let mut inputs: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut targets: Vec<Vec<f64>> = vec![Vec::new(); TARGETS.len()];
    let criteria: Vec<Criterion> = std::iter::once(Criterion::AnyFailure)
        .chain(Outcome::FAILURES.into_iter().map(Criterion::Mode))
        .collect();
    let mut modes: Vec<Vec<bool>> = vec![Vec::new(); criteria.len()];
    // Per criterion, whether the landing is at risk of it (not censored).
    let mut at_risk: Vec<Vec<bool>> = vec![Vec::new(); criteria.len()];
    scan(runs_path, &columns, |b| {
        for i in 0..b.len() {
            if b.sample_id[i] % stride != 0 {
                continue;
            }
            // Landings without a landing (a model or panic row) have no
            // metrics; a margin a mode does not have is NaN and is skipped
            // per target below.
            if !b
                .numeric
                .get("max_stroke_fraction")
                .is_some_and(|v| v[i].is_finite())
            {
                continue;
            }
            for (j, k) in dispersed.iter().enumerate() {
                inputs[j].push(b.numeric.get(k).map_or(f64::NAN, |v| v[i]));
            }
            let value = |k: &str| b.numeric.get(k).map_or(f64::NAN, |v| v[i]);
            for (j, d) in derived.iter().enumerate() {
                inputs[dispersed.len() + j].push(geometry.value(d, &value));
            }
            for (j, t) in TARGETS.iter().enumerate() {
                targets[j].push(b.numeric.get(*t).map_or(f64::NAN, |v| v[i]));
            }
            for ((m, r), c) in modes.iter_mut().zip(&mut at_risk).zip(&criteria) {
                m.push(b.fails(i, c));
                r.push(!b.censored(i, c));
            }
        }
        Ok(())
    })?;
    let mut out = rank_correlations(&names, &inputs, &targets);
    out.extend(logistic_fits(
        &names,
        &inputs,
        (&modes, &at_risk),
        &criteria,
    ));
    Ok(out)
}

/// Spearman's rank correlation of every input with every target over the
/// landings that have the target.
fn rank_correlations(names: &[String], inputs: &[Vec<f64>], targets: &[Vec<f64>]) -> Vec<Row> {
    let mut out = Vec::new();
    for (j, k) in names.iter().enumerate() {
        for (t, tv) in TARGETS.iter().zip(targets) {
            let (a, b): (Vec<f64>, Vec<f64>) = inputs[j]
                .iter()
                .zip(tv)
                .filter(|(_, y)| y.is_finite())
                .map(|(x, y)| (*x, *y))
                .unzip();
            if a.is_empty() {
                continue;
            }
            out.push(Row {
                input: k.clone(),
                target: t.to_string(),
                method: "spearman",
                value: spearman(&a, &b),
                n: a.len() as u64,
                events: 0,
                converged: true,
            });
        }
    }
    out
}

/// The logistic regression of each criterion's failure on the
/// standardised inputs, over the landings at risk of it.
fn logistic_fits(
    names: &[String],
    inputs: &[Vec<f64>],
    (modes, at_risk): (&[Vec<bool>], &[Vec<bool>]),
    criteria: &[Criterion],
) -> Vec<Row> {
    let mut out = Vec::new();
    for ((y, risk), c) in modes.iter().zip(at_risk).zip(criteria) {
        let name = c.name();
        let keep = |v: &[f64]| -> Vec<f64> {
            v.iter()
                .zip(risk)
                .filter(|(_, r)| **r)
                .map(|(x, _)| *x)
                .collect()
        };
        let x: Vec<Vec<f64>> = inputs.iter().map(|v| keep(v)).collect();
        let y: Vec<bool> = y
            .iter()
            .zip(risk)
            .filter(|(_, r)| **r)
            .map(|(f, _)| *f)
            .collect();
        let n = y.len() as u64;
        let events = y.iter().filter(|f| **f).count() as u64;
        let (beta, converged) = if events == 0 || events == n || x.is_empty() {
            (vec![f64::NAN; x.len()], false)
        } else {
            logistic(&x, &y)
        };
        for (j, key) in names.iter().enumerate() {
            out.push(Row {
                input: key.clone(),
                target: name.to_string(),
                method: "logistic",
                value: beta[j],
                n,
                events,
                converged,
            });
        }
    }
    out
}

/// Write `sensitivity.parquet`.
pub fn write(path: &Path, rows: &[Row], metadata: &[(String, String)]) -> crate::Result<()> {
    let schema = Arc::new(Schema::new(vec![
        Field::new("input", DataType::Utf8, false),
        Field::new("target", DataType::Utf8, false),
        Field::new("method", DataType::Utf8, false),
        crate::io::parquet::with_unit(Field::new("value", DataType::Float64, false), "value"),
        Field::new("n", DataType::UInt64, false),
        Field::new("events", DataType::UInt64, false),
        Field::new("converged", DataType::Boolean, false),
    ]));
    let cols: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|r| r.input.clone()),
        )),
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|r| r.target.clone()),
        )),
        Arc::new(StringArray::from_iter_values(rows.iter().map(|r| r.method))),
        Arc::new(Float64Array::from_iter_values(rows.iter().map(|r| r.value))),
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.n))),
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.events))),
        Arc::new(BooleanArray::from_iter(
            rows.iter().map(|r| Some(r.converged)),
        )),
    ];
    crate::io::parquet::write_table(path, schema, cols, metadata)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_is_one_for_monotone_and_handles_ties() {
        let a: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let b: Vec<f64> = a.iter().map(|x| x.powi(3)).collect();
        assert!((spearman(&a, &b) - 1.0).abs() < 1e-12);
        let c: Vec<f64> = a.iter().map(|x| -x.exp()).collect();
        assert!((spearman(&a, &c) + 1.0).abs() < 1e-12);
        assert_eq!(ranks(&[1.0, 2.0, 2.0, 3.0]), vec![0.0, 1.5, 1.5, 3.0]);
    }

    #[test]
    fn logistic_recovers_a_known_slope() {
        // y ~ Bernoulli(sigmoid(2 z)), z standard: coefficient ≈ 2 on the
        // driver and ≈ 0 on noise.
        use rand::{RngExt as _, SeedableRng};
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(3);
        let n = 20_000;
        let z: Vec<f64> = (0..n)
            .map(|_| crate::stats::normal::normal_quantile(rng.random::<f64>()))
            .collect();
        let noise: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
        let y: Vec<bool> = z
            .iter()
            .map(|zi| rng.random::<f64>() < 1.0 / (1.0 + (-2.0 * zi).exp()))
            .collect();
        let (beta, ok) = logistic(&[z, noise], &y);
        assert!(ok);
        assert!((beta[0] - 2.0).abs() < 0.1, "{beta:?}");
        assert!(beta[1].abs() < 0.1, "{beta:?}");
    }

    /// A mode the input separates exactly (every landing above the median
    /// fails) has no finite maximum-likelihood coefficient; the prior keeps
    /// it bounded, and the driver still leads the noise.
    #[test]
    fn a_separated_mode_has_bounded_coefficients() {
        use rand::{RngExt as _, SeedableRng};
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(5);
        let n = 300;
        let z: Vec<f64> = (0..n).map(|_| rng.random::<f64>() - 0.5).collect();
        let noise: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
        let y: Vec<bool> = z.iter().map(|zi| *zi > 0.0).collect();
        let (beta, ok) = logistic(&[z, noise], &y);
        assert!(ok, "{beta:?}");
        // (Without the prior: 15,000.)
        assert!(beta[0] > 3.0 && beta[0] < 6.0 * PRIOR_SD, "{beta:?}");
        assert!(beta[1].abs() < 0.2 * beta[0], "{beta:?}");
    }
}
