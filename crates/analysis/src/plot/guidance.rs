//! The figures of a dataset flown with several guidance models: per truth, the exact cost of each
//! circle's path and what each guidance model adds to it (`guidance-cost`); and the CW-guided cost
//! split into the path's own cost, CW's linearization, J2's part and drag's part (`cw-cost-split`).

use super::{Cell, Figure, Legend, Line, Panel};

/// The circle panels: (maneuver, its name in titles).
const CIRCLES: [(&str, &str); 2] = [("nmc", "NMC"), ("forced-circle", "Forced circle")];

/// The mean Δv of the cell of `maneuver`, `burns`, `size`, `truth` and `guidance` among `cells`.
fn dv(
    cells: &[&Cell],
    maneuver: &str,
    burns: u64,
    size: f64,
    truth: &str,
    guidance: &str,
) -> Option<f64> {
    cells
        .iter()
        .find(|c| {
            c.maneuver.as_deref() == Some(maneuver)
                && c.impulses.map(|k| k as u64) == Some(burns)
                && c.size_km == Some(size)
                && c.truth.as_deref() == Some(truth)
                && c.guidance.as_deref().unwrap_or("cw") == guidance
        })
        .and_then(|c| c.dv_mean_mps)
}

/// Lines of `values` against size, split by sign: the positive part as a line, the magnitude of the
/// negative part as markers labelled so (a log axis shows magnitudes only).
pub(super) fn signed_lines(
    label: &str,
    color: usize,
    dashed: bool,
    points: Vec<(f64, f64)>,
) -> Vec<Line> {
    let (pos, neg): (Vec<_>, Vec<_>) = points.into_iter().partition(|p| p.1 > 0.0);
    let mut out = Vec::new();
    if !pos.is_empty() {
        out.push(Line {
            label: Some(label.to_string()),
            color,
            dashed,
            markers: pos.len() < 12,
            points: pos,
            ..Default::default()
        });
    }
    if !neg.is_empty() {
        out.push(Line {
            label: Some(format!("{label}, where negative (magnitude)")),
            color,
            markers: true,
            no_line: true,
            points: neg.into_iter().map(|(s, v)| (s, -v)).collect(),
            ..Default::default()
        });
    }
    out
}

fn panel(title: String, y_label: &str, lines: Vec<Line>) -> Panel {
    Panel {
        title,
        x_label: "size (km)".into(),
        y_label: y_label.into(),
        log_x: true,
        log_y: true,
        legend: Legend::LowerRight,
        lines,
        ..Default::default()
    }
}

/// The distinct values of `f` among `cells`, sorted.
fn distinct<T: Ord + Clone>(cells: &[&Cell], f: impl Fn(&Cell) -> Option<T>) -> Vec<T> {
    let mut v: Vec<T> = cells.iter().filter_map(|c| f(c)).collect();
    v.sort();
    v.dedup();
    v
}

/// The sizes flown by `maneuver` with `burns`, sorted.
fn sizes(cells: &[&Cell], maneuver: &str, burns: u64) -> Vec<f64> {
    let mut s: Vec<f64> = cells
        .iter()
        .filter(|c| {
            c.maneuver.as_deref() == Some(maneuver) && c.impulses.map(|k| k as u64) == Some(burns)
        })
        .filter_map(|c| c.size_km)
        .collect();
    s.sort_by(f64::total_cmp);
    s.dedup();
    s
}

/// Both figures, for every set of cells that differ only in truth and guidance and were flown with
/// exact guidance.
pub(super) fn guidance_figures(cells: &[Cell]) -> Vec<(&[String], Figure)> {
    let mut bases: Vec<&str> = cells.iter().map(|c| c.base.as_str()).collect();
    bases.sort();
    bases.dedup();
    let mut drawn = Vec::new();
    for b in &bases {
        let mine: Vec<&Cell> = cells
            .iter()
            .filter(|c| c.base == *b && c.size_km.is_some())
            .collect();
        if !mine.iter().any(|c| c.guidance.as_deref() == Some("exact")) {
            continue;
        }
        let label = mine.first().map(|c| c.base_label.as_str()).unwrap_or(b);
        let facets = mine[0].base_facets.as_slice();
        drawn.extend(
            guidance_cost(&mine, label)
                .into_iter()
                .chain(cw_cost_split(&mine, label))
                .map(|f| (facets, f)),
        );
    }
    drawn
}

