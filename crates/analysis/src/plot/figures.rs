//! The figures drawn from a group's cells: Δv against size (the seed paper's Figures 2 and 3),
//! intercepts by start distance (its Figure 4), and the mismatch cost with its fitted power laws.

use super::{Cell, Figure, Legend, Line, Panel};
use crate::trends::Trend;
use rpod_engine::schema::summary;
use std::collections::BTreeMap;

/// The points of one (maneuver, burns) series, by maneuver name and burn count.
type Series = BTreeMap<(String, u64), Vec<(f64, f64)>>;

/// The series' lines, each sorted by x, coloured by its burn count's rank; `legend` names a line
/// from its maneuver and burn count, `solid` says which maneuver is drawn solid.
fn series_lines(
    by: Series,
    legend: impl Fn(&str, u64) -> String,
    solid: &str,
    markers: impl Fn(usize) -> bool,
) -> Vec<Line> {
    let mut burns: Vec<u64> = by.keys().map(|k| k.1).collect();
    burns.sort();
    burns.dedup();
    by.into_iter()
        .map(|((m, k), mut pts)| {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            Line {
                label: Some(legend(&m, k)),
                color: burns.iter().position(|b| *b == k).unwrap_or(0),
                dashed: m != solid,
                markers: markers(pts.len()),
                no_line: false,
                points: pts,
            }
        })
        .collect()
}

/// Circles: a line of `metric` against size per maneuver and burn count, sizes within `range`.
fn circle_lines(
    cells: &[&Cell],
    range: (f64, f64),
    metric: impl Fn(&Cell) -> Option<f64>,
) -> Vec<Line> {
    let mut by = Series::new();
    for c in cells {
        let (Some(m), Some(s), Some(k), Some(v)) = (&c.maneuver, c.size_km, c.impulses, metric(c))
        else {
            continue;
        };
        if s < range.0 || s > range.1 {
            continue;
        }
        by.entry((m.clone(), k as u64)).or_default().push((s, v));
    }
    let legend = |m: &str, k| format!("{} {k}", if m == "nmc" { "NMC" } else { "circle" });
    series_lines(by, legend, "nmc", |n| n < 12)
}

/// Figure 2 (total Δv against size, all sizes) and Figure 3 (500 to 1000 km).
pub(super) fn dv_against_size(cells: &[&Cell], label: &str) -> Vec<Figure> {
    let mut drawn = Vec::new();
    let lines = circle_lines(cells, (0.0, f64::INFINITY), |c| c.dv_mean_mps);
    if lines.is_empty() {
        return drawn;
    }
    let panel = Panel {
        title: format!("Total Δv, NMC (solid) and forced circle (dashed), {label}"),
        x_label: "size (km)".into(),
        y_label: "total Δv (m/s)".into(),
        log_x: true,
        log_y: true,
        legend: Legend::LowerRight,
        lines,
        ..Default::default()
    };
    drawn.push(Figure {
        kind: "fig2-dv-vs-size",
        title: String::new(),
        panels: vec![panel],
        cols: 1,
    });
    let lines = circle_lines(cells, (500.0, 1000.0), |c| c.dv_mean_mps);
    if lines.iter().any(|l| l.points.len() >= 2) {
        let panel = Panel {
            title: format!("Δv, 500–1000 km: NMC (solid), forced circle (dashed), {label}"),
            x_label: "size (km)".into(),
            y_label: "total Δv (m/s)".into(),
            lines,
            ..Default::default()
        };
        drawn.push(Figure {
            kind: "fig3-dv-vs-size-500-1000km",
            title: String::new(),
            panels: vec![panel],
            cols: 1,
        });
    }
    drawn
}

