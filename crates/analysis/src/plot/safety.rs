//! The figures of a watched dataset: the closest approach against size (median and p05 band, the
//! flight's and the abort drifts'), the share of runs an abort drift of which broke a zone against
//! size with its interval, and pictures of single flights in the Hill frame with their abort drifts.

use super::{Band, Legend, Line, Panel, save};
use crate::error::Result;
use crate::table::{f64s, strings};
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::manifest::Manifest;
use rpod_engine::record::RunSpec;
use rpod_engine::schema::{runs, safety, summary, summary_safety};
use rpod_physics::maneuver::watch::Trace;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A series of a watched dataset: circles by (maneuver, burns, truth) against size, intercepts by
/// (maneuver, start distance, truth) against their burn count.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Key {
    circle: bool,
    maneuver: String,
    /// Burns (circles) or the start distance in metres (intercepts).
    what: u64,
    truth: String,
    /// The scenario: the manifest's scenarios are told apart even where the rest is alike.
    scenario: u64,
    /// What else tells it apart: cross-track motion, dispersions.
    note: String,
    /// Whether its runs are dispersed (else each cell is one run, and a share's interval says
    /// nothing).
    dispersed: bool,
}

impl Key {
    fn label(&self, truths: bool) -> String {
        let what = if self.circle {
            format!("{} burns", self.what)
        } else {
            format!("from {} km", self.what as f64 / 1e3)
        };
        let truth = if truths {
            format!(", {}", self.truth)
        } else {
            String::new()
        };
        format!("{}, {what}{}{truth}", self.maneuver, self.note)
    }
}

/// What a series key reads from its frame (runs or summary).
const KEY_COLUMNS: [&str; 13] = [
    runs::MANEUVER.name,
    runs::TRUTH.name,
    runs::IMPULSES.name,
    runs::SIZE_KM.name,
    runs::START_X_KM.name,
    runs::START_Y_KM.name,
    runs::START_Z_KM.name,
    runs::SCENARIO.name,
    runs::INITIAL_POSITION_M.name,
    runs::NAV_POSITION_M.name,
    runs::BURN_MAGNITUDE.name,
    safety::CROSS_TRACK_KM.name,
    safety::CROSS_TRACK_PHASE_DEG.name,
];

/// The rows of a frame (runs or summary) as series: each row's key and x, or `None`.
fn keys(df: &DataFrame) -> Result<Vec<Option<(Key, f64)>>> {
    let m = strings(df, runs::MANEUVER.name)?;
    let t = strings(df, runs::TRUTH.name)?;
    let k = f64s(df, runs::IMPULSES.name)?;
    let s = f64s(df, runs::SIZE_KM.name)?;
    let st = [
        f64s(df, runs::START_X_KM.name)?,
        f64s(df, runs::START_Y_KM.name)?,
        f64s(df, runs::START_Z_KM.name)?,
    ];
    let n = df.height();
    let or_none = |name: &str| -> Result<Vec<Option<f64>>> {
        Ok(crate::table::f64s_if_present(df, name)?.unwrap_or_else(|| vec![None; n]))
    };
    let scenario = or_none(runs::SCENARIO.name)?;
    let sigmas = [
        or_none(runs::INITIAL_POSITION_M.name)?,
        or_none(runs::NAV_POSITION_M.name)?,
        or_none(runs::BURN_MAGNITUDE.name)?,
    ];
    let (ct, phase) = (
        or_none(safety::CROSS_TRACK_KM.name)?,
        or_none(safety::CROSS_TRACK_PHASE_DEG.name)?,
    );
    Ok((0..n)
        .map(|i| {
            let (m, t, k) = (m[i].clone()?, t[i].clone().unwrap_or_default(), k[i]?);
            let start = || {
                let (x, y, z) = (st[0][i]?, st[1][i]?, st[2][i]?);
                Some((x * x + y * y + z * z).sqrt())
            };
            let mut note = String::new();
            if let Some(c) = ct[i].filter(|c| *c > 0.0) {
                note += &format!(
                    ", cross-track {} m at {}°",
                    c * 1e3,
                    phase[i].unwrap_or(0.0)
                );
            }
            let dispersed = sigmas.iter().any(|v| v[i].is_some_and(|x| x > 0.0));
            if dispersed {
                note += ", dispersed";
            }
            let scenario = scenario[i].unwrap_or(0.0) as u64;
            Some(match s[i] {
                Some(size) => (
                    Key {
                        circle: true,
                        maneuver: m,
                        what: k as u64,
                        truth: t,
                        scenario,
                        note,
                        dispersed,
                    },
                    size,
                ),
                None => (
                    Key {
                        circle: false,
                        maneuver: m,
                        what: (start()? * 1e3).round() as u64,
                        truth: t,
                        scenario,
                        note,
                        dispersed,
                    },
                    k,
                ),
            })
        })
        .collect())
}

