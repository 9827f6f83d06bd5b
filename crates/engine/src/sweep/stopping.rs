//! Sampling that stops on precision: a cell under a stopping rule runs batch by batch, and after each
//! batch from the second on its mean Δv's Student-t 95 % half-width is compared with the asked
//! fraction of the mean. The tally is kept in sample order, batch by batch, the same whether the
//! batches were just computed or are read back from their parts (a resume, another shard, the
//! summary), so every reader reaches the same decision bit for bit.

use crate::dataset::{Dataset, Layout};
use crate::error::Result;
use crate::manifest::Stopping;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};
use std::collections::{BTreeMap, BTreeSet};

/// The `p` quantile of Student's t with `dof` degrees of freedom.
pub fn t_quantile(p: f64, dof: f64) -> f64 {
    if !(dof > 0.0) {
        return f64::NAN;
    }
    if dof > 1e7 {
        return Normal::new(0.0, 1.0).expect("unit normal").inverse_cdf(p);
    }
    StudentsT::new(0.0, 1.0, dof)
        .expect("valid t")
        .inverse_cdf(p)
}

/// Half-width of the 95 % confidence interval of a mean from `n` samples of standard deviation `std`.
pub fn mean_ci95(std: f64, n: f64) -> f64 {
    if n < 2.0 {
        return f64::NAN;
    }
    t_quantile(0.975, n - 1.0) * std / n.sqrt()
}

/// Count, mean and sum of squared deviations, by Welford's update (free of cancellation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// Values added.
    pub n: u64,
    mean: f64,
    m2: f64,
}

impl Moments {
    /// Adds one value.
    pub fn add(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }
    /// The mean, where there is a value.
    pub fn mean(&self) -> Option<f64> {
        (self.n > 0).then_some(self.mean)
    }
    /// The sample standard deviation, where there are two values.
    pub fn std(&self) -> Option<f64> {
        (self.n > 1).then(|| (self.m2 / (self.n - 1) as f64).sqrt())
    }
}

/// A cell's `ok` Δv so far, in sample order, and its batches.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    /// Batches added.
    pub batches: u64,
    /// The `ok` runs' Δv.
    pub dv: Moments,
}

impl Tally {
    /// Adds one batch's `ok` runs' Δv, in sample order.
    pub fn add_batch(&mut self, dv_mps: impl IntoIterator<Item = f64>) {
        for x in dv_mps {
            self.dv.add(x);
        }
        self.batches += 1;
    }

    /// The Student-t 95 % half-width of the mean (m/s); NaN below two runs.
    pub fn ci95_mps(&self) -> f64 {
        self.dv
            .std()
            .map_or(f64::NAN, |s| mean_ci95(s, self.dv.n as f64))
    }

    /// Whether the rule is met: from the second batch on, the half-width within `ci95_rel` of |mean|.
    pub fn converged(&self, rule: &Stopping) -> bool {
        self.batches >= 2 && self.ci95_mps() <= rule.ci95_rel * self.dv.mean.abs()
    }

    /// Whether the cell runs no further batch: converged, or at `max`.
    pub fn finished(&self, rule: &Stopping) -> bool {
        self.converged(rule) || self.batches >= rule.max_batches()
    }
}

/// Where a cell under a stopping rule stands in a dataset.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellProgress {
    /// Its batches present, from the first, in order, up to where it stopped.
    pub tally: Tally,
    /// It runs no further batch.
    pub finished: bool,
    /// It stopped because the rule was met.
    pub converged: bool,
}

/// The progress of every cell under a stopping rule whose deal key `owned` accepts, read from the
/// parts `present` (in order, each batch's `ok` Δv; a cell's batches past a missing one are not read).
pub fn progress(
    ds: &Dataset,
    layout: &Layout,
    present: &BTreeSet<u64>,
    owned: impl Fn(u64) -> bool,
) -> Result<BTreeMap<u64, CellProgress>> {
    let mut out = BTreeMap::new();
    for (cell, rule) in layout.batched_cells() {
        if !owned(cell) {
            continue;
        }
        let mut tally = Tally::default();
        while !tally.finished(&rule) {
            let chunk = layout
                .chunk_of(cell, tally.batches)
                .expect("a batched cell's part");
            if !present.contains(&chunk) {
                break;
            }
            tally.add_batch(ds.read_ok_dv(chunk)?);
        }
        out.insert(
            cell,
            CellProgress {
                tally,
                finished: tally.finished(&rule),
                converged: tally.converged(&rule),
            },
        );
    }
    Ok(out)
}

/// Whether every part of `layout` that will be written is present: every part of the scenarios with
/// a fixed sample count, and every cell under a stopping rule finished. Also the parts present and
/// the cells finished against their totals, for messages.
pub fn completeness(ds: &Dataset, layout: &Layout) -> Result<Completeness> {
    let present = ds.present_chunks()?;
    let fixed: Vec<u64> = layout.fixed_chunks().collect();
    let cells = progress(ds, layout, &present, |_| true)?;
    Ok(Completeness {
        fixed_present: fixed.iter().filter(|c| present.contains(c)).count() as u64,
        fixed_total: fixed.len() as u64,
        cells_finished: cells.values().filter(|p| p.finished).count() as u64,
        cells_total: cells.len() as u64,
        cells,
    })
}

/// What [`completeness`] found.
#[derive(Clone, Debug, Default)]
pub struct Completeness {
    /// Parts of fixed-count scenarios present.
    pub fixed_present: u64,
    /// Parts of fixed-count scenarios in all.
    pub fixed_total: u64,
    /// Cells under a stopping rule that are finished.
    pub cells_finished: u64,
    /// Cells under a stopping rule in all.
    pub cells_total: u64,
    /// Each of those cells' progress.
    pub cells: BTreeMap<u64, CellProgress>,
}

impl Completeness {
    /// Whether the dataset is complete.
    pub fn complete(&self) -> bool {
        self.fixed_present == self.fixed_total && self.cells_finished == self.cells_total
    }

    /// What is there, in words.
    pub fn describe(&self) -> String {
        let mut s = format!(
            "{} of {} parts present",
            self.fixed_present, self.fixed_total
        );
        if self.cells_total > 0 {
            s = format!(
                "{s}, {} of {} cells under a stopping rule finished",
                self.cells_finished, self.cells_total
            );
        }
        s
    }
}
