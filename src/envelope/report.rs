//! `report.html`: the page an engineer opens after an overnight run. One
//! self-contained file, with inline CSS and inline SVG figures and no script
//! or network, readable from disk. It shows:
//!
//! * what was run;
//! * P(safe) with its one-sided 95 % bound and the box of inputs it refers
//!   to;
//! * the outcomes and the margin of each failure mode, and the numerical
//!   failures by stage with what to do about them;
//! * the failure probability against each dispersed input, with Wilson 95 %
//!   bands;
//! * the boundary and heat-map figures;
//! * the drivers of each mode, as a tornado of logistic coefficients;
//! * the worst landings of each mode, with their replay commands;
//! * links to the tables.
//!
//! The numbers are those of `summary.json` ([`super::summary`]). P(safe)
//! carries `id="p-safe"` and its exact value in `data-value`, for checks.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::summary::Summary;
use super::BinRow;
use crate::campaign::dispersion::Dispersion;
use crate::stats::interval::wilson;

/// Least scale, log-odds per standard deviation, of the sensitivity bars:
/// inputs with no effect at all draw empty bars, not a division by zero.
const MIN_BAR_SCALE: f64 = 1e-12;

/// What the report says of the run besides the summary.
pub struct RunInfo<'a> {
    /// The dispersed keys and their distributions.
    pub dispersions: &'a [Dispersion],
    /// The manifest (seed, sampler, wall time, identity digest).
    pub manifest: &'a serde_json::Value,
}

pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// One table row: code-formatted key cell, then right-aligned number cells.
fn row(h: &mut String, key: &str, numbers: &[String]) {
    let _ = write!(h, "<tr><td><code>{}</code></td>", esc(key));
    for n in numbers {
        let _ = write!(h, "<td class=\"num\">{n}</td>");
    }
    h.push_str("</tr>");
}

fn pct(p: f64) -> String {
    if p > 0.0 && p < 0.001 {
        format!("{:.4} %", 100.0 * p)
    } else {
        format!("{:.2} %", 100.0 * p)
    }
}

/// A figure file's SVG, inline (the XML declaration dropped).
pub(crate) fn inline_svg(path: &Path) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let start = text.find("<svg")?;
    Some(text[start..].to_string())
}

/// P(any failure) in 10 equal bins of each dispersed input of the run in
/// `dir` (the default 1-D envelopes, computed here whatever the config's
/// `[[envelope]]` tables), in key order.
pub fn input_profiles(dir: &Path) -> crate::Result<Vec<BinRow>> {
    let runs = dir.join("runs.parquet");
    let info = super::runs::inspect(&runs)?;
    let config = info
        .metadata
        .get("envelope.config")
        .ok_or_else(|| crate::err!(Stored, "{} holds no envelope config", runs.display()))?;
    let dispersed = crate::config::plan::StudyPlan::stored(config, "runs")?.dispersed_keys();
    let defs = super::definitions(None, &dispersed, &info.numeric_names)?;
    Ok(super::tables(&runs, &defs, &[], |_| {})?
        .into_iter()
        .skip(1)
        .collect())
}

/// P(failure) against each dispersed input with the Wilson 95 % band, as
/// figures `p_failure_<key>.svg/png`; returns the files.
pub fn probability_figures(dir: &Path, profiles: &[BinRow]) -> crate::Result<Vec<PathBuf>> {
    let mut keys: Vec<&str> = profiles.iter().map(|r| r.x.as_str()).collect();
    keys.dedup();
    let mut files = Vec::new();
    for key in &keys {
        let rows: Vec<&BinRow> = profiles.iter().filter(|r| r.x == *key).collect();
        if rows.is_empty() {
            continue;
        }
        let x: Vec<f64> = rows.iter().map(|r| 0.5 * (r.x_lo + r.x_hi)).collect();
        let p: Vec<f64> = rows.iter().map(|r| 100.0 * r.p_failure()).collect();
        let band: Vec<(f64, f64)> = rows.iter().map(|r| wilson(r.failures, r.n, 0.05)).collect();
        let lo: Vec<f64> = band.iter().map(|b| 100.0 * b.0).collect();
        let hi: Vec<f64> = band.iter().map(|b| 100.0 * b.1).collect();
        let panel = crate::io::plot::Panel {
            y_label: "P(failure) (%)".into(),
            series: vec![
                crate::io::plot::Series {
                    label: "P(failure)".into(),
                    x: &x,
                    y: &p,
                },
                crate::io::plot::Series {
                    label: "Wilson 95 % low".into(),
                    x: &x,
                    y: &lo,
                },
                crate::io::plot::Series {
                    label: "Wilson 95 % high".into(),
                    x: &x,
                    y: &hi,
                },
            ],
        };
        files.extend(crate::io::plot::line_figure(
            &dir.join(format!("p_failure_{}", crate::io::plot::slug(key))),
            &format!(
                "P(any failure) against {}",
                crate::io::plot::lower_first(&crate::io::plot::label(key))
            ),
            &crate::io::plot::label(key),
            &[panel],
        )?);
    }
    Ok(files)
}