/// Per truth, per circle and burn count: the exact cost of the path, and each other model's cost
/// above it.
fn guidance_cost(cells: &[&Cell], label: &str) -> Option<Figure> {
    let truths = distinct(cells, |c| c.truth.clone());
    let models: Vec<String> = distinct(cells, |c| c.guidance.clone())
        .into_iter()
        .filter(|g| g != "exact")
        .collect();
    let burns = distinct(cells, |c| c.impulses.map(|k| k as u64));
    let mut panels = Vec::new();
    for t in &truths {
        for (m, name) in CIRCLES {
            for &k in &burns {
                let ss = sizes(cells, m, k);
                let exact: Vec<(f64, f64)> = ss
                    .iter()
                    .filter_map(|&s| Some((s, dv(cells, m, k, s, t, "exact")?)))
                    .collect();
                if exact.is_empty() {
                    continue;
                }
                let mut lines = signed_lines("exact: the path's cost", 0, false, exact.clone());
                for (i, g) in models.iter().enumerate() {
                    let added: Vec<(f64, f64)> = exact
                        .iter()
                        .filter_map(|&(s, e)| Some((s, dv(cells, m, k, s, t, g)? - e)))
                        .collect();
                    let dashed = g != "cw";
                    lines.extend(signed_lines(&format!("{g}: added"), i + 1, dashed, added));
                }
                panels.push(panel(
                    format!("{name}, {k} burns, {t} truth"),
                    "Δv (m/s): exact, and each model above it",
                    lines,
                ));
            }
        }
    }
    (!panels.is_empty()).then(|| Figure {
        kind: "guidance-cost",
        title: format!("What each guidance model adds to the path's cost, {label}"),
        panels,
        cols: 4,
    })
}

/// Per circle and burn count: CW-guided cost split into the path's own cost (exact, two-body), the
/// linearization (CW less exact, two-body), J2's part (CW under J2 less CW under two-body) and drag's
/// (CW under J2+drag less CW under J2).
fn cw_cost_split(cells: &[&Cell], label: &str) -> Option<Figure> {
    let burns = distinct(cells, |c| c.impulses.map(|k| k as u64));
    let mut panels = Vec::new();
    for (m, name) in CIRCLES {
        for &k in &burns {
            let ss = sizes(cells, m, k);
            let part = |f: &dyn Fn(f64) -> Option<f64>| -> Vec<(f64, f64)> {
                ss.iter().filter_map(|&s| Some((s, f(s)?))).collect()
            };
            let d = |s, t, g| dv(cells, m, k, s, t, g);
            let parts = [
                (
                    "path (exact, two-body)",
                    part(&|s| d(s, "two-body", "exact")),
                ),
                (
                    "CW's linearization",
                    part(&|s| Some(d(s, "two-body", "cw")? - d(s, "two-body", "exact")?)),
                ),
                (
                    "J2",
                    part(&|s| Some(d(s, "j2", "cw")? - d(s, "two-body", "cw")?)),
                ),
                (
                    "drag",
                    part(&|s| Some(d(s, "j2+drag", "cw")? - d(s, "j2", "cw")?)),
                ),
            ];
            if parts[0].1.is_empty() {
                continue;
            }
            let lines = parts
                .into_iter()
                .enumerate()
                .flat_map(|(i, (l, pts))| signed_lines(l, i, i > 0, pts))
                .collect();
            panels.push(panel(
                format!("{name}, {k} burns: CW-guided cost"),
                "Δv (m/s)",
                lines,
            ));
        }
    }
    (!panels.is_empty()).then(|| Figure {
        kind: "cw-cost-split",
        title: format!("The CW-guided cost taken apart, {label}"),
        panels,
        cols: 2,
    })
}
