//! Analysis of datasets: per-cell summaries, power-law trends, regression tests, figures.

pub mod plot;
pub mod regress;
pub mod stats;
pub mod summary;
pub mod table;
pub mod trends;

use crate::dataset::{Dataset, chunk_count, write_atomic};
use crate::error::Result;
use crate::manifest::Manifest;

/// When every part of the dataset is present: builds `summary.parquet` and `trends.parquet` and
/// marks the dataset complete. Returns whether it is complete.
pub fn finalize_if_complete(m: &Manifest, ds: &Dataset) -> Result<bool> {
    let present = ds.present_chunks()?;
    let all = chunk_count(m.run_count());
    if (0..all).any(|c| !present.contains(&c)) {
        return Ok(false);
    }
    let summary = summary::write_summary(m, ds)?;
    let mut t = trends::trends_frame(&trends::trends(&summary)?)?;
    crate::dataset::write_frame(&ds.trends_path(), &mut t)?;
    write_atomic(
        &ds.complete_path(),
        format!(
            "runs = {}\nparts = {}\nfingerprint = \"{}\"\n",
            m.run_count(),
            all,
            m.fingerprint()
        )
        .as_bytes(),
    )?;
    Ok(true)
}
