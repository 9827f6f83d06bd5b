//! The figures of a Monte Carlo dataset, read from its runs: Δv bands (p05–p95) and medians against
//! size, Δv histograms of a few cells, and the running mean of a few cells with its interval against
//! the sample count.

use super::{Band, Cell, Legend, Line, Panel, save};
use crate::error::Result;
use crate::table::{f64s, strings};
use rpod_engine::dataset::Dataset;
use rpod_engine::schema::{runs, summary};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The runs of one (maneuver, burns) series in one size bin: their sizes and Δv.
type Bins = BTreeMap<(String, u64, i64), (Vec<f64>, Vec<f64>)>;

/// One size bin's statistics.
struct BinStats {
    maneuver: String,
    burns: u64,
    size_km: f64,
    p05_mps: f64,
    p50_mps: f64,
    p95_mps: f64,
}

fn quantile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let x = p * (v.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
}

/// The ok circle runs in five log bins of size a decade, so that drawn sizes and grid sizes alike
/// give smooth bands.
fn size_bins(ds: &Dataset) -> Result<Vec<BinStats>> {
    let names = [
        runs::MANEUVER.name,
        runs::IMPULSES.name,
        runs::SIZE_KM.name,
        runs::DV_TOTAL_MPS.name,
    ];
    let (mut rm, mut rk, mut rs, mut rdv) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    crate::table::each_ok_part(ds, &names, |part| {
        rm.extend(strings(part, runs::MANEUVER.name)?);
        rk.extend(f64s(part, runs::IMPULSES.name)?);
        rs.extend(f64s(part, runs::SIZE_KM.name)?);
        rdv.extend(f64s(part, runs::DV_TOTAL_MPS.name)?);
        Ok(())
    })?;
    let mut bins = Bins::new();
    for i in 0..rdv.len() {
        let (Some(m), Some(k), Some(s), Some(d)) = (&rm[i], rk[i], rs[i], rdv[i]) else {
            continue;
        };
        let e = bins
            .entry((m.clone(), k as u64, (s.log10() * 5.0).floor() as i64))
            .or_default();
        e.0.push(s);
        e.1.push(d);
    }
    Ok(bins
        .into_iter()
        .map(|((maneuver, burns, _), (mut sizes, mut dvs))| BinStats {
            maneuver,
            burns,
            size_km: quantile(&mut sizes, 0.5),
            p05_mps: quantile(&mut dvs, 0.05),
            p50_mps: quantile(&mut dvs, 0.5),
            p95_mps: quantile(&mut dvs, 0.95),
        })
        .collect())
}

/// Bands (p05–p95) and medians of Δv against size, a panel for the NMC and one for the forced circle.
pub(super) fn bands(ds: &Dataset) -> Result<Vec<PathBuf>> {
    let bins = size_bins(ds)?;
    let mut panels = Vec::new();
    for maneuver in ["nmc", "forced-circle"] {
        let mine: Vec<&BinStats> = bins.iter().filter(|b| b.maneuver == maneuver).collect();
        let mut burns: Vec<u64> = mine.iter().map(|b| b.burns).collect();
        burns.sort();
        burns.dedup();
        let name = if maneuver == "nmc" {
            "NMC"
        } else {
            "Forced circle"
        };
        let mut panel = Panel {
            title: format!("{name}: median and p05–p95 of total Δv"),
            x_label: "size (km)".into(),
            y_label: "total Δv (m/s)".into(),
            log_x: true,
            log_y: true,
            ..Default::default()
        };
        for (ci, k) in burns.iter().enumerate() {
            let series: Vec<&&BinStats> = mine.iter().filter(|b| b.burns == *k).collect();
            panel.bands.push(Band {
                color: ci,
                points: series
                    .iter()
                    .map(|b| (b.size_km, b.p05_mps, b.p95_mps))
                    .collect(),
            });
            panel.lines.push(Line {
                label: Some(format!("{k} burns")),
                color: ci,
                markers: series.len() < 12,
                points: series.iter().map(|b| (b.size_km, b.p50_mps)).collect(),
                ..Default::default()
            });
        }
        if !panel.lines.is_empty() {
            panels.push(panel);
        }
    }
    if panels.is_empty() {
        return Ok(vec![]);
    }
    save(
        &ds.plots_dir().join("mc-bands"),
        "Monte Carlo: Δv spread against size",
        &panels,
        2,
    )
}