/// What a figure of the run shows, in words, from its file name.
pub fn caption(file: &Path, sweeps: &[super::boundary::Sweep]) -> String {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let named = |prefix: &str| stem.strip_prefix(prefix).map(str::to_owned);
    if let Some(s) =
        named("boundary_").and_then(|n| sweeps.iter().find(|s| crate::io::plot::slug(&s.name) == n))
    {
        return super::boundary::caption(s);
    }
    if named("envelope_").is_some() {
        return "Cells: the failure probability of the landings in each cell, every other input \
                dispersed (n per cell). Black curve, where drawn: the direct sweep, which holds \
                the other inputs at their configured values (see its figure). Blue: where the \
                cells' monotone fit crosses P = 50 %, with the band of its Wilson 95 % bounds."
            .into();
    }
    if named("p_failure_").is_some() {
        return "P(any failure) in 10 equal bins of this input, every other input dispersed; the \
                other two lines bound its Wilson 95 % interval."
            .into();
    }
    if stem == "margins" {
        return "Each failure mode's margin over the campaign: below 0 the mode failed.".into();
    }
    stem
}

/// Write `dir/report.html`; `figures` are the SVG files to show with their
/// captions.
pub fn write(
    dir: &Path,
    summary: &Summary,
    run: &RunInfo,
    figures: &[(PathBuf, String)],
) -> crate::Result<PathBuf> {
    let mut h = String::new();
    section_head(&mut h, summary, run);
    section_p_safe(&mut h, summary, run);
    section_outcomes(&mut h, summary);
    section_drivers(&mut h, summary);
    section_figures(&mut h, figures);
    section_worst(&mut h, summary);
    section_requirements(&mut h, summary);
    section_tables(&mut h, dir);
    h.push_str("</ul></section></body></html>\n");
    let path = dir.join("report.html");
    crate::io::fs::write_atomic(&path, h)?;
    Ok(path)
}

/// The page's the run line: what was run, the config digest and the landings' time.
fn section_head(h: &mut String, summary: &Summary, run: &RunInfo) {
    let m = run.manifest;
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>{name}: landing envelope</title><style>{CSS}</style></head><body>\
         <h1>{name}: landing envelope</h1>\
         <p class=\"run\">{n} landings, seed {seed}, sampler {sampler}, envelope {version}, \
         config digest <code>{config}</code> (as <code>envelope check</code> prints it), \
         {wall:.1} s of landings</p>",
        name = esc(&summary.name),
        n = summary.landings,
        seed = m["seed"],
        sampler = esc(m["sampler"].as_str().unwrap_or("")),
        version = summary.version,
        config = &crate::io::folder::hash_text(m["config"].as_str().unwrap_or(""))[..16],
        wall = m["wall_time_s"].as_f64().unwrap_or(0.0),
    );
}

/// The page's P(safe), its bound, and the box it refers to.
fn section_p_safe(h: &mut String, summary: &Summary, run: &RunInfo) {
    let _ = write!(
        h,
        "<section><h2>P(safe)</h2><p class=\"big\"><span id=\"p-safe\" data-value=\"{:e}\">{}</span> \
         ({} of {} landings safe), at least <span id=\"p-safe-lower\" data-value=\"{:e}\">{}</span> \
         at 95 % confidence (one-sided Clopper-Pearson)</p>\
         <p>over {} (each landing samples every dispersed key):</p>\
         <table><tr><th>dispersed key</th><th>distribution</th></tr>",
        summary.p_safe,
        pct(summary.p_safe),
        summary.safe,
        summary.landings,
        summary.p_safe_lower_95,
        pct(summary.p_safe_lower_95),
        esc(&summary.p_safe_box)
    );
    dispersion_rows(h, run.dispersions);
    h.push_str("</table></section>");
}

