//! The sweep engine: manifest → cells → runs. Runs are computed chunk by chunk on a rayon pool, each
//! chunk in parallel and in run order, and handed to a writer thread that writes it as one part file;
//! memory holds at most a few chunks, however many runs there are. The summary is not built here:
//! the pipeline (`pipeline::run`) finalizes a complete dataset after the sweep.

mod resolve;
pub mod run;
pub mod seeds;
mod worker;

use crate::dataset::{self, Dataset, Layout};
use crate::error::{Conflict, Error, InputError, Interrupted, Result};
use crate::manifest::{Manifest, RunLocation, ScenarioSpan, StopOn};
use crate::record::{RunIds, RunRecord};
use rayon::prelude::*;
use run::{RunJob, Workers};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Shard I of N: the I-th (1-based) of N disjoint slices of the runs. Parts are dealt round-robin, or under a
/// stopping rule their cells ([`Layout::deal_key`]), whose batches run one after another.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// I, 1-based.
    pub index: u64,
    /// N.
    pub count: u64,
}

impl Shard {
    /// The whole sweep as one shard.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` (1-based) of `count`.
    pub fn new(index: u64, count: u64) -> std::result::Result<Shard, InputError> {
        if count == 0 || index == 0 || index > count {
            return Err(InputError::new(format!(
                "shard {index} of {count} does not exist: a shard is I of N with 1 <= I <= N"
            )));
        }
        Ok(Shard { index, count })
    }

    /// `I/N`, as `--shard` (and the Python package's `shard`) write it.
    pub fn parse(s: &str) -> std::result::Result<Shard, InputError> {
        let bad = || InputError::new(format!("`{s}` is not a shard: write I/N with 1 <= I <= N"));
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (i, n): (u64, u64) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        Shard::new(i, n).map_err(|_| bad())
    }

    /// Whether the part or cell of deal key `key` is this shard's.
    pub fn owns(&self, key: u64) -> bool {
        key % self.count == self.index - 1
    }
}

/// How `rpod run` runs a sweep.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The dataset folder.
    pub out: PathBuf,
    /// Overwrite an existing dataset.
    pub force: bool,
    /// Complete an interrupted dataset.
    pub resume: bool,
    /// Compute threads ([`default_threads`] when `None`).
    pub threads: Option<usize>,
    /// The slice of the runs to run.
    pub shard: Shard,
}

/// How a sweep reports its progress, from any of its threads: the command line draws a bar, the
/// Python package its own, a test nothing ([`Silent`]).
pub trait Progress: Sync {
    /// The sweep will fly `runs` runs (with a stopping rule, at most).
    fn start(&self, _runs: u64) {}
    /// `runs` more are flown.
    fn advance(&self, _runs: u64) {}
    /// `runs` fewer will be flown than announced: a cell stopped on its rule.
    fn skip(&self, _runs: u64) {}
    /// The sweep is over.
    fn finish(&self) {}
}

/// No progress shown.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Progress for Silent {}

/// What a sweep did.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Runs in the experiment (with a stopping rule, the most there may be).
    pub runs_total: u64,
    /// Some cells run under a stopping rule, so `runs_total` is a bound.
    pub runs_bounded: bool,
    /// Runs this call wrote.
    pub runs_done: u64,
    /// Runs already there (resumed).
    pub runs_skipped: u64,
    /// Runs written that failed.
    pub failed: u64,
    /// Legs (burns) of the runs that were flown to the end.
    pub legs: u64,
    /// Wall time.
    pub elapsed: Duration,
    /// Whether every part of the dataset is now present (this shard's and the others').
    pub complete: bool,
    /// The damaged files a resume moved aside; their runs were flown again.
    pub healed: Vec<dataset::Healed>,
}

