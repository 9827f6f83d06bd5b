//! Drawing a figure of panels (PNG and SVG, by plotters with a built-in font: no system libraries).
//!
//! Log axes are drawn as linear axes over log10 of the data, labelled with the values themselves.

use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// What the drawing library said when a figure could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct DrawError(String);

impl DrawError {
    fn of(e: impl std::fmt::Display) -> Self {
        DrawError(e.to_string())
    }
}

/// Text sizes in pixels: tick labels, axis descriptions, legends, and at most panel and figure
/// titles. plotters' built-in font places each glyph at half the size plus the glyph's top, cut to
/// a whole pixel, so at an odd size a glyph that sits low (a decimal point) lands a pixel above the
/// digits ("1·5"): every size is even.
pub const TEXT_PX: [u32; 5] = [14, 14, 12, 18, 22];

/// The largest even size at most `px`, and at least 10.
fn even_px(px: f64) -> u32 {
    (2.0 * (px / 2.0).floor()).max(10.0) as u32
}

/// `text` as the PNG figures draw it at `px` pixels: its coverage, a row a pixel row, 0 to 255
/// (the tests read where glyphs sit on it).
pub fn text_bitmap(text: &str, px: u32) -> Vec<Vec<u8>> {
    register_fonts();
    let (w, h) = (px * (text.chars().count() as u32 + 1), 2 * px);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let style = TextStyle::from(("sans-serif", px).into_font()).color(&BLACK);
        let _ = root.draw_text(text, &style, (2, (px / 2) as i32));
        let _ = root.present();
    }
    buf.chunks(3 * w as usize)
        .map(|row| row.chunks(3).map(|p| 255 - p[0]).collect())
        .collect()
}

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

/// A curve of a panel.
#[derive(Clone, Debug, Default)]
pub struct Line {
    /// Its legend entry, if any.
    pub label: Option<String>,
    /// Its colour's index in the palette.
    pub color: usize,
    /// Dashed rather than solid.
    pub dashed: bool,
    /// A marker at each point as well.
    pub markers: bool,
    /// Markers alone, no line through them.
    pub no_line: bool,
    /// (x, y) in data units.
    pub points: Vec<(f64, f64)>,
}

/// A shaded band between two curves.
#[derive(Clone, Debug, Default)]
pub struct Band {
    /// Its colour's index in the palette.
    pub color: usize,
    /// (x, low, high), sorted by x.
    pub points: Vec<(f64, f64, f64)>,
}

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Legend {
    /// At the upper left.
    #[default]
    UpperLeft,
    /// At the lower right.
    LowerRight,
    /// In the corner where it covers fewest of the curves' points, room made for it above the data
    /// where every corner covers some ([`legend_place`]).
    Clear,
}

/// One chart of a figure.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// The chart's caption.
    pub title: String,
    /// The x axis' description.
    pub x_label: String,
    /// The y axis' description.
    pub y_label: String,
    /// A log x axis.
    pub log_x: bool,
    /// A log y axis.
    pub log_y: bool,
    /// The curves.
    pub lines: Vec<Line>,
    /// The bands, drawn under the curves.
    pub bands: Vec<Band>,
    /// Histogram bars: (left, right, count).
    pub bars: Vec<(f64, f64, f64)>,
    /// Where its legend goes.
    pub legend: Legend,
    /// One unit the same length on both axes (a picture in the Hill frame).
    pub equal_aspect: bool,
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