/// A histogram panel's title for a cell.
fn histogram_title(c: &Cell) -> String {
    let what = match (c.size_km, c.start_km[0]) {
        (Some(s), _) => format!("{} km", crate::summary::fmt_num(s)),
        (None, Some(_)) => {
            let [x, y, z] = c.start_km.map(|v| v.unwrap_or(0.0));
            format!("from [{x}, {y}, {z}] km")
        }
        _ => "drawn size".into(),
    };
    let k = c
        .impulses
        .map(|v| format!(", {v} burn{}", if v == 1.0 { "" } else { "s" }))
        .unwrap_or_default();
    let apart = if c.apart.is_empty() {
        String::new()
    } else {
        format!(", {}", c.apart)
    };
    format!(
        "cell {}: {} {what}{k}{apart}",
        c.id.unwrap_or(0.0),
        c.maneuver.clone().unwrap_or_default()
    )
}

/// Up to `most` cells of `min_runs` ok runs or more, spread over the dataset, with their titles.
fn spread_cells(cells: &[Cell], min_runs: f64, most: usize) -> Vec<(u32, String)> {
    let candidates: Vec<(u32, String)> = cells
        .iter()
        .filter(|c| c.n_ok.unwrap_or(0.0) >= min_runs)
        .map(|c| (c.id.unwrap_or(0.0) as u32, histogram_title(c)))
        .collect();
    if candidates.is_empty() {
        return vec![];
    }
    let step = candidates.len().div_ceil(most);
    candidates.into_iter().step_by(step).take(most).collect()
}

/// The ok runs' Δv of each of `chosen`, in sample order.
fn dv_of_cells(ds: &Dataset, chosen: &[(u32, String)]) -> Result<Vec<Vec<f64>>> {
    if chosen.is_empty() {
        return Ok(vec![]);
    }
    let ids: Vec<f64> = chosen.iter().map(|(id, _)| *id as f64).collect();
    let names = [runs::CELL.name, runs::SAMPLE.name, runs::DV_TOTAL_MPS.name];
    // (cell, sample, Δv) of the chosen cells' ok runs.
    let mut rows: Vec<(f64, f64, f64)> = Vec::new();
    crate::table::each_ok_part(ds, &names, |part| {
        let cell = f64s(part, runs::CELL.name)?;
        let sample = f64s(part, runs::SAMPLE.name)?;
        let dv = f64s(part, runs::DV_TOTAL_MPS.name)?;
        for ((c, s), d) in cell.into_iter().zip(sample).zip(dv) {
            if let (Some(c), Some(s), Some(d)) = (c, s, d) {
                if ids.contains(&c) {
                    rows.push((c, s, d));
                }
            }
        }
        Ok(())
    })?;
    rows.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    Ok(ids
        .iter()
        .map(|id| rows.iter().filter(|r| r.0 == *id).map(|r| r.2).collect())
        .collect())
}

/// Histograms of Δv of up to 12 cells with 30 runs or more, spread over the dataset.
pub(super) fn histograms(ds: &Dataset, cells: &[Cell]) -> Result<Vec<PathBuf>> {
    let chosen = spread_cells(cells, 30.0, 12);
    // Each cell's budgets, marked on its histogram.
    let mut budgets: std::collections::BTreeMap<u32, Vec<f64>> = Default::default();
    if ds.budgets_path().exists() {
        let b = crate::table::read_parquet(&ds.budgets_path())?;
        let (c, v) = (
            f64s(&b, summary::CELL.name)?,
            f64s(&b, summary::DV_BUDGET_MPS.name)?,
        );
        for (c, v) in c.into_iter().zip(v) {
            if let (Some(c), Some(v)) = (c, v) {
                budgets.entry(c as u32).or_default().push(v);
            }
        }
    }
    let mut panels = Vec::new();
    for ((id, title), v) in chosen.iter().zip(dv_of_cells(ds, &chosen)?) {
        if !v.is_empty() {
            let none = Vec::new();
            panels.push(histogram(&v, title, budgets.get(id).unwrap_or(&none)));
        }
    }
    if panels.is_empty() {
        return Ok(vec![]);
    }
    save(
        &ds.plots_dir().join("dv-histograms"),
        "Δv histograms per cell",
        &panels,
        4,
    )
}

