//! The figures of error budgets and linear covariance: each cell's Sobol indices as bars
//! (`sensitivity-<output>`), the circles' total indices against size (`error-budget`), and LinCov's σ
//! beside the Monte Carlo's spread (`lincov-vs-mc`).

use super::{Band, Line, Panel, save};
use crate::error::Result;
use crate::table::{f64s, read_parquet, strings};
use polars::prelude::DataFrame;
use rpod_engine::dataset::Dataset;
use rpod_engine::schema::{runs, summary};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Cells a bar-chart figure holds.
const PER_FIGURE: usize = 12;

/// The circle maneuvers, with their names in titles.
const CIRCLES: [(&str, &str); 2] = [("nmc", "NMC"), ("forced-circle", "Forced circle")];

/// A cell as a title names it: maneuver, size or start, burns.
fn cell_title(
    maneuver: &Option<String>,
    size: Option<f64>,
    start: [Option<f64>; 3],
    burns: Option<f64>,
) -> String {
    let from = match start {
        [Some(x), Some(y), Some(z)] => format!(" from [{x}, {y}, {z}] km"),
        _ => String::new(),
    };
    format!(
        "{}{}{from}{}",
        maneuver.as_deref().unwrap_or("?"),
        size.map_or(String::new(), |s| format!(" {s} km")),
        burns.map_or(String::new(), |k| {
            format!(", {k} burn{}", if k == 1.0 { "" } else { "s" })
        })
    )
}

/// One budget row: (source, first order, its half-width, total).
type Row = (String, f64, f64, f64);

/// Bars of every cell's indices, one figure a dozen cells and output; and the circles' total
/// indices against size.
pub fn sensitivity(ds: &Dataset) -> Result<Vec<PathBuf>> {
    let path = ds.sensitivity_path();
    if !path.exists() {
        return Ok(vec![]);
    }
    let df = read_parquet(&path)?;
    let (cell, output, source) = (
        f64s(&df, summary::CELL.name)?,
        strings(&df, "output")?,
        strings(&df, "source")?,
    );
    let (s1, s1c, st) = (
        f64s(&df, "first_order")?,
        f64s(&df, "first_order_ci95")?,
        f64s(&df, "total")?,
    );
    let (maneuver, size, burns) = (
        strings(&df, runs::MANEUVER.name)?,
        f64s(&df, runs::SIZE_KM.name)?,
        f64s(&df, runs::IMPULSES.name)?,
    );
    let start = [
        f64s(&df, runs::START_X_KM.name)?,
        f64s(&df, runs::START_Y_KM.name)?,
        f64s(&df, runs::START_Z_KM.name)?,
    ];
    // (output, cell) → its rows and title.
    let mut by: BTreeMap<(String, u64), (String, Vec<Row>)> = BTreeMap::new();
    let mut series = Series::new();
    for i in 0..df.height() {
        let (Some(o), Some(c), Some(s)) = (&output[i], cell[i], &source[i]) else {
            continue;
        };
        if let (true, Some(m), Some(size), Some(k), Some(total)) = (
            o == runs::DV_TOTAL_MPS.name,
            &maneuver[i],
            size[i],
            burns[i],
            st[i],
        ) {
            let by_source = series.entry((m.clone(), k as u64)).or_default();
            by_source.entry(s.clone()).or_default().push((size, total));
        }
        let e = by.entry((o.clone(), c as u64)).or_insert_with(|| {
            (
                format!(
                    "cell {c}: {}",
                    cell_title(
                        &maneuver[i],
                        size[i],
                        [start[0][i], start[1][i], start[2][i]],
                        burns[i]
                    )
                ),
                vec![],
            )
        });
        e.1.push((
            s.clone(),
            s1[i].unwrap_or(f64::NAN),
            s1c[i].unwrap_or(f64::NAN),
            st[i].unwrap_or(f64::NAN),
        ));
    }
    let dir = ds.plots_dir();
    let mut written = Vec::new();
    let outputs: Vec<String> = {
        let mut o: Vec<String> = by.keys().map(|k| k.0.clone()).collect();
        o.dedup();
        o
    };
    for out in &outputs {
        let panels: Vec<Panel> = by
            .iter()
            .filter(|(k, _)| &k.0 == out)
            .map(|(_, (title, rows))| bar_panel(title, rows))
            .collect();
        let figures = panels.len().div_ceil(PER_FIGURE);
        for (f, chunk) in panels.chunks(PER_FIGURE).enumerate() {
            let stem = if figures > 1 {
                dir.join(format!("sensitivity-{out}-{}", f + 1))
            } else {
                dir.join(format!("sensitivity-{out}"))
            };
            let title = format!(
                "Error budget of {out}: Sobol indices (bars total, dots first order ± 95 %)"
            );
            written.extend(save(&stem, &title, chunk, 4)?);
        }
    }
    written.extend(trend(ds, &series)?);
    Ok(written)
}