/// Runs a worker computes at a time. A batch's dispersed runs fly side by side in groups of one burn
/// count, so when the burn count is drawn run by run a batch has a partly filled group for each:
/// 512 runs leave few of those (3 % faster than 128 on bench/scale.toml, the same on
/// monte-carlo.toml), and with chunks pipelined (16 batches a chunk) the cores still balance.
const BATCH: u64 = 512;

/// Compute threads when none are asked for: one a core and one more where there are several,
/// so that a core whose thread the writer thread has taken a turn from still has work. Over eight
/// alternated sweeps on 2 cores: one a core a median 9.82 M legs/s, one more 9.94, two a core 9.86.
/// With one core, one.
pub fn default_threads() -> usize {
    match std::thread::available_parallelism().map_or(1, |n| n.get()) {
        1 => 1,
        cores => cores + 1,
    }
}

/// Computes the rows of runs `range`, in order, on the current rayon pool.
pub fn compute_runs(
    m: &Manifest,
    spans: &[ScenarioSpan],
    range: std::ops::Range<u64>,
    progress: &dyn Progress,
) -> Vec<RunRecord> {
    let workers = Workers::default();
    let batches: Vec<Vec<RunRecord>> = batch_ranges(range)
        .into_par_iter()
        .map(|runs| compute_batch(m, spans, runs, &workers, progress))
        .collect();
    concat_into(Vec::new(), batches)
}

/// The runs `range` cut into batches of [`BATCH`].
fn batch_ranges(range: std::ops::Range<u64>) -> Vec<std::ops::Range<u64>> {
    (range.start..range.end)
        .step_by(BATCH as usize)
        .map(|first| first..(first + BATCH).min(range.end))
        .collect()
}

/// The rows of one batch of runs, in order, flown by one of `workers`.
fn compute_batch(
    m: &Manifest,
    spans: &[ScenarioSpan],
    range: std::ops::Range<u64>,
    workers: &Workers,
    progress: &dyn Progress,
) -> Vec<RunRecord> {
    let n = range.end - range.start;
    let runs: Vec<RunJob<'_>> = range
        .map(|r| {
            let at = RunLocation::of(spans, r);
            RunJob {
                scenario: &m.scenarios[at.scenario],
                local_cell: at.local_cell,
                ids: RunIds::at(&at, r),
            }
        })
        .collect();
    let batch = workers.with(|w| w.simulate_many(&runs, m.seed, m.record_burns));
    progress.advance(n);
    batch
}

/// `batches` appended to `rows` (emptied first) one by one (one copy of each), not row by row.
fn concat_into(mut rows: Vec<RunRecord>, batches: Vec<Vec<RunRecord>>) -> Vec<RunRecord> {
    rows.clear();
    rows.reserve(batches.iter().map(Vec::len).sum());
    for b in batches {
        rows.extend(b);
    }
    rows
}

/// Runs computed at once at most: the next parts' batches are queued while a part's last ones are
/// computed, so that no thread of the pool waits at a part's end, and a part's rows are put together
/// off the pool. Two parts of [`dataset::CHUNK_RUNS`]; more parts where they are small batches of
/// cells under a stopping rule, so that those cells run side by side.
const RUNS_IN_FLIGHT: u64 = 2 * dataset::CHUNK_RUNS;

/// One chunk's batches as they are computed.
struct ChunkInFlight {
    batches: Vec<std::sync::Mutex<Option<std::thread::Result<Vec<RunRecord>>>>>,
    missing: std::sync::atomic::AtomicUsize,
    runs: u64,
}

