//! `manifest.json`: its types, its constants, and the reader that checks it.

use std::path::{Component, Path, PathBuf};

use ndarray::Array3;
use serde::{Deserialize, Serialize};

use crate::{Direction, Error, ExrPixel, Limits, Result};

/// The manifest's file name inside the folder.
pub const MANIFEST_FILE: &str = "manifest.json";
/// The `format` value of a manifest.
pub const EXR_DIR_FORMAT: &str = "sparse-btf exr-dir";
/// The `format_version` this crate writes and reads.
pub const EXR_DIR_VERSION: u32 = 1;

/// Who wrote an exr-dir, and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WriterInfo {
    /// Tool name (`btf-io`, `btf convert`, a lab's capture software).
    pub tool: String,
    /// Tool version.
    pub version: String,
    /// The parameters it ran with.
    #[serde(default)]
    pub parameters: serde_json::Map<String, serde_json::Value>,
}

/// One image of the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// Path of the EXR image relative to the folder.
    pub file: String,
    /// Light direction `[θ, φ]` in degrees.
    pub light: [f64; 2],
    /// View direction `[θ, φ]` in degrees.
    pub view: [f64; 2],
    /// Position in the light sampling, if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_index: Option<usize>,
    /// Position in the view sampling, if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view_index: Option<usize>,
}

/// The content of `manifest.json` (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Always [`EXR_DIR_FORMAT`].
    pub format: String,
    /// [`EXR_DIR_VERSION`].
    pub format_version: u32,
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
    /// Channel names in plane order.
    pub channels: Vec<String>,
    /// Name of the light sampling.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_sampling: Option<String>,
    /// Name of the view sampling.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view_sampling: Option<String>,
    /// The writer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub writer: Option<WriterInfo>,
    /// The images.
    pub entries: Vec<ManifestEntry>,
}

/// Options of [`write_exr_dir_with`](crate::write_exr_dir_with).
#[derive(Debug, Clone, PartialEq)]
pub struct ExrDirOptions {
    /// Sample type of the images.
    pub pixel: ExrPixel,
    /// Tool name recorded in the manifest (default `btf-io`).
    pub tool: String,
    /// Tool version recorded in the manifest (default this crate's version).
    pub version: String,
    /// Parameters recorded in the manifest, next to the ones this writer adds
    /// (`pixel`, `lights`, `views`, `pairs`).
    pub parameters: serde_json::Map<String, serde_json::Value>,
}

impl Default for ExrDirOptions {
    fn default() -> Self {
        ExrDirOptions {
            pixel: ExrPixel::F32,
            tool: "btf-io".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            parameters: serde_json::Map::new(),
        }
    }
}

/// One measured image with the directions it was taken at.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredImage {
    /// The file it came from (relative to the folder, as in the manifest).
    pub file: String,
    /// Light direction.
    pub light: Direction,
    /// View direction.
    pub view: Direction,
    /// Light index from the manifest, if given.
    pub light_index: Option<usize>,
    /// View index from the manifest, if given.
    pub view_index: Option<usize>,
    /// Values, shape `(channels, height, width)`, channels in [`MeasuredSet::channels`] order.
    pub image: Array3<f32>,
}

/// The images of an exr-dir with their directions as given, not matched to any sampling.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredSet {
    /// The manifest file (for error messages).
    pub source: PathBuf,
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
    /// Channel names.
    pub channels: Vec<String>,
    /// Light sampling name from the manifest.
    pub light_sampling: Option<String>,
    /// View sampling name from the manifest.
    pub view_sampling: Option<String>,
    /// The writer from the manifest.
    pub writer: Option<WriterInfo>,
    /// The images in manifest order.
    pub entries: Vec<MeasuredImage>,
}

/// Byte offset of a serde_json error position (1-based line and column).
fn json_offset(bytes: &[u8], line: usize, column: usize) -> u64 {
    let mut offset = 0usize;
    for _ in 1..line {
        match bytes[offset..].iter().position(|&b| b == b'\n') {
            Some(p) => offset += p + 1,
            None => break,
        }
    }
    (offset + column.saturating_sub(1)).min(bytes.len()) as u64
}

fn safe_relative(file: &str) -> bool {
    let p = Path::new(file);
    !file.is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

/// Reads and checks `manifest.json` of an exr-dir (no image is opened).
pub fn read_manifest(dir: &Path, limits: &Limits) -> Result<Manifest> {
    let path = dir.join(MANIFEST_FILE);
    let meta = match std::fs::metadata(&path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Error::invalid(
                &path,
                0,
                "missing: an exr-dir folder needs a manifest.json",
            ));
        }
        Err(e) => return Err(Error::io(&path, e)),
    };
    limits.check(&path.display().to_string(), meta.len() as u128, 1)?;
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut crate::open_input(&path)?, &mut bytes)
        .map_err(|e| Error::io(&path, e))?;
    let manifest: Manifest = serde_json::from_slice(&bytes).map_err(|e| {
        Error::invalid(
            &path,
            json_offset(&bytes, e.line(), e.column()),
            format!("bad manifest JSON: {e}"),
        )
    })?;
    let bad = |what: String| Error::invalid(&path, 0, what);
    if manifest.format != EXR_DIR_FORMAT {
        return Err(bad(format!("format is {:?}, expected {EXR_DIR_FORMAT:?}", manifest.format)));
    }
    if manifest.format_version != EXR_DIR_VERSION {
        return Err(bad(format!(
            "format_version {} is not supported (this reader knows {EXR_DIR_VERSION})",
            manifest.format_version
        )));
    }
    if manifest.width == 0 || manifest.height == 0 {
        return Err(bad(format!("image size {}×{} is empty", manifest.width, manifest.height)));
    }
    if manifest.channels.is_empty() {
        return Err(bad("no channels".into()));
    }
    for (i, c) in manifest.channels.iter().enumerate() {
        if manifest.channels[..i].contains(c) {
            return Err(bad(format!("channel {c:?} listed twice")));
        }
    }
    if manifest.entries.is_empty() {
        return Err(bad("no entries".into()));
    }
    let mut files = std::collections::HashSet::new();
    for (i, e) in manifest.entries.iter().enumerate() {
        if !safe_relative(&e.file) {
            return Err(bad(format!(
                "entry {i}: file {:?} must be a relative path inside the folder",
                e.file
            )));
        }
        if !files.insert(e.file.as_str()) {
            return Err(bad(format!("entry {i}: file {:?} listed twice", e.file)));
        }
        if !e.light.iter().chain(&e.view).all(|a| a.is_finite()) {
            return Err(bad(format!("entry {i} ({}): non-finite angle", e.file)));
        }
    }
    Ok(manifest)
}
