//! The cluster model (three channel bases + metadata) and its safetensors model file.
//!
//! File layout (README, "Model files"):
//! - tensors `log_y.basis`, `u_over_y.basis`, `v_over_y.basis`: F32, shape `[n', k_c]`,
//!   **row-major** (safetensors stores C order; in memory the bases are column-major),
//!   row index `t·n + r` with `t = dy·p + dx`, `r = v·nL + l` (ABRDF: `t = 0`);
//! - `<channel>.singular_values`: F32 `[k_c]`; `<channel>.mean`: F32 `[n']` only when
//!   `mean` is `true`;
//! - `__metadata__`: string values, JSON inside (see [`ModelInfo`] and [`keys`]).

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use btf_color::ModelChannel;
use btf_io::Sampling;
use serde::{Deserialize, Serialize};

use crate::tensors::{Tensor, TensorFile, file_error};
use crate::{ChannelModel, EigenSpace, Error, LinearModel, ModelKind, Result, TreeMerge};

/// The `format` metadata value of a model file.
pub const MODEL_FORMAT: &str = "sparse-btf-model";
/// The `format_version` this crate writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// The tool version recorded in every file: `btf-model <version>`.
pub fn tool_version() -> String {
    format!("btf-model {}", env!("CARGO_PKG_VERSION"))
}

/// Metadata keys of a model file (`__metadata__`, every value a string).
pub mod keys {
    /// `"sparse-btf-model"`.
    pub const FORMAT: &str = "format";
    /// `"1"`.
    pub const FORMAT_VERSION: &str = "format_version";
    /// `"abrdf"` or `"abtf"`.
    pub const KIND: &str = "kind";
    /// Patch edge `p` (`"1"` for ABRDF).
    pub const PATCH: &str = "patch";
    /// JSON object `{"log_y": k, "u_over_y": k, "v_over_y": k}`.
    pub const COMPONENTS: &str = "components";
    /// Direction pairs `n = nL·nV`.
    pub const PAIRS: &str = "pairs";
    /// JSON `{"name": …, "directions": [{"v": [x, y, z]}, …]}`, unit vectors, z = normal.
    pub const LIGHTS: &str = "lights";
    /// As `lights`.
    pub const VIEWS: &str = "views";
    /// JSON array of the training materials' names.
    pub const MATERIALS: &str = "materials";
    /// Number of data columns (texels or patches) the model was fitted on.
    pub const SAMPLES: &str = "samples";
    /// `"11"`: the channels are colour model 11 (method.md §2).
    pub const COLOR_MODEL: &str = "color_model";
    /// `"true"` if `<channel>.mean` tensors are present (centred fit).
    pub const MEAN: &str = "mean";
    /// `"btf-model 0.1.0"`.
    pub const TOOL_VERSION: &str = "tool_version";
    /// JSON of the fit parameters (`null` if unknown).
    pub const FIT: &str = "fit";
    /// A human-readable description of the tensor layout.
    pub const LAYOUT: &str = "layout";
    /// JSON `{"log_y": [min, max], "u_over_y": […], "v_over_y": […]}`: the range of the
    /// training data per channel (colour model 11), which bounds reconstructions. Optional:
    /// absent when some training material's range is unknown.
    pub const VALUE_RANGE: &str = "value_range";
}

const LAYOUT_TEXT: &str = "<channel>.basis: F32 [rows, k] row-major; row = t*n + r, t = dy*patch + dx, r = v*n_lights + l; columns orthonormal, ordered by descending <channel>.singular_values";

/// What a model file says about its model, readable without loading the bases
/// ([`ModelInfo::read`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelInfo {
    /// ABRDF or ABTF with its patch size.
    pub kind: ModelKind,
    /// Basis vectors per channel, in `ModelChannel::ALL` order.
    pub components: [usize; 3],
    /// The light sampling of the rows.
    pub lights: Sampling,
    /// The view sampling of the rows.
    pub views: Sampling,
    /// Names of the training materials.
    pub materials: Vec<String>,
    /// Data columns the model summarises.
    pub samples: u64,
    /// The colour model of the channels (11).
    pub color_model: u32,
    /// Whether the bases describe centred data (means stored).
    pub mean: bool,
    /// The tool that wrote the file.
    pub tool_version: String,
    /// The fit parameters, as JSON (`null` if unknown).
    pub fit: serde_json::Value,
    /// Per channel `[min, max]` of the training data (colour model 11), if known.
    #[serde(default)]
    pub value_range: Option<[[f32; 2]; 3]>,
}