/// The page's outcomes, modes, margins and the numerical failures by stage.
fn section_outcomes(h: &mut String, summary: &Summary) {
    h.push_str("<section><h2>Outcomes and margins</h2><table class=\"share\"><tr><th>outcome</th><th>landings</th><th>share</th><th></th></tr>");
    for (k, v) in &summary.outcomes {
        let colour = if k == "stable" { "#2ca02c" } else { "#d62728" };
        share_row(h, k, *v, summary.landings, colour);
    }
    h.push_str("</table><p>Failure modes flagged (a landing can fail several ways; the outcome is the first in time):</p><table class=\"share\">");
    for (mode, n) in &summary.modes {
        share_row(h, mode, *n, summary.landings, "#d62728");
    }
    h.push_str("</table><table><tr><th>margin</th><th>least</th><th>failed</th><th>within 0.05 of the boundary</th></tr>");
    for mg in &summary.margins {
        let numbers = [
            format!("{:+.3}", mg.least),
            mg.failed.to_string(),
            mg.near_boundary.to_string(),
        ];
        row(h, &mg.column, &numbers);
    }
    h.push_str("</table>");
    if !summary.numerical_failures.is_empty() {
        h.push_str("<p>Numerical failures (no margins, counted as failed), by the stage that failed:</p><table><tr><th>stage</th><th>landings</th><th>what to do</th><th>replay the first</th></tr>");
        for (stage, f) in &summary.numerical_failures {
            let _ = write!(
                h,
                "<tr><td>{}</td><td class=\"num\">{}</td><td>{}</td><td><code>{}</code></td></tr>",
                esc(stage),
                f.landings,
                esc(f.advice),
                esc(f.replay.first().map_or("", String::as_str))
            );
        }
        h.push_str("</table>");
    }
    if !summary.sweep_numerical_failures.is_empty() {
        h.push_str("<p>Boundary points whose landings failed numerically (no verdict on their criterion: each curve brackets between decided landings only):</p><table><tr><th>boundary</th><th>x</th><th>series</th><th>numerical failures</th><th>crossing next to one</th></tr>");
        for f in &summary.sweep_numerical_failures {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{} = {}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td></tr>",
                esc(&f.boundary),
                esc(&f.x),
                f.x_value,
                if f.series_value.is_nan() { String::new() } else { f.series_value.to_string() },
                f.numerical_failures,
                if f.near_numerical_failure { "yes" } else { "no" }
            );
        }
        h.push_str("</table>");
    }
}

/// The page's the drivers of each mode as a tornado.
fn section_drivers(h: &mut String, summary: &Summary) {
    let _ = write!(
        h,
        "</section><section><h2>Drivers</h2><p>Logistic regression of each failure on the standardised inputs: change of log-odds per standard deviation (right: more failures), over the landings at risk of the mode: one that another mode ended first (a tip-over, a body contact, a numerical failure) is left out. Each coefficient is the posterior mode under a Gaussian prior of standard deviation {} (weakly informative: it bounds the coefficients of a mode the inputs separate, and hundreds of failures outweigh it). A mode with fewer than {} failures or safe landings is not ranked (sensitivity.parquet keeps every coefficient).</p>",
        super::sensitivity::PRIOR_SD,
        super::summary::MIN_DRIVER_EVENTS
    );
    for (mode, list) in &summary.drivers {
        let scale = list
            .iter()
            .map(|d| d.log_odds_per_std.abs())
            .fold(MIN_BAR_SCALE, f64::max);
        let caveat = summary
            .driver_basis
            .get(mode)
            .map(|b| b.caveat())
            .unwrap_or_default();
        let _ = write!(h, "<h3>{}</h3>", esc(mode));
        if !caveat.is_empty() {
            let _ = write!(h, "<p class=\"note\">{}.</p>", esc(&caveat));
        }
        h.push_str("<table class=\"tornado\">");
        for d in list {
            let w = 45.0 * d.log_odds_per_std.abs() / scale;
            let (side, style) = if d.log_odds_per_std >= 0.0 {
                ("pos", format!("margin-left:50%;width:{w:.1}%"))
            } else {
                ("neg", format!("margin-left:{:.1}%;width:{w:.1}%", 50.0 - w))
            };
            let _ = write!(
                h,
                "<tr><td><code>{}</code></td><td class=\"bar\"><div class=\"{side}\" style=\"{style}\"></div></td><td class=\"num\">{:+.2}</td></tr>",
                esc(&d.input),
                d.log_odds_per_std
            );
        }
        h.push_str("</table>");
    }
}

