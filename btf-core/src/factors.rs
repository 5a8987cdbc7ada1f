//! A BTF in factorised form: per channel `d_c = U_c · SxV_cᵀ`, then a colour model, as a
//! DFMF file (UBO2014) stores it, so a fit can start from the factors instead of the dense
//! matrix.

use btf_color::ColorModel;
use ndarray::{Array1, Array2};

use crate::{Metadata, Sampling};

/// A DFMF file's content in factorised form: per channel `d_c = U_c · SxV_cᵀ`, then the
/// colour model. Written and read without the product by btf-io (`write_dfmf_factors`,
/// `read_dfmf_factors`); the fast path of a [`crate::MaterialSource`] that has them.
#[derive(Debug, Clone)]
pub struct DfmfFactors {
    /// Texels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Channel names for the meta-data block (the decoded channels, e.g. `R`,`G`,`B`).
    pub channels: Vec<String>,
    /// Light directions.
    pub lights: Sampling,
    /// View directions.
    pub views: Sampling,
    /// The meta-data block.
    pub metadata: Metadata,
    /// How the decorrelated channels become RGB (model 11 for what this crate writes).
    pub color_model: ColorModel,
    /// One factorisation per channel.
    pub planes: Vec<ChannelFactors>,
}

/// One channel of a [`DfmfFactors`].
#[derive(Debug, Clone)]
pub struct ChannelFactors {
    /// Singular values (informational; decoders ignore them), `K_c`.
    pub s: Array1<f32>,
    /// `n × K_c`, row `v·nL + l`.
    pub u: Array2<f32>,
    /// `W·H × K_c`, row `y·W + x`, right singular vectors scaled by `s`.
    pub sxv: Array2<f32>,
}
