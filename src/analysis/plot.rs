//! Figures (PNG and SVG, by plotters with a built-in font: no system libraries): the seed paper's
//! Figures 2–4, Monte Carlo bands and histograms, and the mismatch cost with its fitted power laws.
//!
//! Log axes are drawn as linear axes over log10 of the data, labelled with the values themselves.

use super::table::{f64s, strings};
use super::trends::Trend;
use crate::dataset::Dataset;
use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use polars::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

#[derive(Clone, Debug, Default)]
pub struct Line {
    pub label: Option<String>,
    pub color: usize,
    pub dashed: bool,
    pub markers: bool,
    /// Markers alone, no line through them.
    pub no_line: bool,
    pub points: Vec<(f64, f64)>,
}

#[derive(Clone, Debug, Default)]
pub struct Band {
    pub color: usize,
    /// (x, low, high), sorted by x.
    pub points: Vec<(f64, f64, f64)>,
}

#[derive(Clone, Debug, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub lines: Vec<Line>,
    pub bands: Vec<Band>,
    /// Histogram bars: (left, right, count).
    pub bars: Vec<(f64, f64, f64)>,
    /// Put the legend at the lower right instead of the upper left.
    pub legend_lower_right: bool,
}

fn register_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

fn tx(v: f64, log: bool) -> Option<f64> {
    if log {
        if v > 0.0 { Some(v.log10()) } else { None }
    } else if v.is_finite() {
        Some(v)
    } else {
        None
    }
}

fn label_value(v: f64, log: bool) -> String {
    let x = if log { 10f64.powf(v) } else { v };
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{x:.0e}")
    } else if a >= 100.0 {
        format!("{x:.0}")
    } else if log {
        let digits = (1 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        let s = format!("{x:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let (lx, ly) = (p.log_x, p.log_y);
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for l in &p.lines {
        for &(x, y) in &l.points {
            if let (Some(x), Some(y)) = (tx(x, lx), tx(y, ly)) {
                xs.push(x);
                ys.push(y);
            }
        }
    }
    for b in &p.bands {
        for &(x, lo, hi) in &b.points {
            if let (Some(x), Some(lo), Some(hi)) = (tx(x, lx), tx(lo, ly), tx(hi, ly)) {
                xs.push(x);
                ys.extend([lo, hi]);
            }
        }
    }
    for &(a, b, c) in &p.bars {
        xs.extend([a, b]);
        ys.extend([0.0, c]);
    }
    if xs.is_empty() {
        return Ok(());
    }
    let span = |v: &[f64]| {
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let pad = if hi > lo { 0.04 * (hi - lo) } else { 0.5 };
        (lo - pad, hi + pad)
    };
    let (x0, x1) = span(&xs);
    let (mut y0, y1) = span(&ys);
    if !p.bars.is_empty() {
        y0 = 0.0;
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", fitted(area, &p.title, 18.0)))
        .margin(10)
        .x_label_area_size(42)
        .y_label_area_size(62)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&|v| label_value(*v, lx))
        .y_label_formatter(&|v| label_value(*v, ly))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for b in &p.bands {
        let c = color(b.color);
        let mut poly: Vec<(f64, f64)> = Vec::new();
        for &(x, lo, _) in &b.points {
            if let (Some(x), Some(lo)) = (tx(x, lx), tx(lo, ly)) {
                poly.push((x, lo));
            }
        }
        for &(x, _, hi) in b.points.iter().rev() {
            if let (Some(x), Some(hi)) = (tx(x, lx), tx(hi, ly)) {
                poly.push((x, hi));
            }
        }
        if poly.len() >= 3 {
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.18).filled())))
                .map_err(e)?;
        }
    }
    if !p.bars.is_empty() {
        chart
            .draw_series(
                p.bars.iter().map(|&(a, b, c)| {
                    Rectangle::new([(a, 0.0), (b, c)], color(0).mix(0.7).filled())
                }),
            )
            .map_err(e)?;
    }
    let mut any_label = false;
    for l in &p.lines {
        let c = color(l.color);
        let pts: Vec<(f64, f64)> = l
            .points
            .iter()
            .filter_map(|&(x, y)| Some((tx(x, lx)?, tx(y, ly)?)))
            .collect();
        let style = ShapeStyle::from(&c).stroke_width(2);
        if l.no_line {
            chart
                .draw_series(pts.iter().map(|&(x, y)| Circle::new((x, y), 3, c.filled())))
                .map_err(e)?;
            continue;
        }
        let drawn = if l.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts.clone(), 8, 5, style))
                .map_err(e)?
        } else {
            chart
                .draw_series(LineSeries::new(pts.clone(), style))
                .map_err(e)?
        };
        if let Some(label) = &l.label {
            any_label = true;
            let dashed = l.dashed;
            // The legend's sample drawn as its curve is: dashes for dashed curves.
            drawn.label(label).legend(move |(x, y)| {
                let (dash, gap) = if dashed { (5, 3) } else { (18, 0) };
                DashedPathElement::new(
                    vec![(x, y), (x + 18, y)],
                    dash,
                    gap,
                    ShapeStyle::from(&c).stroke_width(2),
                )
            });
        }
        if l.markers {
            chart
                .draw_series(pts.iter().map(|&(x, y)| Circle::new((x, y), 3, c.filled())))
                .map_err(e)?;
        }
    }
    if any_label {
        chart
            .configure_series_labels()
            .position(if p.legend_lower_right {
                SeriesLabelPosition::LowerRight
            } else {
                SeriesLabelPosition::UpperLeft
            })
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// The font size, at most `size`, at which `text` fits the width of `area` (a title is one line, and
/// plotters clips it at the edges).
fn fitted<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, size: f64) -> f64 {
    let width = area.dim_in_pixel().0 as f64 - 16.0;
    match area.estimate_text_size(text, &TextStyle::from(("sans-serif", size).into_font())) {
        Ok((w, _)) if w as f64 > width => (size * width / w as f64).max(10.0),
        _ => size,
    }
}

