//! numpy arrays in and out: read-only views of data the Rust objects own (no copy), and
//! copies of the caller's arrays in C order.

use ndarray::{ArrayView, Dimension};
use numpy::{
    AllowTypeChange, Element, PyArray, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::errors::value_error;

/// A read-only numpy view of `view`, which must point into data owned by `owner` (a frozen
/// Python object of this module): the array keeps `owner` alive and never copies.
///
/// `owner` being frozen is what makes the view sound: its Rust value is never mutated nor
/// moved after construction, so the memory stays where it is until `owner` dies, and the
/// view being read-only means Python cannot write where a long call, running without the
/// GIL, may be reading.
#[allow(unsafe_code)]
pub fn view_of<'py, D: Dimension>(
    owner: Bound<'py, PyAny>,
    view: &ArrayView<'_, f32, D>,
) -> Bound<'py, PyArray<f32, D>> {
    // SAFETY: the caller passes a view into `owner`'s own frozen data (see above), and the
    // returned array holds a reference to `owner`, so the data outlive the array.
    let array = unsafe { PyArray::borrow_from_array(view, owner) };
    // Fresh, so no other borrow exists; numpy then refuses to make it writeable again.
    drop(array.readwrite().make_nonwriteable());
    array
}

/// The values of an array-like of `ndim` dimensions as `T` (numpy converts other dtypes)
/// in C order, with its shape; `layout` names the axes in the error for another number of
/// dimensions.
pub fn copy_array<T>(
    obj: &Bound<'_, PyAny>,
    ndim: usize,
    layout: &str,
) -> PyResult<(Vec<T>, Vec<usize>)>
where
    T: Element + Copy,
    for<'a, 'py> Vec<T>: FromPyObject<'a, 'py>,
{
    let array: PyArrayLikeDyn<'_, T, AllowTypeChange> = obj.extract()?;
    let shape = array.shape().to_vec();
    if shape.len() != ndim {
        return Err(value_error(format!(
            "expected an array of {ndim} dimensions {layout}, got shape {shape:?}"
        )));
    }
    let values = match array.as_slice() {
        Ok(slice) => slice.to_vec(),
        // Not C-contiguous (a transposed or sliced view): copied in logical order.
        Err(_) => array.as_array().iter().copied().collect(),
    };
    Ok((values, shape))
}