/// Computes the parts in `ready` (of `layout`) on `pool`, and hands each to `deliver` in the order
/// they were queued, as its batches in order, on the calling thread. `deliver` may queue more parts
/// (a cell's next batch), which go first. Stops queuing when `stop` is raised or `deliver` returns
/// false; the parts in flight are finished and delivered. Returns whether `stop` ended it before
/// every part was queued.
#[allow(clippy::too_many_arguments)]
fn compute_chunks(
    pool: &rayon::ThreadPool,
    m: &Manifest,
    spans: &[ScenarioSpan],
    layout: &Layout,
    mut ready: std::collections::VecDeque<u64>,
    progress: &dyn Progress,
    stop: &AtomicBool,
    mut deliver: impl FnMut(u64, Vec<Vec<RunRecord>>, &mut std::collections::VecDeque<u64>) -> bool,
) -> bool {
    use std::sync::Arc;
    // The batch that completes a chunk says so: one message a chunk, not one a batch.
    let (done_tx, done_rx) = std::sync::mpsc::channel::<()>();
    let mut interrupted = false;
    let workers = &Workers::default();
    pool.in_place_scope(|scope| {
        let mut flying: std::collections::VecDeque<(u64, Arc<ChunkInFlight>)> = Default::default();
        let (mut in_flight, mut go_on) = (0u64, true);
        loop {
            while go_on && (flying.is_empty() || in_flight < RUNS_IN_FLIGHT) {
                let Some(next) = ready.pop_front() else {
                    break;
                };
                if stop.load(Ordering::SeqCst) {
                    (interrupted, go_on) = (true, false);
                    break;
                }
                let range = layout.chunk_range(next);
                let runs = range.end - range.start;
                let batches = batch_ranges(range);
                let chunk = Arc::new(ChunkInFlight {
                    batches: batches.iter().map(|_| Default::default()).collect(),
                    missing: batches.len().into(),
                    runs,
                });
                for (b, runs) in batches.into_iter().enumerate() {
                    let (chunk, done_tx) = (chunk.clone(), done_tx.clone());
                    scope.spawn(move |_| {
                        // A panic is carried to the loop below, which would otherwise wait for
                        // this batch forever.
                        let rows = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                            compute_batch(m, spans, runs, workers, progress)
                        }));
                        *chunk.batches[b].lock().unwrap_or_else(|e| e.into_inner()) = Some(rows);
                        if chunk.missing.fetch_sub(1, Ordering::AcqRel) == 1 {
                            let _ = done_tx.send(());
                        }
                    });
                }
                in_flight += runs;
                flying.push_back((next, chunk));
            }
            let Some((_, front)) = flying.front() else {
                break;
            };
            if front.missing.load(Ordering::Acquire) > 0 {
                // Some chunk in flight is complete, maybe a later one: look again.
                done_rx.recv().expect("the chunks in flight report");
                continue;
            }
            let (c, chunk) = flying.pop_front().expect("a chunk in flight");
            in_flight -= chunk.runs;
            // The last batch's job may not have let go of the chunk yet: its rows are taken out.
            let batches = chunk
                .batches
                .iter()
                .map(|b| {
                    b.lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .take()
                        .expect("every batch set")
                        .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
                })
                .collect();
            go_on &= deliver(c, batches, &mut ready);
        }
    });
    interrupted
}

/// Checks the output folder against the options before anything is written.
fn prepare(m: &Manifest, ds: &Dataset, opts: &RunOptions) -> Result<()> {
    let dir = || ds.root.clone();
    if !ds.exists_nonempty() {
        return Ok(());
    }
    let stored = ds.stored_manifest().map_err(|e| match e {
        Error::Input(problem) => Conflict::BadManifest {
            dir: dir(),
            problem,
        }
        .into(),
        other => other,
    })?;
    let Some((old, notes)) = stored else {
        if opts.force {
            return Ok(());
        }
        return Err(Conflict::NotADataset { dir: dir() }.into());
    };
    let sharded = opts.shard.count > 1;
    if opts.resume || sharded {
        if old.fingerprint() != m.fingerprint() {
            return Err(Conflict::OtherExperiment {
                dir: dir(),
                name: old.name,
            }
            .into());
        }
        if let Some(n) = notes {
            if n.version != crate::VERSION || n.chunk_runs != dataset::CHUNK_RUNS {
                return Err(Conflict::OtherEngine {
                    dir: dir(),
                    version: n.version,
                }
                .into());
            }
        }
    } else if !opts.force {
        return Err(Conflict::Exists { dir: dir() }.into());
    }
    if sharded && !opts.resume && !opts.force {
        let present = ds.present_chunks()?;
        let layout = Layout::of(m);
        if let Some(c) = present
            .iter()
            .find(|c| opts.shard.owns(layout.deal_key(**c)))
        {
            return Err(Conflict::ShardPartPresent {
                dir: dir(),
                part: *c,
                index: opts.shard.index,
                count: opts.shard.count,
            }
            .into());
        }
    }
    Ok(())
}

