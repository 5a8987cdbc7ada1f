//! `Btf`: a material's BTF as a numpy array, and reading and writing it in every form the
//! tool knows (Bonn BDI, DFMF and FMF files, exr-dir folders, UBO2003 / ATRIUM zips).

use std::path::{Path, PathBuf};

use btf_io::{Btf, Crop, ExrDirOptions, Format, ReadOptions, WriteOptions};
use ndarray::{ArrayView3, ArrayView5, ShapeBuilder};
use numpy::{PyArray2, PyArray3, PyArray5};
use pyo3::prelude::*;

use crate::arrays::{copy_array, view_of};
use crate::convert::{degrees, sampling};
use crate::errors::{PyResultExt, value_error};
use crate::progress;

/// A bidirectional texture function: per channel (linear RGB) the value of every texel at
/// every (light, view) pair of its samplings.
///
/// `data` is a read-only float32 array `[channel, y, x, view, light]` that shares the
/// memory of this object (no copy); `y` is the stored row (row 0 on top), `x` the column.
/// Make a changed material with `Btf.from_numpy(changed, btf.lights, btf.views)`.
/// Made by `read`, `synth`, `reconstruct` and `Btf.from_numpy`.
#[pyclass(frozen, name = "Btf", module = "sparse_btf")]
pub struct PyBtf {
    pub btf: Btf,
}

impl PyBtf {
    pub fn new(btf: Btf) -> Self {
        PyBtf { btf }
    }

    fn check_texel(&self, x: usize, y: usize) -> PyResult<()> {
        let (w, h) = (self.btf.width(), self.btf.height());
        if x >= w || y >= h {
            return Err(value_error(format!(
                "texel ({x}, {y}) is outside the {w}×{h} texture (x < {w}, y < {h})"
            )));
        }
        Ok(())
    }
}

/// Channel names for `n` channels given as numbers: RGB for three.
pub fn channel_names(n: usize) -> Vec<String> {
    if n == 3 { Btf::rgb_names() } else { (0..n).map(|c| format!("C{c}")).collect() }
}

#[pymethods]
impl PyBtf {
    /// A Btf from a numpy array `data` of shape `[channel, y, x, view, light]` (linear RGB
    /// for three channels; converted to float32 and copied) and its samplings: each a
    /// `[n, 2]` array of θ, φ in degrees (as `Btf.lights` gives) or a sampling name
    /// (`"dome151"`, `"ubo81"`, `"hemi3x8"`).
    #[staticmethod]
    fn from_numpy(
        data: &Bound<'_, PyAny>,
        lights: &Bound<'_, PyAny>,
        views: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let (lights, views) = (sampling(lights, "lights")?, sampling(views, "views")?);
        let (values, shape) = copy_array::<f32>(data, 5, "[channel, y, x, view, light]")?;
        let [c, h, w, nv, nl] = shape[..] else { unreachable!("five dimensions checked") };
        if (nv, nl) != (views.len(), lights.len()) {
            return Err(value_error(format!(
                "data hold {nv} views × {nl} lights (axes 3 and 4), the samplings {} views and {} lights",
                views.len(),
                lights.len()
            )));
        }
        let btf = Btf::from_data(w, h, channel_names(c), lights, views, values).py()?;
        Ok(PyBtf::new(btf))
    }

