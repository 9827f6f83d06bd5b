//! The per-cell statistics of a dataset, streamed over its parts in run order (a cell's runs are
//! consecutive) with memory that does not grow with the number of runs.
//!
//! Moments, extremes and counts are tallied as the rows go by (Welford's update). Quantiles are exact:
//! a cell of up to [`HOLD`] samples keeps its Δv and miss distance until the stream moves past it and
//! sorts them; a larger cell is read again, first into a histogram of [`BINS`] bins between its
//! extremes, which places every order statistic wanted (the quantiles, their distribution-free
//! intervals' ranks, the median) in a bin, then for the values of those bins alone, and once more for
//! the absolute deviations from the median. So a summary holds at most one small cell's samples, the
//! histograms of the large ones and the values of a few bins each: where a distribution puts most of a
//! large cell in one bin (a point mass), that bin's values are held, at most the cell's own samples.

mod column;

use crate::error::Result;
use column::{Column1, ranks};
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::record::Status;
use rpod_engine::schema::{self, Groups, runs, safety, summary};
use rpod_engine::stats::{Moments, clopper_pearson};
use std::collections::BTreeMap;

/// Samples a cell may have and still be summarized from memory in one pass.
pub const HOLD: u64 = 1 << 18;

/// Histogram bins of a large cell's column.
const BINS: usize = 4096;

/// A column whose quantiles the summary gives: its name in `runs`, the quantiles, and whether its
/// median is wanted (Δv's, for the absolute deviations from it).
struct Quantiled {
    column: &'static str,
    qs: &'static [f64],
    median: bool,
}

/// Δv (5th, 50th and 95th percentiles), the miss distance (95th), and in a watched dataset the
/// closest approach and the abort drifts' (5th: the near side is the one a safety review signs).
const QUANTILED: [Quantiled; 4] = [
    Quantiled {
        column: runs::DV_TOTAL_MPS.name,
        qs: &[0.05, 0.5, 0.95],
        median: true,
    },
    Quantiled {
        column: runs::MISS_M.name,
        qs: &[0.95],
        median: false,
    },
    Quantiled {
        column: safety::RANGE_MIN_M.name,
        qs: &[0.05],
        median: false,
    },
    Quantiled {
        column: safety::ABORT_RANGE_MIN_M.name,
        qs: &[0.05],
        median: false,
    },
];
const DV: usize = 0;
const MISS: usize = 1;
const RANGE: usize = 2;
const ABORT_RANGE: usize = 3;

/// A watched dataset's violation flags, each counted over the runs that have its zone.
const FLAGS: [&str; 5] = [
    safety::KEEP_OUT_VIOLATION.name,
    safety::ELLIPSOID_VIOLATION.name,
    safety::CORRIDOR_VIOLATION.name,
    safety::SPEED_VIOLATION.name,
    safety::ABORT_VIOLATION.name,
];

/// One cell's tallies.
#[derive(Clone, Debug, Default)]
struct Cell {
    id: u32,
    large: bool,
    /// The Δv budgets held against the cell's runs, and how many `ok` runs are over each.
    budgets: Vec<f64>,
    n_over: Vec<u64>,
    n: u64,
    n_failed: u64,
    first_failure: Option<String>,
    /// The quantiled columns, in [`QUANTILED`]'s order (the first two, or all in a watched dataset).
    q: Vec<Column1>,
    ideal: Moments,
    mismatch: Moments,
    burn_max: Option<f64>,
    absdev: Moments,
    /// Each flag of [`FLAGS`]: runs that broke the zone, runs that had it.
    flags: [(u64, u64); 5],
}

impl Cell {
    fn median(&self) -> Option<f64> {
        self.q[DV].quantile(0.5)
    }

    /// Settles a small cell once its rows are all in.
    fn settle_small(&mut self) {
        let dv = self.q[DV].held.clone();
        for (spec, col) in QUANTILED.iter().zip(&mut self.q) {
            col.settle(&ranks(col.moments.n, spec.qs, spec.median), false);
        }
        if let Some(med) = self.median() {
            for x in dv {
                self.absdev.add((x - med).abs());
            }
        }
    }
}

