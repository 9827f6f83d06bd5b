//! Sampling that stops on precision: a cell under a stopping rule runs batch by batch, and after each
//! batch from the second on its mean Δv's Student-t 95 % half-width is compared with the asked
//! fraction of the mean. The tally is kept in sample order, batch by batch, the same whether the
//! batches were just computed or are read back from their parts (a resume, another shard, the
//! summary), so every reader reaches the same decision bit for bit.

use crate::manifest::Stopping;
use crate::stats::{Moments, mean_ci95};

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
        self.batches >= 2 && self.ci95_mps() <= rule.ci95_rel * self.dv.running_mean().abs()
    }

    /// Whether the cell runs no further batch: converged, or at `max`.
    pub fn finished(&self, rule: &Stopping) -> bool {
        self.converged(rule) || self.batches >= rule.max_batches()
    }
}