/// Each series' (x, y) points, by log bin of x.
type Series = BTreeMap<Key, BTreeMap<i64, Vec<(f64, f64)>>>;

/// The ok runs' `column`, by series and log bin of x.
fn series(ds: &Dataset, column: &str) -> Result<Series> {
    let names: Vec<&str> = KEY_COLUMNS.iter().copied().chain([column]).collect();
    let mut out = Series::new();
    crate::table::each_ok_part(ds, &names, |df| add_series(&mut out, df, column))?;
    Ok(out)
}

/// One part's ok runs into `out`.
fn add_series(out: &mut Series, df: &DataFrame, column: &str) -> Result<()> {
    let v = f64s(df, column)?;
    for (key, y) in keys(df)?.into_iter().zip(v) {
        let (Some((key, x)), Some(y)) = (key, y) else {
            continue;
        };
        let bin = (x.log10() * 5.0).round() as i64;
        out.entry(key)
            .or_default()
            .entry(bin)
            .or_default()
            .push((x, y));
    }
    Ok(())
}

/// Each series' colour and dash: one colour for what is flown (maneuver, burns or start, what else
/// tells it apart), solid for the first truth and dashed for the others, so that a truth's twin
/// keeps its colour.
fn styles<'a>(keys: impl Iterator<Item = &'a Key>) -> BTreeMap<Key, (usize, bool)> {
    let keys: Vec<&Key> = keys.collect();
    let first_truth: Option<&String> = keys.iter().map(|k| &k.truth).min();
    let mut colours: BTreeMap<(bool, &str, u64, u64, &str), usize> = BTreeMap::new();
    let mut out = BTreeMap::new();
    for k in &keys {
        let flown = (
            k.circle,
            k.maneuver.as_str(),
            k.what,
            k.scenario,
            k.note.as_str(),
        );
        let next = colours.len();
        let c = *colours.entry(flown).or_insert(next);
        out.insert((*k).clone(), (c, Some(&k.truth) != first_truth));
    }
    out
}

/// Whether the series fly more than one truth (their labels then name it).
fn several_truths<'a>(keys: impl Iterator<Item = &'a Key>) -> bool {
    keys.map(|k| &k.truth)
        .collect::<std::collections::BTreeSet<_>>()
        .len()
        > 1
}

/// A series' curve in its colour and dash, markers at its points.
fn series_line(
    key: &Key,
    truths: bool,
    (color, dashed): (usize, bool),
    points: Vec<(f64, f64)>,
) -> Line {
    Line {
        label: Some(key.label(truths)),
        color,
        dashed,
        markers: true,
        points,
        ..Default::default()
    }
}

fn quantile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let x = p * (v.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
}

/// Panels of `column`'s median (line) and 5th percentile (band's lower edge): circles against size,
/// intercepts against their burns.
fn tail_panels(ds: &Dataset, column: &str, what: &str) -> Result<Vec<Panel>> {
    let series = series(ds, column)?;
    let truths = several_truths(series.keys());
    let mut panels = Vec::new();
    for circle in [true, false] {
        let mut panel = Panel {
            title: format!("{what}: median, shaded to p05"),
            x_label: if circle {
                "size (km)"
            } else {
                "re-targeting burns"
            }
            .into(),
            y_label: format!("{} (m)", safety::RANGE_MIN_M.label),
            log_x: true,
            log_y: true,
            legend: if circle {
                Legend::LowerRight
            } else {
                Legend::UpperLeft
            },
            ..Default::default()
        };
        let style = styles(series.keys().filter(|k| k.circle == circle));
        for (key, bins) in series.iter().filter(|(k, _)| k.circle == circle) {
            let (ci, dashed) = style[key];
            let pts: Vec<(f64, f64, f64)> = bins
                .values()
                .map(|b| {
                    let mut xs: Vec<f64> = b.iter().map(|p| p.0).collect();
                    let mut ys: Vec<f64> = b.iter().map(|p| p.1).collect();
                    (
                        quantile(&mut xs, 0.5),
                        quantile(&mut ys, 0.05),
                        quantile(&mut ys, 0.5),
                    )
                })
                .collect();
            panel.bands.push(Band {
                color: ci,
                points: pts.clone(),
            });
            let points = pts.iter().map(|p| (p.0, p.2)).collect();
            panel
                .lines
                .push(series_line(key, truths, (ci, dashed), points));
        }
        if !panel.lines.is_empty() {
            panels.push(panel);
        }
    }
    Ok(panels)
}

