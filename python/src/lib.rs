//! `sparse_btf._native`, the extension module behind the `sparse_btf` Python package: the
//! library crates' pipeline (read or synthesise, fit, sample, measure, reconstruct,
//! evaluate) on numpy arrays.
//!
//! Key decision: Python objects own the libraries' values (`Btf`, `ClusterModel`,
//! `SampleSetFile`) and are frozen, so arrays handed to Python are read-only views of
//! their memory rather than copies (`arrays.rs`), and a long call can read them on another
//! thread with the GIL released (`progress.rs`).

mod arrays;
mod btf;
mod convert;
mod errors;
mod model;
mod progress;
mod recon;
mod sampling;
mod source;
mod synth;

use pyo3::prelude::*;

/// The extension module; `sparse_btf/__init__.py` re-exports it.
#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<btf::PyBtf>()?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<sampling::PySampleSet>()?;
    m.add_function(wrap_pyfunction!(btf::read, m)?)?;
    m.add_function(wrap_pyfunction!(synth::synth, m)?)?;
    m.add_function(wrap_pyfunction!(model::fit, m)?)?;
    m.add_function(wrap_pyfunction!(sampling::sample, m)?)?;
    m.add_function(wrap_pyfunction!(recon::measure, m)?)?;
    m.add_function(wrap_pyfunction!(recon::reconstruct, m)?)?;
    m.add_function(wrap_pyfunction!(recon::evaluate, m)?)?;
    Ok(())
}