impl ModelInfo {
    /// Rows `n' = p²·nL·nV` of every basis.
    pub fn rows(&self) -> usize {
        self.kind.texels_per_column() * self.lights.len() * self.views.len()
    }

    /// Reads and checks the metadata of a model file, without its tensors' data.
    ///
    /// # Errors
    /// [`Error::File`] for a file that is not a readable model of this format version, or
    /// whose tensor shapes disagree with its metadata; [`Error::Io`] for I/O errors.
    pub fn read(path: &Path) -> Result<ModelInfo> {
        Ok(Self::open(path)?.0)
    }

    fn open(path: &Path) -> Result<(ModelInfo, TensorFile)> {
        let file = TensorFile::open(path)?;
        let meta = file.metadata();
        let info = Self::from_metadata(path, &meta)?;
        let rows = info.rows();
        for (c, &k) in ModelChannel::ALL.iter().zip(&info.components) {
            let expect = |name: String, shape: Vec<usize>| -> Result<()> {
                match file.shape(&name) {
                    Some(s) if s == shape.as_slice() => Ok(()),
                    Some(s) => Err(file_error(
                        path,
                        format!(
                            "tensor `{name}` has shape {s:?}, but the metadata ({:?}, {} direction pairs, k = {k}) need {shape:?}",
                            info.kind,
                            info.lights.len() * info.views.len()
                        ),
                    )),
                    None => Err(file_error(
                        path,
                        format!("tensor `{name}` is missing (tensors: {:?})", file.names()),
                    )),
                }
            };
            expect(format!("{}.basis", c.name()), vec![rows, k])?;
            expect(format!("{}.singular_values", c.name()), vec![k])?;
            if info.mean {
                expect(format!("{}.mean", c.name()), vec![rows])?;
            }
        }
        Ok((info, file))
    }

    fn from_metadata(path: &Path, meta: &HashMap<String, String>) -> Result<ModelInfo> {
        let get = |key: &str| -> Result<&str> {
            meta.get(key)
                .map(String::as_str)
                .ok_or_else(|| file_error(path, format!("metadata key `{key}` is missing")))
        };
        let json = |key: &str| -> Result<serde_json::Value> {
            serde_json::from_str(get(key)?)
                .map_err(|e| file_error(path, format!("metadata `{key}`: {e}")))
        };
        if get(keys::FORMAT)? != MODEL_FORMAT {
            return Err(file_error(
                path,
                format!("not a sparse-btf model (format `{}`)", get(keys::FORMAT)?),
            ));
        }
        let version: u32 = parse(path, keys::FORMAT_VERSION, get(keys::FORMAT_VERSION)?)?;
        if version != FORMAT_VERSION {
            return Err(file_error(
                path,
                format!("model format version {version}, this tool reads {FORMAT_VERSION}"),
            ));
        }
        let patch: usize = parse(path, keys::PATCH, get(keys::PATCH)?)?;
        let kind = match get(keys::KIND)? {
            "abrdf" if patch == 1 => ModelKind::Abrdf,
            "abtf" if patch >= 1 => ModelKind::Abtf { patch },
            other => {
                return Err(file_error(path, format!("model kind `{other}` with patch {patch}")));
            }
        };
        let comp = json(keys::COMPONENTS)?;
        let mut components = [0usize; 3];
        for (c, slot) in ModelChannel::ALL.iter().zip(&mut components) {
            *slot = comp
                .get(c.name())
                .and_then(serde_json::Value::as_u64)
                .and_then(|k| usize::try_from(k).ok())
                .ok_or_else(|| {
                    file_error(path, format!("metadata `components` lacks `{}`: {comp}", c.name()))
                })?;
        }
        let sampling = |key: &str| -> Result<Sampling> {
            serde_json::from_value(json(key)?)
                .map_err(|e| file_error(path, format!("metadata `{key}`: {e}")))
        };
        let (lights, views) = (sampling(keys::LIGHTS)?, sampling(keys::VIEWS)?);
        if lights.is_empty() || views.is_empty() {
            return Err(file_error(path, "empty light or view sampling".into()));
        }
        let pairs: usize = parse(path, keys::PAIRS, get(keys::PAIRS)?)?;
        if pairs != lights.len() * views.len() {
            return Err(file_error(
                path,
                format!(
                    "metadata say {pairs} direction pairs, the samplings {}×{}",
                    lights.len(),
                    views.len()
                ),
            ));
        }
        let materials = serde_json::from_value(json(keys::MATERIALS)?)
            .map_err(|e| file_error(path, format!("metadata `materials`: {e}")))?;
        let value_range = match meta.get(keys::VALUE_RANGE) {
            None => None,
            Some(_) => Some(parse_value_range(path, &json(keys::VALUE_RANGE)?)?),
        };
        let color_model: u32 = parse(path, keys::COLOR_MODEL, get(keys::COLOR_MODEL)?)?;
        if color_model != 11 {
            return Err(file_error(
                path,
                format!("colour model {color_model}; models are fitted in colour model 11"),
            ));
        }
        Ok(ModelInfo {
            kind,
            components,
            lights,
            views,
            materials,
            samples: parse(path, keys::SAMPLES, get(keys::SAMPLES)?)?,
            color_model,
            mean: parse(path, keys::MEAN, get(keys::MEAN)?)?,
            tool_version: get(keys::TOOL_VERSION)?.to_string(),
            fit: json(keys::FIT)?,
            value_range,
        })
    }