/// A tick's label: `v` in the axis' coordinates (log10 of the value on a log axis), `span` the
/// axis' extent in those coordinates.
pub fn label_value(v: f64, log: bool, span: f64) -> String {
    let x = if log { 10f64.powf(v) } else { v };
    let a = x.abs();
    // Digits enough to tell ticks a tenth of the axis apart: a narrow axis about a large value
    // (a running mean of 168.2 … 168.4) needs decimals that its size alone would not give.
    let step = span / 10.0;
    // On a log axis a tenth of it is a factor: the step in value about this tick.
    let step_value = if log {
        a * (10f64.powf(step) - 1.0)
    } else {
        step
    };
    let needed = if step_value > 0.0 && step_value.is_finite() {
        (-step_value.log10().floor()).max(0.0) as usize
    } else {
        0
    };
    // A tick at zero, give or take the rounding of its placement.
    if a < 1e-9 || (!log && a < step * 1e-6) {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) && needed == 0 {
        format!("{x:.0e}")
    } else if a >= 100.0 || needed > 3 {
        format!("{x:.needed$}")
    } else if log {
        let digits = ((1 - a.log10().floor() as i32).max(0) as usize).max(needed);
        format!("{x:.digits$}")
    } else {
        let s = format!("{x:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// The data's extent in drawn (log where asked) coordinates, padded; `None` for an empty panel.
fn extent(p: &Panel) -> Option<((f64, f64), (f64, f64))> {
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
        return None;
    }
    let span = |v: &[f64]| {
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let pad = if hi > lo { 0.04 * (hi - lo) } else { 0.5 };
        (lo - pad, hi + pad)
    };
    let x = span(&xs);
    let (mut y0, y1) = span(&ys);
    if !p.bars.is_empty() {
        y0 = 0.0;
    }
    Some((x, (y0, y1)))
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
) -> std::result::Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| DrawError::of(x);
    let (lx, ly) = (p.log_x, p.log_y);
    let Some(((mut x0, mut x1), (mut y0, mut y1))) = extent(p) else {
        return Ok(());
    };
    if p.equal_aspect {
        // The plotting area less the label areas and margins: widen the narrower range about its
        // middle until a unit spans as many pixels on both axes.
        let (w, h) = area.dim_in_pixel();
        let (pw, ph) = ((w as f64 - 82.0).max(1.0), (h as f64 - 92.0).max(1.0));
        let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        (x0, x1) = (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw);
        (y0, y1) = (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph);
    }
    let corner = match p.legend {
        Legend::UpperLeft => Corner::UpperLeft,
        Legend::LowerRight => Corner::LowerRight,
        Legend::Clear => {
            let (c, top) = legend_place(p, area.dim_in_pixel());
            y1 = top;
            c
        }
    };
    let mut chart = ChartBuilder::on(area)
        .caption(
            &p.title,
            ("sans-serif", fitted(area, &p.title, f64::from(TEXT_PX[3]))),
        )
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
        .x_label_formatter(&|v| label_value(*v, lx, x1 - x0))
        .y_label_formatter(&|v| label_value(*v, ly, y1 - y0))
        .label_style(("sans-serif", TEXT_PX[0]))
        .axis_desc_style(("sans-serif", TEXT_PX[1]))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    draw_areas(&mut chart, p)?;
    if draw_lines(&mut chart, p)? {
        chart
            .configure_series_labels()
            .position(match corner {
                Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
                Corner::UpperRight => SeriesLabelPosition::UpperRight,
                Corner::LowerRight => SeriesLabelPosition::LowerRight,
                Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
            })
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", TEXT_PX[2]))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// The panel's bands and histogram bars.
fn draw_areas<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    p: &Panel,
) -> std::result::Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| DrawError::of(x);
    let (lx, ly) = (p.log_x, p.log_y);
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
    Ok(())
}

/// A corner of a panel's plotting area.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Corner {
    /// Top left.
    UpperLeft,
    /// Top right.
    UpperRight,
    /// Bottom right.
    LowerRight,
    /// Bottom left.
    LowerLeft,
}

