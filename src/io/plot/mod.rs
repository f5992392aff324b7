//! Plots (SVG and PNG) through plotters, with the DejaVu font embedded so
//! that no system font is needed.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::io::timeseries::Recorder;

/// Data range, in the data's unit, below which an axis spans +-0.5 around
/// it (a constant series).
const FLAT_RANGE: f64 = 1e-12;

/// A tick value below which its label reads 0 (never `-0` or `1e-17`).
const ZERO_TICK: f64 = 1e-12;

/// Slack, in probability, when a value is rounded up to 1, 2 or 5 of its
/// decade (a value already on one stays).
const DECADE_ROUND_OFF: f64 = 1e-12;

mod landing;

pub use landing::{compare_rigid, landing_figures, RockOutline};

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The embedded font is valid; a failure here would only lose labels.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// Draw one figure twice, as `stem.svg` and `stem.png`, with
/// `draw(area, args...)`; evaluates to the two paths.
macro_rules! svg_and_png {
    ($stem:expr, $size:expr, $draw:ident($($arg:expr),* $(,)?)) => {{
        register_font();
        let svg = $stem.with_extension("svg");
        let png = $stem.with_extension("png");
        let named = |p: &Path, e: crate::Error| crate::err!(Plot, "cannot draw {}: {e}", p.display());
        $draw(SVGBackend::new(&svg, $size).into_drawing_area(), $($arg),*)
            .map_err(|e| named(&svg, e))?;
        $draw(BitMapBackend::new(&png, $size).into_drawing_area(), $($arg),*)
            .map_err(|e| named(&png, e))?;
        Ok(vec![svg, png])
    }};
}

/// The grid, axis labels and ticks every chart here uses.
fn mesh<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    x: &str,
    y: &str,
) -> crate::Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_mesh()
        .x_desc(x)
        .y_desc(y)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| crate::err!(Plot, "{e}"))
}

/// One line of a panel.
pub struct Series<'a> {
    /// Legend label.
    pub label: String,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates.
    pub y: &'a [f64],
}

/// One panel: stacked vertically in a figure.
pub struct Panel<'a> {
    /// Y axis label with unit.
    pub y_label: String,
    /// Lines.
    pub series: Vec<Series<'a>>,
}

/// Ten distinct colours (Tableau 10); with more series the widths differ.
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Room right of every chart for its legend, px.
const LEGEND_WIDTH: u32 = 220;

fn bounds<'a>(it: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in it.filter(|v| v.is_finite()) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < FLAT_RANGE {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Series of at most this many points get a marker at each (sweeps and
/// binned probabilities, not time histories).
const MARKED_POINTS: usize = 60;

/// A tick label with the digits it needs: `1800`, `0.25`, never `-0`.
fn tick(v: f64) -> String {
    let v = if v.abs() < ZERO_TICK { 0.0 } else { v };
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    panels: &[Panel],
) -> crate::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| crate::err!(Plot, "{e}"))?;
    let root = root
        .titled(title, ("sans-serif", 22))
        .map_err(|e| crate::err!(Plot, "{e}"))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (area, panel) in areas.into_iter().zip(panels) {
        let (x0, x1) = bounds(panel.series.iter().flat_map(|s| s.x.iter()));
        let (y0, y1) = bounds(panel.series.iter().flat_map(|s| s.y.iter()));
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .margin_right(LEGEND_WIDTH)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| crate::err!(Plot, "{e}"))?;
        mesh(&mut chart, x_label, &panel.y_label)?;
        let count = panel.series.len();
        for (k, s) in panel.series.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            // Earlier series drawn wider, so that identical curves (legs of
            // a symmetric landing) stay visible under the later ones.
            let width = 2 + (count - 1 - k).min(3) as u32;
            let points =
                s.x.iter()
                    .zip(s.y.iter())
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .map(|(x, y)| (*x, *y));
            if s.x.len() <= MARKED_POINTS {
                chart
                    .draw_series(points.map(|p| Circle::new(p, 4, color.filled())))
                    .map_err(|e| crate::err!(Plot, "{e}"))?;
            }
            // A non-finite value breaks the line (several outlines in one
            // series).
            let mut segment = Vec::new();
            for (x, y) in s.x.iter().zip(s.y.iter()) {
                if x.is_finite() && y.is_finite() {
                    segment.push((*x, *y));
                    continue;
                }
                chart
                    .draw_series(LineSeries::new(
                        segment.drain(..),
                        color.stroke_width(width),
                    ))
                    .map_err(|e| crate::err!(Plot, "{e}"))?;
            }
            chart
                .draw_series(LineSeries::new(segment, color.stroke_width(width)))
                .map_err(|e| crate::err!(Plot, "{e}"))?;
            // The legend sits in the margin right of the data, never on it.
            let (w, _) = area.dim_in_pixel();
            let (x, y) = (w as i32 - LEGEND_WIDTH as i32 + 16, 24 + 20 * k as i32);
            area.draw(&PathElement::new(
                vec![(x, y), (x + 24, y)],
                color.stroke_width(width),
            ))
            .map_err(|e| crate::err!(Plot, "{e}"))?;
            area.draw(&Text::new(
                s.label.clone(),
                (x + 32, y - 7),
                ("sans-serif", 13),
            ))
            .map_err(|e| crate::err!(Plot, "{e}"))?;
        }
    }
    root.present().map_err(|e| crate::err!(Plot, "{e}"))?;
    Ok(())
}

