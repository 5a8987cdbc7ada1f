//! `Model`: a cluster model (a basis per colour-model-11 channel), fitted by `fit` or read
//! from a model file.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

use btf_color::ModelChannel;
use btf_model::{ClusterFitParams, ClusterModel, FitOutcome, Fitter, LinearModel, ModelKind};
use btf_synth::{Class, ClassSource};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};

use crate::arrays::view_of;
use crate::btf::PyBtf;
use crate::convert::{self, SamplingArg, degrees};
use crate::errors::{PyResultExt, value_error};
use crate::progress;
use crate::source::{Material, Materials};

/// A linear model of a material cluster: per colour-model-11 channel (`log_y`,
/// `u_over_y`, `v_over_y`) an orthonormal basis of single texels' ABRDFs (`kind`
/// `"abrdf"`) or of `patch`×`patch` patches (`"abtf"`), as `btf fit` writes it.
///
/// A basis row is `t·n + v·n_lights + l` for texel `t = dy·patch + dx` of the patch and
/// the pair of light `l` and view `v`, `n = n_lights·n_views` (README, "Model files").
#[pyclass(frozen, name = "Model", module = "sparse_btf")]
pub struct PyModel {
    pub model: ClusterModel,
    /// The file it was loaded from or last saved to: what sample sets and evaluations name.
    path: Mutex<Option<PathBuf>>,
}

impl PyModel {
    fn new(model: ClusterModel, path: Option<PathBuf>) -> Self {
        PyModel { model, path: Mutex::new(path) }
    }

    /// The file name the results record: the model's path, or `model` if it has none.
    pub fn name(&self) -> String {
        self.path().map_or_else(|| "model".to_string(), |p| p.display().to_string())
    }

    /// The path the model was loaded from or saved to.
    pub fn path(&self) -> Option<PathBuf> {
        self.path.lock().unwrap_or_else(PoisonError::into_inner).clone()
    }

    /// The three channel models in colour-model-11 order, as btf-recon takes them.
    pub fn channels(&self) -> btf_recon::ChannelModels<'_> {
        self.model.linear_models()
    }
}

/// A channel given as 0–2 or by name.
fn channel(obj: &Bound<'_, PyAny>) -> PyResult<ModelChannel> {
    if let Ok(i) = obj.extract::<usize>() {
        return ModelChannel::ALL.get(i).copied().ok_or_else(|| {
            value_error(format!("channel {i}: there are 3 (0 log_y, 1 u_over_y, 2 v_over_y)"))
        });
    }
    let name: String =
        obj.extract().map_err(|_| value_error("channel must be 0, 1, 2 or a name"))?;
    ModelChannel::from_name(&name)
        .ok_or_else(|| value_error(format!("unknown channel {name:?} (log_y, u_over_y, v_over_y)")))
}

