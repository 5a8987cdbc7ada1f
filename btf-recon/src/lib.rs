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
//!
//! Past one process: a band of texel rows reconstructs bit-identically to those rows of
//! the whole texture ([`reconstruct_material_rows`]), so a texture split into tiles
//! ([`tile_rows`], [`ReconTile`]) by separate jobs joins ([`assemble`]) into exactly the
//! one-process result. With ABRDF models a texture of any size is reconstructed as DFMF
//! factors without forming the dense result ([`reconstruct_factored`]).
//!
//! ```
//! use btf_color::ModelChannel;
//! use btf_core::Sampling;
//! use btf_model::{ChannelModel, ModelKind};
//! use btf_recon::Reconstructor;
//! use ndarray::{Array1, Array2, ShapeBuilder};
//! let s = Sampling::regular_hemisphere(1, 3); // 4 directions, n = 16 pairs
//! // An orthonormal 2-vector ABRDF basis: e₀ and e₅.
//! let mut u = Array2::<f32>::zeros((16, 2).f());
//! u[[0, 0]] = 1.0;
//! u[[5, 1]] = 1.0;
//! let model = ChannelModel::new(ModelKind::Abrdf, ModelChannel::LogY, s.clone(), s, u, Array1::ones(2)).unwrap();
//! // Measure (light 0, view 0) = row 0 and (light 1, view 1) = row 1·4 + 1 = 5.
//! let rec = Reconstructor::pseudo_inverse(&model, &[(0, 0), (1, 1)], None).unwrap();
//! assert_eq!(rec.info().rank, 2);
//! // 2 measured pairs × 3 texels (a 3×1 texture), one column per texel.
//! let measured = Array2::from_shape_vec((2, 3).f(), vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
//! let full = rec.reconstruct_channel(measured.view(), 3, 1).unwrap(); // 16 × 3
//! assert!((full[[5, 1]] - 4.0).abs() < 1e-6 && full[[7, 1]] == 0.0);
//! ```

mod channels;
mod cv;
mod error;
mod factored;
mod guard;
mod material;
mod measured;
mod measurement;
mod metrics;
mod patches;
mod reconstructor;
mod tile;

pub use channels::ChannelModels;
pub use cv::{CrossValidation, CvReport, ModelChoice, choose_model, cross_validate};
pub use error::{Error, Result};
pub use factored::reconstruct_factored;
pub use guard::{ChannelRanges, Guard, GuardReport, value_range, widen};
pub use material::{
    ChannelReport, Evaluation, ReconParams, ReconReport, evaluate, evaluate_with_projection,
    project_model11, reconstruct_material, reconstruct_material_rows, reconstruct_model11,
    reconstruct_model11_rows, sample_pairs,
};
pub use measurement::{DEFAULT_DIRECTION_TOLERANCE_DEG, Measurement, Noise, match_directions};
pub use metrics::{
    ChannelErrors, RgbComparison, btf_relative_error, channel_errors, compare_rgb, difference_map,
    error_map, out_of_range_fraction, projection_error, projection_errors, psnr, psnr_clamped,
    relative_error,
};
pub use patches::{DEFAULT_BATCH_BYTES, PatchGrid};
pub use reconstructor::{Reconstructor, SolveInfo, Solver, default_rcond, project_into};
pub use tile::{Assembled, ReconTile, TILE_MAGIC, TileHeader, assemble, tile_rows};
