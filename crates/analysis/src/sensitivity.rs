//! The error budget: variance-based sensitivity (Sobol) indices of a cell's Δv and miss per random
//! source, from the runs of the Saltelli design (`sensitivity = true`, see `manifest::Design`).
//!
//! For base sample j, f_A, f_B and f_ABi (A with source i's stream from B); V the variance and f̄ the
//! mean of the 2N values of A and B. First order (Saltelli et al. 2010, its f_B centred):
//! S_i = mean((f_B − f̄) (f_ABi − f_A)) / V. Total
//! (Jansen 1999): ST_i = mean((f_A − f_ABi)²) / (2 V). Intervals: the half-width of the bootstrap's
//! 95 % percentile interval, base samples resampled with replacement.

use crate::error::Result;
use polars::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rpod_engine::dataset::Dataset;
use rpod_engine::manifest::Manifest;
use rpod_engine::record::Status;
use rpod_engine::schema::{runs, summary};
use std::collections::BTreeMap;

/// Bootstrap resamples an interval is taken from.
pub const RESAMPLES: usize = 1000;

/// One source's indices, with their 95 % intervals' half-widths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Indices {
    /// First-order index S_i.
    pub first_order: f64,
    /// Total index ST_i.
    pub total: f64,
    /// Half-width of S_i's bootstrap 95 % interval.
    pub first_order_ci95: f64,
    /// Half-width of ST_i's bootstrap 95 % interval.
    pub total_ci95: f64,
}

/// The point estimates over the base samples `idx` (each index a base sample).
fn estimate(a: &[f64], b: &[f64], ab: &[Vec<f64>], idx: &[usize], out: &mut [(f64, f64)]) {
    let n = idx.len() as f64;
    let mean = idx.iter().map(|&j| a[j] + b[j]).sum::<f64>() / (2.0 * n);
    let dev2 = |x: f64| (x - mean) * (x - mean);
    let var = idx.iter().map(|&j| dev2(a[j]) + dev2(b[j])).sum::<f64>() / (2.0 * n - 1.0);
    // An output that does not vary has no budget to apportion.
    let var = if var > 0.0 { var } else { f64::NAN };
    for (i, abi) in ab.iter().enumerate() {
        let (mut first, mut total) = (0.0, 0.0);
        for &j in idx {
            // Centred: the same expectation (f_ABi − f_A has mean zero), but without the mean's
            // square in the estimator's variance, which swamps it where the mean is far above the
            // spread (a Δv of 8 m/s ± 0.1).
            first += (b[j] - mean) * (abi[j] - a[j]);
            total += (a[j] - abi[j]) * (a[j] - abi[j]);
        }
        out[i] = (first / n / var, total / (2.0 * n) / var);
    }
}