/// The closest approach of the flights and of the abort drifts: medians, and shaded down to the
/// 5th percentile.
pub(super) fn closest_approach(ds: &Dataset) -> Result<Vec<PathBuf>> {
    let mut panels = tail_panels(
        ds,
        safety::RANGE_MIN_M.name,
        "The flight's closest approach",
    )?;
    panels.extend(tail_panels(
        ds,
        safety::ABORT_RANGE_MIN_M.name,
        "The abort drifts' closest approach",
    )?);
    if panels.is_empty() {
        return Ok(vec![]);
    }
    save(
        &ds.plots_dir().join("closest-approach"),
        "Closest approach between burns, and when a burn does not happen",
        &panels,
        2,
    )
}

/// The share of runs an abort drift of which broke a zone, with its Clopper–Pearson 95 % interval
/// shaded: circles against size, intercepts against their burns.
pub(super) fn abort_violations(ds: &Dataset, summary_df: &DataFrame) -> Result<Vec<PathBuf>> {
    let Some(p) =
        crate::table::f64s_if_present(summary_df, summary_safety::P_ABORT_VIOLATION.name)?
    else {
        return Ok(vec![]);
    };
    let lo = f64s(summary_df, summary_safety::P_ABORT_VIOLATION_CI95_LOW.name)?;
    let hi = f64s(summary_df, summary_safety::P_ABORT_VIOLATION_CI95_HIGH.name)?;
    let mut by: BTreeMap<Key, Vec<(f64, f64, f64, f64)>> = BTreeMap::new();
    for (i, key) in keys(summary_df)?.into_iter().enumerate() {
        let (Some((key, x)), Some(p), Some(l), Some(h)) = (key, p[i], lo[i], hi[i]) else {
            continue;
        };
        by.entry(key).or_default().push((x, p, l, h));
    }
    let truths = several_truths(by.keys());
    let mut panels = Vec::new();
    for circle in [true, false] {
        let mut panel = Panel {
            title: "Share of runs with an abort drift that breaks a zone (95 % interval shaded)"
                .into(),
            x_label: if circle {
                "size (km)"
            } else {
                "re-targeting burns"
            }
            .into(),
            y_label: summary_safety::P_ABORT_VIOLATION.label.into(),
            log_x: true,
            legend: Legend::Clear,
            ..Default::default()
        };
        let style = styles(by.keys().filter(|k| k.circle == circle));
        for (key, pts) in by.iter_mut().filter(|(k, _)| k.circle == circle) {
            let (ci, dashed) = style[key];
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            if key.dispersed {
                panel.bands.push(Band {
                    color: ci,
                    points: pts.iter().map(|p| (p.0, p.2, p.3)).collect(),
                });
            }
            let points = pts.iter().map(|p| (p.0, p.1)).collect();
            panel
                .lines
                .push(series_line(key, truths, (ci, dashed), points));
        }
        if !panel.lines.is_empty() {
            panels.push(panel);
        }
    }
    if panels.is_empty() {
        return Ok(vec![]);
    }
    save(
        &ds.plots_dir().join("abort-violations"),
        "When a burn does not happen",
        &panels,
        2,
    )
}

/// A circle of radius `r` (km) about the origin in the (y, x) plane, for the keep-out sphere.
fn circle(r: f64) -> Vec<(f64, f64)> {
    (0..=96)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 96.0;
            (r * a.cos(), r * a.sin())
        })
        .collect()
}

/// One view of a flight: its drifts, the flight over them, its burns and the keep-out sphere, in the
/// plane `view` projects on, each point within `window` km of the target (all where `None`).
fn flight_panel(
    title: &str,
    y_label: &str,
    trace: &Trace,
    keep_out_km: Option<f64>,
    view: fn(&rpod_physics::Vec3) -> (f64, f64),
    window: Option<f64>,
) -> Panel {
    let near = |p: &(f64, f64)| window.is_none_or(|w| p.0.hypot(p.1) <= w);
    let points = |ps: &mut dyn Iterator<Item = &rpod_physics::Vec3>| -> Vec<(f64, f64)> {
        ps.map(view).filter(near).collect()
    };
    // Drifts first, the flight over them.
    let mut lines: Vec<Line> = trace
        .drifts
        .iter()
        .enumerate()
        .map(|(j, d)| Line {
            label: (j == 0).then(|| "abort drifts (a burn skipped)".into()),
            color: 3,
            dashed: true,
            points: points(&mut d.iter()),
            ..Default::default()
        })
        .collect();
    lines.push(Line {
        label: Some("flight".into()),
        color: 0,
        points: points(&mut trace.flight.iter().map(|(_, p)| p)),
        ..Default::default()
    });
    lines.push(Line {
        label: Some("burns".into()),
        color: 0,
        markers: true,
        no_line: true,
        points: points(&mut trace.burns.iter()),
        ..Default::default()
    });
    if let Some(r) = keep_out_km {
        lines.push(Line {
            label: Some("keep-out sphere".into()),
            color: 7,
            points: circle(r),
            ..Default::default()
        });
    }
    Panel {
        title: title.into(),
        x_label: "along-track y (km)".into(),
        y_label: y_label.into(),
        lines,
        equal_aspect: true,
        ..Default::default()
    }
}

