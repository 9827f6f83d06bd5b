//! The figures of a navigated dataset: each burn's estimation error against the filter's own 3σ,
//! for a few runs flown again (what people look at first when a filter is in the loop).

use super::{Band, Line, Panel, save};
use crate::error::Result;
use crate::table::f64s;
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::manifest::Manifest;
use rpod_engine::record::RunSpec;
use rpod_engine::schema::{navigation, runs, summary};
use rpod_physics::Vec3;
use rpod_physics::maneuver::navigated::BurnEstimate;
use std::path::PathBuf;

/// One panel: each Hill axis' error at each burn (`of` gives the error and σ vectors, in km or
/// km/s; `scale` turns them into the panel's unit), the filter's ±3σ shaded.
fn error_panel(
    what: &str,
    unit: &str,
    scale: f64,
    estimates: &[BurnEstimate],
    of: fn(&BurnEstimate) -> (Vec3, Vec3),
) -> Panel {
    let mut p = Panel {
        title: format!("{what}: estimate − truth at each burn, the filter's ±3σ shaded"),
        x_label: "burn".into(),
        y_label: format!("{what} error ({unit})"),
        ..Default::default()
    };
    for (a, name) in ["radial x", "along-track y", "cross-track z"]
        .iter()
        .enumerate()
    {
        let pts: Vec<(f64, f64, f64)> = estimates
            .iter()
            .enumerate()
            .map(|(k, e)| {
                let (err, sigma) = of(e);
                ((k + 1) as f64, err[a] * scale, sigma[a] * scale)
            })
            .collect();
        p.bands.push(Band {
            color: a,
            points: pts.iter().map(|q| (q.0, -3.0 * q.2, 3.0 * q.2)).collect(),
        });
        p.lines.push(Line {
            label: Some((*name).into()),
            color: a,
            markers: true,
            points: pts.iter().map(|q| (q.0, q.1)).collect(),
            ..Default::default()
        });
    }
    p
}

/// Run `run`'s estimation error at each burn against the filter's ±3σ, position and velocity.
pub fn estimate_figure(
    ds: &Dataset,
    run: u64,
    spec: &RunSpec,
    sensor: &str,
    estimates: &[BurnEstimate],
) -> Result<Vec<PathBuf>> {
    if estimates.is_empty() {
        return Ok(vec![]);
    }
    std::fs::create_dir_all(ds.plots_dir()).map_err(|e| crate::Error::io(&ds.plots_dir(), e))?;
    let panels = [
        error_panel("Position", "m", 1e3, estimates, |e| {
            (e.error_km, e.sigma_km)
        }),
        error_panel("Velocity", "mm/s", 1e6, estimates, |e| {
            (e.error_kmps, e.sigma_kmps)
        }),
    ];
    save(
        &ds.plots_dir().join(format!("navigation-run-{run}")),
        &format!(
            "Run {run}: {} with {} burns, navigated by {sensor}",
            spec.maneuver.name(),
            spec.impulses
        ),
        &panels,
        2,
    )
}

/// The estimation error of a few navigated runs (the first run of the first, middle and last
/// navigated cell), flown again.
pub(super) fn navigated_runs(m: &Manifest, ds: &Dataset) -> Result<Vec<PathBuf>> {
    // Each navigated cell's first run, cell by cell.
    let mut firsts = std::collections::BTreeMap::<u64, u64>::new();
    let names = [
        navigation::NEES_MEAN.name,
        summary::CELL.name,
        runs::RUN.name,
    ];
    crate::table::each_part(ds, &names, |part| {
        let nees = f64s(part, navigation::NEES_MEAN.name)?;
        let cells = f64s(part, summary::CELL.name)?;
        for ((n, c), r) in nees.iter().zip(&cells).zip(f64s(part, runs::RUN.name)?) {
            if let (Some(_), Some(c), Some(r)) = (n, c, r) {
                let first = firsts.entry(*c as u64).or_insert(r as u64);
                *first = (*first).min(r as u64);
            }
        }
        Ok(())
    })?;
    let first: Vec<u64> = firsts.into_values().collect();
    let n = first.len();
    let mut picks: Vec<usize> = [0, n / 2, n.saturating_sub(1)]
        .into_iter()
        .filter(|i| *i < n)
        .collect();
    picks.dedup();
    let mut out = Vec::new();
    for i in picks {
        let run = first[i];
        let at = m.locate(run);
        let Ok(r) = rpod_engine::sweep::run::replay(&m.scenarios[at.scenario], &at, run, m.seed)
        else {
            continue;
        };
        let sensor = r.navigation.map_or("", |n| n.sensor.name());
        out.extend(estimate_figure(ds, run, &r.spec, sensor, &r.estimates)?);
    }
    Ok(out)
}