#[pymethods]
impl PyModel {
    /// Reads a model file (safetensors, as `btf fit` writes it); the file is checked
    /// (finite values, orthonormal bases, descending singular values).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let model = progress::run(py, None, |_| ClusterModel::load(&path))?.py()?;
        Ok(PyModel::new(model, Some(path)))
    }

    /// Writes the model file (safetensors, atomically: a temporary name renamed into place).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let model = &self.model;
        progress::run(py, None, |_| model.save(&path))?.py()?;
        *self.path.lock().unwrap_or_else(PoisonError::into_inner) = Some(path);
        Ok(())
    }

    /// The basis of `channel` (0–2 or `"log_y"`, `"u_over_y"`, `"v_over_y"`): a read-only
    /// float32 view `[rows, k]` of this object's memory (column-major), orthonormal
    /// columns by descending singular value.
    fn basis<'py>(
        slf: Bound<'py, Self>,
        channel: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let c = self::channel(channel)?;
        let basis = slf.get().model.channel(c).basis();
        Ok(view_of(slf.clone().into_any(), &basis))
    }

    /// The singular values of `channel`'s basis, descending: a read-only float32 view `[k]`.
    fn singular_values<'py>(
        slf: Bound<'py, Self>,
        channel: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let c = self::channel(channel)?;
        let values = slf.get().model.channel(c).singular_values();
        Ok(view_of(slf.clone().into_any(), &values))
    }

    /// `"abrdf"` or `"abtf"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.model.info().kind {
            ModelKind::Abrdf => "abrdf",
            ModelKind::Abtf { .. } => "abtf",
        }
    }

    /// The patch edge p (1 for an ABRDF model).
    #[getter]
    fn patch(&self) -> usize {
        self.model.info().kind.patch()
    }

    /// Basis vectors per channel: `(k_log_y, k_u_over_y, k_v_over_y)`.
    #[getter]
    fn components(&self) -> (usize, usize, usize) {
        let [a, b, c] = self.model.info().components;
        (a, b, c)
    }

    /// The light directions, `[n_lights, 2]`: θ, φ in degrees.
    #[getter]
    fn lights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        degrees(py, &self.model.info().lights)
    }

    /// The view directions, `[n_views, 2]`: θ, φ in degrees.
    #[getter]
    fn views<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        degrees(py, &self.model.info().views)
    }

    /// The names of the training materials.
    #[getter]
    fn materials(&self) -> Vec<String> {
        self.model.info().materials.clone()
    }

    /// The per-channel `(min, max)` of the training data in colour model 11, which bounds
    /// reconstructions (the guard); `None` if the file records none.
    #[getter]
    fn value_range(&self) -> Option<Vec<(f32, f32)>> {
        self.model.info().value_range.map(|r| r.iter().map(|[a, b]| (*a, *b)).collect())
    }

    /// The file the model was loaded from or last saved to, or `None`.
    #[getter(path)]
    fn path_str(&self) -> Option<String> {
        self.path().map(|p| p.display().to_string())
    }

    fn __repr__(&self) -> String {
        let info = self.model.info();
        format!(
            "<sparse_btf.Model {} patch {}, components {:?}, {}×{} light×view directions, {} materials>",
            self.kind(),
            self.patch(),
            info.components,
            info.lights.len(),
            info.views.len(),
            info.materials.len()
        )
    }
}

/// Components per channel: `K` or `(K_Y, K_U, K_V)`.
#[derive(Clone, Copy)]
pub struct Components(pub [usize; 3]);

impl<'a, 'py> FromPyObject<'a, 'py> for Components {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        convert::components(&obj).map(Components)
    }
}

/// BTF files of a folder (sorted, temporaries skipped), as `btf fit --from DIR` takes them.
fn folder_files(dir: &Path) -> PyResult<Vec<PathBuf>> {
    let mut files = btf_io::list_files(dir).py()?;
    files.retain(|p| btf_io::detect(p).is_ok());
    if files.is_empty() {
        return Err(value_error(format!("{} holds no BTF files", dir.display())));
    }
    Ok(files)
}

/// One item of `materials`: a `Btf` or a path.
fn material(item: &Bound<'_, PyAny>) -> PyResult<Material> {
    if let Ok(btf) = item.cast::<PyBtf>() {
        return Ok(Material::Memory(btf.clone().unbind()));
    }
    item.extract::<PathBuf>().map(Material::File).map_err(|_| {
        value_error(format!(
            "a training material must be a Btf or a path, got {}",
            item.get_type().name().map_or_else(|_| "?".to_string(), |n| n.to_string())
        ))
    })
}

