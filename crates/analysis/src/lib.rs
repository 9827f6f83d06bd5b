//! rpod-analysis: what a dataset says. Per-cell summaries, power-law trends, regression tests,
//! error budgets, figures, and [`pipeline`]: a sweep, then its dataset finalized.

// `!(x > 0.0)` is how this crate says "not positive, or NaN": the negation is the point.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]
#![warn(clippy::too_many_lines)]

pub mod cellstats;
pub mod error;
pub mod messages;
pub mod pipeline;
pub mod plot;
pub mod regress;
pub mod report;
pub mod sensitivity;
pub mod summary;
pub mod table;
pub mod trends;

pub use error::{Error, Result};
use rpod_engine::dataset::{Dataset, Layout, write_atomic};
use rpod_engine::manifest::Manifest;

/// Builds `summary.parquet` and `trends.parquet` from the parts present and, when every part is there,
/// marks the dataset complete. Returns the summary, the trends and whether the dataset is complete.
pub fn finalize(
    m: &Manifest,
    ds: &Dataset,
) -> Result<(polars::prelude::DataFrame, Vec<trends::Trend>, bool)> {
    // Nothing is built from parts that do not verify; COMPLETE only once every part does and
    // nothing else lies among them.
    let verdict = rpod_engine::dataset::verify(ds)?;
    if !verdict.problems.is_empty() {
        return Err(rpod_engine::Error::from(rpod_engine::error::Damaged {
            dir: ds.root.clone(),
            problems: verdict.problems.iter().map(|p| p.to_string()).collect(),
        })
        .into());
    }
    let summary = summary::write_summary(m, ds)?;
    let t = trends::trends(&summary)?;
    rpod_engine::dataset::write_frame(&ds.trends_path(), &mut trends::trends_frame(&t)?)?;
    let layout = Layout::of(m);
    let complete = verdict.whole();
    if !complete {
        let _ = std::fs::remove_file(ds.complete_path());
    }
    if complete {
        let present = verdict.sound;
        let runs: u64 = present
            .iter()
            .map(|c| {
                let r = layout.chunk_range(*c);
                r.end - r.start
            })
            .sum();
        write_atomic(
            &ds.complete_path(),
            format!(
                "runs = {}\nparts = {}\nfingerprint = \"{}\"\n",
                runs,
                present.len(),
                m.fingerprint()
            )
            .as_bytes(),
        )?;
    }
    Ok((summary, t, complete))
}

/// When every part of the dataset is present: [`finalize`]. Returns whether it is complete.
pub fn finalize_if_complete(m: &Manifest, ds: &Dataset) -> Result<bool> {
    if !rpod_engine::dataset::completeness(ds, &Layout::of(m))?.complete() {
        return Ok(false);
    }
    Ok(finalize(m, ds)?.2)
}