/// The Sobol indices of the k sources from the design's outputs: `a`, `b` and each `ab[i]` hold one
/// value a base sample. Bootstrap intervals from `resamples` resamples drawn from `seed`.
pub fn sobol(a: &[f64], b: &[f64], ab: &[Vec<f64>], resamples: usize, seed: u64) -> Vec<Indices> {
    let n = a.len();
    let k = ab.len();
    let all: Vec<usize> = (0..n).collect();
    let mut point = vec![(0.0, 0.0); k];
    estimate(a, b, ab, &all, &mut point);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draws: Vec<Vec<(f64, f64)>> = vec![Vec::with_capacity(resamples); k];
    let mut idx = vec![0usize; n];
    let mut one = vec![(0.0, 0.0); k];
    for _ in 0..resamples {
        for j in idx.iter_mut() {
            *j = rng.random_range(0..n);
        }
        estimate(a, b, ab, &idx, &mut one);
        for (d, o) in draws.iter_mut().zip(&one) {
            d.push(*o);
        }
    }
    let half = |mut v: Vec<f64>| -> f64 {
        v.retain(|x| x.is_finite());
        if v.len() < 2 {
            return f64::NAN;
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v[((p * (v.len() - 1) as f64).round()) as usize];
        (q(0.975) - q(0.025)) / 2.0
    };
    point
        .iter()
        .zip(draws)
        .map(|(&(first_order, total), d)| Indices {
            first_order,
            total,
            first_order_ci95: half(d.iter().map(|x| x.0).collect()),
            total_ci95: half(d.iter().map(|x| x.1).collect()),
        })
        .collect()
}

/// The outputs the budget apportions.
pub const OUTPUTS: [&str; 2] = [runs::DV_TOTAL_MPS.name, runs::MISS_M.name];

/// One cell's design rows as read: by base sample, each row's outputs (None: failed or absent).
type Rows = BTreeMap<u64, Vec<Option<[f64; 2]>>>;

/// The budget of every cell under the design: `sensitivity.parquet`'s rows.
pub fn budget(m: &Manifest, ds: &Dataset) -> Result<DataFrame> {
    if !m.sensitivity {
        return Err(rpod_engine::error::InputError::new(format!(
            "{}: its manifest has no `sensitivity = true`, so its runs are not a Saltelli design",
            ds.root.display()
        ))
        .for_key("DIR")
        .into());
    }
    let spans = m.spans();
    let scenario_of = |cell: u32| {
        let sc = spans.partition_point(|sp| sp.first_cell <= u64::from(cell)) - 1;
        &m.scenarios[sc]
    };
    let mut cells: BTreeMap<u32, Rows> = BTreeMap::new();
    let names = [
        runs::CELL.name,
        runs::STATUS.name,
        runs::SAMPLE.name,
        runs::DV_TOTAL_MPS.name,
        runs::MISS_M.name,
    ];
    for c in ds.sound_chunks()? {
        let part = super::table::read_parquet_columns(&ds.part_path(c), &names)?;
        let cell = part.column(runs::CELL.name)?.u32()?.clone();
        let status = part.column(runs::STATUS.name)?.str()?.clone();
        let sample = part.column(runs::SAMPLE.name)?.u64()?.clone();
        let dv = part.column(runs::DV_TOTAL_MPS.name)?.f64()?.clone();
        let miss = part.column(runs::MISS_M.name)?.f64()?.clone();
        for i in 0..part.height() {
            let (Some(cell), Some(sample)) = (cell.get(i), sample.get(i)) else {
                continue;
            };
            let Some(d) = &scenario_of(cell).design else {
                continue;
            };
            // The row's base sample and its place in it: A, B, then the sources in order.
            let (j, row) = (sample / d.rows(), (sample % d.rows()) as usize);
            let ok = status.get(i) == Some(Status::Ok.as_str());
            let v = match (ok, dv.get(i), miss.get(i)) {
                (true, Some(x), Some(y)) if x.is_finite() && y.is_finite() => Some([x, y]),
                _ => None,
            };
            let rows = cells.entry(cell).or_default();
            rows.entry(j)
                .or_insert_with(|| vec![None; d.rows() as usize])[row] = v;
        }
    }
    let mut out = Columns::default();
    for (cell, rows) in &cells {
        let sc = scenario_of(*cell);
        let d = sc.design.as_ref().expect("a design cell");
        let complete: Vec<Vec<[f64; 2]>> = rows
            .values()
            .filter_map(|r| r.iter().copied().collect::<Option<Vec<_>>>())
            .collect();
        if complete.len() < 2 {
            continue;
        }
        for (o, output) in OUTPUTS.iter().enumerate() {
            let col = |r: usize| -> Vec<f64> { complete.iter().map(|s| s[r][o]).collect() };
            let ab: Vec<Vec<f64>> = (0..d.sources.len()).map(|i| col(i + 2)).collect();
            let seed = m.seed ^ (u64::from(*cell) << 8) ^ o as u64;
            let idx = sobol(&col(0), &col(1), &ab, RESAMPLES, seed);
            for (source, ix) in d.sources.iter().zip(idx) {
                out.push(
                    *cell,
                    sc.index as u32,
                    output,
                    source.name(),
                    complete.len(),
                    ix,
                );
            }
        }
    }
    out.frame()
}

/// `sensitivity.parquet`'s columns as they are gathered.
#[derive(Default)]
struct Columns {
    cell: Vec<u32>,
    scenario: Vec<u32>,
    output: Vec<&'static str>,
    source: Vec<&'static str>,
    n: Vec<u32>,
    first_order: Vec<f64>,
    total: Vec<f64>,
    first_order_ci95: Vec<f64>,
    total_ci95: Vec<f64>,
}

impl Columns {
    fn push(
        &mut self,
        cell: u32,
        scenario: u32,
        output: &'static str,
        source: &'static str,
        n: usize,
        ix: Indices,
    ) {
        self.cell.push(cell);
        self.scenario.push(scenario);
        self.output.push(output);
        self.source.push(source);
        self.n.push(n as u32);
        self.first_order.push(ix.first_order);
        self.total.push(ix.total);
        self.first_order_ci95.push(ix.first_order_ci95);
        self.total_ci95.push(ix.total_ci95);
    }

    fn frame(self) -> Result<DataFrame> {
        let h = self.cell.len();
        Ok(DataFrame::new(
            h,
            vec![
                Column::new(runs::CELL.name.into(), self.cell),
                Column::new(runs::SCENARIO.name.into(), self.scenario),
                Column::new("output".into(), self.output),
                Column::new("source".into(), self.source),
                Column::new(summary::N.name.into(), self.n),
                Column::new("first_order".into(), self.first_order),
                Column::new("total".into(), self.total),
                Column::new("first_order_ci95".into(), self.first_order_ci95),
                Column::new("total_ci95".into(), self.total_ci95),
            ],
        )?)
    }
}

/// The budget joined with the summary's description of each cell (maneuver, size, burns, ...), where
/// the dataset has a summary.
pub fn with_cells(budget: DataFrame, summary: Option<&DataFrame>) -> Result<DataFrame> {
    let Some(s) = summary else {
        return Ok(budget);
    };
    let wanted: Vec<&str> = [
        runs::CELL.name,
        runs::MANEUVER.name,
        runs::GUIDANCE.name,
        runs::TRUTH.name,
        runs::ALTITUDE_KM.name,
        runs::SIZE_KM.name,
        runs::START_X_KM.name,
        runs::START_Y_KM.name,
        runs::START_Z_KM.name,
        runs::IMPULSES.name,
        runs::SPAN_S.name,
    ]
    .into_iter()
    .filter(|c| s.column(c).is_ok())
    .collect();
    super::table::join_on(&budget, &s.select(wanted)?, runs::CELL.name, false)
}

/// Builds the budget of the dataset's cells with their description, writes `sensitivity.parquet`,
/// and returns it.
pub fn write_budget(m: &Manifest, ds: &Dataset) -> Result<DataFrame> {
    let b = budget(m, ds)?;
    let summary = ds
        .summary_path()
        .exists()
        .then(|| super::table::read_parquet(&ds.summary_path()))
        .transpose()?;
    let mut df = with_cells(b, summary.as_ref())?;
    rpod_engine::dataset::write_frame(&ds.sensitivity_path(), &mut df)?;
    Ok(df)
}

/// The budget ranked, cell by cell and output by output: sources by total index, largest first.
pub fn ranked_text(df: &DataFrame) -> Result<String> {
    use super::table::{f64s, strings};
    use std::fmt::Write;
    let mut text = String::new();
    let (cell, output, source) = (
        f64s(df, runs::CELL.name)?,
        strings(df, "output")?,
        strings(df, "source")?,
    );
    let (s1, st, s1c, stc) = (
        f64s(df, "first_order")?,
        f64s(df, "total")?,
        f64s(df, "first_order_ci95")?,
        f64s(df, "total_ci95")?,
    );
    let (maneuver, size, impulses, n) = (
        strings(df, runs::MANEUVER.name)?,
        f64s(df, runs::SIZE_KM.name)?,
        f64s(df, runs::IMPULSES.name)?,
        f64s(df, summary::N.name)?,
    );
    let start = [
        f64s(df, runs::START_X_KM.name)?,
        f64s(df, runs::START_Y_KM.name)?,
        f64s(df, runs::START_Z_KM.name)?,
    ];
    let mut groups: BTreeMap<(u64, String), Vec<usize>> = BTreeMap::new();
    for i in 0..df.height() {
        let key = (
            cell[i].unwrap_or(0.0) as u64,
            output[i].clone().unwrap_or_default(),
        );
        groups.entry(key).or_default().push(i);
    }
    let fmt = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
    for ((c, out), mut rows) in groups {
        let i0 = rows[0];
        rows.sort_by(|a, b| {
            st[*b]
                .unwrap_or(f64::NAN)
                .total_cmp(&st[*a].unwrap_or(f64::NAN))
        });
        let from = match [start[0][i0], start[1][i0], start[2][i0]] {
            [Some(x), Some(y), Some(z)] => format!(" from [{x}, {y}, {z}] km"),
            _ => String::new(),
        };
        let _ = writeln!(
            text,
            "cell {c} {}{}{from}{} — {out} (n = {}):",
            maneuver[i0].as_deref().unwrap_or(""),
            size[i0].map_or(String::new(), |s| format!(" {s} km")),
            impulses[i0].map_or(String::new(), |k| format!(", {k} burns")),
            n[i0].unwrap_or(0.0)
        );
        for (rank, i) in rows.iter().enumerate() {
            let _ = writeln!(
                text,
                "  {}. {:<24} first order {} ± {}   total {} ± {}",
                rank + 1,
                source[*i].as_deref().unwrap_or(""),
                fmt(s1[*i]),
                fmt(s1c[*i]),
                fmt(st[*i]),
                fmt(stc[*i])
            );
        }
    }
    Ok(text)
}