/// The columns the first pass reads, for a dataset of `groups` (`design`: of the error budget's).
fn first_columns(groups: Groups, design: bool) -> Vec<&'static str> {
    let mut v = vec![
        runs::CELL.name,
        runs::STATUS.name,
        runs::DV_TOTAL_MPS.name,
        runs::DV_IDEAL_MPS.name,
        runs::DV_MISMATCH_MPS.name,
        runs::DV_MAX_MPS.name,
        runs::MISS_M.name,
    ];
    if design {
        v.push(runs::SOBOL_MATRIX.name);
    }
    if groups.safety {
        v.extend([QUANTILED[RANGE].column, QUANTILED[ABORT_RANGE].column]);
        v.extend(FLAGS);
    }
    v
}

/// The columns the further passes of the large cells read.
fn again_columns(quantiled: usize, design: bool) -> Vec<&'static str> {
    let mut v = vec![runs::CELL.name];
    v.extend(QUANTILED[..quantiled].iter().map(|q| q.column));
    if design {
        v.push(runs::SOBOL_MATRIX.name);
    }
    v
}

/// Which of a part's rows are summarized: all, or under the error budget's design only the A and B
/// rows, which are independent draws (a swapped row shares all but one source with its A row).
fn summarized(part: &DataFrame, design: bool) -> Result<Vec<bool>> {
    if !design {
        return Ok(vec![true; part.height()]);
    }
    Ok(part
        .column(runs::SOBOL_MATRIX.name)?
        .str()?
        .iter()
        .map(|m| matches!(m, None | Some("A") | Some("B")))
        .collect())
}

/// Streams `chunks` of `ds`, calling `row` with each row's columns `names` (as f64 where numeric).
fn stream(
    ds: &Dataset,
    chunks: &[u64],
    names: &[&str],
    mut each: impl FnMut(&DataFrame) -> Result<()>,
) -> Result<()> {
    for c in chunks {
        let part = super::table::read_parquet_columns(&ds.part_path(*c), names)?;
        each(&part)?;
    }
    Ok(())
}

fn f64_col(df: &DataFrame, name: &str) -> Result<Vec<Option<f64>>> {
    Ok(df
        .column(name)?
        .cast(&DataType::Float64)?
        .f64()?
        .iter()
        .collect())
}

/// The per-cell statistics of the parts `chunks` of `ds`; `budget` gives each cell's Δv budgets and
/// `samples` its (most) samples, which decides whether it is summarized from memory.
pub fn cell_stats(
    ds: &Dataset,
    chunks: &[u64],
    budget: impl Fn(u32) -> Vec<f64>,
    samples: impl Fn(u32) -> u64,
) -> Result<DataFrame> {
    cell_stats_of(ds, chunks, budget, samples, false, Groups::default())
}