/// One cell's bars: total indices as bars, first-order indices as dots with their intervals.
fn bar_panel(title: &str, rows: &[Row]) -> Panel {
    let names: Vec<String> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| format!("{} {}", i + 1, r.0))
        .collect();
    let mut lines = vec![Line {
        label: Some("first order".into()),
        color: 1,
        markers: true,
        no_line: true,
        points: rows
            .iter()
            .enumerate()
            .map(|(i, r)| ((i + 1) as f64, r.1))
            .collect(),
        ..Default::default()
    }];
    for (i, r) in rows.iter().enumerate() {
        let x = (i + 1) as f64;
        lines.push(Line {
            color: 1,
            points: vec![(x, r.1 - r.2), (x, r.1 + r.2)],
            ..Default::default()
        });
    }
    Panel {
        title: title.to_string(),
        x_label: names.join(" · "),
        y_label: "Sobol index".into(),
        bars: rows
            .iter()
            .enumerate()
            .map(|(i, r)| (i as f64 + 0.6, i as f64 + 1.4, r.3))
            .collect(),
        lines,
        ..Default::default()
    }
}

/// (maneuver, burns) → source → (size, total index).
type Series = BTreeMap<(String, u64), BTreeMap<String, Vec<(f64, f64)>>>;

/// (maneuver, burns) → [(size, MC Δv σ, LinCov Δv σ, MC RMS miss, LinCov miss σ)].
type Circles = BTreeMap<(String, u64), Vec<[f64; 5]>>;

/// The circle panels of `lincov-vs-mc`: per maneuver, Δv σ and RMS miss against size.
fn circle_panels(circles: &Circles) -> Vec<Panel> {
    let mut panels = Vec::new();
    for (m, name) in CIRCLES {
        for (what, mc, lin, unit) in [("Δv σ", 1, 2, "m/s"), ("RMS miss", 3, 4, "m")] {
            let mut lines = Vec::new();
            for (j, ((_, k), pts)) in circles.iter().filter(|(key, _)| key.0 == m).enumerate() {
                let mut pts = pts.clone();
                pts.sort_by(|a, b| a[0].total_cmp(&b[0]));
                let pick = |col: usize| -> Vec<(f64, f64)> {
                    pts.iter()
                        .filter(|p| p[col] > 0.0)
                        .map(|p| (p[0], p[col]))
                        .collect()
                };
                lines.push(Line {
                    label: Some(format!("{k} burns, Monte Carlo")),
                    color: j,
                    markers: true,
                    points: pick(mc),
                    ..Default::default()
                });
                lines.push(Line {
                    label: Some(format!("{k} burns, LinCov")),
                    color: j,
                    dashed: true,
                    points: pick(lin),
                    ..Default::default()
                });
            }
            if lines.iter().any(|l| !l.points.is_empty()) {
                panels.push(Panel {
                    title: format!("{name}: {what}"),
                    x_label: "size (km)".into(),
                    y_label: format!("{what} ({unit})"),
                    log_x: true,
                    log_y: true,
                    lines,
                    ..Default::default()
                });
            }
        }
    }
    panels
}

