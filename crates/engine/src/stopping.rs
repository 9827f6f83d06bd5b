//! Sampling that stops on precision: a cell under a stopping rule runs batch by batch, and after each
//! batch from the second on its mean Δv's Student-t 95 % half-width is compared with the asked
//! fraction of the mean (or a zone's share of violations, its Clopper–Pearson interval with the
//! asked fraction or threshold). The tally is kept in sample order, batch by batch, the same whether the
//! batches were just computed or are read back from their parts (a resume, another shard, the
//! summary), so every reader reaches the same decision bit for bit.

use crate::manifest::{StopOn, Stopping};
use crate::stats::{Moments, clopper_pearson, mean_ci95};

/// A cell's `ok` Δv so far, in sample order, its batches, and where its rule watches a zone's share,
/// how many of its `ok` runs broke the zone among those that had it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    /// Batches added.
    pub batches: u64,
    /// The `ok` runs' Δv.
    pub dv: Moments,
    /// Runs that broke the watched zone.
    pub broke: u64,
    /// Runs that had it.
    pub judged: u64,
}

impl Tally {
    /// Adds one batch's `ok` runs' Δv, in sample order.
    pub fn add_batch(&mut self, dv_mps: impl IntoIterator<Item = f64>) {
        for x in dv_mps {
            self.dv.add(x);
        }
        self.batches += 1;
    }

    /// Adds one batch's `ok` runs' Δv and their violations of the watched zone (`None`: the run
    /// does not have it).
    pub fn add_batch_judged(&mut self, runs: impl IntoIterator<Item = (f64, Option<bool>)>) {
        for (x, broke) in runs {
            self.dv.add(x);
            if let Some(b) = broke {
                self.broke += u64::from(b);
                self.judged += 1;
            }
        }
        self.batches += 1;
    }

    /// The Student-t 95 % half-width of the mean (m/s); NaN below two runs.
    pub fn ci95_mps(&self) -> f64 {
        self.dv
            .std()
            .map_or(f64::NAN, |s| mean_ci95(s, self.dv.n as f64))
    }

    /// Whether the rule is met, from the second batch on: the mean's half-width within `ci95_rel`
    /// of |mean|; or the share's interval within `ci95_rel` of it, or decided against `below`.
    pub fn converged(&self, rule: &Stopping) -> bool {
        if self.batches < 2 {
            return false;
        }
        match rule.on {
            StopOn::MeanDv => self.ci95_mps() <= rule.ci95_rel * self.dv.running_mean().abs(),
            StopOn::Share(_) => {
                let Some((lo, hi)) = clopper_pearson(self.broke, self.judged) else {
                    return false;
                };
                match rule.below {
                    Some(x) => hi < x || lo > x,
                    None => {
                        let p = self.broke as f64 / self.judged as f64;
                        p > 0.0 && 0.5 * (hi - lo) <= rule.ci95_rel * p
                    }
                }
            }
        }
    }

    /// Whether the cell runs no further batch: converged, or at `max`.
    pub fn finished(&self, rule: &Stopping) -> bool {
        self.converged(rule) || self.batches >= rule.max_batches()
    }
}