/// [`cell_stats`]; with `design` (a dataset run with `sensitivity = true`), of the A and B rows
/// alone; with the columns of `groups` (a watched dataset's closest approaches and violations).
pub fn cell_stats_of(
    ds: &Dataset,
    chunks: &[u64],
    budget: impl Fn(u32) -> Vec<f64>,
    samples: impl Fn(u32) -> u64,
    design: bool,
    groups: Groups,
) -> Result<DataFrame> {
    let mut cells: Vec<Cell> = Vec::new();
    let ok = Status::Ok.as_str();
    let quantiled = if groups.safety { 4 } else { 2 };
    stream(ds, chunks, &first_columns(groups, design), |part| {
        let keep = summarized(part, design)?;
        let id = part.column(runs::CELL.name)?.u32()?.clone();
        let status = part.column(runs::STATUS.name)?.str()?.clone();
        let (ideal, mismatch, burn) = (
            f64_col(part, runs::DV_IDEAL_MPS.name)?,
            f64_col(part, runs::DV_MISMATCH_MPS.name)?,
            f64_col(part, runs::DV_MAX_MPS.name)?,
        );
        let values: Vec<Vec<Option<f64>>> = QUANTILED[..quantiled]
            .iter()
            .map(|q| f64_col(part, q.column))
            .collect::<Result<_>>()?;
        let flags: Vec<Vec<Option<bool>>> = if groups.safety {
            FLAGS
                .iter()
                .map(|f| Ok(part.column(f)?.bool()?.iter().collect()))
                .collect::<Result<_>>()?
        } else {
            vec![]
        };
        for i in 0..part.height() {
            if !keep[i] {
                continue;
            }
            let c = id.get(i).unwrap_or(0);
            if cells.last().is_none_or(|l| l.id != c) {
                if let Some(prev) = cells.last_mut().filter(|p| !p.large) {
                    prev.settle_small();
                }
                let budgets = budget(c);
                cells.push(Cell {
                    id: c,
                    large: samples(c) > HOLD,
                    n_over: vec![0; budgets.len()],
                    budgets,
                    q: vec![Column1::default(); quantiled],
                    ..Default::default()
                });
            }
            let cell = cells.last_mut().expect("a cell");
            let hold = !cell.large;
            cell.n += 1;
            let st = status.get(i);
            if st != Some(ok) {
                cell.n_failed += 1;
                if cell.first_failure.is_none() {
                    cell.first_failure = st.map(str::to_string);
                }
            }
            for (col, v) in cell.q.iter_mut().zip(&values) {
                if let Some(x) = v[i] {
                    col.add(x, hold);
                }
            }
            if let Some(x) = values[DV][i] {
                for (b, n) in cell.budgets.iter().zip(&mut cell.n_over) {
                    *n += u64::from(x > *b);
                }
            }
            if let Some(x) = ideal[i] {
                cell.ideal.add(x);
            }
            if let Some(x) = mismatch[i] {
                cell.mismatch.add(x);
            }
            if let Some(x) = burn[i] {
                cell.burn_max = Some(cell.burn_max.map_or(x, |m: f64| m.max(x)));
            }
            for (tally, flag) in cell.flags.iter_mut().zip(&flags) {
                if let Some(b) = flag[i] {
                    tally.0 += u64::from(b);
                    tally.1 += 1;
                }
            }
        }
        Ok(())
    })?;
    if let Some(last) = cells.last_mut().filter(|c| !c.large) {
        last.settle_small();
    }
    if cells.iter().any(|c| c.large) {
        large_cells(ds, chunks, &mut cells, quantiled, design)?;
    }
    frame(&cells, groups)
}

/// The three further passes of the large cells: histograms, wanted bins, deviations from the median.
fn large_cells(
    ds: &Dataset,
    chunks: &[u64],
    cells: &mut [Cell],
    quantiled: usize,
    design: bool,
) -> Result<()> {
    let index: BTreeMap<u32, usize> = cells
        .iter()
        .enumerate()
        .filter(|(_, c)| c.large)
        .map(|(i, c)| (c.id, i))
        .collect();
    for i in index.values() {
        for col in &mut cells[*i].q {
            col.hist = vec![0; BINS];
        }
    }
    let columns = again_columns(quantiled, design);
    // Pass 2 fills the histograms, pass 3 holds the wanted bins' values, pass 4 tallies |x − median|.
    for pass in 2..=4 {
        stream(ds, chunks, &columns, |part| {
            let keep = summarized(part, design)?;
            let id = part.column(runs::CELL.name)?.u32()?.clone();
            let values: Vec<Vec<Option<f64>>> = QUANTILED[..quantiled]
                .iter()
                .map(|q| f64_col(part, q.column))
                .collect::<Result<_>>()?;
            for r in 0..part.height() {
                let Some(&i) = id.get(r).and_then(|c| index.get(&c)).filter(|_| keep[r]) else {
                    continue;
                };
                let cell = &mut cells[i];
                for (col, v) in cell.q.iter_mut().zip(&values) {
                    let Some(x) = v[r] else { continue };
                    let b = col.bin(x);
                    match pass {
                        2 => col.hist[b] += 1,
                        3 if col.wanted.contains_key(&b) => col.held.push(x),
                        _ => {}
                    }
                }
                if pass == 4 {
                    if let (Some(x), Some(med)) = (values[DV][r], cell.median()) {
                        cell.absdev.add((x - med).abs());
                    }
                }
            }
            Ok(())
        })?;
        for i in index.values() {
            for (spec, col) in QUANTILED.iter().zip(&mut cells[*i].q) {
                let rk = ranks(col.moments.n, spec.qs, spec.median);
                match pass {
                    2 => col.want(&rk),
                    // Each bin's values in order, bins in order: sorting all of them does both.
                    3 => col.settle(&rk, true),
                    _ => {}
                }
            }
        }
    }
    Ok(())
}