/// The page's the figures, inline, with their captions.
fn section_figures(h: &mut String, figures: &[(PathBuf, String)]) {
    h.push_str("</section><section><h2>Figures</h2>");
    for (f, caption) in figures {
        if let Some(svg) = inline_svg(f) {
            let name = f
                .file_name()
                .map(|n| n.to_string_lossy())
                .unwrap_or_default();
            let _ = write!(
                h,
                "<figure>{svg}<figcaption>{} <span class=\"file\">({})</span></figcaption></figure>",
                esc(caption),
                esc(&name)
            );
        }
    }
}

/// The page's the worst landings of each mode with their replay commands.
fn section_worst(h: &mut String, summary: &Summary) {
    h.push_str("</section><section><h2>Worst landings</h2><table><tr><th>mode</th><th>sample</th><th>margin</th><th>outcome</th><th>replay</th></tr>");
    for (mode, list) in &summary.worst {
        for w in list {
            let _ = write!(
                h,
                "<tr><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{:+.3}</td><td>{}</td><td><code>{}</code></td></tr>",
                esc(mode),
                w.sample_id,
                w.margin,
                esc(&w.outcome),
                esc(&w.replay)
            );
        }
    }
    h.push_str("</table></section>");
}

/// The page's the `[requirements]` verdicts.
fn section_requirements(h: &mut String, summary: &Summary) {
    if !summary.requirements.is_empty() {
        h.push_str("<section><h2>Requirements</h2><p>A mode's requirement is met only with its numerical failures (no verdict on the mode) counted as failing it.</p><table><tr><th>requirement</th><th>required</th><th>achieved</th><th>numerical failures</th><th>verdict</th></tr>");
        for r in &summary.requirements {
            let verdict = if r.met { "met" } else { "<b>NOT MET</b>" };
            let numbers = [
                format!("{:.6}", r.required),
                format!("{:.6}", r.achieved),
                r.numerical_failures.to_string(),
                verdict.to_string(),
            ];
            row(h, &r.key, &numbers);
        }
        h.push_str("</table></section>");
    }
}

/// The page's links to the tables in `dir`.
fn section_tables(h: &mut String, dir: &Path) {
    h.push_str("<section><h2>Tables</h2><ul>");
    for t in [
        "runs.parquet",
        "envelope.parquet",
        "boundary.parquet",
        "sensitivity.parquet",
        "worst.parquet",
        "summary.json",
        "manifest.json",
    ] {
        if dir.join(t).exists() {
            let _ = write!(h, "<li><a href=\"{t}\">{t}</a></li>");
        }
    }
}

pub(crate) const CSS: &str = "body{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}\
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em}\
table{border-collapse:collapse;margin:.5em 0 1em}td,th{padding:.2em .6em;border-bottom:1px solid #eee;text-align:left}\
td.num{text-align:right;font-variant-numeric:tabular-nums}.big{font-size:1.3em}.run{color:#555}\
table.tornado{width:100%;table-layout:fixed}table.tornado td:first-child{width:42%}table.tornado td.num{width:8%}td.bar{width:50%;background:linear-gradient(90deg,transparent 49.8%,#999 49.8%,#999 50.2%,transparent 50.2%)}\
td.bar div{height:.9em}div.pos{background:#d62728}div.neg{background:#1f77b4}\
table.share{min-width:60%}td.sharebar{width:45%}td.sharebar div{height:.9em}\
figure{margin:1em 0}figure svg{max-width:100%;height:auto}figcaption{color:#555;font-size:.9em}p.note{color:#8a5a00;font-size:.9em}";

/// One table row per dispersed key: the key and its distribution.
pub(crate) fn dispersion_rows(h: &mut String, dispersions: &[Dispersion]) {
    for d in dispersions {
        let _ = write!(
            h,
            "<tr><td><code>{}</code></td><td>{}{}</td></tr>",
            esc(&d.key),
            esc(&d.distribution.to_string()),
            if d.relative {
                " × configured value"
            } else {
                ""
            }
        );
    }
}

/// One row of a share table: name, count, percentage and a bar.
fn share_row(h: &mut String, name: &str, count: u64, landings: u64, colour: &str) {
    let share = count as f64 / landings.max(1) as f64;
    let _ = write!(
        h,
        "<tr><td>{}</td><td class=\"num\">{count}</td><td class=\"num\">{}</td>\
         <td class=\"sharebar\"><div style=\"width:{:.1}%;background:{colour}\"></div></td></tr>",
        esc(name),
        pct(share),
        100.0 * share
    );
}