/// A panel of 30 bars over the values' range, with the 95th percentile of the values (linear
/// interpolation between order statistics) and each budget marked.
fn histogram(v: &[f64], title: &str, budgets: &[f64]) -> Panel {
    let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let nb = 30usize;
    let w = if hi > lo {
        (hi - lo) / nb as f64
    } else {
        lo.abs().max(1e-9) * 1e-3
    };
    let mut counts = vec![0.0; nb];
    for x in v {
        counts[(((x - lo) / w) as usize).min(nb - 1)] += 1.0;
    }
    let top = counts.iter().cloned().fold(0.0, f64::max);
    let mut sorted = v.to_vec();
    sorted.sort_by(f64::total_cmp);
    let h = 0.95 * (sorted.len() - 1) as f64;
    let (i, f) = (h.floor() as usize, h - h.floor());
    let p95 = sorted[i] + f * (sorted[(i + 1).min(sorted.len() - 1)] - sorted[i]);
    let mark = |x: f64, label: String, color: usize, dashed: bool| Line {
        label: Some(label),
        color,
        dashed,
        points: vec![(x, 0.0), (x, top)],
        ..Default::default()
    };
    let mut lines = vec![mark(
        p95,
        format!("p95 = {} m/s", crate::summary::fmt_num(p95)),
        3,
        false,
    )];
    for (k, b) in budgets.iter().enumerate() {
        lines.push(mark(
            *b,
            format!("budget = {} m/s", crate::summary::fmt_num(*b)),
            4 + k,
            true,
        ));
    }
    Panel {
        title: title.to_string(),
        x_label: "total Δv (m/s)".into(),
        y_label: "runs".into(),
        bars: counts
            .iter()
            .enumerate()
            .map(|(j, c)| (lo + j as f64 * w, lo + (j + 1) as f64 * w, *c))
            .collect(),
        lines,
        legend: Legend::UpperLeft,
        ..Default::default()
    }
}

/// The running mean of Δv of up to 6 cells with 100 runs or more against the sample count, with its
/// 95 % interval (mean ± 1.96 s/√n), from the tenth run on; the points log-spaced in n.
pub(super) fn convergence(ds: &Dataset, cells: &[Cell]) -> Result<Vec<PathBuf>> {
    let chosen = spread_cells(cells, 100.0, 6);
    let mut panels = Vec::new();
    for ((_, title), v) in chosen.iter().zip(dv_of_cells(ds, &chosen)?) {
        let curve = running_mean(&v, 10, 200);
        if curve.is_empty() {
            continue;
        }
        let last = curve.last().map(|p| p.1).unwrap_or(0.0);
        panels.push(Panel {
            title: title.clone(),
            x_label: "runs".into(),
            y_label: "mean total Δv (m/s)".into(),
            log_x: true,
            lines: vec![
                Line {
                    label: Some("running mean".into()),
                    points: curve.iter().map(|p| (p.0, p.1)).collect(),
                    ..Default::default()
                },
                Line {
                    label: Some("final mean".into()),
                    color: 1,
                    dashed: true,
                    points: vec![(curve[0].0, last), (curve[curve.len() - 1].0, last)],
                    ..Default::default()
                },
            ],
            bands: vec![Band {
                color: 0,
                points: curve.iter().map(|p| (p.0, p.2, p.3)).collect(),
            }],
            ..Default::default()
        });
    }
    if panels.is_empty() {
        return Ok(vec![]);
    }
    save(
        &ds.plots_dir().join("mc-convergence"),
        "Monte Carlo: running mean of total Δv and its 95 % interval",
        &panels,
        3,
    )
}

/// (n, mean, low, high) of the first n values for about `points` log-spaced n from `first` to all.
fn running_mean(v: &[f64], first: usize, points: usize) -> Vec<(f64, f64, f64, f64)> {
    if v.len() < first.max(2) {
        return vec![];
    }
    let ratio = (v.len() as f64 / first as f64).powf(1.0 / points as f64);
    let (mut out, mut next) = (Vec::new(), first as f64);
    let mut m = rpod_engine::stats::Moments::default();
    for (i, x) in v.iter().enumerate() {
        m.add(*x);
        let n = (i + 1) as f64;
        if n >= next || i + 1 == v.len() {
            let (mean, s) = (m.mean().unwrap_or(0.0), m.std().unwrap_or(0.0));
            let half = 1.96 * s / n.sqrt();
            out.push((n, mean, mean - half, mean + half));
            next = (next * ratio).max(n + 1.0);
        }
    }
    out
}