/// Write a stacked line figure as `stem.svg` and `stem.png`; returns both
/// paths.
pub fn line_figure(
    stem: &Path,
    title: &str,
    x_label: &str,
    panels: &[Panel],
) -> crate::Result<Vec<PathBuf>> {
    let height = 300 * panels.len() as u32 + 40;
    svg_and_png!(stem, (1100, height), draw(title, x_label, panels))
}

/// Prose axis label with unit of a config key or column: the label table
/// for the keys an engineer disperses most, else the key's last word(s)
/// with its unit suffix read off (`soil.density_kg_m3` ⇒ `Density
/// (kg/m^3)`).
pub fn label(key: &str) -> String {
    const TABLE: [(&str, &str); 14] = [
        ("terrain.slope_deg", "Slope (deg)"),
        ("terrain.downhill_azimuth_deg", "Downhill azimuth (deg)"),
        ("touchdown.vertical_velocity_mps", "Vertical velocity (m/s)"),
        (
            "touchdown.horizontal_velocity_mps",
            "Horizontal velocity (m/s)",
        ),
        ("touchdown.velocity_azimuth_deg", "Velocity azimuth (deg)"),
        ("touchdown.pitch_deg", "Pitch (deg)"),
        ("touchdown.roll_deg", "Roll (deg)"),
        ("touchdown.yaw_deg", "Yaw (deg)"),
        ("touchdown.pitch_rate_dps", "Pitch rate (deg/s)"),
        ("touchdown.roll_rate_dps", "Roll rate (deg/s)"),
        ("soil.friction_coefficient", "Footpad friction coefficient"),
        ("soil.friction_angle_deg", "Soil friction angle (deg)"),
        ("soil.density_kg_m3", "Soil density (kg/m^3)"),
        ("soil.cohesion_pa", "Soil cohesion (Pa)"),
    ];
    if let Some((_, l)) = TABLE.iter().find(|(k, _)| *k == key) {
        return (*l).to_string();
    }
    let last = key.rsplit('.').next().unwrap_or(key);
    let unit = crate::io::parquet::unit_of(last);
    let mut words = last.to_string();
    if let Some(u) = unit {
        let suffix = crate::io::parquet::unit_suffix(last).unwrap_or("");
        words.truncate(words.len() - suffix.len());
        let words = words.replace('_', " ");
        return format!("{} ({u})", capitalise(words.trim()));
    }
    capitalise(&words.replace('_', " "))
}

/// A file-name part of a name: lower-case letters, digits and single
/// underscores (`critical touchdown.horizontal_velocity_mps vs slope` ⇒
/// `critical_touchdown_horizontal_velocity_mps_vs_slope`), at most 80
/// characters.
pub fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    let out = out.trim_matches('_');
    out.chars().take(80).collect()
}

/// A label inside a sentence: its first letter in lower case (units keep
/// their case: `crush load (N)`).
pub fn lower_first(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_lowercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}

/// A colour from white (0) to deep red (1).
fn heat(p: f64) -> RGBColor {
    let p = if p.is_finite() {
        p.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let g = (255.0 * (1.0 - p)) as u8;
    let b = (255.0 * (1.0 - p) * (1.0 - 0.5 * p)) as u8;
    RGBColor(255, g, b)
}

/// A failure-probability heat map of one 2-D envelope, cells
/// `(x_lo, x_hi, y_lo, y_hi, p, n)`, with an optional boundary curve.
pub fn heat_map(
    stem: &Path,
    title: &str,
    labels: (&str, &str),
    cells: &[(f64, f64, f64, f64, f64, u64)],
    curve: &[(f64, f64)],
    monte_carlo: &[(f64, f64, f64, f64)],
    adaptive: &[(f64, f64, f64, f64)],
) -> crate::Result<Vec<PathBuf>> {
    let map = Map {
        title,
        labels,
        cells,
        curve,
        monte_carlo,
        adaptive,
    };
    svg_and_png!(stem, (1000, 650), draw_map(&map))
}

/// A heat map's contents: the cells `(x0, x1, y0, y1, p, n)` and the
/// curves drawn over them.
struct Map<'a> {
    title: &'a str,
    labels: (&'a str, &'a str),
    cells: &'a [(f64, f64, f64, f64, f64, u64)],
    curve: &'a [(f64, f64)],
    monte_carlo: &'a [(f64, f64, f64, f64)],
    adaptive: &'a [(f64, f64, f64, f64)],
}

