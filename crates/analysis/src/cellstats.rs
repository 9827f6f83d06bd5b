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

use crate::error::Result;
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::record::Status;
use rpod_engine::schema::{self, runs, summary};
use rpod_engine::stats::Moments;
use rpod_engine::stats::quantile_ci_ranks;
use std::collections::BTreeMap;

/// Samples a cell may have and still be summarized from memory in one pass.
pub const HOLD: u64 = 1 << 18;

/// Histogram bins of a large cell's column.
const BINS: usize = 4096;

/// The quantiles of Δv, and of the miss distance, the summary gives.
const DV_Q: [f64; 3] = [0.05, 0.5, 0.95];
const MISS_Q: [f64; 1] = [0.95];

/// One column of a cell: its moments and extremes, and what its quantiles need.
#[derive(Clone, Debug, Default)]
struct Column1 {
    moments: Moments,
    min: f64,
    max: f64,
    /// A small cell's values, or a large cell's values in the wanted bins.
    held: Vec<f64>,
    /// A large cell's histogram.
    hist: Vec<u64>,
    /// A large cell's wanted bins, each with the rank (0-based) of its first value.
    wanted: BTreeMap<usize, u64>,
    /// The order statistics found, by rank (0-based).
    order: BTreeMap<u64, f64>,
}

impl Column1 {
    fn add(&mut self, x: f64, hold: bool) {
        if self.moments.n == 0 {
            (self.min, self.max) = (x, x);
        } else {
            self.min = self.min.min(x);
            self.max = self.max.max(x);
        }
        self.moments.add(x);
        if hold {
            self.held.push(x);
        }
    }

    fn bin(&self, x: f64) -> usize {
        let w = self.max - self.min;
        if !(w > 0.0) {
            return 0;
        }
        (((x - self.min) / w * BINS as f64) as usize).min(BINS - 1)
    }

    /// Places `ranks` in the histogram's bins: the bins whose values the next pass holds.
    fn want(&mut self, ranks: &[u64]) {
        let mut first = Vec::with_capacity(BINS);
        let mut cum = 0;
        for c in &self.hist {
            first.push(cum);
            cum += c;
        }
        for &k in ranks {
            let b = first.partition_point(|&f| f <= k) - 1;
            self.wanted.insert(b, first[b]);
        }
        self.hist = Vec::new();
    }

    /// The order statistics of `ranks` from the held values (a small cell's all, or a large one's
    /// wanted bins).
    fn settle(&mut self, ranks: &[u64], large: bool) {
        self.held.sort_by(f64::total_cmp);
        for &k in ranks {
            let v = if large {
                // The held values are the wanted bins' in order; rank k sits in its bin at k − first.
                let mut offset = 0u64;
                let mut found = None;
                for (&b, &first) in &self.wanted {
                    let count = self.held[offset as usize..]
                        .iter()
                        .take_while(|x| self.bin(**x) == b)
                        .count() as u64;
                    if (first..first + count).contains(&k) {
                        found = Some(self.held[(offset + k - first) as usize]);
                        break;
                    }
                    offset += count;
                }
                found.unwrap_or(f64::NAN)
            } else {
                self.held[k as usize]
            };
            self.order.insert(k, v);
        }
        self.held = Vec::new();
    }

    /// The `q` quantile, linear between order statistics.
    fn quantile(&self, q: f64) -> Option<f64> {
        let n = self.moments.n;
        if n == 0 {
            return None;
        }
        let x = q * (n - 1) as f64;
        let (lo, hi) = (x.floor() as u64, x.ceil() as u64);
        let (a, b) = (self.order.get(&lo)?, self.order.get(&hi)?);
        Some(a + (b - a) * (x - lo as f64))
    }

    /// The distribution-free 95 % interval of the `q` quantile.
    fn quantile_ci(&self, q: f64) -> (Option<f64>, Option<f64>) {
        let (r, s) = quantile_ci_ranks(self.moments.n, q);
        let at = |rank: Option<u64>| rank.and_then(|k| self.order.get(&(k - 1)).copied());
        (at(r), at(s))
    }
}

