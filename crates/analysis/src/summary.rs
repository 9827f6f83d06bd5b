//! Per-cell summaries of a dataset: the statistics of the interface, computed with polars, joined
//! with the cell's grid values from the manifest.

use crate::error::Result;
use polars::prelude::*;
use rpod_engine::dataset::{Dataset, write_frame};
use rpod_engine::manifest::{CellValue, Manifest, Param, Value};
use rpod_engine::schema::{self, DType, runs, summary};
use rpod_engine::stats::mean_ci95;

/// The cells of a manifest as a frame: one row a cell, its fixed and grid values (drawn ones null),
/// and `drawn`, the names of the parameters drawn per run. The columns are the schema's
/// ([`schema::CELL_VALUES`]), each of its type.
pub fn cells_frame(m: &Manifest) -> Result<DataFrame> {
    let mut cell = Vec::new();
    let mut scenario = Vec::new();
    let groups = schema::groups_of(m);
    let described: Vec<&schema::CellValue> = schema::CELL_VALUES
        .iter()
        .chain(schema::SAFETY_CELL_VALUES.iter().filter(|_| groups.safety))
        .chain(
            schema::NAVIGATION_CELL_VALUES
                .iter()
                .filter(|_| groups.navigation),
        )
        .chain(schema::FAR_CELL_VALUES.iter().filter(|_| groups.far))
        .collect();
    let mut values: Vec<Vec<Option<Value>>> = vec![Vec::new(); described.len() + 1];
    let mut drawn = Vec::new();
    for (s, sp) in m.spans().iter().enumerate() {
        let sc = &m.scenarios[s];
        for local in 0..sp.cells {
            cell.push((sp.first_cell + local) as u32);
            scenario.push(s as u32);
            let maneuver = sc.known(Param::Maneuver, local).and_then(Value::maneuver);
            let applies = |p: Param| maneuver.map(|k| p.applies_to(k)).unwrap_or(true);
            let known = |p: Param| sc.known(p, local).filter(|_| applies(p)).copied();
            for (i, v) in described.iter().enumerate() {
                values[i].push(known(v.param));
            }
            values[described.len()].push(known(Param::DvBudgetMps));
            let names: Vec<&str> = Param::ALL
                .iter()
                .filter(|p| matches!(sc.value(**p, local), Some(CellValue::Drawn(_))))
                .map(|p| p.name())
                .collect();
            drawn.push(names.join(","));
        }
    }
    let n = cell.len();
    let mut cols = vec![
        Column::new(summary::CELL.name.into(), cell),
        Column::new(summary::SCENARIO.name.into(), scenario),
    ];
    let budget = schema::CellValue {
        column: summary::DV_BUDGET_MPS,
        param: Param::DvBudgetMps,
        axis: None,
    };
    for (v, col) in described.into_iter().chain([&budget]).zip(values) {
        cols.push(value_column(v, &col));
    }
    cols.push(Column::new(summary::DRAWN.name.into(), drawn));
    Ok(DataFrame::new(n, cols)?)
}

/// A cell-value column of its schema type from the cells' values.
fn value_column(v: &schema::CellValue, values: &[Option<Value>]) -> Column {
    let name = v.column.name.into();
    match v.column.dtype {
        DType::Text => Column::new(
            name,
            values
                .iter()
                .map(|x| x.as_ref().and_then(Value::name))
                .collect::<Vec<_>>(),
        ),
        DType::U32 => Column::new(
            name,
            values
                .iter()
                .map(|x| x.as_ref().and_then(Value::count).map(|n| n as u32))
                .collect::<Vec<_>>(),
        ),
        _ => Column::new(
            name,
            values
                .iter()
                .map(|x| match v.axis {
                    Some(i) => x.as_ref().and_then(Value::vector).map(|w| w.to_array()[i]),
                    None => x.as_ref().and_then(Value::real),
                })
                .collect::<Vec<_>>(),
        ),
    }
}

