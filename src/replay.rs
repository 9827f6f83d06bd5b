//! `rpod replay DIR RUN`: one run flown again from its seed, every burn printed.

use crate::commands::open_dataset;
use crate::{Failed, Outcome, outln};
use rpod_engine::InputError;
use rpod_engine::error::exit;
use rpod_engine::record::Status;
use rpod_engine::sweep::run::Replay;
use std::path::Path;
use std::process::ExitCode;

/// Flies run `run` of the dataset at `dir` again and prints it.
pub fn replay(dir: &Path, run: u64) -> Outcome {
    let (ds, m) = open_dataset(dir)?;
    if run >= m.run_count() {
        return Err(InputError::new(format!(
            "the dataset has runs 0 to {}",
            m.run_count().saturating_sub(1)
        ))
        .for_key("RUN")
        .into());
    }
    let at = m.locate(run);
    let Replay {
        spec,
        burns,
        outcome,
    } = rpod_engine::sweep::run::replay(&m.scenarios[at.scenario], &at, run, m.seed)
        .map_err(|e| Failed::new(format!("run {run}: {e}"), exit::SYSTEM))?;
    outln!(
        "run {run}: cell {}, scenario {}, {} {} burns at {} km altitude",
        at.cell,
        at.scenario,
        spec.maneuver.name(),
        spec.impulses,
        spec.orbit.altitude_km
    );
    outln!(
        "{:>5} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "burn",
        "range_km",
        "nav_pos_m",
        "nav_vel_mps",
        "cmd_mps",
        "exec_mps",
        "exec_err_mps",
        "x_km"
    );
    let mut total = 0.0;
    for (k, b) in burns.iter().enumerate() {
        let e = b.executed_kmps.norm();
        total += e;
        outln!(
            "{:>5} {:>12.4} {:>12.4} {:>12.6} {:>12.6} {:>12.6} {:>12.6} {:>12.4}",
            k + 1,
            b.truth.rho_km.norm(),
            (b.estimate.rho_km - b.truth.rho_km).norm() * 1e3,
            (b.estimate.rhodot_kmps - b.truth.rhodot_kmps).norm() * 1e3,
            b.commanded_kmps.norm() * 1e3,
            e * 1e3,
            (b.executed_kmps - b.commanded_kmps).norm() * 1e3,
            b.truth.rho_km.x
        );
    }
    match outcome {
        Ok(f) => outln!(
            "dv_total {:.9} m/s, miss {:.6} m",
            f.dv_total_kmps * 1e3,
            f.miss_km * 1e3
        ),
        Err(f) => outln!("failed: {} ({f})", Status::of(&f)),
    }
    if let Some(v) = ds.run_value(run, "dv_total_mps")? {
        let same = (v - total * 1e3).abs() <= 1e-9 * v.abs().max(1e-12);
        outln!(
            "dataset row: dv_total {v:.9} m/s ({})",
            if same {
                "the same flight"
            } else {
                "DIFFERENT: was the dataset written by another rpod?"
            }
        );
    }
    Ok(ExitCode::SUCCESS)
}