/// One flight in the Hill frame, along-track y across and radial x up: whole, near the target, and
/// (where it leaves the orbit's plane) cross-track z against y; its burns marked, each abort drift
/// dashed, the keep-out sphere drawn.
pub fn flight_figure(
    ds: &Dataset,
    run: u64,
    spec: &RunSpec,
    keep_out_km: Option<f64>,
    trace: &Trace,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(ds.plots_dir()).map_err(|e| crate::Error::io(&ds.plots_dir(), e))?;
    let all = || {
        trace
            .flight
            .iter()
            .map(|(_, p)| *p)
            .chain(trace.drifts.iter().flatten().copied())
    };
    let extent = all().map(|p| p.norm()).fold(0.0, f64::max);
    let closest = all().map(|p| p.norm()).fold(f64::INFINITY, f64::min);
    let window = 4.0 * keep_out_km.unwrap_or(0.0).max(closest).max(1e-3 * extent);
    let radial = |p: &rpod_physics::Vec3| (p.y, p.x);
    let mut panels = vec![
        flight_panel(
            "The flight and its abort drifts",
            "radial x (km)",
            trace,
            keep_out_km,
            radial,
            None,
        ),
        flight_panel(
            &format!("Within {} m of the target", (window * 1e3).round()),
            "radial x (km)",
            trace,
            keep_out_km,
            radial,
            Some(window),
        ),
    ];
    let out_of_plane = all().map(|p| p.z.abs()).fold(0.0, f64::max);
    if out_of_plane > 0.1 * extent {
        panels.push(flight_panel(
            "Out of the orbit's plane",
            "cross-track z (km)",
            trace,
            keep_out_km,
            |p| (p.y, p.z),
            None,
        ));
    }
    save(
        &ds.plots_dir().join(format!("flight-run-{run}")),
        &format!(
            "Run {run}: {} with {} burns, in the target's Hill frame",
            spec.maneuver.name(),
            spec.impulses
        ),
        &panels,
        panels.len(),
    )
}

/// The flights of the runs whose abort drifts came closest, one picture each (up to three).
pub(super) fn worst_flights(m: &Manifest, ds: &Dataset) -> Result<Vec<PathBuf>> {
    // The runs that have `column`, closest first: (value, cell, run).
    let closest = |column: &str| -> Result<Vec<(f64, f64, f64)>> {
        let mut rows = Vec::new();
        let names = [column, summary::CELL.name, runs::RUN.name];
        crate::table::each_part(ds, &names, |part| {
            let v = f64s(part, column)?;
            let cells = f64s(part, summary::CELL.name)?;
            for ((v, c), r) in v.iter().zip(&cells).zip(f64s(part, runs::RUN.name)?) {
                if let (Some(v), Some(c), Some(r)) = (v, c, r) {
                    rows.push((*v, *c, r));
                }
            }
            Ok(())
        })?;
        // Closest first, NaN last (as polars sorts).
        rows.sort_by(|a, b| a.0.is_nan().cmp(&b.0.is_nan()).then(a.0.total_cmp(&b.0)));
        Ok(rows)
    };
    let mut rows = closest(safety::ABORT_RANGE_MIN_M.name)?;
    if rows.is_empty() {
        rows = closest(safety::RANGE_MIN_M.name)?;
    }
    let mut seen = Vec::new();
    let mut out = Vec::new();
    for (_, c, r) in &rows {
        if seen.contains(c) || seen.len() == 3 {
            continue;
        }
        seen.push(*c);
        let run = *r as u64;
        let at = m.locate(run);
        let Ok((replay, trace)) =
            rpod_engine::sweep::run::trace(&m.scenarios[at.scenario], &at, run, m.seed)
        else {
            continue;
        };
        let keep_out_km = replay.watch.and_then(|w| w.keep_out_m).map(|m| m * 1e-3);
        out.extend(flight_figure(ds, run, &replay.spec, keep_out_km, &trace)?);
    }
    Ok(out)
}
