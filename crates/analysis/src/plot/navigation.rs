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
    let df = ds
        .scan_runs()?
        .filter(col(navigation::NEES_MEAN.name).is_not_null())
        .group_by([col(summary::CELL.name)])
        .agg([col(runs::RUN.name).min()])
        .sort([summary::CELL.name], Default::default())
        .collect()?;
    let first = f64s(&df, runs::RUN.name)?;
    let n = first.len();
    let mut picks: Vec<usize> = [0, n / 2, n.saturating_sub(1)]
        .into_iter()
        .filter(|i| *i < n)
        .collect();
    picks.dedup();
    let mut out = Vec::new();
    for i in picks {
        let Some(run) = first[i].map(|r| r as u64) else {
            continue;
        };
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