/// The ranks (0-based) a column's quantiles `qs` and their intervals need, of `n` values.
fn ranks(n: u64, qs: &[f64], median: bool) -> Vec<u64> {
    if n == 0 {
        return vec![];
    }
    let mut v = Vec::new();
    let with_median: Vec<f64> = qs.iter().copied().chain(median.then_some(0.5)).collect();
    for q in with_median {
        let x = q * (n - 1) as f64;
        v.extend([x.floor() as u64, x.ceil() as u64]);
        let (r, s) = quantile_ci_ranks(n, q);
        v.extend(r.map(|k| k - 1));
        v.extend(s.map(|k| k - 1));
    }
    v.sort();
    v.dedup();
    v
}

/// One cell's tallies.
#[derive(Clone, Debug, Default)]
struct Cell {
    id: u32,
    large: bool,
    budget: Option<f64>,
    n: u64,
    n_failed: u64,
    first_failure: Option<String>,
    dv: Column1,
    ideal: Moments,
    mismatch: Moments,
    burn_max: Option<f64>,
    miss: Column1,
    n_over_budget: u64,
    absdev: Moments,
}

impl Cell {
    fn median(&self) -> Option<f64> {
        self.dv.quantile(0.5)
    }
    /// Settles a small cell once its rows are all in.
    fn settle_small(&mut self) {
        let (rd, rm) = (
            ranks(self.dv.moments.n, &DV_Q, true),
            ranks(self.miss.moments.n, &MISS_Q, false),
        );
        let dv = std::mem::take(&mut self.dv.held);
        self.dv.held = dv.clone();
        self.dv.settle(&rd, false);
        self.miss.settle(&rm, false);
        if let Some(med) = self.median() {
            for x in dv {
                self.absdev.add((x - med).abs());
            }
        }
    }
}

/// The columns a pass reads (the last only for a dataset of the error budget's design).
const FIRST: [&str; 8] = [
    runs::CELL.name,
    runs::STATUS.name,
    runs::DV_TOTAL_MPS.name,
    runs::DV_IDEAL_MPS.name,
    runs::DV_MISMATCH_MPS.name,
    runs::DV_MAX_MPS.name,
    runs::MISS_M.name,
    runs::SOBOL_MATRIX.name,
];
const AGAIN: [&str; 4] = [
    runs::CELL.name,
    runs::DV_TOTAL_MPS.name,
    runs::MISS_M.name,
    runs::SOBOL_MATRIX.name,
];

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

/// The per-cell statistics of the parts `chunks` of `ds`; `budget` gives each cell's Δv budget and
/// `samples` its (most) samples, which decides whether it is summarized from memory.
pub fn cell_stats(
    ds: &Dataset,
    chunks: &[u64],
    budget: impl Fn(u32) -> Option<f64>,
    samples: impl Fn(u32) -> u64,
) -> Result<DataFrame> {
    cell_stats_of(ds, chunks, budget, samples, false)
}