    fn to_metadata(&self) -> BTreeMap<String, String> {
        let comp: serde_json::Map<String, serde_json::Value> = ModelChannel::ALL
            .iter()
            .zip(&self.components)
            .map(|(c, &k)| (c.name().to_string(), k.into()))
            .collect();
        let mut meta = BTreeMap::from([
            (keys::FORMAT.into(), MODEL_FORMAT.into()),
            (keys::FORMAT_VERSION.into(), FORMAT_VERSION.to_string()),
            (
                keys::KIND.into(),
                match self.kind {
                    ModelKind::Abrdf => "abrdf",
                    ModelKind::Abtf { .. } => "abtf",
                }
                .into(),
            ),
            (keys::PATCH.into(), self.kind.patch().to_string()),
            (keys::COMPONENTS.into(), serde_json::Value::Object(comp).to_string()),
            (keys::PAIRS.into(), (self.lights.len() * self.views.len()).to_string()),
            (keys::LIGHTS.into(), to_json(&self.lights)),
            (keys::VIEWS.into(), to_json(&self.views)),
            (keys::MATERIALS.into(), to_json(&self.materials)),
            (keys::SAMPLES.into(), self.samples.to_string()),
            (keys::COLOR_MODEL.into(), self.color_model.to_string()),
            (keys::MEAN.into(), self.mean.to_string()),
            (keys::TOOL_VERSION.into(), self.tool_version.clone()),
            (keys::FIT.into(), self.fit.to_string()),
            (keys::LAYOUT.into(), LAYOUT_TEXT.into()),
        ]);
        if let Some(ranges) = &self.value_range {
            let map: serde_json::Map<String, serde_json::Value> = ModelChannel::ALL
                .iter()
                .zip(ranges)
                .map(|(c, r)| (c.name().to_string(), serde_json::json!(r)))
                .collect();
            meta.insert(keys::VALUE_RANGE.into(), serde_json::Value::Object(map).to_string());
        }
        meta
    }
}

/// Reads `{"log_y": [min, max], …}`: finite values with `min <= max` for every channel.
fn parse_value_range(path: &Path, value: &serde_json::Value) -> Result<[[f32; 2]; 3]> {
    let mut out = [[0.0f32; 2]; 3];
    for (c, slot) in ModelChannel::ALL.iter().zip(&mut out) {
        let r: Option<[f32; 2]> =
            value.get(c.name()).and_then(|v| serde_json::from_value(v.clone()).ok());
        match r {
            Some([lo, hi]) if lo.is_finite() && hi.is_finite() && lo <= hi => *slot = [lo, hi],
            _ => {
                return Err(file_error(
                    path,
                    format!(
                        "metadata `{}` needs finite [min, max] with min <= max for `{}`: {value}",
                        keys::VALUE_RANGE,
                        c.name()
                    ),
                ));
            }
        }
    }
    Ok(out)
}

/// Random probes of the orthonormality check.
const ORTHONORMALITY_PROBES: usize = 2;