/// Where a [`Legend::Clear`] panel drawn `size_px` large puts its legend: the corner whose
/// legend-sized box holds fewest of the curves' points, and the top of the y range (drawn
/// coordinates, log10 on a log axis): the data's, or raised, with the legend at the upper left, so
/// that the legend's rows lie above every point where each corner holds some.
pub fn legend_place(p: &Panel, (w, h): (u32, u32)) -> (Corner, f64) {
    let Some(((x0, x1), (y0, y1))) = extent(p) else {
        return (Corner::UpperLeft, 1.0);
    };
    let (pw, ph) = (
        (f64::from(w) - 82.0).max(1.0),
        (f64::from(h) - 92.0).max(1.0),
    );
    let labels: Vec<&String> = p.lines.iter().filter_map(|l| l.label.as_ref()).collect();
    if labels.is_empty() {
        return (Corner::UpperLeft, y1);
    }
    // A row a label at the legend's font, its sample and frame (DejaVu Sans: about 0.55 em a
    // character), and the frame's margin from the axes.
    let chars = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    let legend_w = 56.0 + 0.55 * f64::from(TEXT_PX[2]) * chars as f64;
    let legend_h = (16.0 + labels.len() as f64 * f64::from(TEXT_PX[2] + 9)).min(0.5 * ph);
    let (wx, hy) = (legend_w / pw * (x1 - x0), legend_h / ph * (y1 - y0));
    let points: Vec<(f64, f64)> = p
        .lines
        .iter()
        .flat_map(|l| l.points.iter())
        .filter_map(|&(x, y)| Some((tx(x, p.log_x)?, tx(y, p.log_y)?)))
        .collect();
    let held = |left: bool, upper: bool| {
        let inx = |x: f64| if left { x <= x0 + wx } else { x >= x1 - wx };
        let iny = |y: f64| if upper { y >= y1 - hy } else { y <= y0 + hy };
        points.iter().filter(|(x, y)| inx(*x) && iny(*y)).count()
    };
    let corners = [
        (Corner::UpperLeft, held(true, true)),
        (Corner::UpperRight, held(false, true)),
        (Corner::LowerRight, held(false, false)),
        (Corner::LowerLeft, held(true, false)),
    ];
    let (best, n) = corners
        .into_iter()
        .min_by_key(|c| c.1)
        .expect("four corners");
    if n == 0 {
        return (best, y1);
    }
    // The legend's rows taken off the top of the plotting area, above the data.
    (
        Corner::UpperLeft,
        y1 + (y1 - y0) * legend_h / (ph - legend_h),
    )
}

/// The panel's lines and markers; returns whether any has a legend entry.
fn draw_lines<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    p: &Panel,
) -> std::result::Result<bool, DrawError>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| DrawError::of(x);
    let (lx, ly) = (p.log_x, p.log_y);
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
            let drawn = chart
                .draw_series(pts.iter().map(|&(x, y)| Circle::new((x, y), 3, c.filled())))
                .map_err(e)?;
            if let (Some(label), false) = (&l.label, pts.is_empty()) {
                any_label = true;
                drawn
                    .label(label)
                    .legend(move |(x, y)| Circle::new((x + 9, y), 3, c.filled()));
            }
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
    Ok(any_label)
}

/// The font size, at most `size` and even, at which `text` fits the width of `area` (a title is one
/// line, and plotters clips it at the edges).
fn fitted<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, size: f64) -> u32 {
    let width = area.dim_in_pixel().0 as f64 - 16.0;
    match area.estimate_text_size(text, &TextStyle::from(("sans-serif", size).into_font())) {
        Ok((w, _)) if w as f64 > width => even_px(size * width / w as f64),
        _ => even_px(size),
    }
}

fn render<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    cols: usize,
) -> std::result::Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(DrawError::of)?;
    let root = if title.is_empty() {
        root
    } else {
        let size = fitted(&root, title, f64::from(TEXT_PX[4]));
        root.titled(title, ("sans-serif", size))
            .map_err(DrawError::of)?
    };
    let rows = panels.len().div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    for (a, p) in areas.iter().zip(panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(DrawError::of)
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
    let fail = |p: &Path, e: DrawError| Error::Figure {
        file: p.to_path_buf(),
        message: e.0,
    };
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
    let name = png
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    // A figure without a title of its own says what it shows in its panels' titles.
    let what = if title.is_empty() {
        panels
            .iter()
            .map(|p| p.title.as_str())
            .collect::<Vec<_>>()
            .join("; ")
    } else {
        title.to_string()
    };
    index_line(stem, &format!("- `{name}` (and `.svg`): {what}"))?;
    Ok(vec![png, svg])
}

/// The index of the figures beside `stem`: `index.md`, one line a figure with its title (the name
/// is kept short; the title, and here the line, say all of what it shows).
pub(super) fn index_line(stem: &Path, line: &str) -> Result<()> {
    use std::io::Write;
    let dir = stem.parent().unwrap_or(Path::new("."));
    let path = dir.join("index.md");
    let new = !path.exists();
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    let head = if new {
        "# Figures\n\nWhat each figure in this folder shows (written by `rpod plot` and `rpod replay --plot`).\n\n"
    } else {
        ""
    };
    writeln!(f, "{head}{line}").map_err(|e| Error::io(&path, e))
}