    /// The values, a read-only float32 view `[channel, y, x, view, light]` of this object's
    /// memory.
    #[getter]
    fn data<'py>(slf: Bound<'py, Self>) -> Bound<'py, PyArray5<f32>> {
        let b = &slf.get().btf;
        let shape = (b.channel_count(), b.height(), b.width(), b.views().len(), b.lights().len());
        let view = ArrayView5::from_shape(shape, b.data()).expect("Btf data are [c][y][x][v][l]");
        view_of(slf.clone().into_any(), &view)
    }

    /// The light directions, `[n_lights, 2]`: θ, φ in degrees.
    #[getter]
    fn lights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        degrees(py, self.btf.lights())
    }

    /// The view directions, `[n_views, 2]`: θ, φ in degrees.
    #[getter]
    fn views<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        degrees(py, self.btf.views())
    }

    /// The names of the light and view samplings (`dome151`, `ubo81`, `hemi3x8`, a file's
    /// name, or `custom`).
    #[getter]
    fn samplings(&self) -> (String, String) {
        (self.btf.lights().name().to_string(), self.btf.views().name().to_string())
    }

    /// Texels per row.
    #[getter]
    fn width(&self) -> usize {
        self.btf.width()
    }

    /// Texel rows.
    #[getter]
    fn height(&self) -> usize {
        self.btf.height()
    }

    /// The channel names (`R`, `G`, `B`).
    #[getter]
    fn channels(&self) -> Vec<String> {
        self.btf.channel_names().to_vec()
    }

    /// The shape of `data`: `(channels, height, width, views, lights)`.
    #[getter]
    fn shape(&self) -> (usize, usize, usize, usize, usize) {
        let b = &self.btf;
        (b.channel_count(), b.height(), b.width(), b.views().len(), b.lights().len())
    }

    /// One texel's ABRDF, a read-only view `[channel, view, light]` (`data[:, y, x]`); `x`
    /// is the column, `y` the stored row (row 0 on top).
    fn abrdf<'py>(
        slf: Bound<'py, Self>,
        x: usize,
        y: usize,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let this = slf.get();
        this.check_texel(x, y)?;
        let b = &this.btf;
        let (nc, nl, nv, plane) =
            (b.channel_count(), b.lights().len(), b.views().len(), b.texels() * b.pairs());
        let start = (y * b.width() + x) * b.pairs();
        let view = ArrayView3::from_shape((nc, nv, nl).strides((plane, nl, 1)), &b.data()[start..])
            .expect("strides stay inside the data");
        Ok(view_of(slf.clone().into_any(), &view))
    }

    /// The texture at one (light, view) pair of indices, a read-only view
    /// `[channel, y, x]` (`data[:, :, :, view, light]`), row 0 on top.
    fn texture<'py>(
        slf: Bound<'py, Self>,
        light: usize,
        view: usize,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let b = &slf.get().btf;
        let (nl, nv) = (b.lights().len(), b.views().len());
        if light >= nl || view >= nv {
            return Err(value_error(format!(
                "pair (light {light}, view {view}) is outside the {nl}×{nv} light×view sampling"
            )));
        }
        let (n, plane) = (b.pairs(), b.texels() * b.pairs());
        let shape = (b.channel_count(), b.height(), b.width()).strides((plane, b.width() * n, n));
        let view = ArrayView3::from_shape(shape, &b.data()[b.pair_index(light, view)..])
            .expect("strides stay inside the data");
        Ok(view_of(slf.clone().into_any(), &view))
    }

    /// Writes the BTF to `path` as `format`: `"bdi"` (f16 ABRDFs), `"dfmf"` (colour
    /// model 11, a truncated SVD per channel, `components` per channel, default all),
    /// `"fmf"` or `"exr-dir"` (a folder of one linear EXR per pair plus manifest.json).
    /// By default the format follows the extension (`.bdi`, `.btf` → DFMF; an existing
    /// folder → exr-dir). The file is written to a temporary name and renamed into place.
    #[pyo3(signature = (path, format=None, *, components=None, progress=None))]
    fn write(
        &self,
        py: Python<'_>,
        path: PathBuf,
        format: Option<&str>,
        components: Option<usize>,
        progress: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let format = output_format(format, &path)?;
        let btf = &self.btf;
        progress::run(py, progress, |sink| match format {
            Some(format) => {
                btf_io::write_with(&path, btf, &WriteOptions { format, components }, sink)
            }
            None => {
                let options = ExrDirOptions {
                    tool: "sparse_btf".into(),
                    version: env!("CARGO_PKG_VERSION").into(),
                    ..ExrDirOptions::default()
                };
                btf_io::write_exr_dir_with(&path, btf, None, &options).map(drop)
            }
        })?
        .py()
    }

    fn __repr__(&self) -> String {
        let b = &self.btf;
        format!(
            "<sparse_btf.Btf {}×{} texels, channels {}, {}×{} light×view directions ({} / {})>",
            b.width(),
            b.height(),
            b.channel_names().join(","),
            b.lights().len(),
            b.views().len(),
            b.lights().name(),
            b.views().name()
        )
    }
}

/// The Bonn format for `name` or the path's extension; `None` for an exr-dir folder.
fn output_format(name: Option<&str>, path: &Path) -> PyResult<Option<Format>> {
    match name {
        Some("exr-dir") => Ok(None),
        Some(name) => match Format::from_name(name) {
            Some(f @ (Format::Bdi | Format::Dfmf | Format::Fmf)) => Ok(Some(f)),
            _ => Err(value_error(format!("unknown format {name:?} (bdi, dfmf, fmf or exr-dir)"))),
        },
        None if path.is_dir() => Ok(None),
        None => match Format::from_extension(path) {
            Some(f) => Ok(Some(f)),
            None => Err(value_error(format!(
                "cannot tell the format from {}; name it .bdi or .btf, or give format=\"bdi\", \"dfmf\", \"fmf\" or \"exr-dir\"",
                path.display()
            ))),
        },
    }
}

/// Reads a BTF: a Bonn BDI, DFMF or FMF file (told by its signature), an exr-dir folder
/// holding a full light × view product, or a UBO2003 / ATRIUM zip of images (8-bit JPEG
/// read as v/255). `crop=(x, y, width, height)` keeps columns `x..x+width` and stored rows
/// `y..y+height` (a Bonn file is read without loading the rest); `components=K` reads only
/// the first K components of a factorised file (DFMF, FMF). Values are linear RGB.
#[pyfunction]
#[pyo3(signature = (path, crop=None, components=None, *, progress=None))]
pub fn read(
    py: Python<'_>,
    path: PathBuf,
    crop: Option<(usize, usize, usize, usize)>,
    components: Option<usize>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyBtf> {
    let crop = crop.map(|(x, y, width, height)| Crop { x, y, width, height });
    if crop.is_some_and(|c| c.width == 0 || c.height == 0) {
        return Err(value_error("the crop needs a non-zero width and height"));
    }
    if components == Some(0) {
        return Err(value_error("components must be at least 1"));
    }
    let btf = progress::run(py, progress, |sink| read_any(&path, crop, components, sink))?.py()?;
    Ok(PyBtf::new(btf))
}

/// What every `btf` command that takes a whole BTF reads ([`btf_io::read_any`]).
fn read_any(
    path: &Path,
    crop: Option<Crop>,
    components: Option<usize>,
    progress: &progress::Sink,
) -> btf_io::Result<Btf> {
    let options = ReadOptions { crop, components, ..ReadOptions::default() };
    btf_io::read_any(path, &options, progress)
}

/// A `Btf` argument: the object itself, or a path that is read (as `read(path)`).
pub fn btf_argument(
    obj: &Bound<'_, PyAny>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Py<PyBtf>> {
    if let Ok(btf) = obj.cast::<PyBtf>() {
        return Ok(btf.clone().unbind());
    }
    let path: PathBuf =
        obj.extract().map_err(|_| value_error("expected a Btf or the path of a BTF file"))?;
    Py::new(obj.py(), read(obj.py(), path, None, None, progress)?)
}
