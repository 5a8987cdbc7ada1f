//! Linear models of a material cluster (method.md §3): a basis `U` (n'×k, orthonormal
//! columns) per colour-model-11 channel, fitted on single texels (ABRDF, `n' = n`) or on
//! p×p patches (ABTF, `n' = p²·n`).
//!
//! Key design decision: a fitted model is the [`ChannelModel`] value type, and everything
//! downstream (sampling strategies, reconstruction) talks to it through the object-safe
//! [`LinearModel`] trait, so other bases (a mean-augmented one, a model read from another
//! tool) plug in without touching those crates.
//!
//! The pieces, in the order a fit uses them:
//! - data: [`abrdf_matrix`] (a zero-copy view), [`abtf_matrix`] / [`abtf_matrix_into`]
//!   over a [`PatchLayout`];
//! - fitters: [`Fitter`] (EM-PCA, exact SVD, randomized SVD) → [`EigenSpace`];
//! - merging: [`EigenSpace::merge`] (Hall, Marshall & Martin 2000), [`BlockMerge`] (many
//!   models, one rotation: what the cluster fits use), [`merge_tree`], [`TreeMerge`];
//!   factored inputs: [`eigenspace_of_factors`];
//! - clusters: [`fit_cluster`] (or [`fit_material`] jobs + [`merge_checkpoints`]) →
//!   [`ClusterModel`], saved as a safetensors model file ([`ClusterModel::save`]).
//!
//! ```
//! use btf_model::{EigenSpace, Fitter};
//! use ndarray::Array2;
//! // A rank-2 matrix: its exact 2-component model captures all of it.
//! let d = Array2::from_shape_fn((6, 5), |(i, j)| (i + 1) as f32 * (j as f32 - 2.0) + (i % 2 * j * j) as f32);
//! let model: EigenSpace = Fitter::ExactSvd.fit(d.view(), 2, 0).unwrap();
//! assert!(model.projection_error(d.view()).unwrap() < 1e-5);
//! ```

mod block_merge;
mod cluster;
mod data;
mod eigen;
mod file;
mod fit;
mod model;
mod tensors;

pub use cluster::{
    CHECKPOINT_FORMAT, Checkpoint, ClusterFitParams, FitOutcome, MaterialFit, fit_cluster,
    fit_material, merge_checkpoints, stale_checkpoints,
};
pub use file::{
    ClusterModel, FORMAT_VERSION, MODEL_FORMAT, ModelInfo, keys, orthonormality_tolerance,
    tool_version,
};

pub use block_merge::BlockMerge;
pub use data::{PatchLayout, abrdf_matrix, abtf_matrix, abtf_matrix_into, patch_positions};
pub use eigen::{
    EigenSpace, TreeMerge, eigenspace_of_abtf_factors, eigenspace_of_factors, merge_tree,
    projection_error,
};
pub use fit::{EmPcaParams, EmPcaReport, Fitter, RandomizedSvdParams};
pub use model::{ChannelModel, LinearModel, ModelKind};

use std::path::PathBuf;

/// Errors of `btf-model`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Data that do not fit together (row counts, channels, samplings): what was
    /// compared, what it should have been and what it was.
    #[error("{what}: expected {expected}, found {found}")]
    Mismatch {
        /// What was compared, e.g. `"project: data rows"`.
        what: &'static str,
        /// What fits.
        expected: String,
        /// What was given.
        found: String,
    },
    /// A parameter outside its valid range.
    #[error("{what}: invalid parameter: {reason}")]
    InvalidParameter {
        /// The operation or parameter set.
        what: &'static str,
        /// What was wrong, with the offending value.
        reason: String,
    },
    /// A model or checkpoint file that is not what it should be.
    #[error("{}: {what}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// A file-format or I/O problem.
    #[error(transparent)]
    Io(#[from] btf_core::Error),
    /// A numerical failure from the linear-algebra layer.
    #[error(transparent)]
    Linalg(#[from] btf_linalg::Error),
}

/// Result type of `btf-model`.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An [`Error::Mismatch`].
    pub fn mismatch(what: &'static str, expected: impl ToString, found: impl ToString) -> Self {
        Error::Mismatch { what, expected: expected.to_string(), found: found.to_string() }
    }

    /// An [`Error::InvalidParameter`].
    pub fn invalid_parameter(what: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParameter { what, reason: reason.into() }
    }
}
