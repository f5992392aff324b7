//! `report.html` of a subset-simulation campaign: the failure probability
//! of each mode with its coefficient of variation and 95 % interval, the
//! levels it took, and the tail of each margin the levels trace (level `i`'s
//! threshold `b_i` is exceeded with probability `p0^i`: the margin's
//! cumulative distribution down to the failure level). The rows are not an
//! independent sample, so the page has no envelopes, P(safe) or
//! sensitivities, and says so. One self-contained file, as the campaign's.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::report::{dispersion_rows, esc, inline_svg, CSS};
use crate::campaign::dispersion::Dispersion;
use crate::campaign::reliability::{self, Report};
use crate::campaign::{Campaign, RunOptions};
use crate::stats::subset::Estimate;

/// Run the subset campaign ([`reliability::run`]) and write its
/// `report.html`; the page's files follow the tables in the report's list.
pub fn run(c: &Campaign, opts: &RunOptions) -> crate::Result<Report> {
    let mut r = reliability::run(c, opts)?;
    let box_description = c.box_description();
    let page = Run {
        name: &c.name(),
        seed: c.spec.seed,
        per_level: r.per_level,
        landings: r.landings,
        wall_time_s: r.wall_time_s,
        box_description,
        dispersions: &c.spec.dims,
    };
    let rows: Vec<ModeRow> = r
        .modes
        .iter()
        .map(|m| ModeRow {
            mode: m.mode.name(),
            estimate: &m.estimate,
            landings: m.landings,
            numerical_failures: m.numerical_failures,
        })
        .collect();
    let files = write(&opts.out, &page, &rows)?;
    r.files.extend(files);
    Ok(r)
}

/// One mode's estimate as the page shows it.
pub struct ModeRow<'a> {
    /// Mode name (`any_failure` or a failure mode).
    pub mode: &'a str,
    /// The estimate and its levels.
    pub estimate: &'a Estimate,
    /// Landings run for it.
    pub landings: u64,
    /// Landings with no margin (counted as failed).
    pub numerical_failures: u64,
}

/// What the page says of the run.
pub struct Run<'a> {
    /// Config name.
    pub name: &'a str,
    /// Master seed.
    pub seed: u64,
    /// Landings per level and the level probability `p0`.
    pub per_level: (u64, f64),
    /// Landings over all modes.
    pub landings: u64,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// What the dispersions span (`campaign.box`, or their count).
    pub box_description: String,
    /// The dispersed keys.
    pub dispersions: &'a [Dispersion],
}

/// The margin tails: per mode, `log10 P(g ≤ b_i)` against `b_i` over its
/// levels (the last at 0, the estimate itself).
fn tail_figure(dir: &Path, run: &Run, modes: &[ModeRow]) -> crate::Result<Vec<PathBuf>> {
    let series: Vec<(String, Vec<f64>, Vec<f64>)> = modes
        .iter()
        .map(|m| {
            let mut p = 1.0;
            let (mut x, mut y) = (Vec::new(), Vec::new());
            for l in &m.estimate.levels {
                p *= l.probability;
                if p > 0.0 {
                    x.push(l.threshold);
                    y.push(p.log10());
                }
            }
            (m.mode.to_string(), x, y)
        })
        .collect();
    let panel = crate::io::plot::Panel {
        y_label: "log10 P(margin ≤ threshold)".into(),
        series: series
            .iter()
            .map(|(label, x, y)| crate::io::plot::Series {
                label: label.clone(),
                x,
                y,
            })
            .collect(),
    };
    crate::io::plot::line_figure(
        &dir.join("reliability_tail"),
        &format!(
            "{}: margin tails by subset simulation (the last level at 0 is P(fail))",
            run.name
        ),
        "Margin threshold of the level",
        &[panel],
    )
}

/// Write `report.html` (and its figure) into `dir`; returns the files.
pub fn write(dir: &Path, run: &Run, modes: &[ModeRow]) -> crate::Result<Vec<PathBuf>> {
    let mut files = tail_figure(dir, run, modes)?;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>{name}: failure probabilities</title><style>{CSS}</style></head><body>\
         <h1>{name}: failure probabilities by subset simulation</h1>\
         <p class=\"run\">{n} landings, seed {seed}, {per} landings per level at p0 = {p0}, \
         {wall:.1} s of landings</p>\
         <p>Over {boxed}. The landings of the conditional levels crowd the failure region: \
         they are not an independent sample of the box, so this page gives no envelopes, \
         P(safe) or sensitivities; <code>runs.parquet</code> holds every landing with its \
         level, chain and standard-normal coordinates.</p>",
        name = esc(run.name),
        n = run.landings,
        seed = run.seed,
        per = run.per_level.0,
        p0 = run.per_level.1,
        wall = run.wall_time_s,
        boxed = esc(&run.box_description),
    );
    h.push_str(
        "<section><h2>Failure probabilities</h2><table><tr><th>mode</th><th>P(fail)</th>\
         <th>CoV</th><th>95 % interval</th><th>levels</th><th>landings</th>\
         <th>no margin</th><th>reached P(fail)</th></tr>",
    );
    for m in modes {
        let e = m.estimate;
        let _ = write!(
            h,
            "<tr><td><code>{mode}</code></td>\
             <td class=\"num\" id=\"p-{mode}\" data-value=\"{p:e}\">{p:.3e}</td>\
             <td class=\"num\">{cov:.2}</td><td class=\"num\">{lo:.3e} to {hi:.3e}</td>\
             <td class=\"num\">{levels}</td><td class=\"num\">{landings}</td>\
             <td class=\"num\">{numerical}</td><td>{converged}</td></tr>",
            mode = esc(m.mode),
            p = e.probability,
            cov = e.cov,
            lo = e.interval_95.0,
            hi = e.interval_95.1,
            levels = e.levels.len(),
            landings = m.landings,
            numerical = m.numerical_failures,
            converged = if e.converged {
                "yes".to_string()
            } else {
                format!(
                    "no: stopped at max_levels; P(fail) is at most {:.3e}, the probability of \
                     the last level's threshold",
                    e.bound()
                )
            },
        );
    }
    h.push_str(
        "</table><p>The coefficient of variation counts the correlation along each level's \
         chains and between chains seeded from one chain of the level before, but takes the \
         levels as independent, so it is a lower bound; the interval is lognormal. \
         A landing with no margin (a numerical failure) counts as failed.</p></section>",
    );
    if let Some(svg) = files
        .iter()
        .find(|f| f.extension().is_some_and(|e| e == "svg"))
        .and_then(|f| inline_svg(f))
    {
        let _ = write!(
            h,
            "<section><h2>Margin tails</h2><figure>{svg}<figcaption>Each mode's levels: the \
             threshold on its margin and the probability of a margin at or below it, the \
             product of the levels' conditional probabilities; the last point, at 0, is \
             P(fail).</figcaption></figure></section>"
        );
    }
    h.push_str("<section><h2>Dispersions</h2><table><tr><th>key</th><th>distribution</th></tr>");
    dispersion_rows(&mut h, run.dispersions);
    h.push_str("</table></section><section><h2>Tables</h2><ul>");
    for t in ["runs.parquet", "reliability.parquet"] {
        let _ = write!(h, "<li><a href=\"{t}\">{t}</a></li>");
    }
    h.push_str("</ul></section></body></html>\n");
    let path = dir.join("report.html");
    crate::io::fs::write_atomic(&path, h)?;
    files.push(path);
    Ok(files)
}
