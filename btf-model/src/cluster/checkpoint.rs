//! The checkpoint file of one (material, channel) eigenspace, and the checks of a folder
//! of them against a source.

use std::path::{Path, PathBuf};

use btf_color::ModelChannel;
use btf_core::{MaterialSource, Sampling};

use crate::file::{to_json, tool_version};
use crate::tensors::{Tensor, TensorFile, file_error};
use crate::{EigenSpace, Result};

use super::*;

/// One (material, channel) eigenspace on disk: a safetensors file with tensors `basis`
/// (`[n', k]`, row-major), `singular_values` and, for centred fits, `mean`, and the run's
/// parameters in its metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The material's index in the source.
    pub index: usize,
    /// Materials in the source (so a merge can tell whether any are missing).
    pub total: usize,
    /// The material's name.
    pub material: String,
    /// The channel.
    pub channel: ModelChannel,
    /// The light sampling.
    pub lights: Sampling,
    /// The view sampling.
    pub views: Sampling,
    /// The parameters of the run that wrote it (without the checkpoint folder).
    pub params: ClusterFitParams,
    /// The eigenspace.
    pub space: EigenSpace,
    /// `[min, max]` of the channel's data, if recorded.
    pub value_range: Option<[f32; 2]>,
    /// What the material was: [`MaterialSource::fingerprint`] when it was fitted.
    pub input: serde_json::Value,
}

/// `format` value of checkpoint files.
pub const CHECKPOINT_FORMAT: &str = "sparse-btf-checkpoint";
/// `format_version` of checkpoint files: 2 records the input's fingerprint.
const CHECKPOINT_VERSION: &str = "2";

impl Checkpoint {
    /// `0003-gravel04.log_y.safetensors`.
    pub fn file_name(index: usize, material: &str, channel: ModelChannel) -> String {
        format!("{index:04}-{material}.{}.safetensors", channel.name())
    }

    /// Writes the checkpoint into `dir` (atomically) and returns its path.
    ///
    /// # Errors
    /// [`Error::Io`](crate::Error::Io) if writing fails.
    pub fn save(&self, dir: &Path) -> Result<PathBuf> {
        let path = dir.join(Self::file_name(self.index, &self.material, self.channel));
        let mut tensors = vec![
            ("basis".to_string(), Tensor::Matrix(self.space.basis.view())),
            ("singular_values".to_string(), Tensor::Vector(self.space.singular_values.view())),
        ];
        if let Some(mean) = &self.space.mean {
            tensors.push(("mean".to_string(), Tensor::Vector(mean.view())));
        }
        let mut meta = std::collections::BTreeMap::from([
            ("format".to_string(), CHECKPOINT_FORMAT.to_string()),
            ("format_version".to_string(), CHECKPOINT_VERSION.to_string()),
            ("input".to_string(), self.input.to_string()),
            ("index".to_string(), self.index.to_string()),
            ("total".to_string(), self.total.to_string()),
            ("material".to_string(), self.material.clone()),
            ("channel".to_string(), self.channel.name().to_string()),
            ("samples".to_string(), self.space.samples.to_string()),
            ("lights".to_string(), to_json(&self.lights)),
            ("views".to_string(), to_json(&self.views)),
            ("params".to_string(), to_json(&self.params)),
            ("tool_version".to_string(), tool_version()),
        ]);
        if let Some(r) = self.value_range {
            meta.insert("value_range".to_string(), to_json(&r));
        }
        crate::tensors::write(&path, tensors, meta)?;
        Ok(path)
    }

    /// Reads a checkpoint, checking the tensor shapes against its samplings and kind.
    ///
    /// # Errors
    /// [`Error::File`](crate::Error::File) for a file that is not a valid checkpoint; [`Error::Io`](crate::Error::Io).
    pub fn load(path: &Path) -> Result<Checkpoint> {
        let (mut head, mut file) = Self::open(path)?;
        let rows = head.params.kind.texels_per_column() * head.lights.len() * head.views.len();
        let k = match file.shape("basis") {
            Some(&[r, k]) if r == rows => k,
            other => {
                return Err(file_error(
                    path,
                    format!(
                        "tensor `basis` has shape {other:?}, {rows} rows expected from the kind and samplings"
                    ),
                ));
            }
        };
        head.space.basis = file.read_matrix("basis", rows, k)?;
        head.space.singular_values = file.read_vector("singular_values", k)?;
        if head.params.mean {
            head.space.mean = Some(file.read_vector("mean", rows)?);
        }
        Ok(head)
    }

