//! The cluster model (three channel bases + metadata) and its safetensors model file.
//!
//! File layout (README, "Model files"):
//! - tensors `log_y.basis`, `u_over_y.basis`, `v_over_y.basis`: F32, shape `[n', k_c]`,
//!   **row-major** (safetensors stores C order; in memory the bases are column-major),
//!   row index `t·n + r` with `t = dy·p + dx`, `r = v·nL + l` (ABRDF: `t = 0`);
//! - `<channel>.singular_values`: F32 `[k_c]`; `<channel>.mean`: F32 `[n']` only when
//!   `mean` is `true`;
//! - `__metadata__`: string values, JSON inside (see [`ModelInfo`] and [`keys`]).

mod info;
mod validate;

use std::path::Path;

use btf_color::ModelChannel;
use serde::Serialize;

use crate::tensors::Tensor;
use crate::{BlockMerge, ChannelModel, EigenSpace, Error, LinearModel, Result};
use validate::validate;

pub use info::ModelInfo;
pub use validate::orthonormality_tolerance;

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
                return Err(Error::mismatch(
                    "cluster model channel",
                    format!(
                        "{} of kind {:?} on the first channel's samplings, with a mean if it has one",
                        c.name(),
                        first.kind()
                    ),
                    format!(
                        "{} of kind {:?} on {}×{} directions{}",
                        model.channel().name(),
                        model.kind(),
                        model.lights().len(),
                        model.views().len(),
                        if model.mean().is_some() { " with a mean" } else { " without a mean" }
                    ),
                ));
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
    /// `btf_core::Limits::default()`.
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

    /// Merges cluster models (e.g. the per-cluster ABRDF models into a global one) with a
    /// [`BlockMerge`], keeping at most `keep` components per channel. The material lists are
    /// concatenated; the fit parameters of the result are `{"merged": [...]}`.
    ///
    /// # Errors
    /// [`Error::Mismatch`] if the models differ in kind, sampling or mean setting;
    /// as [`crate::EigenSpace::merge`].
    pub fn merge(models: &[ClusterModel], keep: usize) -> Result<ClusterModel> {
        let first = models
            .first()
            .ok_or_else(|| Error::invalid_parameter("ClusterModel::merge", "no models to merge"))?;
        for m in models {
            if m.info.kind != first.info.kind
                || !m.info.lights.same_directions(&first.info.lights, 1e-9)
                || !m.info.views.same_directions(&first.info.views, 1e-9)
                || m.info.mean != first.info.mean
            {
                let describe = |i: &ModelInfo| {
                    format!(
                        "{:?} on {}×{} directions, mean {}",
                        i.kind,
                        i.lights.len(),
                        i.views.len(),
                        i.mean
                    )
                };
                return Err(Error::mismatch(
                    "ClusterModel::merge: kind, samplings and mean of every model",
                    describe(&first.info),
                    describe(&m.info),
                ));
            }
        }
        let mut channels = Vec::with_capacity(3);
        for c in ModelChannel::ALL {
            let mut merge = BlockMerge::new(keep);
            for m in models {
                merge.push(m.channel(c).to_eigenspace(m.info.samples))?;
            }
            let space: EigenSpace = merge.finish()?;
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
mod tests;
