//! The files a measured material travels in: the Bonn formats (BDI, DFMF, FMF), UBO2003 /
//! ATRIUM archives, OpenEXR images, exr-dir folders of measured images, and 8-bit PNG
//! pictures (the workspace's one PNG writer).
//!
//! The data model itself ([`Btf`], [`Sampling`], [`Progress`], [`Limits`],
//! [`MaterialSource`], [`write_atomic`], [`Error`]) is btf-core's, re-exported here so that
//! a reader of files needs one crate. Every allocation sized by a file header is checked
//! against [`Limits`] first, and every file is written through [`write_atomic`] (temp
//! file + rename).
//!
//! ```no_run
//! let btf = btf_io::read_any(
//!     std::path::Path::new("wool.btf"),
//!     &btf_io::ReadOptions::default(),
//!     &btf_io::NoProgress,
//! )?;
//! btf_io::write(std::path::Path::new("wool.bdi"), &btf, &btf_io::WriteOptions::new(btf_io::Format::Bdi))?;
//! # Ok::<(), btf_io::Error>(())
//! ```

mod any;
mod bdi;
mod decode;
mod dfmf;
mod exr;
#[cfg(test)]
mod factor_tests;
mod factors;
mod file_source;
mod fmf;
mod format;
mod header;
mod manifest;
mod planes;
mod png;
mod selection;
mod ubo2003;

pub use any::{BtfSummary, Form, inspect_any, read_any};
pub use btf_core::{
    Btf, ChannelFactors, DfmfFactors, Direction, Error, Flow, Limits, MaterialSet, MaterialSource,
    Metadata, NoProgress, Pair, PairSet, Progress, Result, Sampling, TempFolder, file_fingerprint,
    is_input, is_temporary, list_files, note_input, open_input, product_rows, protect_inputs,
    remove_temporaries, write_atomic, write_atomic_with,
};
pub use dfmf::write_dfmf_factors;
pub use exr::{
    ExrOptions, ExrPixel, PlanarImage, read_exr_image, read_texture_exr, write_abrdf_exr,
    write_exr_image, write_rgb_exr, write_texture_exr,
};
pub use factors::read_dfmf_factors;
pub use file_source::FileSource;
pub use format::{
    FileInfo, Format, ReadOptions, WriteOptions, color_model_name, detect, inspect,
    parse_header_bytes, read, read_bytes, read_with, write, write_with,
};
pub use header::Signature;
pub use manifest::{
    EXR_DIR_FORMAT, EXR_DIR_VERSION, ExrDirOptions, MANIFEST_FILE, Manifest, ManifestEntry,
    MeasuredImage, MeasuredSet, Product, WriterInfo, build_exr_dir, read_exr_dir, read_exr_dir_btf,
    read_manifest, write_exr_dir, write_exr_dir_with,
};
pub use png::{PngColor, write_png, write_rgb_png};
pub use selection::Crop;
pub use ubo2003::{
    Ubo2003Info, Ubo2003Kind, Ubo2003Options, inspect_ubo2003, parse_member_name, read_ubo2003,
    read_ubo2003_with,
};