/// Each cell's label: its maneuver and the values of the cell columns that differ from cell to cell
/// in `summary` (`size_km=10 impulses=16 truth=j2`), so that no two cells of one dataset read
/// alike. Shared by the printouts that name cells (`rpod regress`, `rpod check`).
pub fn cell_labels(summary: &DataFrame) -> Vec<String> {
    let skip = [
        summary::CELL.name,
        summary::SCENARIO.name,
        runs::MANEUVER.name,
    ];
    let described: Vec<&str> = rpod_engine::schema::summary_columns(schema::Groups {
        safety: true,
        navigation: true,
        far: true,
        lists: false,
    })
    .iter()
    .map(|c| c.name)
    .take_while(|n| *n != summary::N.name)
    .filter(|n| !skip.contains(n) && *n != summary::DRAWN.name)
    .collect();
    let text = |c: &Column, i: usize| -> Option<String> {
        let v = c.get(i).ok()?;
        match v {
            AnyValue::Null => None,
            AnyValue::String(s) => Some(s.to_string()),
            AnyValue::StringOwned(s) => Some(s.to_string()),
            AnyValue::Float64(x) => Some(fmt_num(x)),
            other => Some(other.to_string()),
        }
    };
    let varying: Vec<&Column> = described
        .iter()
        .filter_map(|n| summary.column(n).ok())
        .filter(|c| {
            let first = text(c, 0);
            (1..summary.height()).any(|i| text(c, i) != first)
        })
        .collect();
    let maneuver = summary.column(runs::MANEUVER.name).ok();
    (0..summary.height())
        .map(|i| {
            let mut parts: Vec<String> = maneuver.and_then(|m| text(m, i)).into_iter().collect();
            for c in &varying {
                if let Some(v) = text(c, i) {
                    parts.push(format!("{}={v}", c.name()));
                }
            }
            parts.join(" ")
        })
        .collect()
}

/// The share of each cell's flown runs over each of its budgets and its Clopper–Pearson 95 %
/// interval: the long table of `budgets.parquet`, a row a cell and budget (`budgets`: each cell's,
/// by cell). The summary's own `p_over_budget` columns are the cell's where it has one budget
/// (null without one or with several).
fn budget_columns(out: &mut DataFrame, budgets: &[Vec<f64>]) -> Result<DataFrame> {
    let cell = out.column(summary::CELL.name)?.u32()?.clone();
    let scenario = out.column(summary::SCENARIO.name)?.u32()?.clone();
    let over = out.column(super::cellstats::N_OVER_BUDGET)?.list()?.clone();
    let n_ok = out.column(summary::N_OK.name)?.u64()?.clone();
    let mut cols: [Vec<Option<f64>>; 3] = Default::default();
    let mut long = BudgetRows::default();
    for i in 0..out.height() {
        let (Some(c), Some(n)) = (cell.get(i), n_ok.get(i)) else {
            cols.iter_mut().for_each(|v| v.push(None));
            continue;
        };
        let b = budgets
            .get(c as usize)
            .map(Vec::as_slice)
            .unwrap_or_default();
        let counts: Vec<u64> = over
            .get_as_series(i)
            .map(|s| s.u64().map(|k| k.into_no_null_iter().collect()))
            .transpose()?
            .unwrap_or_default();
        let mut first = None;
        for (budget, k) in b.iter().zip(counts) {
            let ci = (n > 0)
                .then(|| rpod_engine::stats::clopper_pearson(k, n))
                .flatten()
                .map(|(lo, hi)| (k as f64 / n as f64, lo, hi));
            first = first.or(Some(ci));
            long.push(c, scenario.get(i).unwrap_or(0), *budget, n, ci);
        }
        let ci = if b.len() == 1 { first.flatten() } else { None };
        cols[0].push(ci.map(|c| c.0));
        cols[1].push(ci.map(|c| c.1));
        cols[2].push(ci.map(|c| c.2));
    }
    let _ = out.drop_in_place(super::cellstats::N_OVER_BUDGET)?;
    let [p, lo, hi] = cols;
    out.with_column(Column::new(summary::P_OVER_BUDGET.name.into(), p))?;
    out.with_column(Column::new(summary::P_OVER_BUDGET_CI95_LOW.name.into(), lo))?;
    out.with_column(Column::new(
        summary::P_OVER_BUDGET_CI95_HIGH.name.into(),
        hi,
    ))?;
    long.frame()
}

