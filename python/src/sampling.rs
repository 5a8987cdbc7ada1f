//! `SampleSet`: the (light, view) pairs to measure, chosen by `sample` for a model, in the
//! JSON file form `btf sample` writes.

use std::path::PathBuf;
use std::sync::{Mutex, PoisonError};
use std::time::Instant;

use btf_color::ModelChannel;
use btf_io::Sampling;
use btf_sampling::{Budget, SampleSet, SampleSetFile, StrategyParams, strategy_by_name};
use ndarray::Array2;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{PyResultExt, value_error};
use crate::model::PyModel;
use crate::progress;

/// A sample set: distinct (light, view) index pairs of a model's samplings, the strategy
/// that chose them and κ, the condition number of the measurement matrix for the model's
/// basis (`btf sample` writes the same file).
#[pyclass(frozen, name = "SampleSet", module = "sparse_btf")]
pub struct PySampleSet {
    file: SampleSetFile,
    /// The file it was read from or last saved to.
    path: Mutex<Option<PathBuf>>,
}

impl PySampleSet {
    /// The path it was read from or saved to.
    pub fn path(&self) -> Option<PathBuf> {
        self.path.lock().unwrap_or_else(PoisonError::into_inner).clone()
    }

    /// The pairs, checked against the samplings they are used with (the stored directions
    /// must be those at the indices), `against` naming them in errors: a `ValueError`, as
    /// the set is valid but does not fit these data.
    pub fn on(&self, lights: &Sampling, views: &Sampling, against: &str) -> PyResult<SampleSet> {
        let label = self.path().unwrap_or_else(|| PathBuf::from("the sample set"));
        self.file
            .sample_set_on(&label, lights, views, against)
            .map_err(|e| value_error(e.to_string()))
    }
}

#[pymethods]
impl PySampleSet {
    /// Reads a sample-set file (JSON, as `btf sample` writes it).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let file = SampleSetFile::read(&path).py()?;
        Ok(PySampleSet { file, path: Mutex::new(Some(path)) })
    }

    /// Writes the sample-set file (JSON, atomically).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.file.write(&path).py()?;
        *self.path.lock().unwrap_or_else(PoisonError::into_inner) = Some(path);
        Ok(())
    }

    /// The pairs, an int64 array `[n, 2]` of light and view indices.
    #[getter]
    fn pairs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        let p = &self.file.pairs;
        // Indices of a sampling of at most a few thousand directions fit any integer type.
        let array = Array2::from_shape_fn((p.len(), 2), |(i, j)| p[i][j] as i64);
        PyArray2::from_owned_array(py, array)
    }

    /// κ of the measurement matrix for the model's basis (`inf` if rank-deficient).
    #[getter]
    fn kappa(&self) -> f64 {
        self.file.kappa
    }

    /// The strategy that chose the set (`alg1`, `pmap7`, …).
    #[getter]
    fn strategy(&self) -> &str {
        &self.file.strategy
    }

    /// The seed the strategy ran with.
    #[getter]
    fn seed(&self) -> u64 {
        self.file.seed
    }

    /// What measuring it costs: `{"pairs", "lights" (dome shots), "cameras"}`.
    #[getter]
    fn cost<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.file.cost;
        let dict = PyDict::new(py);
        dict.set_item("pairs", c.pairs)?;
        dict.set_item("lights", c.lights)?;
        dict.set_item("cameras", c.cameras)?;
        Ok(dict)
    }

    /// The file it was read from or last saved to, or `None`.
    #[getter(path)]
    fn path_str(&self) -> Option<String> {
        self.path().map(|p| p.display().to_string())
    }

    fn __len__(&self) -> usize {
        self.file.pairs.len()
    }

    fn __repr__(&self) -> String {
        let c = self.file.cost;
        format!(
            "<sparse_btf.SampleSet {}: {} pairs ({} lights, {} cameras), κ = {:.4}>",
            self.file.strategy, c.pairs, c.lights, c.cameras, self.file.kappa
        )
    }
}

/// Chooses the (light, view) pairs to measure for `model`, as `btf sample` does:
/// `strategy` `"alg1"` (Algorithm 1), `"alg1-naive"`, `"pmapN"` (the N×N parabolic grid,
/// `"pmap7"` = 37 × 37 pairs on the dome; its own pair count), `"product"` (light ×
/// camera subsets of `lights` × `views`), `"greedy"` or `"random"`, within `budget` pairs,
/// on the basis of `channel`. `steps` and `patience` bound the search (alg1: 2000 steps).
#[pyfunction]
#[pyo3(signature = (model, strategy="alg1", budget=1369, seed=0, *, lights=None, views=None, steps=None, patience=None, channel="log_y", progress=None))]
#[allow(clippy::too_many_arguments)] // the Python signature
pub fn sample(
    py: Python<'_>,
    model: &Bound<'_, PyModel>,
    strategy: &str,
    budget: usize,
    seed: u64,
    lights: Option<usize>,
    views: Option<usize>,
    steps: Option<usize>,
    patience: Option<usize>,
    channel: &str,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PySampleSet> {
    let channel_name = channel;
    let channel = ModelChannel::from_name(channel).ok_or_else(|| {
        value_error(format!("unknown channel {channel:?} (log_y, u_over_y, v_over_y)"))
    })?;
    let params = StrategyParams::default().steps(steps).patience(patience);
    let strategy = strategy_by_name(strategy, &params).py()?;
    let owner = model.get();
    let basis = owner.model.channel(channel);
    let budget = Budget::pairs(budget).lights(lights).views(views);
    let start = Instant::now();
    let set =
        progress::run(py, progress, |sink| strategy.select(basis, &budget, seed, sink))?.py()?;
    let parameters = serde_json::json!({
        "budget": budget.pairs, "lights": lights, "views": views,
        "steps": steps, "patience": patience, "channel": channel_name,
        "seconds": start.elapsed().as_secs_f64(),
    });
    let file = SampleSetFile::new(&set, basis, &owner.name(), parameters).py()?;
    Ok(PySampleSet { file, path: Mutex::new(None) })
}

/// The sample set `samples` (a `SampleSet` or a path to its file).
pub fn sample_set(samples: &Bound<'_, PyAny>) -> PyResult<Py<PySampleSet>> {
    if let Ok(set) = samples.cast::<PySampleSet>() {
        return Ok(set.clone().unbind());
    }
    let path: PathBuf = samples
        .extract()
        .map_err(|_| value_error("samples must be a SampleSet or the path of its file"))?;
    Py::new(samples.py(), PySampleSet::load(path)?)
}