/// Tolerance of `‖UᵀU g − g‖ / ‖g‖` for a basis of `k` columns: storage in f32 rounds each
/// entry by at most `ε/2` relative, so `|(UᵀU − I)ᵢⱼ| ≤ ε` and `‖UᵀU − I‖₂ ≤ k·ε` for a
/// basis orthonormal before rounding; a factor 16 covers the f32 products of merging.
pub fn orthonormality_tolerance(k: usize) -> f64 {
    16.0 * k.max(1) as f64 * f64::from(f32::EPSILON)
}

/// What loading promises about a channel: finite values, singular values finite,
/// non-negative and descending, and orthonormal columns within
/// [`orthonormality_tolerance`] (checked on random vectors, `O(n'·k)` per probe).
fn validate(path: &Path, model: &ChannelModel) -> Result<()> {
    let name = model.channel().name();
    let bad = |what: String| Err(file_error(path, format!("channel {name}: {what}")));
    if let Some(((r, c), v)) = model.basis().indexed_iter().find(|(_, v)| !v.is_finite()) {
        return bad(format!("basis value {v} at row {r}, column {c} is not finite"));
    }
    if let Some(mean) = model.mean()
        && let Some((i, v)) = mean.iter().enumerate().find(|(_, v)| !v.is_finite())
    {
        return bad(format!("mean value {v} at row {i} is not finite"));
    }
    let sv = model.singular_values();
    for (i, &s) in sv.iter().enumerate() {
        if !s.is_finite() || s < 0.0 {
            return bad(format!("singular value {i} is {s}; they must be finite and >= 0"));
        }
        if i > 0 && s > sv[i - 1] {
            return bad(format!(
                "singular values not descending: σ{} = {} < σ{i} = {s}",
                i - 1,
                sv[i - 1]
            ));
        }
    }
    let u = model.basis();
    let k = u.ncols();
    let tol = orthonormality_tolerance(k);
    // A fixed SplitMix64 stream: the check is reproducible, yet no basis is built to pass it.
    let mut state = 0x5eed_u64;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..ORTHONORMALITY_PROBES.min(k) {
        let g: Vec<f64> = (0..k).map(|_| next()).collect();
        let mut h = vec![0.0f64; u.nrows()];
        for (col, &gj) in u.columns().into_iter().zip(&g) {
            for (hi, &x) in h.iter_mut().zip(col) {
                *hi += gj * f64::from(x);
            }
        }
        let (mut err, mut norm) = (0.0f64, 0.0f64);
        for (col, &gj) in u.columns().into_iter().zip(&g) {
            let dot: f64 = col.iter().zip(&h).map(|(&x, &hi)| f64::from(x) * hi).sum();
            err += (dot - gj) * (dot - gj);
            norm += gj * gj;
        }
        let rel = (err / norm).sqrt();
        if rel.is_nan() || rel > tol {
            return bad(format!(
                "basis not orthonormal: ‖UᵀU g − g‖/‖g‖ = {rel:.3e} for a random g, tolerance {tol:.3e} (16·k·ε_f32, k = {k})"
            ));
        }
    }
    Ok(())
}

/// The union of per-channel ranges; `None` if any is unknown.
pub(crate) fn union_ranges<'a>(
    ranges: impl IntoIterator<Item = Option<&'a [[f32; 2]; 3]>>,
) -> Option<[[f32; 2]; 3]> {
    let mut out: Option<[[f32; 2]; 3]> = None;
    for r in ranges {
        let r = r?;
        out = Some(match out {
            None => *r,
            Some(o) => std::array::from_fn(|c| [o[c][0].min(r[c][0]), o[c][1].max(r[c][1])]),
        });
    }
    out
}

/// A JSON string of plain data (cannot fail for the types used here).
pub(crate) fn to_json<T: Serialize>(value: &T) -> String {
    serde_json::to_string(value).expect("plain data serialise")
}

fn parse<T: std::str::FromStr>(path: &Path, key: &str, value: &str) -> Result<T>
where
    T::Err: std::fmt::Display,
{
    value.parse().map_err(|e| file_error(path, format!("metadata `{key}` = `{value}`: {e}")))
}

/// The fitted model of a material cluster: one [`ChannelModel`] per colour-model-11
/// channel (log Y, U/Y, V/Y) and what made it.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterModel {
    channels: [ChannelModel; 3],
    info: ModelInfo,
}

