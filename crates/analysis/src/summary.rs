//! Per-cell summaries of a dataset: the statistics of the interface, computed with polars, joined
//! with the cell's grid values from the manifest.

use super::stats::mean_ci95;
use polars::prelude::*;
use rpod_engine::dataset::{Dataset, write_frame};
use rpod_engine::error::Result;
use rpod_engine::manifest::{Manifest, Param, Value};

/// The cells of a manifest as a frame: one row a cell, its fixed and grid values (drawn ones null),
/// and `drawn`, the names of the parameters drawn per run.
pub fn cells_frame(m: &Manifest) -> Result<DataFrame> {
    let spans = m.spans();
    let mut cell = Vec::new();
    let mut scenario = Vec::new();
    let mut text: Vec<Vec<Option<String>>> = vec![Vec::new(); 3];

    let mut vecs: Vec<Vec<Option<f64>>> = vec![Vec::new(); 6];
    let mut counts: Vec<Vec<Option<u32>>> = vec![Vec::new(); 2];
    let mut drawn = Vec::new();
    let text_p = [Param::Maneuver, Param::Guidance, Param::Truth];
    // Altitude, size and span first (they have places of their own), then the target's orbit and
    // ballistic coefficients, then the dispersions.
    let real_p: Vec<Param> = [Param::AltitudeKm, Param::SizeKm, Param::SpanS]
        .into_iter()
        .chain(Param::orbit())
        .chain(Param::dispersions())
        .chain([Param::DvBudgetMps])
        .collect();
    let mut reals: Vec<Vec<Option<f64>>> = vec![Vec::new(); real_p.len()];
    let count_p = [Param::Revolutions, Param::Impulses];
    for (s, sp) in spans.iter().enumerate() {
        let sc = &m.scenarios[s];
        for local in 0..sp.cells {
            cell.push((sp.first_cell + local) as u32);
            scenario.push(s as u32);
            let maneuver = sc.known(Param::Maneuver, local).and_then(Value::maneuver);
            let applies = |p: Param| maneuver.map(|k| p.applies_to(k)).unwrap_or(true);
            let known = |p: Param| sc.known(p, local).filter(|_| applies(p));
            for (i, p) in text_p.iter().enumerate() {
                text[i].push(known(*p).and_then(Value::name).map(str::to_string));
            }
            for (i, p) in real_p.iter().enumerate() {
                reals[i].push(known(*p).and_then(Value::real));
            }
            for (i, p) in count_p.iter().enumerate() {
                counts[i].push(known(*p).and_then(Value::count).map(|n| n as u32));
            }
            for (j, p) in [Param::StartKm, Param::GoalKm].iter().enumerate() {
                let v = known(*p).and_then(Value::vector);
                vecs[3 * j].push(v.map(|v| v.x));
                vecs[3 * j + 1].push(v.map(|v| v.y));
                vecs[3 * j + 2].push(v.map(|v| v.z));
            }
            let names: Vec<&str> = Param::ALL
                .iter()
                .filter(|p| {
                    matches!(
                        sc.value(**p, local),
                        Some(rpod_engine::manifest::CellValue::Drawn(_))
                    )
                })
                .map(|p| p.name())
                .collect();
            drawn.push(names.join(","));
        }
    }
    let n = cell.len();
    let mut cols = vec![
        Column::new("cell".into(), cell),
        Column::new("scenario".into(), scenario),
    ];
    for (i, p) in text_p.iter().enumerate() {
        cols.push(Column::new(p.name().into(), std::mem::take(&mut text[i])));
    }
    cols.push(Column::new(
        "altitude_km".into(),
        std::mem::take(&mut reals[0]),
    ));
    cols.push(Column::new("size_km".into(), std::mem::take(&mut reals[1])));
    cols.push(Column::new(
        "revolutions".into(),
        std::mem::take(&mut counts[0]),
    ));
    for (j, name) in [
        "start_x_km",
        "start_y_km",
        "start_z_km",
        "goal_x_km",
        "goal_y_km",
        "goal_z_km",
    ]
    .iter()
    .enumerate()
    {
        cols.push(Column::new((*name).into(), std::mem::take(&mut vecs[j])));
    }
    cols.push(Column::new("span_s".into(), std::mem::take(&mut reals[2])));
    cols.push(Column::new(
        "impulses".into(),
        std::mem::take(&mut counts[1]),
    ));
    for (i, p) in real_p.iter().enumerate().skip(3) {
        cols.push(Column::new(p.name().into(), std::mem::take(&mut reals[i])));
    }
    cols.push(Column::new("drawn".into(), drawn));
    Ok(DataFrame::new(n, cols)?)
}