/// A navigated group of cells of one scenario whose measurement interval varies:
/// (scenario, maneuver, size, burns, sensor).
type TradeKey = (u64, String, u64, u64, String);

/// A sensor trade: for the navigated cells of a scenario that differ in measurement interval,
/// Δv's p95 and σ against the interval, a line per angle noise (or position noise), for the
/// groups with the most cells (at most three).
pub(super) fn sensor_trade(ds: &Dataset, summary: &DataFrame) -> Result<Vec<PathBuf>> {
    let v = |c: &str| f64s(summary, c);
    let texts = |c: &str| crate::table::strings(summary, c);
    let (scenario, size, burns) = (
        v(summary::SCENARIO.name)?,
        v(runs::SIZE_KM.name)?,
        v(runs::IMPULSES.name)?,
    );
    let (maneuver, sensor) = (texts(runs::MANEUVER.name)?, texts(navigation::SENSOR.name)?);
    let (rate, angle, position) = (
        v(navigation::RATE_S.name)?,
        v(navigation::ANGLE_SIGMA_DEG.name)?,
        v(navigation::POSITION_SIGMA_M.name)?,
    );
    let (p95, sd) = (v(summary::DV_P95_MPS.name)?, v(summary::DV_STD_MPS.name)?);
    // key → noise (bits of the f64, for ordering) → [(rate, p95, σ)].
    let mut groups: std::collections::BTreeMap<
        TradeKey,
        std::collections::BTreeMap<u64, Vec<[f64; 3]>>,
    > = Default::default();
    for i in 0..summary.height() {
        let (Some(s), Some(r), Some(q), Some(d)) = (&sensor[i], rate[i], p95[i], sd[i]) else {
            continue;
        };
        let noise = if s == "position" {
            position[i]
        } else {
            angle[i]
        };
        let key = (
            scenario[i].unwrap_or(0.0) as u64,
            maneuver[i].clone().unwrap_or_default(),
            size[i].unwrap_or(0.0).to_bits(),
            burns[i].unwrap_or(0.0) as u64,
            s.clone(),
        );
        groups
            .entry(key)
            .or_default()
            .entry(noise.unwrap_or(0.0).to_bits())
            .or_default()
            .push([r, q, d]);
    }
    let mut ranked: Vec<_> = groups
        .into_iter()
        .filter(|(_, lines)| lines.values().any(|pts| pts.len() >= 2))
        .collect();
    // A trade of noise against rate where there is one; a rate alone otherwise.
    if ranked.iter().any(|(_, lines)| lines.len() >= 2) {
        ranked.retain(|(_, lines)| lines.len() >= 2);
    }
    ranked.sort_by_key(|(_, lines)| std::cmp::Reverse(lines.values().map(Vec::len).sum::<usize>()));
    let mut panels = Vec::new();
    for ((sc, m, size_bits, k, s), lines) in ranked.into_iter().take(3) {
        let unit = if s == "position" { "m" } else { "°" };
        let size = f64::from_bits(size_bits);
        for (what, col) in [("p95 Δv", 1), ("Δv σ", 2)] {
            panels.push(Panel {
                title: format!("scenario {sc}: {m} {size} km, {k} burns, {s}: {what}"),
                x_label: "measurement interval rate_s (s)".into(),
                y_label: format!("{what} (m/s)"),
                log_x: true,
                log_y: true,
                lines: lines
                    .iter()
                    .enumerate()
                    .map(|(j, (noise, pts))| {
                        let mut pts = pts.clone();
                        pts.sort_by(|a, b| a[0].total_cmp(&b[0]));
                        Line {
                            label: Some(format!("noise {}{unit}", f64::from_bits(*noise))),
                            color: j,
                            markers: true,
                            points: pts.iter().map(|p| (p[0], p[col])).collect(),
                            ..Default::default()
                        }
                    })
                    .collect(),
                ..Default::default()
            });
        }
    }
    if panels.is_empty() {
        return Ok(vec![]);
    }
    std::fs::create_dir_all(ds.plots_dir()).map_err(|e| crate::Error::io(&ds.plots_dir(), e))?;
    save(
        &ds.plots_dir().join("navigation-trade"),
        "Sensor trade: Δv against the measurement interval, a line per sensor noise",
        &panels,
        2,
    )
}
