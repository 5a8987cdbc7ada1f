//! `synth`: a material of the built-in procedural database.

use btf_synth::{Class, MaterialSpec, SynthOptions};
use pyo3::prelude::*;

use crate::btf::PyBtf;
use crate::convert::SamplingArg;
use crate::errors::PyResultExt;
use crate::progress;

/// Generates member `index` (1–12; 12 is held out of the class models) of the built-in
/// class `cls` (carpet, cloth, gravel, leather, metal, stone, wall-tile, wallpaper, wood)
/// at `size`×`size` texels, with the same `sampling` for lights and views (a name:
/// `"dome151"`, `"ubo81"`, `"hemiRxO"` such as `"hemi3x8"`, or a `[n, 2]` array of θ, φ in
/// degrees) and `subsamples` footprint samples per texel axis. `seed` 0 is the default
/// database; the same arguments give the same material bit for bit, as `btf synth` does.
#[pyfunction]
#[pyo3(
    signature = (cls, index, size, sampling=SamplingArg::named("dome151"), seed=0, *, subsamples=2, progress=None),
    text_signature = "(cls, index, size, sampling='dome151', seed=0, *, subsamples=2, progress=None)"
)]
#[allow(clippy::too_many_arguments)] // the Python signature
pub fn synth(
    py: Python<'_>,
    cls: &str,
    index: usize,
    size: usize,
    sampling: SamplingArg,
    seed: u64,
    subsamples: usize,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyBtf> {
    let directions = sampling.0;
    let spec = MaterialSpec { class: Class::from_id(cls).py()?, index, size, seed };
    spec.validate().py()?;
    let options = SynthOptions { subsamples, ..SynthOptions::default() };
    let btf = progress::run(py, progress, |sink| {
        btf_synth::generate(&spec, &directions, &directions, &options, sink)
    })?
    .py()?;
    Ok(PyBtf::new(btf))
}
