//! The `exr-dir` form: a folder of per-(light, view) OpenEXR images plus `manifest.json`.
//!
//! This is how a lab's own (sparse) measurements arrive: one linear image per photographed
//! (light, view) pair and a manifest saying which directions each image was taken at. The
//! same folder form is what this crate writes for a whole BTF or a subset of its pairs.
//!
//! ```json
//! {
//!   "format": "sparse-btf exr-dir",
//!   "format_version": 1,
//!   "width": 256, "height": 256,
//!   "channels": ["R", "G", "B"],
//!   "light_sampling": "dome151", "view_sampling": "dome151",
//!   "writer": {"tool": "btf-io", "version": "0.1.0", "parameters": {"pixel": "f32"}},
//!   "entries": [
//!     {"file": "l000_v000.exr", "light": [0.0, 0.0], "view": [0.0, 0.0],
//!      "light_index": 0, "view_index": 0}
//!   ]
//! }
//! ```
//!
//! - `light`, `view`: `[θ, φ]` in **degrees** (θ from the surface normal, φ from +x towards
//!   +y, docs/formats.md §3); any real φ is accepted.
//! - `light_index`, `view_index` (optional): positions in the light and view samplings.
//!   When every entry has both, [`MeasuredSet::into_btf`] orders the samplings by them;
//!   when none has them, the directions are numbered in order of first appearance.
//! - `channels`: the order of the image planes; every image must contain these channels
//!   (extra ones, such as alpha, are ignored). Images are linear values, row 0 on top.
//! - `file`: a path relative to the folder (no `..`, not absolute).
//! - `writer` (optional when read): the tool, its version and the parameters it ran with.
//! - `light_sampling`, `view_sampling` (optional): names given to the samplings.
//!
//! Writing builds the whole folder beside the target and renames it into place when
//! complete ([`build_exr_dir`]), so a folder whose manifest exists holds every image it
//! lists, and a failed run leaves the previous folder intact; a target holding anything
//! this tool did not write is refused.

mod product;
mod read;
mod schema;
#[cfg(test)]
mod tests;
mod write;

pub use product::Product;
pub(crate) use read::read_exr_dir_selected;
pub use read::{read_exr_dir, read_exr_dir_btf};
pub use schema::{
    EXR_DIR_FORMAT, EXR_DIR_VERSION, ExrDirOptions, MANIFEST_FILE, Manifest, ManifestEntry,
    MeasuredImage, MeasuredSet, WriterInfo, read_manifest,
};
pub use write::{build_exr_dir, write_exr_dir, write_exr_dir_with};
