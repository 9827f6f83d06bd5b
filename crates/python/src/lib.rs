#![warn(missing_docs)]
//! `rpod._rpod`: the engine as the Python package `rpod` calls it (python/rpod/__init__.py is the
//! typed layer users see). Values cross as Python's own (dicts, lists, floats) and frames as Parquet
//! bytes that Python's polars reads, so that no second Arrow implementation is pinned to ours.

mod convert;
mod flight;
mod sweep;

use convert::{frame_bytes, toml_to_py};
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rpod_analysis::messages::{self, Doing};
use rpod_engine::dataset::Dataset;
use rpod_engine::error::{Error as EngineError, InputError};
use rpod_engine::manifest::Manifest;
use std::path::{Path, PathBuf};

/// What the package is doing, for the advice its errors give: options named as its arguments.
const PYTHON: Doing = Doing {
    resume: false,
    sharded: false,
    lincov: false,
    python: true,
};

pyo3::create_exception!(
    _rpod,
    Failure,
    PyException,
    "An engine error: (kind, message, file, line, key, why, exit_status, dir); the package raises it \
     again as ManifestError, DatasetError or RpodError."
);

/// Where a manifest comes from, as the package passes it (`(path, text, label, lines)`): a file, or
/// text it was given (a TOML string, or the TOML form of a dict, whose line numbers are its own and
/// so are not reported).
#[derive(FromPyObject)]
pub(crate) struct Source(Option<PathBuf>, Option<String>, String, bool);

impl Source {
    fn load(&self) -> PyResult<Manifest> {
        let m = match (&self.0, &self.1) {
            (Some(p), _) => Manifest::load(p),
            (None, Some(t)) => Manifest::parse(Path::new(&self.2), t),
            (None, None) => Err(InputError::new("no manifest given").for_key("manifest")),
        };
        m.map_err(|e| self.input(e))
    }

    fn input(&self, mut e: InputError) -> PyErr {
        if !self.3 {
            e.line = None;
        }
        input_failure(e)
    }
}

pub(crate) fn failure(
    kind: &str,
    message: String,
    e: Option<&InputError>,
    exit_status: u8,
    dir: Option<&Path>,
) -> PyErr {
    Failure::new_err((
        kind.to_string(),
        message,
        e.and_then(|e| e.file.as_ref().map(|f| f.display().to_string())),
        e.and_then(|e| e.line),
        e.and_then(|e| e.key.clone()),
        e.map(|e| e.message.clone()),
        exit_status,
        dir.map(|d| d.display().to_string()),
    ))
}

pub(crate) fn input_failure(e: InputError) -> PyErr {
    failure(
        "input",
        e.to_string(),
        Some(&e),
        rpod_engine::error::exit::INPUT,
        None,
    )
}

/// An analysis (or engine) error as the package raises it, in the words the command line uses.
pub(crate) fn analysis_failure(e: &rpod_analysis::Error, doing: Doing) -> PyErr {
    failure_reading(e, doing, None)
}

/// [`analysis_failure`] of reading the dataset at `reading`, where a folder that is no dataset (an
/// input error of the engine's) is the dataset's fault, not the manifest's.
pub(crate) fn failure_reading(
    e: &rpod_analysis::Error,
    doing: Doing,
    reading: Option<&Path>,
) -> PyErr {
    let message = messages::render_analysis(e, doing);
    let code = e.exit_code();
    match e {
        rpod_analysis::Error::Engine(EngineError::Input(i)) => match reading {
            Some(dir) => failure("dataset", message, Some(i), code, Some(dir)),
            None => failure("input", message, Some(i), code, None),
        },
        rpod_analysis::Error::Engine(EngineError::Conflict(c)) => {
            failure("dataset", message, None, code, Some(c.dir()))
        }
        rpod_analysis::Error::Engine(EngineError::Damaged(d)) => {
            failure("dataset", message, None, code, Some(&d.dir))
        }
        rpod_analysis::Error::Engine(EngineError::Interrupted(i)) => {
            failure("interrupted", message, None, code, Some(&i.dir))
        }
        _ => failure("system", message, None, code, None),
    }
}

pub(crate) fn engine_failure(e: EngineError) -> PyErr {
    analysis_failure(&e.into(), PYTHON)
}

/// An engine error of reading the dataset at `dir`.
pub(crate) fn reading_failure(e: rpod_analysis::Error, dir: &Path) -> PyErr {
    failure_reading(&e, PYTHON, Some(dir))
}

