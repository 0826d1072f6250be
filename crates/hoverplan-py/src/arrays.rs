//! numpy arrays out of the library's vectors (read-only: a plan is a record, not a buffer to
//! edit), numpy arrays in (any float or integer array-like the package has converted), and the
//! bytes a pickle carries (little-endian f64, exact).

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::IntoPyArray;
use pyo3::prelude::*;

fn read_only<'py, T: numpy::Element, D: numpy::ndarray::Dimension>(
    a: Bound<'py, numpy::PyArray<T, D>>,
) -> PyResult<Bound<'py, PyAny>> {
    let any = a.into_any();
    any.call_method1("setflags", (false,))?;
    Ok(any)
}

/// A read-only `(n,)` float64 array.
pub fn vec1<'py>(py: Python<'py>, v: &[f64]) -> PyResult<Bound<'py, PyAny>> {
    read_only(Array1::from(v.to_vec()).into_pyarray(py))
}

/// A read-only `(rows.len(), W)` float64 array.
pub fn rows<'py, const W: usize>(py: Python<'py>, rows: &[[f64; W]]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let a = Array2::from_shape_vec((rows.len(), W), flat)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    read_only(a.into_pyarray(py))
}

/// A read-only `(a, b, c)` float64 array from row-major `flat`.
pub fn cube<'py>(py: Python<'py>, shape: (usize, usize, usize), flat: &[f64]) -> PyResult<Bound<'py, PyAny>> {
    let a = Array3::from_shape_vec(shape, flat.to_vec())
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    read_only(a.into_pyarray(py))
}

/// A read-only `(n,)` array of any numpy element type.
pub fn vec_of<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>) -> PyResult<Bound<'py, PyAny>> {
    read_only(Array1::from(v).into_pyarray(py))
}

/// f64 values as little-endian bytes (exact, for pickling).
pub fn to_bytes(v: impl IntoIterator<Item = f64>) -> Vec<u8> {
    v.into_iter().flat_map(f64::to_le_bytes).collect()
}

/// The f64 values of [`to_bytes`].
pub fn from_bytes(b: &[u8]) -> Vec<f64> {
    b.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect()
}

/// Rows of width `W` from a flat vector (a trailing partial row is dropped).
pub fn chunked<const W: usize>(flat: &[f64]) -> Vec<[f64; W]> {
    flat.chunks_exact(W).map(|c| std::array::from_fn(|i| c[i])).collect()
}

/// `obj` as a C-contiguous `(n, width)` float64 array (anything numpy takes: lists, arrays of any
/// float or integer type); `err` builds the exception naming `what` and the `shape` expected.
pub fn float_rows<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    shape: &str,
    width: usize,
    err: fn(String) -> PyErr,
) -> PyResult<numpy::PyReadonlyArray2<'py, f64>> {
    let np = obj.py().import("numpy")?;
    let a = np
        .call_method1("ascontiguousarray", (obj, "float64"))
        .map_err(|e| err(format!("{what}: not an array of numbers ({e})")))?;
    checked_rows(a, what, shape, width, err)
}

/// `obj` as a C-contiguous `(n, width)` int64 array; a float or other non-integer array is an
/// error (a face index of 1.5 is not rounded).
pub fn int_rows<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    shape: &str,
    width: usize,
    err: fn(String) -> PyErr,
) -> PyResult<numpy::PyReadonlyArray2<'py, i64>> {
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("asarray", (obj,)).map_err(|e| err(format!("{what}: not an array ({e})")))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    let size: usize = a.getattr("size")?.extract()?;
    if size > 0 && kind != "i" && kind != "u" {
        let dtype = a.getattr("dtype")?.str()?.to_string();
        return Err(err(format!("{what}: must be integers, got dtype {dtype}")));
    }
    let a = np
        .call_method1("ascontiguousarray", (a, "int64"))
        .map_err(|e| err(format!("{what}: cannot be held as 64-bit integers ({e})")))?;
    checked_rows(a, what, shape, width, err)
}

fn checked_rows<'py, T: numpy::Element>(
    a: Bound<'py, PyAny>,
    what: &str,
    shape: &str,
    width: usize,
    err: fn(String) -> PyErr,
) -> PyResult<numpy::PyReadonlyArray2<'py, T>> {
    let dims: Vec<usize> = a.getattr("shape")?.extract()?;
    if dims.len() != 2 || dims[1] != width {
        return Err(err(format!("{what} must have shape {shape}, got {dims:?}")));
    }
    a.extract().map_err(|e: PyErr| err(format!("{what}: {e}")))
}