impl Map<'_> {
    /// The title, naming the curves drawn over the cells.
    fn caption(&self) -> String {
        let mut said = Vec::new();
        if !self.curve.is_empty() {
            said.push("black: sweep");
        }
        if !self.monte_carlo.is_empty() {
            said.push("blue: P = 50 % ± 95 %");
        }
        if !self.adaptive.is_empty() {
            said.push("green: adaptive P = 50 % and band");
        }
        if said.is_empty() {
            self.title.to_string()
        } else {
            format!("{} ({})", self.title, said.join("; "))
        }
    }
}

/// The Monte Carlo (blue) and adaptive (green) boundaries with their bands.
fn draw_bands<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    monte_carlo: &[(f64, f64, f64, f64)],
    adaptive: &[(f64, f64, f64, f64)],
) -> crate::Result<()>
where
    DB::ErrorType: 'static,
{
    let finite = |v: f64| v.is_finite();
    let green = RGBColor(0, 140, 60);
    for (points, colour) in [(monte_carlo, COLORS[0]), (adaptive, green)] {
        for (k, width) in [(1usize, 3u32), (2, 1), (3, 1)] {
            let line: Vec<(f64, f64)> = points
                .iter()
                .map(|p| (p.0, [p.1, p.2, p.3][k - 1]))
                .filter(|p| finite(p.1))
                .collect();
            chart
                .draw_series(LineSeries::new(
                    line.iter().copied(),
                    colour.stroke_width(width),
                ))
                .map_err(|e| crate::err!(Plot, "{e}"))?;
            if k == 1 {
                chart
                    .draw_series(line.iter().map(|p| Circle::new(*p, 3, colour.filled())))
                    .map_err(|e| crate::err!(Plot, "{e}"))?;
            }
        }
    }
    Ok(())
}

fn draw_map<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, map: &Map) -> crate::Result<()>
where
    DB::ErrorType: 'static,
{
    let Map {
        title: _,
        labels,
        cells,
        curve,
        monte_carlo,
        adaptive,
    } = *map;
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| crate::err!(Plot, "{e}");
    root.fill(&WHITE).map_err(e)?;
    // The colour scale runs to the largest cell probability (rounded up
    // to a 1-2-5 step), so that a few per cent of tip-over shows.
    let top = nice_ceiling(
        cells
            .iter()
            .filter(|c| c.5 > 0)
            .map(|c| c.4)
            .fold(0.0, f64::max),
    );
    let (root, bar) = root.split_horizontally(root.dim_in_pixel().0 as i32 - 110);
    colour_bar(&bar, top).map_err(e)?;
    let (x0, x1) = bounds(cells.iter().flat_map(|c| [&c.0, &c.1]));
    // The y range holds the cells and every curve drawn over them, so
    // that a boundary above the envelope's bins shows, not clipped.
    let (y0, y1) = bounds(
        cells
            .iter()
            .flat_map(|c| [&c.2, &c.3])
            .chain(curve.iter().map(|p| &p.1))
            .chain(
                monte_carlo
                    .iter()
                    .chain(adaptive)
                    .flat_map(|p| [&p.1, &p.2, &p.3]),
            ),
    );
    let caption = map.caption();
    // A long title in a smaller font, so that it fits the width.
    let size = if caption.chars().count() > 90 { 13 } else { 17 };
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", size))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    mesh(&mut chart, &label(labels.0), &label(labels.1))?;
    chart
        .draw_series(cells.iter().map(|c| {
            let color = if c.5 == 0 {
                RGBColor(230, 230, 230)
            } else {
                heat(c.4 / top)
            };
            Rectangle::new([(c.0, c.2), (c.1, c.3)], color.filled())
        }))
        .map_err(e)?;
    chart
        .draw_series(cells.iter().filter(|c| c.5 > 0).map(|c| {
            Text::new(
                format!("{} n={}", percent(c.4), c.5),
                (0.5 * (c.0 + c.1), 0.5 * (c.2 + c.3)),
                ("sans-serif", 11).into_font().style(FontStyle::Normal),
            )
        }))
        .map_err(e)?;
    if !curve.is_empty() {
        // Named in the title, not by a legend over the cells.
        chart
            .draw_series(LineSeries::new(
                curve.iter().copied(),
                BLACK.stroke_width(3),
            ))
            .map_err(e)?;
    }
    draw_bands(&mut chart, monte_carlo, adaptive)?;
    root.present().map_err(e)?;
    Ok(())
}