impl ClusterModel {
    /// Assembles a model; the channels must be log Y, U/Y, V/Y in that order and share
    /// kind and samplings, and all or none carry a mean.
    ///
    /// # Errors
    /// [`Error::Mismatch`] if they do not.
    pub fn new(
        channels: [ChannelModel; 3],
        materials: Vec<String>,
        samples: u64,
        fit: serde_json::Value,
    ) -> Result<Self> {
        let first = &channels[0];
        for (c, model) in ModelChannel::ALL.iter().zip(&channels) {
            if model.channel() != *c
                || model.kind() != first.kind()
                || model.lights() != first.lights()
                || model.views() != first.views()
                || model.mean().is_some() != first.mean().is_some()
            {
                return Err(Error::Mismatch(format!(
                    "cluster model channels must be log_y, u_over_y, v_over_y with one kind, sampling and mean setting; channel {} is {:?} {:?}",
                    c.name(),
                    model.channel(),
                    model.kind()
                )));
            }
        }
        let info = ModelInfo {
            kind: first.kind(),
            components: [
                channels[0].components(),
                channels[1].components(),
                channels[2].components(),
            ],
            lights: first.lights().clone(),
            views: first.views().clone(),
            materials,
            samples,
            color_model: 11,
            mean: first.mean().is_some(),
            tool_version: tool_version(),
            fit,
            value_range: None,
        };
        Ok(ClusterModel { channels, info })
    }

    /// The model with the training data's range per channel (`[min, max]`, colour model
    /// 11) recorded, or forgotten with `None`. Fits record it; reconstruction bounds its
    /// result by it.
    #[must_use]
    pub fn with_value_range(mut self, range: Option<[[f32; 2]; 3]>) -> Self {
        self.info.value_range = range;
        self
    }

    /// The model's metadata.
    pub fn info(&self) -> &ModelInfo {
        &self.info
    }

    /// One channel's model.
    pub fn channel(&self, channel: ModelChannel) -> &ChannelModel {
        &self.channels[channel.index()]
    }

    /// All three, in `ModelChannel::ALL` order.
    pub fn channels(&self) -> &[ChannelModel; 3] {
        &self.channels
    }

    /// All three as linear models, in `ModelChannel::ALL` order: what a reconstruction
    /// takes (`btf_recon::ChannelModels`).
    pub fn linear_models(&self) -> [&dyn LinearModel; 3] {
        let [log_y, u, v] = &self.channels;
        [log_y, u, v]
    }

    /// The three channel models, in `ModelChannel::ALL` order, without copying them.
    pub fn into_channels(self) -> [ChannelModel; 3] {
        self.channels
    }

    /// Writes the model file atomically (see the module docs for the layout).
    ///
    /// # Errors
    /// [`Error::Io`] if writing fails.
    pub fn save(&self, path: &Path) -> Result<()> {
        let mut tensors = Vec::new();
        for model in &self.channels {
            let name = model.channel().name();
            tensors.push((format!("{name}.basis"), Tensor::Matrix(model.basis())));
            tensors
                .push((format!("{name}.singular_values"), Tensor::Vector(model.singular_values())));
            if let Some(mean) = model.mean() {
                tensors.push((format!("{name}.mean"), Tensor::Vector(mean)));
            }
        }
        crate::tensors::write(path, tensors, self.info.to_metadata())?;
        log::info!(
            "wrote model {} ({:?}, k = {:?})",
            path.display(),
            self.info.kind,
            self.info.components
        );
        Ok(())
    }

    /// Reads a model file, checking every tensor's shape against the metadata first.
    ///
    /// # Errors
    /// As [`ModelInfo::read`], and [`Error::Io`] (`TooLarge`) if a basis exceeds
    /// `btf_io::Limits::default()`.
    pub fn load(path: &Path) -> Result<ClusterModel> {
        let (info, mut file) = ModelInfo::open(path)?;
        let rows = info.rows();
        let mut channels = Vec::with_capacity(3);
        for (c, &k) in ModelChannel::ALL.iter().zip(&info.components) {
            let basis = file.read_matrix(&format!("{}.basis", c.name()), rows, k)?;
            let sv = file.read_vector(&format!("{}.singular_values", c.name()), k)?;
            let mut model = ChannelModel::new(
                info.kind,
                *c,
                info.lights.clone(),
                info.views.clone(),
                basis,
                sv,
            )?;
            if info.mean {
                model = model.with_mean(file.read_vector(&format!("{}.mean", c.name()), rows)?)?;
            }
            validate(path, &model)?;
            channels.push(model);
        }
        let channels: [ChannelModel; 3] = channels.try_into().expect("three channels");
        Ok(ClusterModel { channels, info })
    }