/// The share of each cell's flown runs over its budget and its Clopper–Pearson 95 % interval
/// (`p_over_budget`, `p_over_budget_ci95_low`, `p_over_budget_ci95_high`; null without a budget).
fn budget_columns(out: &mut DataFrame) -> Result<()> {
    let budget = out.column("dv_budget_mps")?.f64()?.clone();
    let over = out.column("n_over_budget")?.u64()?.clone();
    let n_ok = out.column("n_ok")?.u64()?.clone();
    let mut cols: [Vec<Option<f64>>; 3] = Default::default();
    for ((b, k), n) in budget.iter().zip(over.iter()).zip(n_ok.iter()) {
        let ci = match (b, k, n) {
            (Some(_), Some(k), Some(n)) if n > 0 => {
                super::stats::clopper_pearson(k, n).map(|(lo, hi)| (k as f64 / n as f64, lo, hi))
            }
            _ => None,
        };
        cols[0].push(ci.map(|c| c.0));
        cols[1].push(ci.map(|c| c.1));
        cols[2].push(ci.map(|c| c.2));
    }
    let _ = out.drop_in_place("n_over_budget")?;
    let [p, lo, hi] = cols;
    out.with_column(Column::new("p_over_budget".into(), p))?;
    out.with_column(Column::new("p_over_budget_ci95_low".into(), lo))?;
    out.with_column(Column::new("p_over_budget_ci95_high".into(), hi))?;
    Ok(())
}

/// The per-cell statistics of the runs present in `ds`, streamed over the parts in run order
/// ([`super::cellstats`]: memory that does not grow with the runs), joined with the cells' values.
pub fn summary_frame(m: &Manifest, ds: &Dataset) -> Result<DataFrame> {
    let chunks: Vec<u64> = ds.present_chunks()?.into_iter().collect();
    if chunks.is_empty() {
        return Err(rpod_engine::error::InputError::new(format!(
            "{} holds no runs (no runs/part-*.parquet)",
            ds.root.display()
        ))
        .into());
    }
    let cells = cells_frame(m)?;
    let budget: Vec<Option<f64>> = cells.column("dv_budget_mps")?.f64()?.iter().collect();
    let mut samples: Vec<u64> = Vec::new();
    for (sc, sp) in m.scenarios.iter().zip(m.spans()) {
        samples.extend(std::iter::repeat_n(sc.samples, sp.cells as usize));
    }
    let stats = super::cellstats::cell_stats_of(
        ds,
        &chunks,
        |c| budget.get(c as usize).copied().flatten(),
        |c| samples.get(c as usize).copied().unwrap_or(0),
        m.sensitivity,
    )?;
    let mut out = cells
        .lazy()
        .join(
            stats.lazy(),
            [col("cell")],
            [col("cell")],
            JoinArgs::new(JoinType::Inner),
        )
        .sort(["cell"], Default::default())
        .collect()?;
    let n_ok = out.column("n_ok")?.u64()?.clone();
    let std = out.column("dv_std_mps")?.f64()?.clone();
    let ci: Vec<Option<f64>> = n_ok
        .iter()
        .zip(std.iter())
        .map(|(n, s)| match (n, s) {
            (Some(n), Some(s)) if n >= 2 => Some(mean_ci95(s, n as f64)),
            _ => None,
        })
        .collect();
    let pos = out
        .get_column_index("dv_max_mps")
        .map(|i| i + 1)
        .unwrap_or(out.width());
    out.insert_column(pos, Column::new("dv_mean_ci95_mps".into(), ci))?;
    let layout = rpod_engine::dataset::Layout::of(m);
    if layout.has_batches() {
        let present = ds.present_chunks()?;
        let progress = rpod_engine::sweep::stopping::progress(ds, &layout, &present, |_| true)?;
        let converged: Vec<Option<bool>> = out
            .column("cell")?
            .u32()?
            .iter()
            .map(|c| progress.get(&(c? as u64)).map(|p| p.converged))
            .collect();
        out.insert_column(pos + 1, Column::new("converged".into(), converged))?;
    }
    budget_columns(&mut out)?;
    Ok(out)
}

/// Builds the summary from the parts present and writes `summary.parquet`.
pub fn write_summary(m: &Manifest, ds: &Dataset) -> Result<DataFrame> {
    let mut df = summary_frame(m, ds)?;
    write_frame(&ds.summary_path(), &mut df)?;
    Ok(df)
}

/// Formats a number for a terminal table: 4 significant digits, no exponent for ordinary sizes.
pub fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return "-".into();
    }
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e6).contains(&a) {
        format!("{x:.3e}")
    } else {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        format!("{x:.decimals$}")
    }
}

fn cell_text(c: &Column, i: usize) -> String {
    match c.get(i) {
        Ok(AnyValue::Null) | Err(_) => "-".into(),
        Ok(AnyValue::Float64(x)) => fmt_num(x),
        Ok(AnyValue::String("")) => "-".into(),
        Ok(AnyValue::String(s)) => s.to_string(),
        Ok(AnyValue::StringOwned(s)) if s.is_empty() => "-".into(),
        Ok(AnyValue::StringOwned(s)) => s.to_string(),
        Ok(v) => format!("{v}"),
    }
}

