//! What a model file says about its model: [`ModelInfo`], read from and written to the
//! file's `__metadata__`, and the check of the tensor shapes against it.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use btf_color::ModelChannel;
use btf_core::Sampling;
use serde::{Deserialize, Serialize};

use super::{FORMAT_VERSION, MODEL_FORMAT, keys, to_json};
use crate::tensors::{TensorFile, file_error};
use crate::{ModelKind, Result};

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
    /// [`Error::File`](crate::Error::File) for a file that is not a readable model of this
    /// format version, or whose tensor shapes disagree with its metadata;
    /// [`Error::Io`](crate::Error::Io) for I/O errors.
    pub fn read(path: &Path) -> Result<ModelInfo> {
        Ok(Self::open(path)?.0)
    }

    pub(super) fn open(path: &Path) -> Result<(ModelInfo, TensorFile)> {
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

    pub(super) fn to_metadata(&self) -> BTreeMap<String, String> {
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

fn parse<T: std::str::FromStr>(path: &Path, key: &str, value: &str) -> Result<T>
where
    T::Err: std::fmt::Display,
{
    value.parse().map_err(|e| file_error(path, format!("metadata `{key}` = `{value}`: {e}")))
}