    /// The checkpoint's metadata, with an empty eigenspace (for planning a merge without
    /// loading every basis).
    ///
    /// # Errors
    /// As [`Checkpoint::load`].
    pub fn load_header(path: &Path) -> Result<Checkpoint> {
        Ok(Self::open(path)?.0)
    }

    fn open(path: &Path) -> Result<(Checkpoint, TensorFile)> {
        let file = TensorFile::open(path)?;
        let meta = file.metadata();
        let get = |key: &str| -> Result<&str> {
            meta.get(key)
                .map(String::as_str)
                .ok_or_else(|| file_error(path, format!("metadata key `{key}` is missing")))
        };
        if get("format")? != CHECKPOINT_FORMAT {
            return Err(file_error(path, "not a sparse-btf checkpoint".into()));
        }
        if get("format_version")? != CHECKPOINT_VERSION {
            return Err(file_error(
                path,
                format!(
                    "checkpoint format version {}, this tool reads {CHECKPOINT_VERSION} (which records the input's fingerprint); delete it or use another checkpoint folder",
                    get("format_version")?
                ),
            ));
        }
        let num = |key: &str| -> Result<u64> {
            get(key)?.parse().map_err(|e| file_error(path, format!("metadata `{key}`: {e}")))
        };
        let json = |key: &str| -> Result<serde_json::Value> {
            serde_json::from_str(get(key)?)
                .map_err(|e| file_error(path, format!("metadata `{key}`: {e}")))
        };
        let de = |key: &str| -> Result<Sampling> {
            serde_json::from_value(json(key)?)
                .map_err(|e| file_error(path, format!("metadata `{key}`: {e}")))
        };
        let channel = ModelChannel::from_name(get("channel")?).ok_or_else(|| {
            file_error(path, format!("unknown channel `{}`", get("channel").unwrap_or_default()))
        })?;
        let params: ClusterFitParams = serde_json::from_value(json("params")?)
            .map_err(|e| file_error(path, format!("metadata `params`: {e}")))?;
        let to_usize =
            |v: u64| usize::try_from(v).map_err(|_| file_error(path, format!("{v} out of range")));
        let value_range = match meta.get("value_range") {
            None => None,
            Some(text) => match serde_json::from_str::<[f32; 2]>(text) {
                Ok([lo, hi]) if lo.is_finite() && hi.is_finite() && lo <= hi => Some([lo, hi]),
                _ => {
                    return Err(file_error(
                        path,
                        format!("metadata `value_range` = `{text}`: not a finite [min, max]"),
                    ));
                }
            },
        };
        let head = Checkpoint {
            index: to_usize(num("index")?)?,
            total: to_usize(num("total")?)?,
            material: get("material")?.to_string(),
            channel,
            lights: de("lights")?,
            views: de("views")?,
            params,
            space: EigenSpace {
                basis: ndarray::Array2::zeros((0, 0)),
                singular_values: ndarray::Array1::zeros(0),
                samples: num("samples")?,
                mean: None,
            },
            value_range,
            input: json("input")?,
        };
        Ok((head, file))
    }
}

/// The checkpoints in `dir` of `source`'s materials that were fitted on another input: their
/// recorded fingerprint differs from [`MaterialSource::fingerprint`] now (a replaced file,
/// another crop or size). A fit refuses these; a caller that wants those materials fitted
/// anew removes them first. Only checkpoints under the names this source's materials
/// would use are examined, so other files in `dir` are left alone.
///
/// # Errors
/// As [`Checkpoint::load_header`] and [`MaterialSource::fingerprint`].
pub fn stale_checkpoints(dir: &Path, source: &dyn MaterialSource) -> Result<Vec<PathBuf>> {
    let mut stale = Vec::new();
    for index in 0..source.len() {
        let name = source.name(index);
        let mut input = None;
        for c in ModelChannel::ALL {
            let path = dir.join(Checkpoint::file_name(index, &name, c));
            if !path.is_file() {
                continue;
            }
            let recorded = Checkpoint::load_header(&path)?.input;
            let now = match &input {
                Some(v) => v,
                None => input.insert(source.fingerprint(index)?),
            };
            if &recorded != now {
                stale.push(path);
            }
        }
    }
    Ok(stale)
}

/// Whether a file name has the form [`Checkpoint::file_name`] gives (other files in the
/// folder, such as a model written next to the checkpoints, are ignored).
pub(super) fn is_checkpoint_name(name: &str) -> bool {
    let digits = name.bytes().take_while(u8::is_ascii_digit).count();
    digits >= 4
        && name[digits..].starts_with('-')
        && ModelChannel::ALL.iter().any(|c| name.ends_with(&format!(".{}.safetensors", c.name())))
}