/// The counts of a cell's `ok` runs over each of its budgets (a list, in the budgets' order): a
/// column of the frame [`cell_stats`] gives, which the summary turns into `p_over_budget` and its
/// interval for each budget.
pub const N_OVER_BUDGET: &str = "n_over_budget";

/// The cells' statistics as the summary's columns.
fn frame(cells: &[Cell], groups: Groups) -> Result<DataFrame> {
    use summary as s;
    let f = |g: &dyn Fn(&Cell) -> Option<f64>| cells.iter().map(g).collect::<Vec<Option<f64>>>();
    let u = |g: &dyn Fn(&Cell) -> u64| cells.iter().map(g).collect::<Vec<u64>>();
    let some = |n: u64, x: f64| (n > 0).then_some(x);
    let col = |c: schema::Column, v: Vec<Option<f64>>| Column::new(c.name.into(), v);
    let mut cols = vec![
        Column::new(
            s::CELL.name.into(),
            cells.iter().map(|c| c.id).collect::<Vec<u32>>(),
        ),
        Column::new(s::N.name.into(), u(&|c| c.n)),
        Column::new(s::N_FAILED.name.into(), u(&|c| c.n_failed)),
        Column::new(s::N_OK.name.into(), u(&|c| c.q[DV].moments.n)),
        col(s::DV_MEAN_MPS, f(&|c| c.q[DV].moments.mean())),
        col(s::DV_STD_MPS, f(&|c| c.q[DV].moments.std())),
        col(s::DV_MIN_MPS, f(&|c| some(c.q[DV].moments.n, c.q[DV].min))),
        col(s::DV_P05_MPS, f(&|c| c.q[DV].quantile(0.05))),
        col(s::DV_P50_MPS, f(&|c| c.q[DV].quantile(0.5))),
        col(s::DV_P95_MPS, f(&|c| c.q[DV].quantile(0.95))),
        col(s::DV_MAX_MPS, f(&|c| some(c.q[DV].moments.n, c.q[DV].max))),
        col(s::DV_ABSDEV_MEAN_MPS, f(&|c| c.absdev.mean())),
        col(s::DV_ABSDEV_STD_MPS, f(&|c| c.absdev.std())),
        col(s::DV_IDEAL_MEAN_MPS, f(&|c| c.ideal.mean())),
        col(s::DV_MISMATCH_MEAN_MPS, f(&|c| c.mismatch.mean())),
        col(s::DV_MISMATCH_STD_MPS, f(&|c| c.mismatch.std())),
        col(s::DV_BURN_MAX_MPS, f(&|c| c.burn_max)),
        col(s::MISS_MEAN_M, f(&|c| c.q[MISS].moments.mean())),
        col(s::MISS_STD_M, f(&|c| c.q[MISS].moments.std())),
        col(s::MISS_P95_M, f(&|c| c.q[MISS].quantile(0.95))),
        col(
            s::MISS_MAX_M,
            f(&|c| some(c.q[MISS].moments.n, c.q[MISS].max)),
        ),
        {
            let l: ListChunked = cells
                .iter()
                .map(|c| Some(Series::new(PlSmallStr::EMPTY, c.n_over.as_slice())))
                .collect();
            l.into_series()
                .with_name(N_OVER_BUDGET.into())
                .into_column()
        },
        Column::new(
            s::FIRST_FAILURE.name.into(),
            cells
                .iter()
                .map(|c| c.first_failure.clone())
                .collect::<Vec<Option<String>>>(),
        ),
        col(s::DV_P05_CI95_LOW_MPS, f(&|c| c.q[DV].quantile_ci(0.05).0)),
        col(s::DV_P05_CI95_HIGH_MPS, f(&|c| c.q[DV].quantile_ci(0.05).1)),
        col(s::DV_P50_CI95_LOW_MPS, f(&|c| c.q[DV].quantile_ci(0.5).0)),
        col(s::DV_P50_CI95_HIGH_MPS, f(&|c| c.q[DV].quantile_ci(0.5).1)),
        col(s::DV_P95_CI95_LOW_MPS, f(&|c| c.q[DV].quantile_ci(0.95).0)),
        col(s::DV_P95_CI95_HIGH_MPS, f(&|c| c.q[DV].quantile_ci(0.95).1)),
        col(
            s::MISS_P95_CI95_LOW_M,
            f(&|c| c.q[MISS].quantile_ci(0.95).0),
        ),
        col(
            s::MISS_P95_CI95_HIGH_M,
            f(&|c| c.q[MISS].quantile_ci(0.95).1),
        ),
    ];
    if groups.safety {
        cols.extend(safety_columns(cells));
    }
    Ok(DataFrame::new(cells.len(), cols)?)
}