/// Figure 4: intercepts' Δv by start distance, a panel for V-bar starts and one for R-bar starts.
pub(super) fn intercepts(cells: &[&Cell], label: &str) -> Option<Figure> {
    let mut panels = Vec::new();
    for dir_name in ["V-bar", "R-bar"] {
        let mut by = Series::new();
        for c in cells {
            let (Some(m), [Some(x), Some(y), Some(z)], Some(k), Some(v)) =
                (&c.maneuver, c.start_km, c.impulses, c.dv_mean_mps)
            else {
                continue;
            };
            let d = (x * x + y * y + z * z).sqrt();
            let along = if dir_name == "V-bar" { y } else { x };
            if along.abs() <= 0.999 * d {
                continue;
            }
            by.entry((m.clone(), k as u64)).or_default().push((d, v));
        }
        // A panel a maneuver: one legend of burn counts each, not both maneuvers' in one.
        for (m, what) in [
            ("intercept-cw", "CW transfer"),
            ("intercept-line", "forced line"),
        ] {
            let mine: Series = by
                .iter()
                .filter(|(k, _)| k.0 == m)
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect();
            if mine.is_empty() {
                continue;
            }
            panels.push(Panel {
                title: format!("From {dir_name}: {what}"),
                x_label: "start distance (km)".into(),
                y_label: "total Δv (m/s)".into(),
                log_x: true,
                log_y: true,
                legend: Legend::LowerRight,
                lines: series_lines(
                    mine,
                    |_: &str, k| format!("{k} burn{}", if k == 1 { "" } else { "s" }),
                    "intercept-cw",
                    |_| true,
                ),
                ..Default::default()
            });
        }
    }
    (!panels.is_empty()).then(|| Figure {
        kind: "fig4-intercepts",
        title: format!("Intercept Δv, {label}"),
        panels,
        cols: 2,
    })
}

/// The mismatch cost against size: the cells as points, the fitted power laws as lines, a panel
/// for the NMC and one for the forced circle.
pub(super) fn mismatch_power_laws(
    cells: &[&Cell],
    label: &str,
    trends: &[Trend],
) -> Option<Figure> {
    let alt = cells.first().and_then(|c| c.altitude_km);
    let mut panels = Vec::new();
    for (maneuver, title) in [("nmc", "NMC"), ("forced-circle", "Forced circle")] {
        let mut lines = Vec::new();
        for l in circle_lines(cells, (0.0, f64::INFINITY), |c| c.dv_mismatch_mean_mps) {
            let legend = l.label.clone().unwrap_or_default();
            let (m, k) = legend.split_once(' ').unwrap_or(("", ""));
            if (m == "NMC") != (maneuver == "nmc") {
                continue;
            }
            // A log axis shows magnitudes: a cell at or below zero (the truth cheaper than CW's own
            // dynamics) is drawn as its magnitude, with a marker of its own, and is not fitted.
            let (points, below): (Vec<_>, Vec<_>) =
                l.points.iter().copied().partition(|p| p.1 > 0.0);
            if !below.is_empty() {
                lines.push(Line {
                    label: Some(format!("{k} burns: cells where negative (magnitude)")),
                    color: l.color,
                    no_line: true,
                    markers: true,
                    points: below.iter().map(|&(s, v)| (s, -v)).collect(),
                    ..Default::default()
                });
            }
            if points.len() < 2 {
                continue;
            }
            let fit = trends.iter().find(|t| {
                t.kind == "power-law"
                    && t.metric == summary::DV_MISMATCH_MEAN_MPS.name
                    && t.maneuver == maneuver
                    && t.impulses.map(|v| (v as u64).to_string()).as_deref() == Some(k)
                    && t.altitude_km == alt
            });
            // The legend names the points through their fit's entry, or their own without one.
            lines.push(Line {
                label: fit
                    .is_none()
                    .then(|| format!("{k} burns: cells (points), no power law")),
                color: l.color,
                no_line: true,
                markers: true,
                points,
                ..Default::default()
            });
            if let Some(fit) = fit {
                lines.push(fit_line(fit, k, l.color));
            }
        }
        if !lines.is_empty() {
            panels.push(mismatch_panel(
                format!("{title}: cells (points) and fitted power laws"),
                lines,
            ));
        }
    }
    (!panels.is_empty()).then(|| Figure {
        kind: "mismatch-power-law",
        title: format!("Cost of the model mismatch, {label}"),
        panels,
        cols: 2,
    })
}

