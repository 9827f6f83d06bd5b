//! How a manifest's runs are cut into part files. Runs of scenarios with a fixed sample count are cut
//! into parts of [`CHUNK_RUNS`] consecutive global indices, each stretch of such scenarios together
//! (so a manifest without a stopping rule is cut exactly as `chunk * CHUNK_RUNS`). A scenario with a
//! stopping rule reserves `max` runs a cell and has one part a cell and batch, numbered cell by
//! cell; the parts past where a cell stopped are never written.

use super::CHUNK_RUNS;
use crate::manifest::{Manifest, Stopping};
use std::ops::Range;

/// The parts of a manifest's dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    segments: Vec<Segment>,
}

#[derive(Clone, Debug, PartialEq)]
struct Segment {
    first_chunk: u64,
    chunks: u64,
    first_run: u64,
    runs: u64,
    /// A scenario with a stopping rule: its first cell and rule.
    batched: Option<(u64, Stopping)>,
}

/// One part of a scenario with a stopping rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block {
    /// The cell, counted across the manifest.
    pub cell: u64,
    /// The batch, from 0.
    pub batch: u64,
    /// The cell's rule.
    pub rule: Stopping,
}

impl Layout {
    /// The parts of `m`'s dataset.
    pub fn of(m: &Manifest) -> Layout {
        let mut segments: Vec<Segment> = Vec::new();
        let mut first_chunk = 0;
        for (sc, sp) in m.scenarios.iter().zip(m.spans()) {
            let runs = sp.cells * sp.samples;
            match sc.stopping {
                Some(rule) => {
                    let chunks = sp.cells * rule.max_batches();
                    segments.push(Segment {
                        first_chunk,
                        chunks,
                        first_run: sp.first_run,
                        runs,
                        batched: Some((sp.first_cell, rule)),
                    });
                    first_chunk += chunks;
                }
                None => {
                    if let Some(last) = segments.last_mut().filter(|s| s.batched.is_none()) {
                        last.runs += runs;
                        first_chunk -= last.chunks;
                        last.chunks = last.runs.div_ceil(CHUNK_RUNS);
                        first_chunk += last.chunks;
                    } else {
                        let chunks = runs.div_ceil(CHUNK_RUNS);
                        segments.push(Segment {
                            first_chunk,
                            chunks,
                            first_run: sp.first_run,
                            runs,
                            batched: None,
                        });
                        first_chunk += chunks;
                    }
                }
            }
        }
        Layout { segments }
    }

    /// Parts the dataset has at most.
    pub fn chunk_count(&self) -> u64 {
        self.segments.last().map_or(0, |s| s.first_chunk + s.chunks)
    }

    fn segment(&self, chunk: u64) -> &Segment {
        let i = self.segments.partition_point(|s| s.first_chunk <= chunk) - 1;
        &self.segments[i]
    }

    /// The global runs of part `chunk`.
    pub fn chunk_range(&self, chunk: u64) -> Range<u64> {
        let s = self.segment(chunk);
        let k = chunk - s.first_chunk;
        match s.batched {
            None => s.first_run + k * CHUNK_RUNS..s.first_run + ((k + 1) * CHUNK_RUNS).min(s.runs),
            Some((_, rule)) => {
                let (local, b) = (k / rule.max_batches(), k % rule.max_batches());
                let first = s.first_run + local * rule.max;
                first + b * rule.batch..first + ((b + 1) * rule.batch).min(rule.max)
            }
        }
    }

    /// The cell and batch of part `chunk`, where its scenario has a stopping rule.
    pub fn block(&self, chunk: u64) -> Option<Block> {
        let s = self.segment(chunk);
        let (first_cell, rule) = s.batched?;
        let k = chunk - s.first_chunk;
        Some(Block {
            cell: first_cell + k / rule.max_batches(),
            batch: k % rule.max_batches(),
            rule,
        })
    }

    /// The part of `cell`'s batch `batch` (a cell of a scenario with a stopping rule).
    pub fn chunk_of(&self, cell: u64, batch: u64) -> Option<u64> {
        self.segments.iter().find_map(|s| {
            let (first_cell, rule) = s.batched?;
            let cells = s.chunks / rule.max_batches();
            (first_cell..first_cell + cells)
                .contains(&cell)
                .then(|| s.first_chunk + (cell - first_cell) * rule.max_batches() + batch)
        })
    }

    /// The stopping rule of `cell`, where it has one.
    pub fn rule_of(&self, cell: u64) -> Option<Stopping> {
        self.chunk_of(cell, 0)
            .and_then(|c| self.block(c))
            .map(|b| b.rule)
    }

    /// The cells under a stopping rule, each with its rule.
    pub fn batched_cells(&self) -> impl Iterator<Item = (u64, Stopping)> + '_ {
        self.segments.iter().flat_map(|s| {
            s.batched.into_iter().flat_map(move |(first_cell, rule)| {
                (first_cell..first_cell + s.chunks / rule.max_batches()).map(move |c| (c, rule))
            })
        })
    }

    /// The parts of scenarios without a stopping rule: every one is written.
    pub fn fixed_chunks(&self) -> impl Iterator<Item = u64> + '_ {
        self.segments
            .iter()
            .filter(|s| s.batched.is_none())
            .flat_map(|s| s.first_chunk..s.first_chunk + s.chunks)
    }

    /// What a shard is dealt by: the part itself, or its cell where a stopping rule runs the cell's
    /// batches one after another.
    pub fn deal_key(&self, chunk: u64) -> u64 {
        self.block(chunk).map_or(chunk, |b| b.cell)
    }

    /// Whether any scenario has a stopping rule.
    pub fn has_batches(&self) -> bool {
        self.segments.iter().any(|s| s.batched.is_some())
    }
}
