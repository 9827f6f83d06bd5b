//! Values across the boundary: Python dicts to TOML and back, frames as Parquet bytes.

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use rpod_engine::error::InputError;

/// The TOML text of `manifest`, a dict nested as the TOML is.
pub fn dict_to_toml(manifest: &Bound<'_, PyDict>) -> Result<String, InputError> {
    match value(manifest.as_any(), "")? {
        toml::Value::Table(t) => Ok(t.to_string()),
        _ => unreachable!("a dict is a table"),
    }
}

fn value(v: &Bound<'_, PyAny>, key: &str) -> Result<toml::Value, InputError> {
    let bad =
        |why: String| InputError::new(why).for_key(if key.is_empty() { "manifest" } else { key });
    // bool before int: Python's True is an int.
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract().unwrap_or(false)));
    }
    if v.is_instance_of::<PyInt>() {
        return v
            .extract::<i64>()
            .map(toml::Value::Integer)
            .map_err(|_| bad(format!("{v} does not fit a 64-bit integer")));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract().unwrap_or(f64::NAN)));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract().unwrap_or_default()));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let Ok(k) = k.extract::<String>() else {
                return Err(bad(format!("the key {k} is not a string")));
            };
            if x.is_none() {
                continue;
            }
            let sub = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            t.insert(k, value(&x, &sub)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, x) in v.try_iter().map_err(|e| bad(e.to_string()))?.enumerate() {
            let x = x.map_err(|e| bad(e.to_string()))?;
            a.push(value(&x, &format!("{key}[{}]", i + 1))?);
        }
        return Ok(toml::Value::Array(a));
    }
    // NumPy's scalars and the like: whatever reads as a number.
    if let Ok(i) = v.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    let ty = v
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_default();
    Err(bad(format!(
        "a value of type {ty} has no TOML form: give a number, string, bool, list or dict"
    )))
}

/// A TOML value as Python's own (dates as their TOML text).
pub fn toml_to_py(py: Python<'_>, v: &toml::Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Float(x) => x.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any().unbind(),
        toml::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(toml_to_py(py, x)?)?;
            }
            l.into_any().unbind()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A frame as the bytes of a Parquet file, for Python's polars to read.
pub fn frame_bytes(py: Python<'_>, df: &polars::prelude::DataFrame) -> PyResult<Py<PyAny>> {
    use polars::prelude::ParquetWriter;
    let mut df = df.clone();
    let mut buf = Vec::new();
    ParquetWriter::new(&mut buf)
        .finish(&mut df)
        .map_err(|e| crate::engine_failure(e.into()))?;
    Ok(PyBytes::new(py, &buf).into_any().unbind())
}
