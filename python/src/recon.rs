//! The measurement side: `measure` (a simulated sparse measurement), `reconstruct` (the full
//! BTF from measured images) and `evaluate` (both, with the errors `btf eval` reports).

use std::ffi::CString;
use std::path::PathBuf;

use btf_color::ModelChannel;
use btf_io::Limits;
use btf_recon::{
    CrossValidation, DEFAULT_DIRECTION_TOLERANCE_DEG, Guard, Measurement, Noise, ReconParams,
    Solver,
};
use ndarray::Array4;
use numpy::PyArray4;
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;

use crate::arrays::copy_array;
use crate::btf::{PyBtf, btf_argument, channel_names};
use crate::convert::json;
use crate::errors::{PyResultExt, value_error};
use crate::model::PyModel;
use crate::progress;
use crate::sampling::sample_set;

/// The solver for `ridge`: `None` the paper's pseudo-inverse, `"auto"` ridge with λ by
/// cross-validation (folds seeded by `seed`), a number a fixed λ relative to ‖MUΣ‖₂².
fn solver(ridge: Option<&Bound<'_, PyAny>>, seed: u64) -> PyResult<Solver> {
    let Some(ridge) = ridge else {
        return Ok(Solver::PseudoInverse { rcond: None });
    };
    if let Ok(text) = ridge.extract::<String>() {
        return match text.as_str() {
            "auto" => Ok(Solver::RidgeCv(CrossValidation { seed, ..CrossValidation::default() })),
            _ => Err(value_error(format!(
                "ridge must be None, \"auto\" or a positive λ, got {text:?}"
            ))),
        };
    }
    match ridge.extract::<f64>() {
        Ok(l) if l.is_finite() && l > 0.0 => Ok(Solver::Ridge { relative_lambda: l }),
        _ => Err(value_error("ridge must be None, \"auto\" or a positive relative λ")),
    }
}

/// The guard `btf reconstruct` uses: the model's training range, else the measured range
/// (with a warning), or none for the raw solution.
fn guard(py: Python<'_>, model: &PyModel, raw: bool) -> PyResult<Guard> {
    if raw {
        return Ok(Guard::Off);
    }
    let guard = Guard::for_model(&model.model);
    if guard == Guard::Measured {
        let message = format!(
            "{} records no training range (an older fit); the reconstruction is bounded by the measured range instead",
            model.name()
        );
        let message = CString::new(message).unwrap_or_default();
        PyErr::warn(py, &py.get_type::<PyUserWarning>(), &message, 2)?;
    }
    Ok(guard)
}

/// Simulated sensor noise from `(shot, read)`.
fn noise(noise: Option<(f64, f64)>, seed: u64) -> Option<Noise> {
    noise.map(|(shot, read)| Noise { shot, read, seed })
}

/// Simulates measuring `btf` (a `Btf` or a path) at the pairs of `samples` (a `SampleSet`
/// or its file), as `btf measure` does: the images, a float32 array `[n, channel, y, x]`
/// in the order of `samples.pairs`, linear RGB, optionally with seeded sensor noise
/// `noise=(shot, read)` per value `x + sqrt(shot·max(x, 0))·z₁ + read·z₂`.
#[pyfunction]
#[pyo3(signature = (btf, samples, noise=None, seed=0, *, progress=None))]
pub fn measure<'py>(
    py: Python<'py>,
    btf: &Bound<'py, PyAny>,
    samples: &Bound<'py, PyAny>,
    noise: Option<(f64, f64)>,
    seed: u64,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray4<f32>>> {
    let btf = btf_argument(btf, progress)?;
    let full = &btf.get().btf;
    let set = sample_set(samples)?.get().on(full.lights(), full.views(), "the BTF")?;
    let noise = self::noise(noise, seed);
    let images = progress::run(py, progress, |_| -> btf_recon::Result<Array4<f32>> {
        let m = Measurement::simulate(full, &set.pairs, noise.as_ref())?;
        let (ns, nc, h, w) = (set.pairs.len(), m.channel_names().len(), m.height(), m.width());
        let (texels, data) = (h * w, m.data());
        // [channel][texel][sample] → [sample][channel][y][x]
        Ok(Array4::from_shape_fn((ns, nc, h, w), |(s, c, y, x)| {
            data[(c * texels + y * w + x) * ns + s]
        }))
    })?
    .py()?;
    Ok(PyArray4::from_owned_array(py, images))
}