/// A log-log panel of the mismatch cost against size.
fn mismatch_panel(title: String, lines: Vec<Line>) -> Panel {
    Panel {
        title,
        x_label: "size (km)".into(),
        y_label: "mismatch Δv − Δv(CW ideal) (m/s)".into(),
        log_x: true,
        log_y: true,
        legend: Legend::LowerRight,
        lines,
        ..Default::default()
    }
}

/// The fitted power law of `k` burns as a line over its sizes.
fn fit_line(t: &Trend, k: &str, color: usize) -> Line {
    Line {
        label: Some(format!(
            "{k} burns: cells (points), fit ∝ size^{:.3}",
            t.exponent
        )),
        color,
        points: (0..=20)
            .map(|j| {
                let s = t.size_min_km * (t.size_max_km / t.size_min_km).powf(j as f64 / 20.0);
                (s, t.coefficient_mps * s.powf(t.exponent))
            })
            .collect(),
        ..Default::default()
    }
}

/// The mismatch cost against size by truth: for each target orbit flown under several truths, the NMC
/// and the forced circle at one burn count (16 where flown), a line a truth.
pub(super) fn mismatch_by_truth(cells: &[Cell]) -> Vec<(&[String], Figure)> {
    let mut worlds: Vec<&str> = cells.iter().map(|c| c.world.as_str()).collect();
    worlds.sort();
    worlds.dedup();
    let mut drawn = Vec::new();
    for w in &worlds {
        let mine: Vec<&Cell> = cells
            .iter()
            .filter(|c| c.world == *w && c.size_km.is_some())
            .collect();
        let mut truths: Vec<&str> = mine.iter().filter_map(|c| c.truth.as_deref()).collect();
        truths.sort();
        truths.dedup();
        if truths.len() < 2 {
            continue;
        }
        let mut burns: Vec<u64> = mine
            .iter()
            .filter_map(|c| c.impulses.map(|k| k as u64))
            .collect();
        burns.sort();
        burns.dedup();
        let Some(k) = burns.iter().find(|k| **k == 16).or(burns.first()).copied() else {
            continue;
        };
        let mut panels = Vec::new();
        for (maneuver, name) in [("nmc", "NMC"), ("forced-circle", "Forced circle")] {
            let lines: Vec<Line> = truths
                .iter()
                .enumerate()
                .flat_map(|(ci, t)| {
                    let mut pts: Vec<(f64, f64)> = mine
                        .iter()
                        .filter(|c| {
                            c.maneuver.as_deref() == Some(maneuver)
                                && c.truth.as_deref() == Some(*t)
                                && c.impulses.map(|v| v as u64) == Some(k)
                        })
                        .filter_map(|c| Some((c.size_km?, c.dv_mismatch_mean_mps?)))
                        .collect();
                    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                    // A world cheaper than CW's own dynamics at some size: its magnitude, marked so.
                    super::guidance::signed_lines(t, ci, t.ends_with("+drag"), pts)
                })
                .collect();
            if !lines.is_empty() {
                panels.push(mismatch_panel(
                    format!("{name}, {k} burns: mismatch by truth"),
                    lines,
                ));
            }
        }
        if panels.is_empty() {
            continue;
        }
        let label = mine.first().map(|c| c.label.as_str()).unwrap_or(w);
        // The label names a truth other than two-body; the figure is of all of them.
        let label = label
            .split(", ")
            .filter(|p| !p.ends_with(" truth"))
            .collect::<Vec<_>>()
            .join(", ");
        drawn.push((
            mine[0].world_facets.as_slice(),
            Figure {
                kind: "mismatch-by-truth",
                title: format!("The model mismatch by truth, {label}"),
                panels,
                cols: 2,
            },
        ));
    }
    drawn
}