/// The rows of `budgets.parquet` as they are gathered.
#[derive(Default)]
struct BudgetRows {
    cell: Vec<u32>,
    scenario: Vec<u32>,
    budget: Vec<f64>,
    n_ok: Vec<u64>,
    p: [Vec<Option<f64>>; 3],
}

impl BudgetRows {
    fn push(
        &mut self,
        cell: u32,
        scenario: u32,
        budget: f64,
        n_ok: u64,
        ci: Option<(f64, f64, f64)>,
    ) {
        self.cell.push(cell);
        self.scenario.push(scenario);
        self.budget.push(budget);
        self.n_ok.push(n_ok);
        self.p[0].push(ci.map(|c| c.0));
        self.p[1].push(ci.map(|c| c.1));
        self.p[2].push(ci.map(|c| c.2));
    }

    fn frame(self) -> Result<DataFrame> {
        let [p, lo, hi] = self.p;
        Ok(DataFrame::new(
            self.cell.len(),
            vec![
                Column::new(summary::CELL.name.into(), self.cell),
                Column::new(summary::SCENARIO.name.into(), self.scenario),
                Column::new(summary::DV_BUDGET_MPS.name.into(), self.budget),
                Column::new(summary::N_OK.name.into(), self.n_ok),
                Column::new(summary::P_OVER_BUDGET.name.into(), p),
                Column::new(summary::P_OVER_BUDGET_CI95_LOW.name.into(), lo),
                Column::new(summary::P_OVER_BUDGET_CI95_HIGH.name.into(), hi),
            ],
        )?)
    }
}

/// The per-cell statistics of the runs present in `ds`, streamed over the parts in run order
/// ([`super::cellstats`]: memory that does not grow with the runs), joined with the cells' values;
/// and the long table of every cell's budgets.
pub fn summary_and_budgets(m: &Manifest, ds: &Dataset) -> Result<(DataFrame, DataFrame)> {
    let chunks: Vec<u64> = ds.sound_chunks()?.into_iter().collect();
    if chunks.is_empty() {
        return Err(rpod_engine::error::InputError::new(format!(
            "{} holds no runs (no runs/part-*.parquet)",
            ds.root.display()
        ))
        .into());
    }
    let cells = cells_frame(m)?;
    let mut samples: Vec<u64> = Vec::new();
    let mut budgets: Vec<Vec<f64>> = Vec::new();
    for (sc, sp) in m.scenarios.iter().zip(m.spans()) {
        samples.extend(std::iter::repeat_n(sc.samples, sp.cells as usize));
        budgets.extend(std::iter::repeat_n(sc.budgets_mps(), sp.cells as usize));
    }
    let stats = super::cellstats::cell_stats_of(
        ds,
        &chunks,
        |c| budgets.get(c as usize).cloned().unwrap_or_default(),
        |c| samples.get(c as usize).copied().unwrap_or(0),
        m.sensitivity,
        schema::groups_of(m),
    )?;
    let mut out = super::table::join_on(&cells, &stats, summary::CELL.name, true)?;
    let n_ok = out.column(summary::N_OK.name)?.u64()?.clone();
    let std = out.column(summary::DV_STD_MPS.name)?.f64()?.clone();
    let ci: Vec<Option<f64>> = n_ok
        .iter()
        .zip(std.iter())
        .map(|(n, s)| match (n, s) {
            (Some(n), Some(s)) if n >= 2 => Some(mean_ci95(s, n as f64)),
            _ => None,
        })
        .collect();
    let pos = out
        .get_column_index(summary::DV_MAX_MPS.name)
        .map(|i| i + 1)
        .unwrap_or(out.width());
    out.insert_column(pos, Column::new(summary::DV_MEAN_CI95_MPS.name.into(), ci))?;
    let layout = rpod_engine::dataset::Layout::of(m);
    if layout.has_batches() {
        let present = ds.sound_chunks()?;
        let progress = rpod_engine::dataset::progress(ds, &layout, &present, |_| true)?;
        let converged: Vec<Option<bool>> = out
            .column(summary::CELL.name)?
            .u32()?
            .iter()
            .map(|c| progress.get(&(c? as u64)).map(|p| p.converged))
            .collect();
        out.insert_column(
            pos + 1,
            Column::new(summary::CONVERGED.name.into(), converged),
        )?;
    }
    let budgets = budget_columns(&mut out, &budgets)?;
    Ok((out, budgets))
}

