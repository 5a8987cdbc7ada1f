//! Reconstruction of a full BTF from a sparse measurement with a linear model, and honest
//! errors for it (method.md §4): `B ≈ U (MU)⁺ B̃` per colour-model-11 channel.
//!
//! Key design decision: the operator `(MU)⁺` is computed **once** per (model, sample set)
//! from a thin SVD of `MU` in f64 (never the normal equations), with an explicit rank
//! cutoff ([`default_rcond`]), and then applied to all patches of a texture as batched
//! matrix products ([`Reconstructor`]). An ABTF texture is covered by every overlapping
//! p×p patch position and blended by the mean over the patches containing each texel
//! ([`PatchGrid`]); an ABRDF model is the case p = 1.
//!
//! Beyond the paper: ridge regularisation with the model's singular values as prior scale
//! ([`Solver::Ridge`]), its weight chosen by cross-validation on held-out *measured* pairs
//! ([`CrossValidation`]), and the choice of a cluster model from the measurement alone
//! ([`choose_model`]).

mod cv;
mod error;
mod material;
mod measurement;
mod metrics;
mod patches;
mod reconstructor;

pub use cv::{CrossValidation, CvReport, ModelChoice, choose_model, cross_validate};
pub use error::{Error, Result};
pub use material::{
    ChannelModels, ChannelReport, Evaluation, ReconParams, evaluate, project_model11,
    reconstruct_material, reconstruct_model11,
};
pub use measurement::{
    DEFAULT_DIRECTION_TOLERANCE_DEG, MeasuredImage, Measurement, Noise, match_directions,
};
pub use metrics::{
    ChannelErrors, channel_errors, difference_image, error_map, psnr, relative_error, write_png,
};
pub use patches::{DEFAULT_BATCH_BYTES, PatchGrid};
pub use reconstructor::{Reconstructor, SolveInfo, Solver, default_rcond, project_into};