/// `p` as a percentage with the digits it needs.
fn percent(p: f64) -> String {
    if p == 0.0 {
        "0%".into()
    } else if p < 0.01 {
        format!("{:.1}%", 100.0 * p)
    } else {
        format!("{:.0}%", 100.0 * p)
    }
}

/// The least 1-2-5 step at or above `p` (at least 1 %, at most 1).
fn nice_ceiling(p: f64) -> f64 {
    let p = p.clamp(0.01, 1.0);
    let decade = 10f64.powf(p.log10().floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if m * decade >= p - DECADE_ROUND_OFF {
            return (m * decade).min(1.0);
        }
    }
    1.0
}

/// A vertical colour bar from 0 to `top`, labelled in per cent.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    top: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, h) = area.dim_in_pixel();
    let (x0, y0, y1) = (20i32, 60i32, h as i32 - 60);
    let steps = 50;
    for k in 0..steps {
        let f0 = k as f64 / steps as f64;
        let f1 = (k + 1) as f64 / steps as f64;
        let ya = y1 - ((y1 - y0) as f64 * f1) as i32;
        let yb = y1 - ((y1 - y0) as f64 * f0) as i32;
        area.draw(&Rectangle::new(
            [(x0, ya), (x0 + 22, yb)],
            heat(f0).filled(),
        ))?;
    }
    area.draw(&Rectangle::new([(x0, y0), (x0 + 22, y1)], BLACK))?;
    for k in 0..=4 {
        let f = k as f64 / 4.0;
        let y = y1 - ((y1 - y0) as f64 * f) as i32;
        area.draw(&Text::new(
            percent(f * top),
            (x0 + 28, y - 7),
            ("sans-serif", 13),
        ))?;
    }
    area.draw(&Text::new(
        "P(failure)",
        (x0 - 10, y0 - 30),
        ("sans-serif", 13),
    ))?;
    let _ = w;
    Ok(())
}

/// Histograms, one panel each: `(label, bin edges, counts, limit)`.
pub fn histograms(
    stem: &Path,
    title: &str,
    panels: &[(String, Vec<f64>, Vec<u64>, f64)],
) -> crate::Result<Vec<PathBuf>> {
    fn draw_h<DB: DrawingBackend>(
        root: DrawingArea<DB, Shift>,
        title: &str,
        panels: &[(String, Vec<f64>, Vec<u64>, f64)],
    ) -> crate::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| crate::err!(Plot, "{e}");
        root.fill(&WHITE).map_err(e)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(e)?;
        for (area, (label, edges, counts, limit)) in
            root.split_evenly((panels.len(), 1)).into_iter().zip(panels)
        {
            let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
            let (x0, x1) = (edges[0], edges[edges.len() - 1]);
            let mut chart = ChartBuilder::on(&area)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(x0..x1, 0.0..top)
                .map_err(e)?;
            // The limit is named in the axis label, not by a legend over
            // the bars.
            let desc = format!(
                "{} (red line: limit {}, failed below it; beyond the axis in the end bins)",
                self::label(label),
                tick(*limit)
            );
            mesh(&mut chart, &desc, "landings")?;
            chart
                .draw_series(counts.iter().enumerate().map(|(k, c)| {
                    Rectangle::new(
                        [(edges[k], 0.0), (edges[k + 1], *c as f64)],
                        COLORS[0].mix(0.7).filled(),
                    )
                }))
                .map_err(e)?;
            chart
                .draw_series(LineSeries::new(
                    [(*limit, 0.0), (*limit, top)],
                    COLORS[1].stroke_width(3),
                ))
                .map_err(e)?;
        }
        root.present().map_err(e)?;
        Ok(())
    }
    let height = 320 * panels.len() as u32 + 40;
    svg_and_png!(stem, (900, height), draw_h(title, panels))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A figure that cannot be written is a sentence naming its file, not
    /// the backend's debug dump.
    #[test]
    fn a_figure_that_cannot_be_written_names_its_file() {
        let (x, y) = ([0.0, 1.0], [1.0, 2.0]);
        let panels = [Panel {
            y_label: "y".into(),
            series: vec![Series {
                label: "s".into(),
                x: &x,
                y: &y,
            }],
        }];
        let stem = Path::new("/nonexistent-folder-of-envelope/figure");
        let e = line_figure(stem, "t", "x", &panels)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("cannot draw /nonexistent-folder-of-envelope/figure.svg: "),
            "{e}"
        );
        assert!(!e.contains("BackendError("), "{e}");
    }
}