/// The TOML text of a manifest given as a dict (nested as the TOML is).
#[pyfunction]
fn dict_to_toml(manifest: &Bound<'_, PyDict>) -> PyResult<String> {
    convert::dict_to_toml(manifest).map_err(input_failure)
}

/// A TOML text as a dict.
#[pyfunction]
fn toml_to_dict(py: Python<'_>, text: &str) -> PyResult<Py<PyAny>> {
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| input_failure(InputError::new(e.to_string())))?;
    toml_to_py(py, &toml::Value::Table(table))
}

/// A manifest validated: its name, seed, cells and stopping rules, and the cells' table.
#[pyfunction]
fn check(py: Python<'_>, src: Source) -> PyResult<Py<PyAny>> {
    let (m, cells) = py.detach(|| {
        let m = src.load()?;
        let cells =
            rpod_analysis::summary::cells_frame(&m).map_err(|e| analysis_failure(&e, PYTHON))?;
        PyResult::Ok((m, cells))
    })?;
    let d = PyDict::new(py);
    d.set_item("name", &m.name)?;
    d.set_item("seed", m.seed)?;
    d.set_item("scenarios", m.scenarios.len())?;
    d.set_item("cells", m.cell_count())?;
    d.set_item("runs", m.run_count())?;
    d.set_item(
        "runs_bounded",
        m.scenarios.iter().any(|s| s.stopping.is_some()),
    )?;
    let stopping: Vec<Option<String>> = m
        .scenarios
        .iter()
        .map(|s| s.stopping.as_ref().map(|st| st.describe()))
        .collect();
    d.set_item("stopping", stopping)?;
    d.set_item("text", rpod_analysis::summary::cells_text(&m, &cells))?;
    d.set_item("table", frame_bytes(py, &cells)?)?;
    Ok(d.into_any().unbind())
}

/// An existing dataset, refused where any part fails its check: its folder, manifest and state.
#[pyfunction]
fn open(py: Python<'_>, dir: PathBuf) -> PyResult<Py<PyAny>> {
    let (ds, m) = py
        .detach(|| Dataset::open_sound(&dir))
        .map_err(|e| reading_failure(e.into(), &dir))?;
    dataset_info(py, &ds, &m)
}

pub(crate) fn dataset_info(py: Python<'_>, ds: &Dataset, m: &Manifest) -> PyResult<Py<PyAny>> {
    let d = PyDict::new(py);
    d.set_item("root", &ds.root)?;
    d.set_item("manifest_text", &m.text)?;
    d.set_item("complete", ds.is_complete())?;
    d.set_item("runs", m.run_count())?;
    for (name, p) in [
        ("summary_path", ds.summary_path()),
        ("trends_path", ds.trends_path()),
        ("budgets_path", ds.budgets_path()),
        ("sensitivity_path", ds.sensitivity_path()),
        ("lincov_path", ds.lincov_path()),
    ] {
        d.set_item(name, p)?;
    }
    Ok(d.into_any().unbind())
}

/// Builds summary.parquet and trends.parquet from the parts present (`rpod summarize`); returns
/// whether the dataset is complete.
#[pyfunction]
fn summarize(py: Python<'_>, dir: PathBuf) -> PyResult<bool> {
    py.detach(|| {
        let (ds, m) = Dataset::open_sound(&dir)?;
        Ok(rpod_analysis::finalize(&m, &ds)?.2)
    })
    .map_err(|e: rpod_analysis::Error| reading_failure(e, &dir))
}

/// The error budget of a dataset run with `sensitivity = true` (`rpod sensitivity`).
#[pyfunction]
fn sensitivity(py: Python<'_>, dir: PathBuf) -> PyResult<Py<PyAny>> {
    let df = py
        .detach(|| {
            let (ds, m) = Dataset::open_sound(&dir)?;
            rpod_analysis::sensitivity::write_budget(&m, &ds)
        })
        .map_err(|e| reading_failure(e, &dir))?;
    frame_bytes(py, &df)
}

/// Linear covariance of a manifest's CW-guided cells, written into `out` (`rpod lincov`).
#[pyfunction]
fn lincov(py: Python<'_>, src: Source, out: Option<PathBuf>) -> PyResult<(Py<PyAny>, String)> {
    let m = src.load()?;
    let dir = out.unwrap_or_else(|| sweep::default_out(&m));
    let doing = Doing {
        lincov: true,
        ..PYTHON
    };
    let df = py
        .detach(|| rpod_engine::lincov::write(&m, &dir))
        .map_err(|e| analysis_failure(&e.into(), doing))?;
    Ok((frame_bytes(py, &df)?, dir.display().to_string()))
}

