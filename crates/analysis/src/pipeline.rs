//! The one function that runs an experiment end to end: the sweep writes the parts, then, once every
//! part is present (whichever shard wrote the last), the summary and trends are built and the
//! dataset is marked complete. The sweep knows nothing of the analysis; this is where they meet.

use crate::error::Result;
use rpod_engine::dataset::Dataset;
use rpod_engine::manifest::Manifest;
use rpod_engine::sweep::{self, Progress, Report, RunOptions};
use std::sync::atomic::AtomicBool;

/// Runs (this shard's share of) `m` into `opts.out` and finalizes the dataset when it is complete.
/// `stop` is raised by Ctrl-C: the chunks in flight are written, then the run ends, resumable.
pub fn run(
    m: &Manifest,
    opts: &RunOptions,
    stop: &AtomicBool,
    progress: &dyn Progress,
) -> Result<Report> {
    let report = sweep::execute(m, opts, stop, progress)?;
    if report.complete {
        crate::finalize(m, &Dataset::new(&opts.out))?;
    }
    Ok(report)
}