fn render<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    cols: usize,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = if title.is_empty() {
        root
    } else {
        let size = fitted(&root, title, 22.0);
        root.titled(title, ("sans-serif", size))
            .map_err(|e| e.to_string())?
    };
    let rows = panels.len().div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    for (a, p) in areas.iter().zip(panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Writes `stem.png` and `stem.svg`.
pub fn save(stem: &Path, title: &str, panels: &[Panel], cols: usize) -> Result<Vec<PathBuf>> {
    register_fonts();
    let cols = cols.max(1).min(panels.len().max(1));
    let rows = panels.len().div_ceil(cols) as u32;
    let size = (
        560 * cols as u32,
        440 * rows + if title.is_empty() { 0 } else { 30 },
    );
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let fail = |p: &Path, m: String| Error::Data(format!("{}: {m}", p.display()));
    render(
        BitMapBackend::new(&png, size).into_drawing_area(),
        title,
        panels,
        cols,
    )
    .map_err(|m| fail(&png, m))?;
    render(
        SVGBackend::new(&svg, size).into_drawing_area(),
        title,
        panels,
        cols,
    )
    .map_err(|m| fail(&svg, m))?;
    Ok(vec![png, svg])
}

struct SummaryRows {
    maneuver: Vec<Option<String>>,
    size: Vec<Option<f64>>,
    impulses: Vec<Option<f64>>,
    altitude: Vec<Option<f64>>,
    sx: Vec<Option<f64>>,
    sy: Vec<Option<f64>>,
    sz: Vec<Option<f64>>,
    dv: Vec<Option<f64>>,
    mismatch: Vec<Option<f64>>,
    n: Vec<Option<f64>>,
    cell: Vec<Option<f64>>,
    group: Vec<String>,
    /// Each row's group as a title shows it.
    label: Vec<String>,
}

impl SummaryRows {
    /// The title text of group `g`.
    fn label<'a>(&'a self, g: &'a str) -> &'a str {
        self.group
            .iter()
            .position(|x| x == g)
            .map(|i| self.label[i].as_str())
            .unwrap_or(g)
    }
}

fn rows(summary: &DataFrame) -> Result<SummaryRows> {
    let mut disp: Vec<&str> = crate::manifest::Param::dispersions()
        .map(|p| p.name())
        .collect();
    disp.extend(["revolutions", "span_s"]);
    let extra: Vec<Vec<Option<f64>>> = disp
        .iter()
        .map(|c| f64s(summary, c))
        .collect::<Result<_>>()?;
    let truth = strings(summary, "truth")?;
    let altitude = f64s(summary, "altitude_km")?;
    // Cells that share everything but maneuver, size and burns draw into one figure.
    let group = (0..summary.height())
        .map(|i| {
            let mut s = format!(
                "{} altitude{}",
                altitude[i]
                    .map(|a| format!("{a} km"))
                    .unwrap_or("drawn".into()),
                match truth[i].as_deref() {
                    Some("two-body") | None => String::new(),
                    Some(t) => format!(", {t} truth"),
                }
            );
            let mut label = s.clone();
            let mut dispersed = false;
            for (c, v) in disp.iter().zip(&extra) {
                if let Some(x) = v[i].filter(|x| *x != 0.0) {
                    if (*c != "revolutions" || x != 1.0) && *c != "span_s" {
                        s.push_str(&format!(", {c} {x}"));
                        if *c == "revolutions" {
                            label.push_str(&format!(", {x} revolutions"));
                        } else {
                            dispersed = true;
                        }
                    }
                }
            }
            // Titles name the dispersions only as such: eight sigmas do not fit a title's line
            // (the manifest and the file name tell them apart).
            if dispersed {
                label.push_str(", dispersed");
            }
            (s, label)
        })
        .collect::<Vec<_>>();
    let (group, label) = group.into_iter().unzip();
    Ok(SummaryRows {
        maneuver: strings(summary, "maneuver")?,
        size: f64s(summary, "size_km")?,
        impulses: f64s(summary, "impulses")?,
        altitude,
        sx: f64s(summary, "start_x_km")?,
        sy: f64s(summary, "start_y_km")?,
        sz: f64s(summary, "start_z_km")?,
        dv: f64s(summary, "dv_mean_mps")?,
        mismatch: f64s(summary, "dv_mismatch_mean_mps")?,
        n: f64s(summary, "n_ok")?,
        cell: f64s(summary, "cell")?,
        group,
        label,
    })
}

fn slug(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    while out.contains("--") {
        out = out.replace("--", "-");
    }
    out.trim_matches('-').to_string()
}

#[allow(clippy::needless_range_loop)] // parallel columns, indexed together
/// Circles: lines of mean Δv against size, per maneuver and burn count, for each group of cells.
fn circle_lines(
    r: &SummaryRows,
    group: &str,
    size_range: (f64, f64),
    metric: &[Option<f64>],
) -> Vec<Line> {
    let mut by: BTreeMap<(String, u64), Vec<(f64, f64)>> = BTreeMap::new();
    for i in 0..r.size.len() {
        let (Some(m), Some(s), Some(k), Some(v)) =
            (&r.maneuver[i], r.size[i], r.impulses[i], metric[i])
        else {
            continue;
        };
        if r.group[i] != group || s < size_range.0 || s > size_range.1 {
            continue;
        }
        by.entry((m.clone(), k as u64)).or_default().push((s, v));
    }
    let burns: Vec<u64> = {
        let mut b: Vec<u64> = by.keys().map(|k| k.1).collect();
        b.sort();
        b.dedup();
        b
    };
    by.into_iter()
        .map(|((m, k), mut pts)| {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            Line {
                label: Some(format!("{} {k}", if m == "nmc" { "NMC" } else { "circle" })),
                color: burns.iter().position(|b| *b == k).unwrap_or(0),
                dashed: m != "nmc",
                markers: pts.len() < 12,
                no_line: false,
                points: pts,
            }
        })
        .collect()
}

/// Writes every figure the dataset supports into `DIR/plots`; returns the files written.
pub fn plot_dataset(ds: &Dataset, summary: &DataFrame, trends: &[Trend]) -> Result<Vec<PathBuf>> {
    let dir = ds.plots_dir();
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let r = rows(summary)?;
    let mut written = Vec::new();
    let mut groups: Vec<String> = r.group.clone();
    groups.sort();
    groups.dedup();
    for g in &groups {
        let suffix = if groups.len() > 1 {
            format!("-{}", slug(g))
        } else {
            String::new()
        };
        let lines = circle_lines(&r, g, (0.0, f64::INFINITY), &r.dv);
        if !lines.is_empty() {
            let panel = Panel {
                title: format!(
                    "Total Δv, NMC (solid) and forced circle (dashed), {}",
                    r.label(g)
                ),
                x_label: "size (km)".into(),
                y_label: "total Δv (m/s)".into(),
                log_x: true,
                log_y: true,
                legend_lower_right: true,
                lines,
                ..Default::default()
            };
            written.extend(save(
                &dir.join(format!("fig2-dv-vs-size{suffix}")),
                "",
                &[panel],
                1,
            )?);
            let lines = circle_lines(&r, g, (500.0, 1000.0), &r.dv);
            if lines.iter().any(|l| l.points.len() >= 2) {
                let panel = Panel {
                    title: format!(
                        "Δv, 500–1000 km: NMC (solid), forced circle (dashed), {}",
                        r.label(g)
                    ),
                    x_label: "size (km)".into(),
                    y_label: "total Δv (m/s)".into(),
                    lines,
                    ..Default::default()
                };
                written.extend(save(
                    &dir.join(format!("fig3-dv-vs-size-500-1000km{suffix}")),
                    "",
                    &[panel],
                    1,
                )?);
            }
        }
        // Figure 4: intercepts by start distance, V-bar and R-bar panels.
        let mut panels = Vec::new();
        for dir_name in ["V-bar", "R-bar"] {
            let mut by: BTreeMap<(String, u64), Vec<(f64, f64)>> = BTreeMap::new();
            for i in 0..r.dv.len() {
                let (Some(m), Some(x), Some(y), Some(z), Some(k), Some(v)) = (
                    &r.maneuver[i],
                    r.sx[i],
                    r.sy[i],
                    r.sz[i],
                    r.impulses[i],
                    r.dv[i],
                ) else {
                    continue;
                };
                if r.group[i] != *g {
                    continue;
                }
                let d = (x * x + y * y + z * z).sqrt();
                let is_v = y.abs() > 0.999 * d;
                let is_r = x.abs() > 0.999 * d;
                if (dir_name == "V-bar" && !is_v) || (dir_name == "R-bar" && !is_r) {
                    continue;
                }
                by.entry((m.clone(), k as u64)).or_default().push((d, v));
            }
            if by.is_empty() {
                continue;
            }
            let mut burns: Vec<u64> = by.keys().map(|k| k.1).collect();
            burns.sort();
            burns.dedup();
            let lines = by
                .into_iter()
                .map(|((m, k), mut pts)| {
                    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                    Line {
                        label: Some(format!(
                            "{} {k}",
                            if m == "intercept-cw" { "CW" } else { "line" }
                        )),
                        color: burns.iter().position(|b| *b == k).unwrap_or(0),
                        dashed: m != "intercept-cw",
                        markers: true,
                        no_line: false,
                        points: pts,
                    }
                })
                .collect();
            panels.push(Panel {
                title: format!("From {dir_name}: CW transfer (solid), forced line (dashed)"),
                x_label: "start distance (km)".into(),
                y_label: "total Δv (m/s)".into(),
                log_x: true,
                log_y: true,
                legend_lower_right: true,
                lines,
                ..Default::default()
            });
        }
        if !panels.is_empty() {
            written.extend(save(
                &dir.join(format!("fig4-intercepts{suffix}")),
                &format!("Intercept Δv, {}", r.label(g)),
                &panels,
                2,
            )?);
        }
        // Mismatch cost against size: the cells as points, the fitted power laws as lines.
        let alt = r
            .altitude
            .iter()
            .zip(&r.group)
            .find(|(_, gg)| *gg == g)
            .and_then(|(a, _)| *a);
        let mut panels = Vec::new();
        for (maneuver, title) in [("nmc", "NMC"), ("forced-circle", "Forced circle")] {
            let mut lines = Vec::new();
            for l in circle_lines(&r, g, (0.0, f64::INFINITY), &r.mismatch) {
                let label = l.label.clone().unwrap_or_default();
                let (m, k) = label.split_once(' ').unwrap_or(("", ""));
                if (m == "NMC") != (maneuver == "nmc") {
                    continue;
                }
                let points: Vec<(f64, f64)> =
                    l.points.iter().copied().filter(|p| p.1 > 0.0).collect();
                if points.len() < 2 {
                    continue;
                }
                let fit = trends.iter().find(|t| {
                    t.kind == "power-law"
                        && t.metric == "dv_mismatch_mean_mps"
                        && t.maneuver == maneuver
                        && t.impulses.map(|v| (v as u64).to_string()).as_deref() == Some(k)
                        && t.altitude_km == alt
                });
                let label = match fit {
                    Some(t) => format!("{k} burns: ∝ size^{:.3}", t.exponent),
                    None => format!("{k} burns (no power law)"),
                };
                lines.push(Line {
                    label: None,
                    color: l.color,
                    no_line: true,
                    points,
                    ..Default::default()
                });
                if let Some(t) = fit {
                    let pts = (0..=20)
                        .map(|j| {
                            let s = t.size_min_km
                                * (t.size_max_km / t.size_min_km).powf(j as f64 / 20.0);
                            (s, t.coefficient_mps * s.powf(t.exponent))
                        })
                        .collect();
                    lines.push(Line {
                        label: Some(label),
                        color: l.color,
                        points: pts,
                        ..Default::default()
                    });
                } else {
                    lines.push(Line {
                        label: Some(label),
                        color: l.color,
                        no_line: true,
                        points: vec![],
                        ..Default::default()
                    });
                }
            }
            if !lines.is_empty() {
                panels.push(Panel {
                    title: format!("{title}: cells (points) and fitted power laws"),
                    x_label: "size (km)".into(),
                    y_label: "mismatch Δv − Δv(CW ideal) (m/s)".into(),
                    log_x: true,
                    log_y: true,
                    legend_lower_right: true,
                    lines,
                    ..Default::default()
                });
            }
        }
        if !panels.is_empty() {
            written.extend(save(
                &dir.join(format!("mismatch-power-law{suffix}")),
                &format!("Cost of the model mismatch, {}", r.label(g)),
                &panels,
                2,
            )?);
        }
    }
    let n_max = r.n.iter().filter_map(|x| *x).fold(0.0, f64::max);
    if n_max >= 10.0 {
        written.extend(monte_carlo_figures(ds, &r)?);
    }
    Ok(written)
}

/// Bands (p05–p95) and medians of Δv against size from the runs, and Δv histograms per cell.
fn monte_carlo_figures(ds: &Dataset, r: &SummaryRows) -> Result<Vec<PathBuf>> {
    let dir = ds.plots_dir();
    let mut written = Vec::new();
    // Five log bins a decade, so drawn sizes and grid sizes alike give smooth bands.
    let runs = ds
        .scan_runs()?
        .filter(
            col("status")
                .eq(lit("ok"))
                .and(col("size_km").is_not_null()),
        )
        .select([
            col("maneuver"),
            col("impulses"),
            col("size_km"),
            col("dv_total_mps"),
        ])
        .collect()?;
    let (rm, rk, rs, rdv) = (
        strings(&runs, "maneuver")?,
        f64s(&runs, "impulses")?,
        f64s(&runs, "size_km")?,
        f64s(&runs, "dv_total_mps")?,
    );
    type Bins = BTreeMap<(String, u64, i64), (Vec<f64>, Vec<f64>)>;
    let mut bins: Bins = BTreeMap::new();
    for i in 0..rdv.len() {
        let (Some(mm), Some(kk), Some(ss), Some(d)) = (&rm[i], rk[i], rs[i], rdv[i]) else {
            continue;
        };
        let e = bins
            .entry((mm.clone(), kk as u64, (ss.log10() * 5.0).floor() as i64))
            .or_default();
        e.0.push(ss);
        e.1.push(d);
    }
    let q = |v: &mut Vec<f64>, p: f64| {
        v.sort_by(f64::total_cmp);
        let x = p * (v.len() - 1) as f64;
        let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
        v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
    };
    let (mut m, mut k, mut s, mut p05, mut p50, mut p95) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    for ((mm, kk, _), (mut sizes, mut dvs)) in bins {
        m.push(Some(mm));
        k.push(Some(kk as f64));
        s.push(Some(q(&mut sizes, 0.5)));
        p05.push(Some(q(&mut dvs, 0.05)));
        p50.push(Some(q(&mut dvs, 0.5)));
        p95.push(Some(q(&mut dvs, 0.95)));
    }
    let mut panels = Vec::new();
    for maneuver in ["nmc", "forced-circle"] {
        let mut burns: Vec<u64> = (0..m.len())
            .filter(|&i| m[i].as_deref() == Some(maneuver))
            .filter_map(|i| k[i].map(|v| v as u64))
            .collect();
        burns.sort();
        burns.dedup();
        let mut panel = Panel {
            title: format!(
                "{}: median and p05–p95 of total Δv",
                if maneuver == "nmc" {
                    "NMC"
                } else {
                    "Forced circle"
                }
            ),
            x_label: "size (km)".into(),
            y_label: "total Δv (m/s)".into(),
            log_x: true,
            log_y: true,
            ..Default::default()
        };
        for (ci, b) in burns.iter().enumerate() {
            let idx: Vec<usize> = (0..m.len())
                .filter(|&i| m[i].as_deref() == Some(maneuver) && k[i] == Some(*b as f64))
                .collect();
            let band: Vec<(f64, f64, f64)> = idx
                .iter()
                .filter_map(|&i| Some((s[i]?, p05[i]?, p95[i]?)))
                .collect();
            let med: Vec<(f64, f64)> = idx.iter().filter_map(|&i| Some((s[i]?, p50[i]?))).collect();
            panel.bands.push(Band {
                color: ci,
                points: band,
            });
            panel.lines.push(Line {
                label: Some(format!("{b} burns")),
                color: ci,
                dashed: false,
                markers: med.len() < 12,
                no_line: false,
                points: med,
            });
        }
        if !panel.lines.is_empty() {
            panels.push(panel);
        }
    }
    if !panels.is_empty() {
        written.extend(save(
            &dir.join("mc-bands"),
            "Monte Carlo: Δv spread against size",
            &panels,
            2,
        )?);
    }
    // Histograms of up to 12 cells with enough runs, spread over the dataset.
    let cells: Vec<(u32, String)> = (0..r.cell.len())
        .filter(|&i| r.n[i].unwrap_or(0.0) >= 30.0)
        .map(|i| {
            let what = match (r.size[i], r.sx[i]) {
                (Some(s), _) => format!("{} km", super::summary::fmt_num(s)),
                (None, Some(_)) => format!(
                    "from [{}, {}, {}] km",
                    r.sx[i].unwrap_or(0.0),
                    r.sy[i].unwrap_or(0.0),
                    r.sz[i].unwrap_or(0.0)
                ),
                _ => "drawn size".into(),
            };
            let k = r.impulses[i]
                .map(|v| format!(", {v} burns"))
                .unwrap_or_default();
            (
                r.cell[i].unwrap_or(0.0) as u32,
                format!(
                    "cell {}: {} {what}{k}",
                    r.cell[i].unwrap_or(0.0),
                    r.maneuver[i].clone().unwrap_or_default()
                ),
            )
        })
        .collect();
    if !cells.is_empty() {
        let step = cells.len().div_ceil(12);
        let chosen: Vec<&(u32, String)> = cells.iter().step_by(step).take(12).collect();
        let (lo_id, hi_id) = (
            chosen.first().map(|c| c.0).unwrap_or(0),
            chosen.last().map(|c| c.0).unwrap_or(0),
        );
        let runs = ds
            .scan_runs()?
            .filter(col("status").eq(lit("ok")))
            .filter(
                col("cell")
                    .gt_eq(lit(lo_id))
                    .and(col("cell").lt_eq(lit(hi_id))),
            )
            .select([col("cell"), col("dv_total_mps")])
            .collect()?;
        let cell_col = f64s(&runs, "cell")?;
        let dv = f64s(&runs, "dv_total_mps")?;
        let mut panels = Vec::new();
        for (id, title) in chosen {
            let v: Vec<f64> = (0..dv.len())
                .filter(|&i| cell_col[i] == Some(*id as f64))
                .filter_map(|i| dv[i])
                .collect();
            if v.is_empty() {
                continue;
            }
            let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let nb = 30usize;
            let w = if hi > lo {
                (hi - lo) / nb as f64
            } else {
                lo.abs().max(1e-9) * 1e-3
            };
            let mut counts = vec![0.0; nb];
            for x in &v {
                counts[(((x - lo) / w) as usize).min(nb - 1)] += 1.0;
            }
            panels.push(Panel {
                title: title.clone(),
                x_label: "total Δv (m/s)".into(),
                y_label: "runs".into(),
                bars: counts
                    .iter()
                    .enumerate()
                    .map(|(j, c)| (lo + j as f64 * w, lo + (j + 1) as f64 * w, *c))
                    .collect(),
                ..Default::default()
            });
        }
        if !panels.is_empty() {
            written.extend(save(
                &dir.join("dv-histograms"),
                "Δv histograms per cell",
                &panels,
                4,
            )?);
        }
    }
    Ok(written)
}
