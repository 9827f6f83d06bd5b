//! `rpod.run`: the sweep on a thread of its own while the caller's thread, the GIL released between
//! looks, draws the progress and watches for Ctrl-C (Python's own signal handling).

use crate::{Source, analysis_failure, dataset_info, failure, input_failure};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rpod_analysis::messages::Doing;
use rpod_engine::InputError;
use rpod_engine::dataset::Dataset;
use rpod_engine::error::Conflict;
use rpod_engine::manifest::Manifest;
use rpod_engine::sweep::{Progress, RunOptions, Shard};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// Where a dataset goes when `out` is not given: as the command line's `--out`.
pub fn default_out(m: &Manifest) -> PathBuf {
    PathBuf::from("data/runs").join(&m.name)
}

/// The sweep's counts, read by the caller's thread.
#[derive(Default)]
struct Counts {
    total: AtomicU64,
    done: AtomicU64,
}

impl Progress for Counts {
    fn start(&self, runs: u64) {
        self.total.store(runs, Ordering::Relaxed);
    }
    fn advance(&self, runs: u64) {
        self.done.fetch_add(runs, Ordering::Relaxed);
    }
    fn skip(&self, runs: u64) {
        let _ = self
            .total
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |t| {
                Some(t.saturating_sub(runs))
            });
    }
}

/// How often the caller's thread looks at the sweep.
const LOOK: Duration = Duration::from_millis(100);

/// Runs (a shard of) a manifest into `out`; returns the dataset's description and the sweep's report.
#[pyfunction]
#[pyo3(signature = (src, out, threads, shard, resume, force, progress))]
#[allow(clippy::too_many_arguments)] // rpod.run's own arguments
pub fn run(
    py: Python<'_>,
    src: Source,
    out: Option<PathBuf>,
    threads: Option<usize>,
    shard: Option<String>,
    resume: bool,
    force: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<(Py<PyAny>, Py<PyAny>)> {
    if resume && force {
        return Err(input_failure(InputError::new(
            "resume completes a dataset and force starts it over: choose one",
        )));
    }
    if threads == Some(0) {
        return Err(input_failure(
            InputError::new("must be at least 1").for_key("threads"),
        ));
    }
    let shard = match &shard {
        Some(s) => Shard::parse(s).map_err(|e| input_failure(e.for_key("shard")))?,
        None => Shard::WHOLE,
    };
    let doing = Doing {
        resume,
        sharded: shard.count > 1,
        lincov: false,
        python: true,
    };
    let failed = |e: rpod_analysis::Error| analysis_failure(&e, doing);
    let m = match (&src.0, &src.1, &out, resume) {
        (None, None, Some(dir), true) => match Dataset::new(dir)
            .stored_manifest()
            .map_err(|e| failed(e.into()))?
        {
            Some((m, _)) => m,
            None => {
                let e = rpod_engine::Error::from(Conflict::NothingToResume { dir: dir.clone() });
                return Err(failed(e.into()));
            }
        },
        _ => src.load()?,
    };
    let opts = RunOptions {
        out: out.unwrap_or_else(|| default_out(&m)),
        force,
        resume,
        threads,
        shard,
    };
    let stop = AtomicBool::new(false);
    let counts = Counts::default();
    let mut interrupted: Option<PyErr> = None;
    let result = std::thread::scope(|s| -> PyResult<_> {
        let (tx, mut rx) = mpsc::channel::<()>();
        let (m, opts, stop, counts) = (&m, &opts, &stop, &counts);
        let sweep = s.spawn(move || {
            let r = rpod_analysis::pipeline::run(m, opts, stop, counts);
            let _ = tx.send(());
            r
        });
        loop {
            // A receiver is Send, not Sync: lent, not shared.
            let r = &mut rx;
            // Finished, or gone without a word (a panic): either way the thread is done.
            let finished = py.detach(move || {
                !matches!(r.recv_timeout(LOOK), Err(mpsc::RecvTimeoutError::Timeout))
            });
            if interrupted.is_none() {
                if let Err(e) = py.check_signals() {
                    // The parts in flight are written; the sweep then ends, resumable.
                    stop.store(true, Ordering::SeqCst);
                    interrupted = Some(e);
                }
            }
            if let Some(cb) = &progress {
                let (done, total) = (
                    counts.done.load(Ordering::Relaxed),
                    counts.total.load(Ordering::Relaxed),
                );
                if let Err(e) = cb.call1(py, (done, total, finished)) {
                    stop.store(true, Ordering::SeqCst);
                    interrupted.get_or_insert(e);
                }
            }
            if finished {
                break;
            }
        }
        Ok(sweep.join())
    })?;
    let result = result.map_err(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        failure(
            "system",
            format!("the engine panicked: {what}; the finished parts are kept"),
            None,
            rpod_engine::error::exit::SYSTEM,
            None,
        )
    })?;
    let report = match (result, interrupted) {
        // The sweep's own failure (a full disk, a folder that does not fit) is what to report; the
        // interruption rides along as its cause.
        (Err(e), Some(int))
            if !matches!(
                e,
                rpod_analysis::Error::Engine(rpod_engine::Error::Interrupted(_))
            ) =>
        {
            let err = failed(e);
            err.set_cause(py, Some(int));
            return Err(err);
        }
        (_, Some(int)) => return Err(int),
        (r, None) => r.map_err(failed)?,
    };
    let ds = Dataset::new(&opts.out);
    let r = PyDict::new(py);
    r.set_item("runs_total", report.runs_total)?;
    r.set_item("runs_bounded", report.runs_bounded)?;
    r.set_item("runs_done", report.runs_done)?;
    r.set_item("runs_skipped", report.runs_skipped)?;
    r.set_item("failed", report.failed)?;
    r.set_item("legs", report.legs)?;
    r.set_item("elapsed_s", report.elapsed.as_secs_f64())?;
    r.set_item("complete", report.complete)?;
    let healed: Vec<String> = report.healed.iter().map(|h| h.to_string()).collect();
    r.set_item("healed", healed)?;
    Ok((dataset_info(py, &ds, &m)?, r.into_any().unbind()))
}
