//! `rpod.fly` and `Dataset.replay`: one run flown again from its seed, as `rpod replay` flies it.

use crate::{Source, engine_failure, input_failure};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rpod_engine::InputError;
use rpod_engine::dataset::Dataset;
use rpod_engine::manifest::Manifest;
use rpod_engine::record::Status;
use rpod_engine::sweep::run::Replay;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// The last manifest `fly` parsed: a notebook flies the same parameters again and again. Held only
/// to look or store, never across Python or the flight.
static LAST: Mutex<Option<(String, Arc<Manifest>)>> = Mutex::new(None);

/// Run `run` of the manifest `text` (the package builds it from `fly`'s parameters).
#[pyfunction]
#[pyo3(signature = (text, run))]
pub fn fly(py: Python<'_>, text: String, run: u64) -> PyResult<Py<PyAny>> {
    let last = || LAST.lock().unwrap_or_else(|p| p.into_inner());
    let cached = last()
        .as_ref()
        .filter(|(t, _)| *t == text)
        .map(|(_, m)| m.clone());
    let m = match cached {
        Some(m) => m,
        None => {
            let src = Source(None, Some(text.clone()), "rpod.fly".into(), false);
            let m = Arc::new(py.detach(|| src.load())?);
            *last() = Some((text, m.clone()));
            m
        }
    };
    flown(py, &m, run, None)
}

/// Run `run` of the dataset at `dir` flown again, with the dataset's own Δv for comparison.
#[pyfunction]
pub fn replay(py: Python<'_>, dir: PathBuf, run: u64) -> PyResult<Py<PyAny>> {
    let (ds, m) = py
        .detach(|| Dataset::open_sound(&dir))
        .map_err(|e| crate::reading_failure(e.into(), &dir))?;
    flown(py, &m, run, Some(&ds))
}

fn flown(py: Python<'_>, m: &Manifest, run: u64, ds: Option<&Dataset>) -> PyResult<Py<PyAny>> {
    if run >= m.run_count() {
        return Err(input_failure(
            InputError::new(format!(
                "the experiment has runs 0 to {}",
                m.run_count().saturating_sub(1)
            ))
            .for_key("run"),
        ));
    }
    let at = m.locate(run);
    let sc = &m.scenarios[at.scenario];
    let Replay {
        spec,
        burns,
        outcome,
        safety,
        ..
    } = rpod_engine::sweep::run::replay(sc, &at, run, m.seed)
        .map_err(|e| crate::engine_failure(rpod_engine::Error::Data(format!("run {run}: {e}"))))?;
    let d = PyDict::new(py);
    d.set_item("run", run)?;
    d.set_item("cell", at.cell)?;
    d.set_item("scenario", at.scenario)?;
    d.set_item("maneuver", spec.maneuver.name())?;
    d.set_item("impulses", spec.impulses)?;
    d.set_item("altitude_km", spec.orbit.altitude_km)?;
    match &outcome {
        Ok(f) => {
            d.set_item("status", "ok")?;
            d.set_item("dv_total_mps", f.dv_total_kmps * 1e3)?;
            d.set_item("dv_max_mps", f.dv_max_kmps * 1e3)?;
            d.set_item("miss_m", f.miss_km * 1e3)?;
        }
        Err(f) => {
            d.set_item("status", Status::of(f).to_string())?;
            d.set_item("reason", f.to_string())?;
        }
    }
    if let Some(s) = &safety {
        d.set_item("range_min_m", s.flight.range_km * 1e3)?;
        d.set_item("range_min_t_s", s.flight.range_t_s)?;
        d.set_item("rc_separation_min_m", s.flight.rc_km * 1e3)?;
    }
    if let Some(ds) = ds {
        d.set_item(
            "dataset_dv_total_mps",
            ds.run_value(run, "dv_total_mps").map_err(engine_failure)?,
        )?;
    }
    let plan = spec.plan();
    let mut cols: Vec<(&str, Vec<f64>)> = [
        "t_s",
        "x_m",
        "y_m",
        "z_m",
        "vx_mps",
        "vy_mps",
        "vz_mps",
        "nav_x_m",
        "nav_y_m",
        "nav_z_m",
        "nav_vx_mps",
        "nav_vy_mps",
        "nav_vz_mps",
        "cmd_x_mps",
        "cmd_y_mps",
        "cmd_z_mps",
        "exec_x_mps",
        "exec_y_mps",
        "exec_z_mps",
        "cmd_mps",
        "dv_mps",
    ]
    .into_iter()
    .map(|c| (c, Vec::with_capacity(burns.len())))
    .collect();
    for (j, b) in burns.iter().enumerate() {
        let (t, r, v) = (plan.burn(j).0, &b.truth, &b.estimate);
        let values = [
            t,
            r.rho_km.x * 1e3,
            r.rho_km.y * 1e3,
            r.rho_km.z * 1e3,
            r.rhodot_kmps.x * 1e3,
            r.rhodot_kmps.y * 1e3,
            r.rhodot_kmps.z * 1e3,
            v.rho_km.x * 1e3,
            v.rho_km.y * 1e3,
            v.rho_km.z * 1e3,
            v.rhodot_kmps.x * 1e3,
            v.rhodot_kmps.y * 1e3,
            v.rhodot_kmps.z * 1e3,
            b.commanded_kmps.x * 1e3,
            b.commanded_kmps.y * 1e3,
            b.commanded_kmps.z * 1e3,
            b.executed_kmps.x * 1e3,
            b.executed_kmps.y * 1e3,
            b.executed_kmps.z * 1e3,
            b.commanded_kmps.norm() * 1e3,
            b.executed_kmps.norm() * 1e3,
        ];
        for ((_, col), x) in cols.iter_mut().zip(values) {
            col.push(x);
        }
    }
    let burns_d = PyDict::new(py);
    burns_d.set_item("burn", (1..=burns.len() as u32).collect::<Vec<u32>>())?;
    for (name, col) in cols {
        burns_d.set_item(name, col)?;
    }
    d.set_item("burns", burns_d)?;
    Ok(d.into_any().unbind())
}
