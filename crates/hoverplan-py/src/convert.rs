//! Python values to JSON values and back. Floats cross exactly in both directions (no text in
//! between), which is what keeps settings given as a dict bit-identical to the same settings in
//! a scenario file.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;

/// A dict, list, tuple, str, bool, int, float or None (nested) as a JSON value; `what` names it
/// in errors.
pub fn to_json(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(u) = obj.extract::<u64>() {
            return Ok(Value::from(u));
        }
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::from(i));
        }
        return Err(PyTypeError::new_err(format!("{what}: integer {obj} is out of range")));
    }
    if obj.is_instance_of::<PyFloat>() {
        let f: f64 = obj.extract()?;
        // Non-finite numbers have no JSON form; the settings' own checks name them.
        return Ok(serde_json::Number::from_f64(f).map(Value::Number).unwrap_or(Value::Null));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| PyTypeError::new_err(format!("{what}: keys must be strings")))?;
            let inner = to_json(&v, &format!("{what}.{key}"))?;
            map.insert(key, inner);
        }
        return Ok(Value::Object(map));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() || obj.hasattr("tolist")? {
        let seq = if obj.hasattr("tolist")? { obj.call_method0("tolist")? } else { obj.clone() };
        if seq.is_instance_of::<PyFloat>() || seq.is_instance_of::<PyInt>() {
            return to_json(&seq, what);
        }
        let mut out = Vec::new();
        for item in seq.try_iter()? {
            out.push(to_json(&item?, what)?);
        }
        return Ok(Value::Array(out));
    }
    Err(PyTypeError::new_err(format!("{what}: cannot use a {} here", obj.get_type().name()?)))
}

/// A JSON value as Python objects (through the `json` module: dicts, lists, floats, None).
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (v.to_string(),))
}
