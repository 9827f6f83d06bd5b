//! How far a dataset has come: the parts present, and each cell under a stopping rule read back from
//! its batches ([`progress`]), so that the sweep, a resume, another shard and the summary reach the
//! same decision, and [`completeness`] says whether every part that will be written is there.

use super::{Dataset, Layout};
use crate::error::Result;
use crate::manifest::StopOn;
use crate::stopping::Tally;
use std::collections::{BTreeMap, BTreeSet};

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
            match rule.on {
                StopOn::MeanDv => tally.add_batch(ds.read_ok_dv(chunk)?),
                StopOn::Share(zone) => tally.add_batch_judged(ds.read_ok_judged(chunk, zone)?),
            }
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
    completeness_with(ds, layout, &ds.present_chunks()?)
}

/// [`completeness`] counting only the parts `present`.
pub fn completeness_with(
    ds: &Dataset,
    layout: &Layout,
    present: &BTreeSet<u64>,
) -> Result<Completeness> {
    let fixed: Vec<u64> = layout.fixed_chunks().collect();
    let cells = progress(ds, layout, present, |_| true)?;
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