/// The circles' total index of Δv by source against size, a panel a maneuver and burn count.
fn trend(ds: &Dataset, series: &Series) -> Result<Vec<PathBuf>> {
    let panels: Vec<Panel> = CIRCLES
        .iter()
        .flat_map(|(m, name)| {
            series
                .iter()
                .filter(move |(k, _)| k.0 == *m)
                .map(move |((_, k), sources)| Panel {
                    title: format!("{name}, {k} burns"),
                    x_label: "size (km)".into(),
                    y_label: "total Sobol index of Δv".into(),
                    log_x: true,
                    lines: sources
                        .iter()
                        .enumerate()
                        .map(|(i, (s, pts))| {
                            let mut pts = pts.clone();
                            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                            Line {
                                label: Some(s.clone()),
                                color: i,
                                markers: true,
                                points: pts,
                                ..Default::default()
                            }
                        })
                        .collect(),
                    ..Default::default()
                })
        })
        .collect();
    if panels.is_empty() {
        return Ok(vec![]);
    }
    save(
        &ds.plots_dir().join("error-budget"),
        "Which error drives the Δv spread: total Sobol index by source",
        &panels,
        3,
    )
}

/// Each cell's RMS navigation error in the Monte Carlo over LinCov's (its RMS over the burns
/// against the mean square of the runs' nav_error_position_rms_m), where both have it.
fn navigation_ratio(
    ds: &Dataset,
    lc: &DataFrame,
    lc_cell: &[Option<f64>],
) -> Result<Vec<(f64, f64)>> {
    let lc_nav = f64s(lc, rpod_engine::lincov::NAV_RMS)?;
    let nav_name = runs::NAV_ERROR_POSITION_RMS_M.name;
    // Each cell's sum of squares and count, then the root of their mean.
    let mut sums = BTreeMap::<u64, (f64, f64)>::new();
    crate::table::each_part(ds, &[nav_name, summary::CELL.name], |part| {
        let cells = f64s(part, summary::CELL.name)?;
        for (v, c) in f64s(part, nav_name)?.into_iter().zip(cells) {
            if let (Some(v), Some(c)) = (v, c) {
                let s = sums.entry(c as u64).or_default();
                (s.0, s.1) = (s.0 + v * v, s.1 + 1.0);
            }
        }
        Ok(())
    })?;
    let mc_nav: BTreeMap<u64, f64> = sums
        .into_iter()
        .map(|(c, (s, n))| (c, (s / n).sqrt()))
        .collect();
    Ok((0..lc.height())
        .filter_map(|i| {
            let c = lc_cell[i]?;
            let (l, m) = (lc_nav[i]?, *mc_nav.get(&(c as u64))?);
            (l > 0.0).then_some((c, m / l))
        })
        .collect())
}

/// Every cell's ratio of the Monte Carlo to LinCov: Δv σ, RMS miss, RMS navigation error.
fn ratio_panel(
    last_cell: f64,
    dv_ratio: Vec<(f64, f64)>,
    miss_ratio: Vec<(f64, f64)>,
    nav_ratio: Vec<(f64, f64)>,
) -> Panel {
    Panel {
        title: "Every cell: Monte Carlo / LinCov".into(),
        x_label: summary::CELL.label.into(),
        y_label: "ratio (1: LinCov describes the Monte Carlo)".into(),
        log_y: true,
        bands: vec![Band {
            color: 7,
            points: vec![(0.0, 0.9, 1.1), (last_cell, 0.9, 1.1)],
        }],
        lines: vec![
            Line {
                label: Some("Δv σ".into()),
                color: 0,
                markers: true,
                no_line: true,
                points: dv_ratio,
                ..Default::default()
            },
            Line {
                label: Some("RMS miss".into()),
                color: 1,
                markers: true,
                no_line: true,
                points: miss_ratio,
                ..Default::default()
            },
            Line {
                label: Some("RMS navigation error".into()),
                color: 2,
                markers: true,
                no_line: true,
                points: nav_ratio,
                ..Default::default()
            },
        ],
        ..Default::default()
    }
}