/// Prints the named columns of `df` that hold any value, aligned; at most `limit` rows.
pub fn print_columns(df: &DataFrame, names: &[&str], limit: usize) -> Result<()> {
    let cols: Vec<&Column> = names
        .iter()
        .filter_map(|n| df.column(n).ok())
        .filter(|c| c.null_count() < c.len())
        .collect();
    let rows = df.height().min(limit);
    let mut cells: Vec<Vec<String>> = vec![cols.iter().map(|c| c.name().to_string()).collect()];
    for i in 0..rows {
        cells.push(cols.iter().map(|c| cell_text(c, i)).collect());
    }
    let widths: Vec<usize> = (0..cols.len())
        .map(|j| cells.iter().map(|r| r[j].len()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for r in &cells {
        let line: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(s, w)| format!("{s:>w$}"))
            .collect();
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
    }
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    let _ = write!(stdout, "{out}");
    if df.height() > rows {
        let _ = writeln!(stdout, "... {} more rows", df.height() - rows);
    }
    Ok(())
}

/// The per-cell table of a summary.
pub fn print_table(df: &DataFrame) -> Result<()> {
    // The target's orbit and the ballistic coefficients where a cell sets them apart from the default.
    let defaults = [
        ("eccentricity", 0.0),
        ("inclination_deg", 0.0),
        ("raan_deg", 0.0),
        ("arg_periapsis_deg", 0.0),
        ("arg_latitude_deg", 0.0),
        ("ballistic_chaser_m2_kg", 0.01),
        ("ballistic_target_m2_kg", 0.01),
    ];
    let orbit: Vec<&str> = defaults
        .iter()
        .filter(|(c, d)| {
            df.column(c)
                .ok()
                .and_then(|c| c.f64().ok().map(|v| v.iter().any(|x| x != Some(*d))))
                .unwrap_or(false)
        })
        .map(|(c, _)| *c)
        .collect();
    // The guidance column where a model other than CW flies.
    let guided = df
        .column("guidance")
        .ok()
        .and_then(|c| {
            c.str()
                .ok()
                .map(|v| v.iter().any(|g| g.is_some_and(|g| g != "cw")))
        })
        .unwrap_or(false);
    let head = ["cell", "maneuver", "guidance", "truth", "altitude_km"];
    let names: Vec<&str> = head
        .into_iter()
        .filter(|c| guided || *c != "guidance")
        .chain(orbit)
        .chain(TABLE_TAIL.iter().copied())
        .collect();
    print_columns(df, &names, usize::MAX)
}

/// The summary table's columns after the cell's orbit.
const TABLE_TAIL: [&str; 23] = [
    "size_km",
    "start_x_km",
    "start_y_km",
    "start_z_km",
    "span_s",
    "impulses",
    "revolutions",
    "drawn",
    "n",
    "n_failed",
    "dv_mean_mps",
    "dv_mean_ci95_mps",
    "converged",
    "dv_p05_mps",
    "dv_p50_mps",
    "dv_p95_mps",
    "dv_budget_mps",
    "p_over_budget",
    "dv_ideal_mean_mps",
    "dv_mismatch_mean_mps",
    "miss_mean_m",
    "miss_p95_m",
    "first_failure",
];

/// The cells of a manifest, for `rpod check`.
pub fn print_cells(m: &Manifest, cells: &DataFrame) -> Result<()> {
    for sc in &m.scenarios {
        let axes = sc.axes();
        let described: Vec<String> = axes
            .iter()
            .map(|(p, n)| format!("{} ({n})", p.name()))
            .collect();
        let samples = match &sc.stopping {
            None => format!("{} samples", sc.samples),
            Some(_) => format!("up to {} samples", sc.samples),
        };
        rpod_engine::outln!(
            "scenario {} (line {}): {} cells x {samples}; grid axes: {}",
            sc.index + 1,
            sc.line,
            sc.cell_count(),
            if described.is_empty() {
                "none".to_string()
            } else {
                described.join(" x ")
            }
        );
        if let Some(rule) = &sc.stopping {
            rpod_engine::outln!(
                "  stopping rule: {}: {} to {} runs a cell",
                rule.describe(),
                (2 * rule.batch).min(rule.max),
                rule.max
            );
        }
        if let Some(d) = &sc.design {
            rpod_engine::outln!("  error budget: {}", d.describe());
        } else if m.sensitivity {
            rpod_engine::outln!("  error budget: no random input; the cells run as they are");
        }
        for p in Param::ALL {
            if let Some(rpod_engine::manifest::Spec::Drawn(d)) = &sc.specs[p.index()] {
                rpod_engine::outln!("  drawn per run: {} ~ {d}", p.name());
            }
        }
    }
    print_columns(
        cells,
        &[
            "cell",
            "scenario",
            "maneuver",
            "guidance",
            "truth",
            "altitude_km",
            "size_km",
            "start_x_km",
            "start_y_km",
            "start_z_km",
            "span_s",
            "impulses",
            "revolutions",
            "burn_magnitude",
            "nav_position_m",
            "dv_budget_mps",
            "drawn",
        ],
        40,
    )
}