/// Every figure `rpod plot` draws for the dataset; returns the files and the notes.
#[pyfunction]
fn plot(py: Python<'_>, dir: PathBuf) -> PyResult<(Vec<String>, Vec<String>)> {
    py.detach(|| {
        let (ds, m) = Dataset::open_sound(&dir)?;
        let summary = rpod_analysis::summary::summary_frame(&m, &ds)?;
        let trends = rpod_analysis::trends::trends(&summary)?;
        let f = rpod_analysis::plot::plot_dataset(&m, &ds, &summary, &trends)?;
        Ok((
            f.files.iter().map(|p| p.display().to_string()).collect(),
            f.notes.clone(),
        ))
    })
    .map_err(|e: rpod_analysis::Error| reading_failure(e, &dir))
}

/// Two datasets' statistical comparison (`rpod regress`): cells, tests, findings, notes, report.
#[pyfunction]
#[pyo3(signature = (baseline, candidate, alpha, tolerance, spread_tolerance, exponent_tolerance))]
fn regress(
    py: Python<'_>,
    baseline: PathBuf,
    candidate: PathBuf,
    alpha: f64,
    tolerance: f64,
    spread_tolerance: f64,
    exponent_tolerance: f64,
) -> PyResult<Py<PyAny>> {
    use rpod_analysis::regress;
    let tol = regress::Tolerances {
        alpha,
        mean: tolerance,
        spread: spread_tolerance,
        exponent: exponent_tolerance,
        ..Default::default()
    };
    tol.check([
        "alpha",
        "tolerance",
        "spread_tolerance",
        "exponent_tolerance",
    ])
    .map_err(input_failure)?;
    let outcome = py.detach(|| {
        let b = regress::load(&baseline).map_err(|e| reading_failure(e, &baseline))?;
        let c = regress::load(&candidate).map_err(|e| reading_failure(e, &candidate))?;
        regress::compare(&b, &c, &tol).map_err(|e| analysis_failure(&e, PYTHON))
    })?;
    let note = regress::version_note(&baseline, &candidate);
    let mut report = regress::report(&outcome, &tol);
    let mut notes = outcome.notes.clone();
    if let Some(n) = note {
        report = format!("{n}\n{report}");
        notes.insert(0, n);
    }
    let d = PyDict::new(py);
    d.set_item("cells", outcome.cells)?;
    d.set_item("tests", outcome.tests)?;
    d.set_item("notes", notes)?;
    d.set_item("report", report)?;
    let findings = PyList::empty(py);
    for f in &outcome.findings {
        let row = PyDict::new(py);
        row.set_item("scope", &f.scope)?;
        row.set_item("cell", f.cell)?;
        row.set_item("metric", f.metric)?;
        row.set_item("baseline", f.baseline)?;
        row.set_item("candidate", f.candidate)?;
        row.set_item("change", f.change)?;
        row.set_item("p_adjusted", f.p_adjusted)?;
        findings.append(row)?;
    }
    d.set_item("findings", findings)?;
    Ok(d.into_any().unbind())
}

/// The HTML report of a dataset (`rpod report`): its path, size and, against a baseline, the findings.
#[pyfunction]
#[pyo3(signature = (dir, baseline, out))]
fn report(
    py: Python<'_>,
    dir: PathBuf,
    baseline: Option<PathBuf>,
    out: Option<PathBuf>,
) -> PyResult<(String, usize, Option<usize>)> {
    let tol = rpod_analysis::regress::Tolerances::default();
    let w = py
        .detach(|| rpod_analysis::report::write(&dir, baseline.as_deref(), out.as_deref(), &tol))
        .map_err(|e| reading_failure(e, &dir))?;
    Ok((
        w.path.display().to_string(),
        w.bytes,
        w.outcome.map(|o| o.findings.len()),
    ))
}

#[pymodule]
fn _rpod(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ENGINE_VERSION", rpod_engine::VERSION)?;
    m.add("Failure", m.py().get_type::<Failure>())?;
    m.add_function(wrap_pyfunction!(dict_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(toml_to_dict, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(open, m)?)?;
    m.add_function(wrap_pyfunction!(summarize, m)?)?;
    m.add_function(wrap_pyfunction!(sensitivity, m)?)?;
    m.add_function(wrap_pyfunction!(lincov, m)?)?;
    m.add_function(wrap_pyfunction!(plot, m)?)?;
    m.add_function(wrap_pyfunction!(regress, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::run, m)?)?;
    m.add_function(wrap_pyfunction!(flight::fly, m)?)?;
    m.add_function(wrap_pyfunction!(flight::replay, m)?)?;
    Ok(())
}