/// [`cell_stats`]; with `design` (a dataset run with `sensitivity = true`), of the A and B rows alone.
pub fn cell_stats_of(
    ds: &Dataset,
    chunks: &[u64],
    budget: impl Fn(u32) -> Option<f64>,
    samples: impl Fn(u32) -> u64,
    design: bool,
) -> Result<DataFrame> {
    let mut cells: Vec<Cell> = Vec::new();
    let ok = Status::Ok.as_str();
    let (first, again) = if design {
        (&FIRST[..], &AGAIN[..])
    } else {
        (&FIRST[..7], &AGAIN[..3])
    };
    stream(ds, chunks, first, |part| {
        let keep = summarized(part, design)?;
        let id = part.column(runs::CELL.name)?.u32()?.clone();
        let status = part.column(runs::STATUS.name)?.str()?.clone();
        let (dv, ideal, mismatch, burn, miss) = (
            f64_col(part, runs::DV_TOTAL_MPS.name)?,
            f64_col(part, runs::DV_IDEAL_MPS.name)?,
            f64_col(part, runs::DV_MISMATCH_MPS.name)?,
            f64_col(part, runs::DV_MAX_MPS.name)?,
            f64_col(part, runs::MISS_M.name)?,
        );
        for i in 0..part.height() {
            if !keep[i] {
                continue;
            }
            let c = id.get(i).unwrap_or(0);
            if cells.last().is_none_or(|l| l.id != c) {
                if let Some(prev) = cells.last_mut().filter(|p| !p.large) {
                    prev.settle_small();
                }
                cells.push(Cell {
                    id: c,
                    large: samples(c) > HOLD,
                    budget: budget(c),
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
            if let Some(x) = dv[i] {
                cell.dv.add(x, hold);
                if cell.budget.is_some_and(|b| x > b) {
                    cell.n_over_budget += 1;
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
            if let Some(x) = miss[i] {
                cell.miss.add(x, hold);
            }
        }
        Ok(())
    })?;
    if let Some(last) = cells.last_mut().filter(|c| !c.large) {
        last.settle_small();
    }
    if cells.iter().any(|c| c.large) {
        large_cells(ds, chunks, &mut cells, again, design)?;
    }
    frame(&cells)
}

/// The three further passes of the large cells: histograms, wanted bins, deviations from the median.
fn large_cells(
    ds: &Dataset,
    chunks: &[u64],
    cells: &mut [Cell],
    columns: &[&str],
    design: bool,
) -> Result<()> {
    let index: BTreeMap<u32, usize> = cells
        .iter()
        .enumerate()
        .filter(|(_, c)| c.large)
        .map(|(i, c)| (c.id, i))
        .collect();
    for i in index.values() {
        cells[*i].dv.hist = vec![0; BINS];
        cells[*i].miss.hist = vec![0; BINS];
    }
    // Pass 2 fills the histograms, pass 3 holds the wanted bins' values, pass 4 tallies |x − median|.
    for pass in 2..=4 {
        stream(ds, chunks, columns, |part| {
            let keep = summarized(part, design)?;
            let id = part.column(runs::CELL.name)?.u32()?.clone();
            let (dv, miss) = (
                f64_col(part, runs::DV_TOTAL_MPS.name)?,
                f64_col(part, runs::MISS_M.name)?,
            );
            for r in 0..part.height() {
                let Some(&i) = id.get(r).and_then(|c| index.get(&c)).filter(|_| keep[r]) else {
                    continue;
                };
                let cell = &mut cells[i];
                for (col, x) in [(&mut cell.dv, dv[r]), (&mut cell.miss, miss[r])] {
                    let Some(x) = x else { continue };
                    let b = col.bin(x);
                    match pass {
                        2 => col.hist[b] += 1,
                        3 if col.wanted.contains_key(&b) => col.held.push(x),
                        _ => {}
                    }
                }
                if pass == 4 {
                    if let (Some(x), Some(med)) = (dv[r], cell.median()) {
                        cell.absdev.add((x - med).abs());
                    }
                }
            }
            Ok(())
        })?;
        for i in index.values() {
            let cell = &mut cells[*i];
            let (rd, rm) = (
                ranks(cell.dv.moments.n, &DV_Q, true),
                ranks(cell.miss.moments.n, &MISS_Q, false),
            );
            match pass {
                2 => {
                    cell.dv.want(&rd);
                    cell.miss.want(&rm);
                }
                3 => {
                    // Each bin's values in order, bins in order: sorting all of them does both.
                    cell.dv.settle(&rd, true);
                    cell.miss.settle(&rm, true);
                }
                _ => {}
            }
        }
    }
    Ok(())
}

/// The count of a cell's `ok` runs over its budget: a column of the frame [`cell_stats`] gives, which
/// the summary turns into `p_over_budget` and its interval.
pub const N_OVER_BUDGET: &str = "n_over_budget";

/// The cells' statistics as the summary's columns.
fn frame(cells: &[Cell]) -> Result<DataFrame> {
    use summary as s;
    let f = |g: &dyn Fn(&Cell) -> Option<f64>| cells.iter().map(g).collect::<Vec<Option<f64>>>();
    let u = |g: &dyn Fn(&Cell) -> u64| cells.iter().map(g).collect::<Vec<u64>>();
    let some = |n: u64, x: f64| (n > 0).then_some(x);
    let col = |c: schema::Column, v: Vec<Option<f64>>| Column::new(c.name.into(), v);
    let cols = vec![
        Column::new(
            s::CELL.name.into(),
            cells.iter().map(|c| c.id).collect::<Vec<u32>>(),
        ),
        Column::new(s::N.name.into(), u(&|c| c.n)),
        Column::new(s::N_FAILED.name.into(), u(&|c| c.n_failed)),
        Column::new(s::N_OK.name.into(), u(&|c| c.dv.moments.n)),
        col(s::DV_MEAN_MPS, f(&|c| c.dv.moments.mean())),
        col(s::DV_STD_MPS, f(&|c| c.dv.moments.std())),
        col(s::DV_MIN_MPS, f(&|c| some(c.dv.moments.n, c.dv.min))),
        col(s::DV_P05_MPS, f(&|c| c.dv.quantile(DV_Q[0]))),
        col(s::DV_P50_MPS, f(&|c| c.dv.quantile(DV_Q[1]))),
        col(s::DV_P95_MPS, f(&|c| c.dv.quantile(DV_Q[2]))),
        col(s::DV_MAX_MPS, f(&|c| some(c.dv.moments.n, c.dv.max))),
        col(s::DV_ABSDEV_MEAN_MPS, f(&|c| c.absdev.mean())),
        col(s::DV_ABSDEV_STD_MPS, f(&|c| c.absdev.std())),
        col(s::DV_IDEAL_MEAN_MPS, f(&|c| c.ideal.mean())),
        col(s::DV_MISMATCH_MEAN_MPS, f(&|c| c.mismatch.mean())),
        col(s::DV_MISMATCH_STD_MPS, f(&|c| c.mismatch.std())),
        col(s::DV_BURN_MAX_MPS, f(&|c| c.burn_max)),
        col(s::MISS_MEAN_M, f(&|c| c.miss.moments.mean())),
        col(s::MISS_STD_M, f(&|c| c.miss.moments.std())),
        col(s::MISS_P95_M, f(&|c| c.miss.quantile(MISS_Q[0]))),
        col(s::MISS_MAX_M, f(&|c| some(c.miss.moments.n, c.miss.max))),
        Column::new(N_OVER_BUDGET.into(), u(&|c| c.n_over_budget)),
        Column::new(
            s::FIRST_FAILURE.name.into(),
            cells
                .iter()
                .map(|c| c.first_failure.clone())
                .collect::<Vec<Option<String>>>(),
        ),
        col(s::DV_P05_CI95_LOW_MPS, f(&|c| c.dv.quantile_ci(DV_Q[0]).0)),
        col(s::DV_P05_CI95_HIGH_MPS, f(&|c| c.dv.quantile_ci(DV_Q[0]).1)),
        col(s::DV_P50_CI95_LOW_MPS, f(&|c| c.dv.quantile_ci(DV_Q[1]).0)),
        col(s::DV_P50_CI95_HIGH_MPS, f(&|c| c.dv.quantile_ci(DV_Q[1]).1)),
        col(s::DV_P95_CI95_LOW_MPS, f(&|c| c.dv.quantile_ci(DV_Q[2]).0)),
        col(s::DV_P95_CI95_HIGH_MPS, f(&|c| c.dv.quantile_ci(DV_Q[2]).1)),
        col(
            s::MISS_P95_CI95_LOW_M,
            f(&|c| c.miss.quantile_ci(MISS_Q[0]).0),
        ),
        col(
            s::MISS_P95_CI95_HIGH_M,
            f(&|c| c.miss.quantile_ci(MISS_Q[0]).1),
        ),
    ];
    Ok(DataFrame::new(cells.len(), cols)?)
}