/// The training materials: a class name, a folder, one `Btf` or path, or a list of them.
fn source(
    materials: &Bound<'_, PyAny>,
    size: usize,
    sampling: SamplingArg,
    members: Option<Vec<usize>>,
) -> PyResult<Box<dyn btf_io::MaterialSource>> {
    if materials.is_instance_of::<PyList>() || materials.is_instance_of::<PyTuple>() {
        let items: Vec<Material> =
            materials.try_iter()?.map(|item| material(&item?)).collect::<PyResult<_>>()?;
        return Ok(Box::new(Materials::new(items)));
    }
    if let Ok(name) = materials.extract::<String>()
        && !Path::new(&name).exists()
    {
        let class = Class::from_id(&name).py()?;
        let members = members.unwrap_or_else(|| (1..=11).collect());
        if let Some(&bad) = members.iter().find(|&&m| m == 0 || m > 12) {
            return Err(value_error(format!("the built-in classes have members 1–12, got {bad}")));
        }
        let s = sampling.0;
        return Ok(Box::new(ClassSource::new(class, members, size, s.clone(), s)));
    }
    if let Ok(path) = materials.extract::<PathBuf>()
        && path.is_dir()
    {
        let files = folder_files(&path)?.into_iter().map(Material::File).collect();
        return Ok(Box::new(Materials::new(files)));
    }
    Ok(Box::new(Materials::new(vec![material(materials)?])))
}

/// Fits a cluster model, as `btf fit` does: per material and channel an eigenspace of
/// `components` vectors (`K` or `(K_Y, K_U, K_V)`; ABTF: non-overlapping
/// `patch`×`patch` patches), merged to `keep` components.
///
/// `materials` is a built-in class name (members `members`, default 1–11, generated at
/// `size`² texels and `sampling` directions, as `btf fit --class`), a folder of BTF files,
/// or a `Btf`, a path, or a list of them. `fitter` is `"randomized"`, `"em-pca"` or
/// `"exact"`; `mean=True` fits centred data. With `checkpoints` (a folder) every
/// (material, channel) eigenspace is saved, and a rerun resumes where an interrupted fit
/// stopped.
#[pyfunction]
#[pyo3(
    signature = (materials, kind="abtf", patch=3, components=Components([200, 100, 100]), keep=2048, seed=0, progress=None, *, size=32, sampling=SamplingArg::named("dome151"), members=None, fitter="randomized", mean=false, checkpoints=None),
    text_signature = "(materials, kind='abtf', patch=3, components=(200, 100, 100), keep=2048, seed=0, progress=None, *, size=32, sampling='dome151', members=None, fitter='randomized', mean=False, checkpoints=None)"
)]
#[allow(clippy::too_many_arguments)] // the Python signature
pub fn fit(
    py: Python<'_>,
    materials: &Bound<'_, PyAny>,
    kind: &str,
    patch: usize,
    components: Components,
    keep: usize,
    seed: u64,
    progress: Option<&Bound<'_, PyAny>>,
    size: usize,
    sampling: SamplingArg,
    members: Option<Vec<usize>>,
    fitter: &str,
    mean: bool,
    checkpoints: Option<PathBuf>,
) -> PyResult<PyModel> {
    let kind = match kind {
        "abrdf" => ModelKind::Abrdf,
        "abtf" => ModelKind::Abtf { patch },
        other => {
            return Err(value_error(format!("kind must be \"abtf\" or \"abrdf\", got {other:?}")));
        }
    };
    let fitter = Fitter::by_name(fitter).ok_or_else(|| {
        value_error(format!("unknown fitter {fitter:?} (one of {})", Fitter::NAMES.join(", ")))
    })?;
    let mut params =
        ClusterFitParams::new(kind).components(components.0).keep(keep).fitter(fitter).seed(seed);
    params.mean = mean;
    params.checkpoint_dir = checkpoints;
    params.check().py()?;
    let source = source(materials, size, sampling, members)?;
    let outcome =
        progress::run(py, progress, |sink| btf_model::fit_cluster(source.as_ref(), &params, sink))?
            .py()?;
    match outcome {
        FitOutcome::Done(model) => Ok(PyModel::new(model, None)),
        FitOutcome::Stopped { completed, total } => {
            Err(PyRuntimeError::new_err(format!("stopped after {completed} of {total} materials")))
        }
    }
}
