//! Small conversions between the libraries' values and Python's: samplings as `[n, 2]`
//! arrays of θ, φ in degrees, JSON values as dicts and lists.

use btf_io::{Direction, Sampling};
use ndarray::Array2;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays::copy_array;
use crate::errors::value_error;

/// A sampling's directions as a `[n, 2]` array of θ, φ in degrees.
pub fn degrees<'py>(py: Python<'py>, sampling: &Sampling) -> Bound<'py, PyArray2<f64>> {
    let dirs = sampling.directions();
    let array = Array2::from_shape_fn((dirs.len(), 2), |(i, j)| dirs[i].degrees()[j]);
    PyArray2::from_owned_array(py, array)
}

/// A sampling from a name (`dome151`, `ubo81`, `hemiRxO`) or a `[n, 2]` array of θ, φ in
/// degrees; an array holding a named sampling's directions gets its name.
pub fn sampling(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Sampling> {
    if let Ok(name) = obj.extract::<String>() {
        return Sampling::by_name(&name).ok_or_else(|| {
            value_error(format!(
                "{what}: unknown sampling {name:?} (dome151, ubo81 or hemiRxO, e.g. hemi3x8)"
            ))
        });
    }
    let (values, shape) =
        copy_array::<f64>(obj, 2, &format!("for {what}, [n, 2] of θ, φ in degrees"))?;
    if shape[1] != 2 || shape[0] == 0 {
        return Err(value_error(format!(
            "{what} must be a non-empty [n, 2] array of θ, φ in degrees, got shape {shape:?}"
        )));
    }
    let mut directions = Vec::with_capacity(shape[0]);
    for pair in values.chunks_exact(2) {
        let (theta, phi) = (pair[0], pair[1]);
        if !(theta.is_finite() && phi.is_finite()) {
            return Err(value_error(format!("{what}: direction ({theta}, {phi}) is not finite")));
        }
        directions.push(Direction::from_degrees(theta, phi));
    }
    let custom = Sampling::new("custom", directions);
    // The libraries' own tolerance for samplings that went through f32 (file headers).
    let named = ["dome151", "ubo81"]
        .into_iter()
        .filter_map(Sampling::by_name)
        .find(|s| s.same_directions(&custom, 1e-6));
    Ok(named.unwrap_or(custom))
}

/// A sampling argument (see [`sampling`]), for signatures with a named default.
pub struct SamplingArg(pub Sampling);

impl SamplingArg {
    /// The sampling of a known name.
    ///
    /// # Panics
    /// If the name is not one `Sampling::by_name` knows (a programmer error).
    pub fn named(name: &str) -> Self {
        SamplingArg(Sampling::by_name(name).expect("a known sampling name"))
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for SamplingArg {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        sampling(&obj, "sampling").map(SamplingArg)
    }
}

/// A JSON value as the Python object `json.loads` would give.
pub fn json<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i)) => i.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (key, item) in map {
                dict.set_item(key, json(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// Components per channel from `K` or `(K_Y, K_U, K_V)`.
pub fn components(obj: &Bound<'_, PyAny>) -> PyResult<[usize; 3]> {
    if let Ok(k) = obj.extract::<usize>() {
        return Ok([k; 3]);
    }
    obj.extract::<(usize, usize, usize)>()
        .map(|(a, b, c)| [a, b, c])
        .map_err(|_| value_error("components must be K or (K_Y, K_U, K_V), non-negative integers"))
}
