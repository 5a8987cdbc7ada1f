//! The data model of a measured material and the files it travels in.
//!
//! A [`Btf`] holds `W×H` texels, a light and a view [`Sampling`] and per channel the
//! matrix `B ∈ R^{n×m}` of method.md §1: `n = views·lights` direction pairs (row
//! `v·nL + l`, light fastest, as the Bonn files), `m = W·H` texels (`y·W + x`). Design
//! decision: one texel's ABRDF is contiguous, so a channel is a column-major `n×m`
//! matrix that linear-model code can view without a copy.
//!
//! This crate knows nothing of models, sampling strategies or reconstruction. Every
//! allocation sized by a file header is checked against [`Limits`] first, and every file
//! is written through [`write_atomic`] (temp file + rename).
//!
//! ```
//! use btf_io::{Btf, Limits, Sampling};
//! let dome = Sampling::regular_hemisphere(3, 6);
//! let mut btf = Btf::zeros(4, 2, vec!["R".into(), "G".into(), "B".into()],
//!     dome.clone(), dome, &Limits::default()).unwrap();
//! btf.abrdf_mut(0, 1, 1).fill(0.5);
//! assert_eq!(btf.abrdf(0, 1, 1).len(), btf.pairs());
//! assert_eq!(btf.channel_matrix(0).dim(), (btf.pairs(), 8));
//! ```

mod any;
mod atomic;
mod bdi;
mod btf;
mod dfmf;
mod direction;
mod error;
mod exr;
#[cfg(test)]
mod factor_tests;
mod fmf;
mod format;
mod header;
mod input;
mod manifest;
mod planes;
mod progress;
mod sampling;
mod selection;
mod source;
mod ubo2003;

pub use any::read_any;
pub use atomic::{
    TempFolder, is_temporary, list_files, remove_temporaries, write_atomic, write_atomic_with,
};
pub use btf::{Btf, Limits, Metadata};
pub use dfmf::{ChannelFactors, DfmfFactors, write_dfmf_factors};
pub use direction::Direction;
pub use error::{Error, Result};
pub use exr::{
    ExrOptions, ExrPixel, PlanarImage, read_exr_image, read_texture_exr, write_abrdf_exr,
    write_exr_image, write_texture_exr,
};
pub use format::{
    FileInfo, FileSource, Format, ReadOptions, WriteOptions, color_model_name, detect, inspect,
    parse_header_bytes, read, read_bytes, read_dfmf_factors, read_with, write, write_with,
};
pub use header::Signature;
pub use input::{is_input, note_input, open_input, protect_inputs};
pub use manifest::{
    EXR_DIR_FORMAT, EXR_DIR_VERSION, ExrDirOptions, MANIFEST_FILE, Manifest, ManifestEntry,
    MeasuredImage, MeasuredSet, Product, WriterInfo, build_exr_dir, read_exr_dir, read_exr_dir_btf,
    read_manifest, write_exr_dir, write_exr_dir_with,
};
pub use progress::{Flow, NoProgress, Progress};
pub use sampling::Sampling;
pub use selection::Crop;
pub use source::{MaterialSource, file_fingerprint};
pub use ubo2003::{
    Ubo2003Info, Ubo2003Kind, Ubo2003Options, inspect_ubo2003, parse_member_name, read_ubo2003,
    read_ubo2003_with, srgb_to_linear,
};