    /// Merges cluster models (e.g. the per-cluster ABRDF models into a global one) along a
    /// balanced tree, keeping at most `keep` components per channel. The material lists are
    /// concatenated; the fit parameters of the result are `{"merged": [...]}`.
    ///
    /// # Errors
    /// [`Error::Mismatch`] if the models differ in kind, sampling or mean setting;
    /// as [`crate::EigenSpace::merge`].
    pub fn merge(models: &[ClusterModel], keep: usize) -> Result<ClusterModel> {
        let first = models.first().ok_or_else(|| Error::Mismatch("merge of no models".into()))?;
        for m in models {
            if m.info.kind != first.info.kind
                || !m.info.lights.same_directions(&first.info.lights, 1e-9)
                || !m.info.views.same_directions(&first.info.views, 1e-9)
                || m.info.mean != first.info.mean
            {
                return Err(Error::Mismatch(format!(
                    "models differ in kind, sampling or mean: {:?} {}×{} vs {:?} {}×{}",
                    m.info.kind,
                    m.info.lights.len(),
                    m.info.views.len(),
                    first.info.kind,
                    first.info.lights.len(),
                    first.info.views.len()
                )));
            }
        }
        let mut channels = Vec::with_capacity(3);
        for c in ModelChannel::ALL {
            let mut tree = TreeMerge::new(keep);
            for m in models {
                tree.push(m.channel(c).to_eigenspace(m.info.samples))?;
            }
            let space: EigenSpace = tree.finish()?;
            channels.push(ChannelModel::from_eigenspace(
                first.info.kind,
                c,
                first.info.lights.clone(),
                first.info.views.clone(),
                space,
            )?);
        }
        let materials = models.iter().flat_map(|m| m.info.materials.iter().cloned()).collect();
        let samples = models.iter().map(|m| m.info.samples).sum();
        let fit = serde_json::json!({ "merged": models.iter().map(|m| m.info.fit.clone()).collect::<Vec<_>>(), "keep": keep });
        let range = union_ranges(models.iter().map(|m| m.info.value_range.as_ref()));
        Ok(ClusterModel::new(
            channels.try_into().expect("three channels"),
            materials,
            samples,
            fit,
        )?
        .with_value_range(range))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{Array1, Array2, ShapeBuilder};

    fn tiny() -> ClusterModel {
        let s = Sampling::regular_hemisphere(1, 3);
        let rows = s.len() * s.len();
        let channels = ModelChannel::ALL.map(|c| {
            let k = 2 + c.index();
            let basis =
                Array2::from_shape_fn((rows, k).f(), |(i, j)| if i == j { 1.0 } else { 0.0 });
            let sv = Array1::from_iter((0..k).map(|i| (k - i) as f32));
            ChannelModel::new(ModelKind::Abrdf, c, s.clone(), s.clone(), basis, sv).unwrap()
        });
        ClusterModel::new(channels, vec!["a".into()], 16, serde_json::Value::Null).unwrap()
    }

    /// Rewrites a saved model with one metadata value replaced (tensors unchanged).
    fn tampered(path: &Path, changes: &[(&str, &str)]) {
        let model = tiny();
        let mut meta = model.info.to_metadata();
        for (key, value) in changes {
            meta.insert(key.to_string(), value.to_string());
        }
        let mut tensors = Vec::new();
        for m in &model.channels {
            tensors.push((format!("{}.basis", m.channel().name()), Tensor::Matrix(m.basis())));
            tensors.push((
                format!("{}.singular_values", m.channel().name()),
                Tensor::Vector(m.singular_values()),
            ));
        }
        crate::tensors::write(path, tensors, meta).unwrap();
    }

    #[test]
    fn round_trip_and_python_readable_names() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.safetensors");
        let model = tiny();
        model.save(&path).unwrap();
        assert_eq!(ClusterModel::load(&path).unwrap(), model);
        let bytes = std::fs::read(&path).unwrap();
        let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
        let mut names = st.names();
        names.sort();
        assert_eq!(
            names,
            [
                "log_y.basis",
                "log_y.singular_values",
                "u_over_y.basis",
                "u_over_y.singular_values",
                "v_over_y.basis",
                "v_over_y.singular_values"
            ]
        );
        assert_eq!(st.tensor("u_over_y.basis").unwrap().shape(), &[16, 3]);
    }

