//! The moved cells drawn with baseline and candidate together: each cell's mean Δv with its 95 %
//! interval and its spread, the baseline's above the candidate's (an SVG of its own, inline).

use crate::error::Result;
use crate::table::f64s;
use polars::prelude::DataFrame;
use std::fmt::Write;

const PANEL: f64 = 430.0;
const LEFT: f64 = 90.0;
const GAP: f64 = 30.0;
const ROW: f64 = 30.0;
const TOP: f64 = 64.0;

/// A panel: a value and its half-interval a cell, baseline and candidate.
struct Panel {
    title: &'static str,
    rows: Vec<((f64, f64), (f64, f64))>,
}

fn values(
    df: &DataFrame,
    value: &str,
    half: Option<&str>,
    cells: &[usize],
) -> Result<Vec<(f64, f64)>> {
    let v = f64s(df, value)?;
    let h = match half {
        Some(h) => f64s(df, h)?,
        None => vec![None; v.len()],
    };
    Ok(cells
        .iter()
        .map(|&i| {
            (
                v.get(i).copied().flatten().unwrap_or(f64::NAN),
                h.get(i).copied().flatten().unwrap_or(0.0),
            )
        })
        .collect())
}

/// The figure for `cells` (at most forty, the first).
pub fn figure(base: &DataFrame, cand: &DataFrame, cells: &[usize]) -> Result<String> {
    let cells: Vec<usize> = cells.iter().copied().take(40).collect();
    if cells.is_empty() {
        return Ok(String::new());
    }
    let mut panels = Vec::new();
    for (title, value, half) in [
        (
            "mean Δv (m/s), 95 % interval",
            "dv_mean_mps",
            Some("dv_mean_ci95_mps"),
        ),
        ("Δv spread, standard deviation (m/s)", "dv_std_mps", None),
    ] {
        let (b, c) = (
            values(base, value, half, &cells)?,
            values(cand, value, half, &cells)?,
        );
        panels.push(Panel {
            title,
            rows: b.into_iter().zip(c).collect(),
        });
    }
    let width = LEFT + 2.0 * PANEL + GAP;
    let h = TOP + ROW * cells.len() as f64 + 40.0;
    let mut s = format!(
        "<figure data-figure=\"moved-cells\"><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" \
         height=\"{h}\" viewBox=\"0 0 {width} {h}\" font-family=\"DejaVu Sans, sans-serif\" font-size=\"12\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{LEFT}\" y=\"18\" font-size=\"14\">The moved cells, baseline against candidate</text>\n\
         <circle cx=\"{LEFT}\" cy=\"32\" r=\"4\" fill=\"#6b7785\"/><text x=\"{}\" y=\"36\">baseline</text>\n\
         <circle cx=\"{}\" cy=\"32\" r=\"4\" fill=\"#c0392b\"/><text x=\"{}\" y=\"36\">candidate</text>\n",
        LEFT + 8.0,
        LEFT + 90.0,
        LEFT + 98.0
    );
    for (k, cell) in cells.iter().enumerate() {
        let y = TOP + ROW * k as f64 + ROW / 2.0 + 4.0;
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{y}\" text-anchor=\"end\">cell {cell}</text>",
            LEFT - 10.0
        );
    }
    for (p, panel) in panels.iter().enumerate() {
        let x0 = LEFT + p as f64 * (PANEL + GAP);
        draw_panel(&mut s, panel, x0, cells.len());
    }
    s.push_str("</svg><figcaption>moved-cells: baseline (grey) and candidate (red)</figcaption></figure>\n");
    Ok(s)
}

fn draw_panel(s: &mut String, panel: &Panel, x0: f64, n: usize) {
    let ends = panel
        .rows
        .iter()
        .flat_map(|(b, c)| [b.0 - b.1, b.0 + b.1, c.0 - c.1, c.0 + c.1]);
    let (lo, hi) = ends
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return;
    }
    let log = lo > 0.0 && hi / lo > 30.0;
    let (a, b) = if log {
        (lo.log10(), hi.log10())
    } else {
        (lo, hi)
    };
    let pad = ((b - a) * 0.06).max(1e-12);
    let (a, b) = (a - pad, b + pad);
    let x = |v: f64| {
        let v = if log { v.max(10f64.powf(a)).log10() } else { v };
        x0 + (v - a) / (b - a) * PANEL
    };
    let _ = writeln!(
        s,
        "<text x=\"{x0}\" y=\"{}\">{}{}</text>",
        TOP - 8.0,
        panel.title,
        if log { ", log scale" } else { "" }
    );
    for (k, (bv, cv)) in panel.rows.iter().enumerate() {
        let y = TOP + ROW * k as f64 + ROW / 2.0;
        for (dy, (m, ci), colour) in [(-5.0, *bv, "#6b7785"), (5.0, *cv, "#c0392b")] {
            if !m.is_finite() {
                continue;
            }
            let _ = writeln!(
                s,
                "<line x1=\"{x1:.1}\" x2=\"{x2:.1}\" y1=\"{yy:.1}\" y2=\"{yy:.1}\" stroke=\"{colour}\" stroke-width=\"2\"/>\
                 <circle cx=\"{xm:.1}\" cy=\"{yy:.1}\" r=\"4\" fill=\"{colour}\"/>",
                x1 = x(m - ci),
                x2 = x(m + ci),
                yy = y + dy,
                xm = x(m)
            );
        }
    }
    let axis = TOP + ROW * n as f64 + 6.0;
    let _ = writeln!(
        s,
        "<line x1=\"{x0}\" x2=\"{}\" y1=\"{axis}\" y2=\"{axis}\" stroke=\"#333\"/>",
        x0 + PANEL
    );
    for t in 0..=4 {
        let v = a + (b - a) * t as f64 / 4.0;
        let shown = if log { 10f64.powf(v) } else { v };
        let px = x0 + PANEL * t as f64 / 4.0;
        let _ = writeln!(
            s,
            "<line x1=\"{px}\" x2=\"{px}\" y1=\"{axis}\" y2=\"{}\" stroke=\"#333\"/><text x=\"{px}\" y=\"{}\" \
             text-anchor=\"middle\">{}</text>",
            axis + 5.0,
            axis + 19.0,
            crate::summary::fmt_num(shown)
        );
    }
}
