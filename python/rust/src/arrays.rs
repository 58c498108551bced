//! Results as Python objects: JSON-shaped values through `json.loads`, columns as numpy
//! arrays.

use crate::errors::json_err;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyList};

/// A JSON text as Python objects (`json.loads`: floats round-trip exactly).
pub(crate) fn loads<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

pub(crate) fn to_py<'py>(
    py: Python<'py>,
    v: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    loads(py, &serde_json::to_string(v).map_err(json_err)?)
}

pub(crate) fn numpy_from<'py>(
    py: Python<'py>,
    bytes: Vec<u8>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    py.import("numpy")?
        .call_method1("frombuffer", (PyByteArray::new(py, &bytes), dtype))
}

/// A writable 1-D numpy float64 array.
pub(crate) fn f64_array<'py>(py: Python<'py>, v: &[f64]) -> PyResult<Bound<'py, PyAny>> {
    numpy_from(py, v.iter().flat_map(|x| x.to_le_bytes()).collect(), "<f8")
}

pub(crate) fn u64_array<'py>(py: Python<'py>, v: &[u64]) -> PyResult<Bound<'py, PyAny>> {
    numpy_from(py, v.iter().flat_map(|x| x.to_le_bytes()).collect(), "<u8")
}

pub(crate) fn bool_array<'py>(py: Python<'py>, v: &[bool]) -> PyResult<Bound<'py, PyAny>> {
    numpy_from(py, v.iter().map(|&b| b as u8).collect(), "bool")
}

pub(crate) fn str_array<'py, S: AsRef<str>>(
    py: Python<'py>,
    v: &[S],
) -> PyResult<Bound<'py, PyAny>> {
    let list = PyList::new(py, v.iter().map(|s| s.as_ref()))?;
    py.import("numpy")?
        .call_method1("array", (list, py.import("builtins")?.getattr("str")?))
}
