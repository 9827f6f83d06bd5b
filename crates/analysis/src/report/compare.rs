//! The moved cells drawn with baseline and candidate together: for each metric that moved, each of
//! its cells' values (with the 95 % interval where the summary holds one), the baseline's above the
//! candidate's (an SVG of its own, inline).

use crate::error::Result;
use crate::regress::Finding;
use crate::table::f64s;
use polars::prelude::DataFrame;
use std::fmt::Write;

const PANEL: f64 = 620.0;
const LEFT: f64 = 90.0;
const ROW: f64 = 30.0;
const TOP: f64 = 64.0;

/// A panel: a value and its half-interval a cell, baseline and candidate.
struct Panel {
    title: String,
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

/// What a moved metric is drawn as: the summary column, its half-interval, the axis's words.
fn drawn_as(metric: &str) -> Option<(&'static str, Option<&'static str>, &'static str)> {
    Some(match metric {
        "dv_mean_mps" => (
            "dv_mean_mps",
            Some("dv_mean_ci95_mps"),
            "mean Δv (m/s), 95 % interval",
        ),
        "dv_spread_mps" => ("dv_std_mps", None, "Δv spread, standard deviation (m/s)"),
        "dv_p95_mps" => ("dv_p95_mps", None, "95th percentile of Δv (m/s)"),
        "miss_mean_m" => ("miss_mean_m", None, "mean miss (m)"),
        "failure_rate" => ("n_failed", None, "failed runs"),
        "p_over_budget" => ("p_over_budget", None, "share of runs over budget"),
        _ => return None,
    })
}

/// A figure for each metric that moved in some cell, its moved cells (the first forty) with
/// baseline and candidate together.
pub fn figures(base: &DataFrame, cand: &DataFrame, findings: &[Finding]) -> Result<String> {
    let mut out = String::new();
    let mut metrics: Vec<&str> = Vec::new();
    for f in findings.iter().filter(|f| f.cell.is_some()) {
        if !metrics.contains(&f.metric) {
            metrics.push(f.metric);
        }
    }
    for metric in metrics {
        let Some((value, half, words)) = drawn_as(metric) else {
            continue;
        };
        let all: Vec<usize> = findings
            .iter()
            .filter(|f| f.metric == metric)
            .filter_map(|f| f.cell)
            .collect();
        let cells: Vec<usize> = all.iter().copied().take(40).collect();
        let (b, c) = (
            values(base, value, half, &cells)?,
            values(cand, value, half, &cells)?,
        );
        let panel = Panel {
            title: words.to_string(),
            rows: b.into_iter().zip(c).collect(),
        };
        let more = all.len() - cells.len();
        out.push_str(&figure(&panel, &cells, metric, more));
    }
    Ok(out)
}

fn figure(panel: &Panel, cells: &[usize], metric: &str, more: usize) -> String {
    let width = LEFT + PANEL + 40.0;
    let h = TOP + ROW * cells.len() as f64 + 40.0;
    let mut s = format!(
        "<figure data-figure=\"moved-{metric}\"><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" \
         height=\"{h}\" viewBox=\"0 0 {width} {h}\" font-family=\"DejaVu Sans, sans-serif\" font-size=\"12\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{LEFT}\" y=\"18\" font-size=\"14\">{metric} moved: baseline against candidate</text>\n\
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
    draw_panel(&mut s, panel, LEFT, cells.len());
    let _ = writeln!(
        s,
        "</svg><figcaption>moved-{metric}: the cells whose {metric} moved, baseline (grey) and candidate \
         (red){}</figcaption></figure>",
        if more > 0 {
            format!("; {more} more not drawn")
        } else {
            String::new()
        }
    );
    s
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

/// The dataset's Δv-against-size curves with the baseline drawn under the candidate: each family
/// of cells (maneuver, burns, truth, guidance, altitude) that has a moved cell and two sizes or more,
/// its moved cells ringed (the first six families).
pub fn curves(base: &DataFrame, cand: &DataFrame, findings: &[Finding]) -> Result<String> {
    let size = f64s(cand, "size_km")?;
    let (bm, cm) = (f64s(base, "dv_mean_mps")?, f64s(cand, "dv_mean_mps")?);
    let key_of = |i: usize| -> Result<String> {
        let mut k = Vec::new();
        for (c, unit) in [
            ("maneuver", ""),
            ("impulses", " burns"),
            ("truth", ""),
            ("guidance", " guidance"),
            ("altitude_km", " km"),
        ] {
            if let Ok(col) = cand.column(c) {
                k.push(format!("{}{unit}", col.get(i)?.str_value()));
            }
        }
        Ok(k.join(", "))
    };
    let moved: Vec<usize> = findings.iter().filter_map(|f| f.cell).collect();
    let mut families: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, _) in size.iter().enumerate().filter(|(_, x)| x.is_some()) {
        let k = key_of(i)?;
        match families.iter_mut().find(|(f, _)| *f == k) {
            Some((_, v)) => v.push(i),
            None => families.push((k, vec![i])),
        }
    }
    let mut out = String::new();
    let chosen = families
        .into_iter()
        .filter(|(_, cells)| cells.len() >= 2 && cells.iter().any(|c| moved.contains(c)))
        .take(6);
    for (n, (key, cells)) in chosen.enumerate() {
        let pts = |m: &[Option<f64>]| -> Vec<(f64, f64)> {
            cells
                .iter()
                .filter_map(|&i| Some((size[i]?, m.get(i).copied().flatten()?)))
                .filter(|(x, y)| *x > 0.0 && *y > 0.0)
                .collect()
        };
        let (b, c) = (pts(&bm), pts(&cm));
        if b.len() < 2 || c.len() < 2 {
            continue;
        }
        let ringed: Vec<(f64, f64)> = cells
            .iter()
            .filter(|i| moved.contains(i))
            .filter_map(|&i| Some((size[i]?, cm.get(i).copied().flatten()?)))
            .collect();
        out.push_str(&curve_svg(n + 1, &key, &b, &c, &ringed));
    }
    Ok(out)
}

fn curve_svg(
    n: usize,
    key: &str,
    b: &[(f64, f64)],
    c: &[(f64, f64)],
    ringed: &[(f64, f64)],
) -> String {
    let (w, h, l, r, t, bot) = (460.0, 300.0, 70.0, 16.0, 40.0, 42.0);
    let all = b.iter().chain(c);
    let (x0, x1, y0, y1) = all.fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, bb, cc, d), &(x, y)| (a.min(x), bb.max(x), cc.min(y), d.max(y)),
    );
    let (lx0, lx1) = (x0.log10(), (x1.log10()).max(x0.log10() + 1e-9));
    let (ly0, ly1) = (y0.log10() - 0.05, y1.log10() + 0.05);
    let px = |x: f64| l + (x.log10() - lx0) / (lx1 - lx0) * (w - l - r);
    let py = |y: f64| h - bot - (y.log10() - ly0) / (ly1 - ly0) * (h - t - bot);
    let path = |p: &[(f64, f64)]| {
        p.iter()
            .map(|&(x, y)| format!("{:.1},{:.1}", px(x), py(y)))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let name = format!("moved-curve-{n}");
    let mut s = format!(
        "<figure data-figure=\"{name}\"><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
         viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans, sans-serif\" font-size=\"11\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{l}\" y=\"16\" font-size=\"12\">{}</text>\n\
         <polyline points=\"{}\" fill=\"none\" stroke=\"#6b7785\" stroke-width=\"2\" stroke-dasharray=\"6 4\"/>\n\
         <polyline points=\"{}\" fill=\"none\" stroke=\"#c0392b\" stroke-width=\"1.5\"/>\n",
        super::html::esc(key),
        path(b),
        path(c)
    );
    for &(x, y) in ringed {
        let _ = writeln!(
            s,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"6\" fill=\"none\" stroke=\"#c0392b\" stroke-width=\"1.5\"/>",
            px(x),
            py(y)
        );
    }
    let (ax, ay) = (h - bot, l);
    let _ = writeln!(
        s,
        "<line x1=\"{l}\" x2=\"{}\" y1=\"{ax}\" y2=\"{ax}\" stroke=\"#333\"/><line x1=\"{ay}\" x2=\"{ay}\" y1=\"{t}\" y2=\"{ax}\" stroke=\"#333\"/>",
        w - r
    );
    for (v, anchor_x) in [(x0, px(x0)), (x1, px(x1))] {
        let _ = writeln!(
            s,
            "<text x=\"{anchor_x:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            ax + 15.0,
            crate::summary::fmt_num(v)
        );
    }
    for v in [y0, y1] {
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            l - 6.0,
            py(v) + 4.0,
            crate::summary::fmt_num(v)
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">size (km), log</text>\
         <text x=\"14\" y=\"{}\" transform=\"rotate(-90 14 {})\" text-anchor=\"middle\">mean Δv (m/s), log</text>",
        (l + w - r) / 2.0,
        h - 8.0,
        (t + h - bot) / 2.0,
        (t + h - bot) / 2.0
    );
    let _ = writeln!(
        s,
        "</svg><figcaption>{name}: mean Δv against size, baseline (grey, dashed) and candidate (red), \
         moved cells ringed</figcaption></figure>"
    );
    s
}