/// The MC spread of each cell beside LinCov's, where the dataset has both: per circle maneuver,
/// Δv σ and RMS miss against size (MC solid, LinCov dashed), and every cell's ratio MC / LinCov.
pub fn lincov_vs_mc(
    ds: &Dataset,
    summary: &DataFrame,
    notes: &mut Vec<String>,
) -> Result<Vec<PathBuf>> {
    let path = ds.lincov_path();
    if !path.exists() {
        return Ok(vec![]);
    }
    let lc = read_parquet(&path)?;
    let own = ds.stored_manifest()?.map(|(m, _)| m.fingerprint());
    if strings(&lc, "manifest_fingerprint")?
        .first()
        .cloned()
        .flatten()
        != own
    {
        notes.push(
            "lincov.parquet is of another manifest than the dataset's: no lincov-vs-mc figure"
                .into(),
        );
        return Ok(vec![]);
    }
    let lc_cell = f64s(&lc, summary::CELL.name)?;
    let (lc_dv, lc_miss) = (f64s(&lc, "dv_total_sigma_mps")?, f64s(&lc, "miss_sigma_m")?);
    let lincov: BTreeMap<u64, (Option<f64>, Option<f64>)> = (0..lc.height())
        .filter_map(|i| lc_cell[i].map(|c| (c as u64, (lc_dv[i], lc_miss[i]))))
        .collect();
    let (cell, maneuver, size, burns) = (
        f64s(summary, summary::CELL.name)?,
        strings(summary, runs::MANEUVER.name)?,
        f64s(summary, runs::SIZE_KM.name)?,
        f64s(summary, runs::IMPULSES.name)?,
    );
    let (sd, mm, ms, n) = (
        f64s(summary, summary::DV_STD_MPS.name)?,
        f64s(summary, summary::MISS_MEAN_M.name)?,
        f64s(summary, summary::MISS_STD_M.name)?,
        f64s(summary, summary::N_OK.name)?,
    );
    let nav_ratio = navigation_ratio(ds, &lc, &lc_cell)?;
    let mut circles = Circles::new();
    let (mut dv_ratio, mut miss_ratio) = (Vec::new(), Vec::new());
    for i in 0..summary.height() {
        let Some(c) = cell[i] else { continue };
        let Some(&(Some(ldv), Some(lmiss))) = lincov.get(&(c as u64)) else {
            continue;
        };
        let (Some(sd), Some(mm), Some(ms), Some(n)) = (sd[i], mm[i], ms[i], n[i]) else {
            continue;
        };
        if n < 10.0 {
            continue;
        }
        let rms = (mm * mm + ms * ms * (n - 1.0) / n).sqrt();
        if ldv > 0.0 {
            dv_ratio.push((c, sd / ldv));
        }
        miss_ratio.push((c, rms / lmiss));
        if let (Some(m), Some(s), Some(k)) = (&maneuver[i], size[i], burns[i]) {
            circles
                .entry((m.clone(), k as u64))
                .or_default()
                .push([s, sd, ldv, rms, lmiss]);
        }
    }
    if miss_ratio.is_empty() {
        return Ok(vec![]);
    }
    // Against size only where size is what tells a maneuver's cells apart: with more axes (a
    // sensor, a rate, a truth) the lines would join unlike cells; the ratio panel still shows them.
    let one_per_size = circles.values().all(|pts| {
        let mut sizes: Vec<u64> = pts.iter().map(|p| p[0].to_bits()).collect();
        sizes.sort_unstable();
        sizes.windows(2).all(|w| w[0] != w[1])
    });
    let mut panels = if one_per_size {
        circle_panels(&circles)
    } else {
        notes.push(
            "lincov-vs-mc: the cells differ in more than size, so only their ratios are drawn"
                .into(),
        );
        Vec::new()
    };
    let last_cell = cell.iter().flatten().fold(0.0, |a: f64, b| a.max(*b));
    panels.push(ratio_panel(last_cell, dv_ratio, miss_ratio, nav_ratio));
    save(
        &ds.plots_dir().join("lincov-vs-mc"),
        "Linear covariance (CW dynamics) beside the Monte Carlo (the truth)",
        &panels,
        2,
    )
}