    /// Damaged numbers are refused on load with an error naming the file and channel.
    #[test]
    fn models_with_bad_numbers_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.safetensors");
        type Edit = dyn Fn(&mut Array2<f32>, &mut Array1<f32>);
        let edits: [(&str, &Edit); 7] = [
            ("basis value inf at row 1, column 0", &|u, _| u[[1, 0]] = f32::INFINITY),
            ("basis value NaN", &|u, _| u[[3, 1]] = f32::NAN),
            ("singular value 1 is -1", &|_, s| s[1] = -1.0),
            ("singular value 0 is inf", &|_, s| s[0] = f32::INFINITY),
            ("not descending", &|_, s| s[1] = 5.0),
            ("not orthonormal", &|u, _| u.column_mut(1).mapv_inplace(|x| 2.0 * x)),
            ("not orthonormal", &|u, _| u[[5, 0]] = 0.25),
        ];
        for (needle, edit) in edits {
            let model = tiny();
            let mut tensors = Vec::new();
            let mut owned = Vec::new();
            for m in &model.channels {
                let (mut u, mut s) = (m.basis().to_owned(), m.singular_values().to_owned());
                if m.channel() == ModelChannel::UOverY {
                    edit(&mut u, &mut s);
                }
                owned.push((m.channel().name(), u, s));
            }
            for (name, u, s) in &owned {
                tensors.push((format!("{name}.basis"), Tensor::Matrix(u.view())));
                tensors.push((format!("{name}.singular_values"), Tensor::Vector(s.view())));
            }
            crate::tensors::write(&path, tensors, model.info.to_metadata()).unwrap();
            match ClusterModel::load(&path).unwrap_err() {
                Error::File { path: p, what } => {
                    assert_eq!(p, path);
                    assert!(
                        what.starts_with("channel u_over_y: ") && what.contains(needle),
                        "{what}"
                    );
                }
                other => panic!("{needle}: expected Error::File, got {other:?}"),
            }
        }
        // An f64-orthonormal basis rounded to f32 passes the stated tolerance.
        let s = Sampling::regular_hemisphere(1, 3);
        let a =
            Array2::from_shape_fn((16, 12).f(), |(i, j)| ((i * 7 + j * j * 3) % 11) as f64 - 5.0);
        let q = btf_linalg::orthonormalize(a.view()).mapv(|x| x as f32);
        let sv = Array1::from_iter((0..12).map(|i| (12 - i) as f32));
        let m =
            ChannelModel::new(ModelKind::Abrdf, ModelChannel::LogY, s.clone(), s, q, sv).unwrap();
        validate(&path, &m).unwrap();
        tampered(&path, &[(keys::COLOR_MODEL, "12")]);
        let err = ClusterModel::load(&path).unwrap_err().to_string();
        assert!(err.contains("bad.safetensors") && err.contains("colour model 12"), "{err}");
    }

    #[test]
    fn metadata_that_disagrees_with_the_tensors_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.safetensors");
        for (changes, needle) in [
            (
                &[(keys::COMPONENTS, r#"{"log_y":3,"u_over_y":3,"v_over_y":4}"#)][..],
                "log_y.basis` has shape [16, 2]",
            ),
            (&[(keys::COMPONENTS, r#"{"log_y":2}"#)], "lacks `u_over_y`"),
            (
                &[(keys::KIND, "abtf"), (keys::PATCH, "2")],
                "log_y.basis` has shape [16, 2], but the metadata (Abtf",
            ),
            (&[(keys::PATCH, "2")], "kind `abrdf` with patch 2"),
            (&[(keys::PAIRS, "15")], "15 direction pairs"),
            (&[(keys::FORMAT, "something-else")], "not a sparse-btf model"),
            (&[(keys::FORMAT_VERSION, "2")], "format version 2"),
            (&[(keys::MEAN, "true")], "log_y.mean` is missing"),
            (&[(keys::LIGHTS, "[1,2")], "metadata `lights`"),
            (&[(keys::SAMPLES, "-1")], "metadata `samples`"),
        ] {
            tampered(&path, changes);
            let err = ClusterModel::load(&path).unwrap_err().to_string();
            assert!(err.contains(needle) && err.contains("bad.safetensors"), "{changes:?}: {err}");
            assert!(ModelInfo::read(&path).is_err());
        }
        // A truncated file.
        tiny().save(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 4]).unwrap();
        assert!(ClusterModel::load(&path).is_err());
    }
}