/// A watched dataset's summary columns: each zone's share of violations with its Clopper–Pearson
/// interval, and the near tail of the closest approaches with its order-statistic interval.
fn safety_columns(cells: &[Cell]) -> Vec<Column> {
    use schema::summary_safety as s;
    let f = |g: &dyn Fn(&Cell) -> Option<f64>| cells.iter().map(g).collect::<Vec<Option<f64>>>();
    let col = |c: schema::Column, v: Vec<Option<f64>>| Column::new(c.name.into(), v);
    let mut out = Vec::new();
    let shares = [
        (
            s::P_KEEP_OUT_VIOLATION,
            s::P_KEEP_OUT_VIOLATION_CI95_LOW,
            s::P_KEEP_OUT_VIOLATION_CI95_HIGH,
        ),
        (
            s::P_ELLIPSOID_VIOLATION,
            s::P_ELLIPSOID_VIOLATION_CI95_LOW,
            s::P_ELLIPSOID_VIOLATION_CI95_HIGH,
        ),
        (
            s::P_CORRIDOR_VIOLATION,
            s::P_CORRIDOR_VIOLATION_CI95_LOW,
            s::P_CORRIDOR_VIOLATION_CI95_HIGH,
        ),
        (
            s::P_SPEED_VIOLATION,
            s::P_SPEED_VIOLATION_CI95_LOW,
            s::P_SPEED_VIOLATION_CI95_HIGH,
        ),
        (
            s::P_ABORT_VIOLATION,
            s::P_ABORT_VIOLATION_CI95_LOW,
            s::P_ABORT_VIOLATION_CI95_HIGH,
        ),
    ];
    for (k, (p, lo, hi)) in shares.into_iter().enumerate() {
        let share = |c: &Cell| {
            let (v, n) = c.flags[k];
            clopper_pearson(v, n).map(|(l, h)| (v as f64 / n as f64, l, h))
        };
        out.push(col(p, f(&|c| share(c).map(|x| x.0))));
        out.push(col(lo, f(&|c| share(c).map(|x| x.1))));
        out.push(col(hi, f(&|c| share(c).map(|x| x.2))));
    }
    let tails = [
        (
            RANGE,
            s::RANGE_MIN_P05_M,
            s::RANGE_MIN_P05_CI95_LOW_M,
            s::RANGE_MIN_P05_CI95_HIGH_M,
            s::RANGE_MIN_MIN_M,
        ),
        (
            ABORT_RANGE,
            s::ABORT_RANGE_MIN_P05_M,
            s::ABORT_RANGE_MIN_P05_CI95_LOW_M,
            s::ABORT_RANGE_MIN_P05_CI95_HIGH_M,
            s::ABORT_RANGE_MIN_MIN_M,
        ),
    ];
    for (j, p05, lo, hi, min) in tails {
        out.push(col(p05, f(&|c| c.q[j].quantile(0.05))));
        out.push(col(lo, f(&|c| c.q[j].quantile_ci(0.05).0)));
        out.push(col(hi, f(&|c| c.q[j].quantile_ci(0.05).1)));
        out.push(col(
            min,
            f(&|c| (c.q[j].moments.n > 0).then_some(c.q[j].min)),
        ));
    }
    out
}