/// Removes what `--force` replaces: the parts, their index and what was built from them (a
/// resume's `damaged/` is kept).
fn start_over(ds: &Dataset) {
    for p in [ds.summary_path(), ds.trends_path(), ds.complete_path()] {
        let _ = std::fs::remove_file(p);
    }
    let _ = std::fs::remove_dir_all(ds.runs_dir());
    let _ = std::fs::remove_dir_all(ds.index_dir());
}

/// Runs (this shard's share of) the manifest into `opts.out`, telling `progress` how far it is.
/// `stop` is raised by Ctrl-C: the chunk in flight is finished and written, then the run ends,
/// resumable.
pub fn execute(
    m: &Manifest,
    opts: &RunOptions,
    stop: &AtomicBool,
    progress: &dyn Progress,
) -> Result<Report> {
    let ds = Dataset::new(&opts.out);
    prepare(m, &ds, opts)?;
    let t0 = Instant::now();
    if opts.force && opts.shard.count == 1 && !opts.resume {
        start_over(&ds);
    }
    // The manifest first: a sibling shard starting at the same moment then finds a folder that holds
    // either nothing of ours yet or this experiment's manifest, never runs/ without one.
    std::fs::create_dir_all(&ds.root).map_err(|e| Error::io(&ds.root, e))?;
    let _ = std::fs::remove_file(ds.complete_path());
    ds.write_manifest(m)?;
    std::fs::create_dir_all(ds.runs_dir()).map_err(|e| Error::io(&ds.runs_dir(), e))?;
    let layout = Layout::of(m);
    let owns = |c: u64| opts.shard.owns(layout.deal_key(c));
    ds.remove_stale_temporaries(owns)?;
    let mut report_healed = Vec::new();

    let spans = m.spans();
    let present = if opts.resume {
        // A resume heals: what does not verify is moved aside and flown again.
        report_healed = dataset::heal(&ds, owns)?;
        ds.present_chunks()?
    } else {
        Default::default()
    };
    let runs_of = |c: u64| {
        let r = layout.chunk_range(c);
        r.end - r.start
    };
    // Cells under a stopping rule go first, one batch each, so that they run side by side; each
    // delivered batch queues its cell's next one until the cell is finished.
    let mut cells = dataset::progress(&ds, &layout, &present, |cell| opts.shard.owns(cell))?;
    cells.retain(|_, p| !p.finished);
    let mut ready: std::collections::VecDeque<u64> = cells
        .iter()
        .filter_map(|(cell, p)| layout.chunk_of(*cell, p.tally.batches))
        .collect();
    ready.extend(
        layout
            .fixed_chunks()
            .filter(|c| owns(*c) && !present.contains(c)),
    );
    let cell_runs_left = |cell: u64, p: &dataset::CellProgress| {
        layout
            .rule_of(cell)
            .map_or(0, |r| r.max - (p.tally.batches * r.batch).min(r.max))
    };
    let todo_runs: u64 = layout
        .fixed_chunks()
        .filter(|c| owns(*c) && !present.contains(c))
        .map(runs_of)
        .sum::<u64>()
        + cells
            .iter()
            .map(|(c, p)| cell_runs_left(*c, p))
            .sum::<u64>();
    let mut report = Report {
        runs_total: m.run_count(),
        runs_bounded: layout.has_batches(),
        healed: report_healed,
        ..Default::default()
    };
    report.runs_skipped = present
        .iter()
        .filter(|c| owns(**c))
        .map(|c| runs_of(*c))
        .sum();

    progress.start(todo_runs);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.unwrap_or_else(default_threads))
        .build()?;

    let (tx, rx) = std::sync::mpsc::sync_channel::<(u64, Vec<RunRecord>)>(1);
    let writer_ds = ds.clone();
    let (groups, compression) = (crate::schema::groups_of(m), m.compression);
    // The writer hands each chunk's rows back, emptied, for a later chunk to fill.
    let (back_tx, back_rx) = std::sync::mpsc::channel::<Vec<RunRecord>>();
    let writer = spawn_writer(
        writer_ds,
        (groups, compression, m.fingerprint()),
        rx,
        back_tx,
    );
    let deliver =
        |c: u64, batches: Vec<Vec<RunRecord>>, ready: &mut std::collections::VecDeque<u64>| {
            let rows = concat_into(back_rx.try_recv().unwrap_or_default(), batches);
            if let Some(block) = layout.block(c) {
                let p = cells
                    .get_mut(&block.cell)
                    .expect("a running cell's progress");
                let ok = rows.iter().filter(|r| r.ok());
                match block.rule.on {
                    StopOn::MeanDv => p.tally.add_batch(ok.filter_map(|r| r.dv_total_mps)),
                    StopOn::Share(zone) => p.tally.add_batch_judged(
                        ok.filter_map(|r| Some((r.dv_total_mps?, r.violation(zone)))),
                    ),
                }
                if p.tally.finished(&block.rule) {
                    p.finished = true;
                    progress.skip(cell_runs_left(block.cell, p));
                } else if let Some(next) = layout.chunk_of(block.cell, p.tally.batches) {
                    ready.push_front(next);
                }
            }
            // A send fails only when the writer failed; its error is reported below.
            tx.send((c, rows)).is_ok()
        };
    let interrupted = compute_chunks(&pool, m, &spans, &layout, ready, progress, stop, deliver);
    drop(tx);
    let (runs, failed, legs) = writer.join().map_err(|_| Error::WriterPanicked)??;
    progress.finish();
    report.runs_done = runs;
    report.failed = failed;
    report.legs = legs;
    report.elapsed = t0.elapsed();
    if interrupted {
        return Err(Interrupted {
            dir: ds.root.clone(),
            written: runs,
            todo: todo_runs,
            bounded: layout.has_batches(),
        }
        .into());
    }
    report.complete = dataset::completeness(&ds, &layout)?.complete();
    Ok(report)
}

/// The writer thread: writes each part it is handed and hands its rows back, emptied; returns the
/// runs, failed runs and legs it wrote.
fn spawn_writer(
    writer_ds: Dataset,
    (groups, compression, fingerprint): (
        crate::schema::Groups,
        crate::manifest::Compression,
        String,
    ),
    rx: std::sync::mpsc::Receiver<(u64, Vec<RunRecord>)>,
    back_tx: std::sync::mpsc::Sender<Vec<RunRecord>>,
) -> std::thread::JoinHandle<Result<(u64, u64, u64)>> {
    std::thread::spawn(move || -> Result<(u64, u64, u64)> {
        let (mut runs, mut failed, mut legs) = (0u64, 0u64, 0u64);
        for (chunk, mut records) in rx {
            writer_ds.write_part(chunk, &records, groups, compression, &fingerprint)?;
            runs += records.len() as u64;
            failed += records.iter().filter(|r| !r.ok()).count() as u64;
            legs += records
                .iter()
                .filter(|r| r.ok())
                .map(|r| r.burns.unwrap_or(0) as u64)
                .sum::<u64>();
            records.clear();
            let _ = back_tx.send(records);
        }
        Ok((runs, failed, legs))
    })
}
