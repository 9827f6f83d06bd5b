//! One column of a cell as the summary streams it: moments and extremes as the rows go by, and the
//! order statistics its quantiles and their intervals need, from the values held (a small cell's
//! all, a large one's wanted bins).

use super::BINS;
use rpod_engine::stats::{Moments, quantile_ci_ranks};
use std::collections::BTreeMap;

/// One column of a cell: its moments and extremes, and what its quantiles need.
#[derive(Clone, Debug, Default)]
pub(super) struct Column1 {
    pub(super) moments: Moments,
    pub(super) min: f64,
    pub(super) max: f64,
    /// A small cell's values, or a large cell's values in the wanted bins.
    pub(super) held: Vec<f64>,
    /// A large cell's histogram.
    pub(super) hist: Vec<u64>,
    /// A large cell's wanted bins, each with the rank (0-based) of its first value.
    pub(super) wanted: BTreeMap<usize, u64>,
    /// The order statistics found, by rank (0-based).
    order: BTreeMap<u64, f64>,
}

impl Column1 {
    pub(super) fn add(&mut self, x: f64, hold: bool) {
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

    pub(super) fn bin(&self, x: f64) -> usize {
        let w = self.max - self.min;
        if !(w > 0.0) {
            return 0;
        }
        (((x - self.min) / w * BINS as f64) as usize).min(BINS - 1)
    }

    /// Places `ranks` in the histogram's bins: the bins whose values the next pass holds.
    pub(super) fn want(&mut self, ranks: &[u64]) {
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
    pub(super) fn settle(&mut self, ranks: &[u64], large: bool) {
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
    pub(super) fn quantile(&self, q: f64) -> Option<f64> {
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
    pub(super) fn quantile_ci(&self, q: f64) -> (Option<f64>, Option<f64>) {
        let (r, s) = quantile_ci_ranks(self.moments.n, q);
        let at = |rank: Option<u64>| rank.and_then(|k| self.order.get(&(k - 1)).copied());
        (at(r), at(s))
    }
}

/// The ranks (0-based) a column's quantiles `qs` and their intervals need, of `n` values.
pub(super) fn ranks(n: u64, qs: &[f64], median: bool) -> Vec<u64> {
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