/// Reconstructs the full BTF from a sparse measurement, as `btf reconstruct` does:
/// `B ≈ U (MU)⁺ B̃` per colour-model-11 channel, every overlapping patch blended.
///
/// `images` are the measured textures at the pairs of `samples` (a `SampleSet` or its
/// file): a float32 array `[n, channel, y, x]` in the order of `samples.pairs` (linear RGB,
/// e.g. a lab's own capture, or what `measure` returns), or the path of an exr-dir folder
/// (images matched to the model's directions within `tolerance` degrees). `ridge`: `None`
/// (the paper's pseudo-inverse), `"auto"` (λ by cross-validation, folds seeded by `seed`)
/// or a λ relative to ‖MUΣ‖₂². The result is bounded by the model's training range unless
/// `raw=True`.
#[pyfunction]
#[pyo3(signature = (model, samples, images, ridge=None, *, seed=0, raw=false, tolerance=DEFAULT_DIRECTION_TOLERANCE_DEG, progress=None), text_signature = "(model, samples, images, ridge=None, *, seed=0, raw=False, tolerance=2.0, progress=None)")]
#[allow(clippy::too_many_arguments)] // the Python signature
pub fn reconstruct(
    py: Python<'_>,
    model: &Bound<'_, PyModel>,
    samples: &Bound<'_, PyAny>,
    images: &Bound<'_, PyAny>,
    ridge: Option<&Bound<'_, PyAny>>,
    seed: u64,
    raw: bool,
    tolerance: f64,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyBtf> {
    let model = model.get();
    let info = model.model.info();
    let (lights, views) = (info.lights.clone(), info.views.clone());
    let set =
        sample_set(samples)?.get().on(&lights, &views, &format!("the model {}", model.name()))?;
    let pairs =
        btf_recon::sample_pairs(&set, model.model.channel(ModelChannel::LogY)).py()?.to_vec();
    let params = ReconParams::default().solver(solver(ridge, seed)?).guard(guard(py, model, raw)?);
    let measured = match images.extract::<PathBuf>() {
        Ok(dir) => progress::run(py, None, |_| -> btf_recon::Result<Measurement> {
            Measurement::read_exr_dir(&dir, lights, views, tolerance, &Limits::default())?
                .reordered(&pairs)
        })?
        .py()?,
        Err(_) => measurement(images, lights, views, pairs)?,
    };
    let channels = model.channels();
    let (btf, _report) = progress::run(py, progress, |sink| {
        btf_recon::reconstruct_material(&channels, &measured, &params, sink)
    })?
    .py()?;
    Ok(PyBtf::new(btf))
}

/// A measurement from images `[n, channel, y, x]` at `pairs`, in that order.
fn measurement(
    images: &Bound<'_, PyAny>,
    lights: btf_io::Sampling,
    views: btf_io::Sampling,
    pairs: Vec<(usize, usize)>,
) -> PyResult<Measurement> {
    let (values, shape) = copy_array::<f32>(images, 4, "[n, channel, y, x]")?;
    let [ns, nc, h, w] = shape[..] else { unreachable!("four dimensions checked") };
    if ns != pairs.len() {
        return Err(value_error(format!(
            "images hold {ns} measurements (axis 0), the sample set {} pairs",
            pairs.len()
        )));
    }
    let texels = h * w;
    // [sample][channel][texel] → [channel][texel][sample]
    let mut data = vec![0.0f32; values.len()];
    for (s, image) in values.chunks_exact(nc * texels.max(1)).enumerate() {
        for (ct, &v) in image.iter().enumerate() {
            data[ct * ns + s] = v;
        }
    }
    Measurement::from_data(w, h, lights, views, pairs, channel_names(nc), data).py()
}

/// Simulates measuring `truth` (a `Btf` or a path) at the pairs of `samples`, reconstructs
/// it and compares, as `btf eval --json` does; the dict has its keys: `projection_error`
/// and `reconstruction_error` (each `log_y`, `u_over_y`, `v_over_y`: relative Frobenius
/// errors in colour model 11), `rgb_error`, `psnr_rgb`, `psnr_rgb_clamped`,
/// `out_of_range`, `guard`, `seconds`, `channels`, `model`, `samples` (their paths, if
/// any) and `pairs`. `ridge`, `raw` as for `reconstruct`; `noise=(shot, read)` as for
/// `measure`, seeded by `seed` (which also seeds the cross-validation folds).
#[pyfunction]
#[pyo3(signature = (model, samples, truth, ridge=None, noise=None, seed=0, raw=false, *, progress=None))]
#[allow(clippy::too_many_arguments)] // the Python signature
pub fn evaluate<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyModel>,
    samples: &Bound<'py, PyAny>,
    truth: &Bound<'py, PyAny>,
    ridge: Option<&Bound<'py, PyAny>>,
    noise: Option<(f64, f64)>,
    seed: u64,
    raw: bool,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let model = model.get();
    let truth = btf_argument(truth, progress)?;
    let full = &truth.get().btf;
    let info = model.model.info();
    let samples = sample_set(samples)?;
    let set =
        samples.get().on(&info.lights, &info.views, &format!("the model {}", model.name()))?;
    let pairs = btf_recon::sample_pairs(&set, model.model.channel(ModelChannel::LogY)).py()?;
    let noise = self::noise(noise, seed);
    let params = ReconParams::default().solver(solver(ridge, seed)?).guard(guard(py, model, raw)?);
    let channels = model.channels();
    let (evaluation, _rec) = progress::run(py, progress, |sink| {
        btf_recon::evaluate(&channels, full, pairs, noise.as_ref(), &params, sink)
    })?
    .py()?;
    let mut value = serde_json::to_value(&evaluation)
        .map_err(|e| value_error(format!("the evaluation as JSON: {e}")))?;
    value["model"] = model.path().map(|p| p.display().to_string()).into();
    value["samples"] = samples.get().path().map(|p| p.display().to_string()).into();
    value["pairs"] = pairs.len().into();
    json(py, &value)
}