/// The per-cell statistics of the runs present in `ds` ([`summary_and_budgets`]'s first).
pub fn summary_frame(m: &Manifest, ds: &Dataset) -> Result<DataFrame> {
    Ok(summary_and_budgets(m, ds)?.0)
}

/// Builds the summary from the parts present and writes `summary.parquet`, and where a scenario
/// sets budgets, `budgets.parquet` (a row a cell and budget).
pub fn write_summary(m: &Manifest, ds: &Dataset) -> Result<DataFrame> {
    let (mut df, mut budgets) = summary_and_budgets(m, ds)?;
    write_frame(&ds.summary_path(), &mut df)?;
    let path = ds.budgets_path();
    if budgets.height() > 0 {
        write_frame(&path, &mut budgets)?;
    } else if path.exists() {
        std::fs::remove_file(&path).map_err(|e| crate::Error::io(&path, e))?;
    }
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

/// The named columns of `df` that hold any value, aligned; at most `limit` rows.
pub fn columns_text(df: &DataFrame, names: &[&str], limit: usize) -> String {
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
    if df.height() > rows {
        out.push_str(&format!("... {} more rows\n", df.height() - rows));
    }
    out
}

/// The per-cell table of a summary.
pub fn table_text(df: &DataFrame) -> String {
    // The target's orbit and the ballistic coefficients where a cell sets them apart from the default.
    let defaults: Vec<(&str, f64)> = Param::orbit()
        .map(|p| (p.name(), p.default_real().unwrap_or(0.0)))
        .collect();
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
        .column(runs::GUIDANCE.name)
        .ok()
        .and_then(|c| {
            c.str()
                .ok()
                .map(|v| v.iter().any(|g| g.is_some_and(|g| g != "cw")))
        })
        .unwrap_or(false);
    let head = [
        summary::CELL.name,
        runs::MANEUVER.name,
        runs::GUIDANCE.name,
        runs::TRUTH.name,
        runs::ALTITUDE_KM.name,
    ];
    let names: Vec<&str> = head
        .into_iter()
        .filter(|c| guided || *c != runs::GUIDANCE.name)
        .chain(orbit)
        .chain(PATH)
        .chain(NAVIGATION_HEAD)
        .chain(TABLE_TAIL)
        .chain(SAFETY_TAIL)
        .collect();
    columns_text(df, &names, usize::MAX)
}

/// A watched dataset's sign-off figures in the table (absent columns drop out).
const SAFETY_TAIL: [&str; 8] = [
    rpod_engine::schema::summary_safety::RANGE_MIN_P05_M.name,
    rpod_engine::schema::summary_safety::RANGE_MIN_P05_CI95_LOW_M.name,
    rpod_engine::schema::summary_safety::P_KEEP_OUT_VIOLATION.name,
    rpod_engine::schema::summary_safety::P_KEEP_OUT_VIOLATION_CI95_HIGH.name,
    rpod_engine::schema::summary_safety::ABORT_RANGE_MIN_P05_M.name,
    rpod_engine::schema::summary_safety::ABORT_RANGE_MIN_P05_CI95_LOW_M.name,
    rpod_engine::schema::summary_safety::P_ABORT_VIOLATION.name,
    rpod_engine::schema::summary_safety::P_ABORT_VIOLATION_CI95_HIGH.name,
];

/// A navigated cell's sensor and rate (absent columns drop out).
const NAVIGATION_HEAD: [&str; 2] = [
    rpod_engine::schema::navigation::SENSOR.name,
    rpod_engine::schema::navigation::RATE_S.name,
];

/// A cell's path: a circle's size, an intercept's start and span, the burns and revolutions.
const PATH: [&str; 7] = [
    runs::SIZE_KM.name,
    runs::START_X_KM.name,
    runs::START_Y_KM.name,
    runs::START_Z_KM.name,
    runs::SPAN_S.name,
    runs::IMPULSES.name,
    runs::REVOLUTIONS.name,
];

/// The summary table's columns after the cell's orbit and path.
const TABLE_TAIL: [&str; 18] = [
    summary::DRAWN.name,
    summary::N.name,
    summary::N_FAILED.name,
    summary::DV_MEAN_MPS.name,
    summary::DV_MEAN_CI95_MPS.name,
    summary::CONVERGED.name,
    summary::DV_P05_MPS.name,
    summary::DV_P50_MPS.name,
    summary::DV_P95_MPS.name,
    summary::DV_P95_CI95_HIGH_MPS.name,
    summary::DV_BUDGET_MPS.name,
    summary::P_OVER_BUDGET.name,
    summary::P_OVER_BUDGET_CI95_HIGH.name,
    summary::DV_IDEAL_MEAN_MPS.name,
    summary::DV_MISMATCH_MEAN_MPS.name,
    summary::MISS_MEAN_M.name,
    summary::MISS_P95_M.name,
    summary::FIRST_FAILURE.name,
];

/// The cells of a manifest, for `rpod check`.
pub fn cells_text(m: &Manifest, cells: &DataFrame) -> String {
    use std::fmt::Write;
    let mut out = String::new();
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
        let _ = writeln!(
            out,
            "scenario {} ([[scenario]] {} of the manifest, line {}): {} cells x {samples}; grid axes: {}",
            sc.index,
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
            let _ = writeln!(
                out,
                "  stopping rule: {}: {} to {} runs a cell",
                rule.describe(),
                (2 * rule.batch).min(rule.max),
                rule.max
            );
        }
        let budgets = sc.budgets_mps();
        if !budgets.is_empty() {
            let shown: Vec<String> = budgets.iter().map(|b| fmt_num(*b)).collect();
            let _ = writeln!(
                out,
                "  Δv budgets: {} m/s, each held against every cell's same runs",
                shown.join(", ")
            );
        }
        if let Some(d) = &sc.design {
            let _ = writeln!(out, "  error budget: {}", d.describe());
        } else if m.sensitivity {
            let _ = writeln!(
                out,
                "  error budget: no random input; the cells run as they are"
            );
        }
        for p in Param::ALL {
            if let Some(rpod_engine::manifest::Spec::Drawn(d)) = &sc.specs[p.index()] {
                let _ = writeln!(out, "  drawn per run: {} ~ {d}", p.name());
            }
        }
    }
    let head = [
        summary::CELL.name,
        summary::SCENARIO.name,
        runs::MANEUVER.name,
        runs::GUIDANCE.name,
        runs::TRUTH.name,
        runs::ALTITUDE_KM.name,
        runs::ECCENTRICITY.name,
        runs::INCLINATION_DEG.name,
    ];
    let tail = [
        runs::BURN_MAGNITUDE.name,
        runs::NAV_POSITION_M.name,
        summary::DV_BUDGET_MPS.name,
        summary::DRAWN.name,
    ];
    let names: Vec<&str> = head.into_iter().chain(PATH).chain(tail).collect();
    out.push_str(&columns_text(cells, &names, 40));
    out
}
