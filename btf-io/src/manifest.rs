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
//!   +y, spec §3); any real φ is accepted.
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

use std::path::{Component, Path, PathBuf};

use ndarray::{Array3, Axis};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{
    Btf, Direction, Error, ExrOptions, ExrPixel, Limits, PlanarImage, Result, Sampling, TempFolder,
    read_exr_image, write_atomic, write_exr_image,
};

/// The manifest's file name inside the folder.
pub const MANIFEST_FILE: &str = "manifest.json";
/// The `format` value of a manifest.
pub const EXR_DIR_FORMAT: &str = "sparse-btf exr-dir";
/// The `format_version` this crate writes and reads.
pub const EXR_DIR_VERSION: u32 = 1;

/// Two directions closer than this (radians, about 0.2″) are the same sampled direction;
/// degrees written by this crate round-trip to ~1e-15.
const SAME_DIRECTION: f64 = 1e-6;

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

/// Options of [`write_exr_dir_with`].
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

fn entry_file_name(light: usize, view: usize, nl: usize, nv: usize) -> String {
    let digits = |n: usize| n.saturating_sub(1).max(1).to_string().len().max(3);
    format!("l{light:0lw$}_v{view:0vw$}.exr", lw = digits(nl), vw = digits(nv))
}

/// Writes every (light, view) pair of `btf` (or only `pairs`, as `(light, view)`) as one
/// EXR image each into `dir`, plus `manifest.json`; returns the manifest.
pub fn write_exr_dir(dir: &Path, btf: &Btf, pairs: Option<&[(usize, usize)]>) -> Result<Manifest> {
    write_exr_dir_with(dir, btf, pairs, &ExrDirOptions::default())
}

/// [`write_exr_dir`] with options. Images are named `l{light}_v{view}.exr`; a colour-model-11
/// BTF is written as linear RGB.
pub fn write_exr_dir_with(
    dir: &Path,
    btf: &Btf,
    pairs: Option<&[(usize, usize)]>,
    options: &ExrDirOptions,
) -> Result<Manifest> {
    let (nl, nv) = (btf.lights().len(), btf.views().len());
    let all: Vec<(usize, usize)>;
    let pairs = match pairs {
        Some(p) => p,
        None => {
            all = (0..nv).flat_map(|v| (0..nl).map(move |l| (l, v))).collect();
            &all
        }
    };
    let mut seen = vec![false; nl * nv];
    for &(l, v) in pairs {
        if l >= nl || v >= nv {
            return Err(Error::Argument(format!(
                "pair (light {l}, view {v}) outside the BTF's {nl}×{nv} directions"
            )));
        }
        if std::mem::replace(&mut seen[v * nl + l], true) {
            return Err(Error::Argument(format!("pair (light {l}, view {v}) listed twice")));
        }
    }
    if pairs.is_empty() {
        return Err(Error::Argument("an exr-dir needs at least one (light, view) pair".into()));
    }
    build_exr_dir(dir, |dir| {
        let exr_options = ExrOptions { pixel: options.pixel, comment: None };
        // Images are independent files: encode and write them in parallel; report the first
        // failure in pair order.
        let written: Vec<Result<(ManifestEntry, Vec<String>)>> = pairs
            .par_iter()
            .map(|&(l, v)| {
                let file = entry_file_name(l, v, nl, nv);
                let image = PlanarImage::from_texture(btf, l, v);
                let (ld, vd) =
                    (btf.lights().direction(l).degrees(), btf.views().direction(v).degrees());
                let comment = format!(
                    "light {l} (theta {:.4}, phi {:.4} deg), view {v} (theta {:.4}, phi {:.4} deg)",
                    ld[0], ld[1], vd[0], vd[1]
                );
                write_exr_image(
                    &dir.join(&file),
                    &image,
                    &ExrOptions { comment: Some(comment), ..exr_options.clone() },
                )?;
                let entry = ManifestEntry {
                    file,
                    light: ld,
                    view: vd,
                    light_index: Some(l),
                    view_index: Some(v),
                };
                Ok((entry, image.channels))
            })
            .collect();
        let mut entries = Vec::with_capacity(pairs.len());
        let mut channels = Vec::new();
        for r in written {
            let (entry, names) = r?;
            entries.push(entry);
            channels = names;
        }
        let mut parameters = options.parameters.clone();
        let pixel = match options.pixel {
            ExrPixel::F32 => "f32",
            ExrPixel::F16 => "f16",
        };
        parameters.insert("pixel".into(), pixel.into());
        parameters.insert("lights".into(), nl.into());
        parameters.insert("views".into(), nv.into());
        parameters.insert("pairs".into(), pairs.len().into());
        parameters.insert("source_channels".into(), btf.channel_names().to_vec().into());
        let manifest = Manifest {
            format: EXR_DIR_FORMAT.into(),
            format_version: EXR_DIR_VERSION,
            width: btf.width(),
            height: btf.height(),
            channels,
            light_sampling: Some(btf.lights().name().to_string()),
            view_sampling: Some(btf.views().name().to_string()),
            writer: Some(WriterInfo {
                tool: options.tool.clone(),
                version: options.version.clone(),
                parameters,
            }),
            entries,
        };
        Ok(manifest)
    })
}

/// Builds the exr-dir `dir` safely: `write` puts the images into a fresh temporary folder
/// beside `dir` (the path it is given) and returns their manifest; this writes
/// `manifest.json` there and renames the folder onto `dir` only when all is complete, so a
/// failed or interrupted run leaves `dir` as it was (see [`TempFolder`]).
///
/// An existing `dir` is replaced only if it is empty or an exr-dir this tool wrote (a
/// manifest whose writer is `btf-io` or a `btf` command, and no file or folder besides
/// the manifest and the images it lists); anything else is refused before any work.
///
/// # Errors
/// [`Error::Refused`] for a `dir` holding something else; [`Error::Io`]; the errors of
/// `write`.
pub fn build_exr_dir<E: From<Error>>(
    dir: &Path,
    write: impl FnOnce(&Path) -> std::result::Result<Manifest, E>,
) -> std::result::Result<Manifest, E> {
    check_replaceable(dir)?;
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    }
    let folder = TempFolder::new(dir)?;
    let manifest = write(folder.path())?;
    let mut json = serde_json::to_vec_pretty(&manifest)
        .map_err(|e| Error::Argument(format!("cannot serialise the manifest: {e}")))?;
    json.push(b'\n');
    write_atomic(&folder.path().join(MANIFEST_FILE), &json)?;
    // Checked again: another process may have written into the target meanwhile.
    check_replaceable(dir)?;
    folder.commit()?;
    Ok(manifest)
}

/// Whether an exr-dir writer may replace `dir` (see [`build_exr_dir`]).
fn check_replaceable(dir: &Path) -> Result<()> {
    let meta = match std::fs::symlink_metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(Error::io(dir, e)),
    };
    let refuse = |what: String| Error::Refused { path: dir.to_path_buf(), what };
    if !meta.is_dir() {
        return Err(refuse("exists and is not a folder; choose another output".into()));
    }
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        names.push(entry.map_err(|e| Error::io(dir, e))?.file_name());
    }
    if names.is_empty() {
        return Ok(());
    }
    let not_ours = "holds files this tool did not write; remove them or choose another output";
    if !names.iter().any(|n| n == MANIFEST_FILE) {
        return Err(refuse(format!("{not_ours} (no {MANIFEST_FILE})")));
    }
    let manifest =
        read_manifest(dir, &Limits::default()).map_err(|e| refuse(format!("{not_ours} ({e})")))?;
    let ours = manifest
        .writer
        .as_ref()
        .is_some_and(|w| w.tool == "btf-io" || w.tool == "btf" || w.tool.starts_with("btf "));
    if !ours {
        return Err(refuse(format!(
            "{not_ours} (its manifest was written by {})",
            manifest
                .writer
                .map_or_else(|| "an unnamed tool".to_string(), |w| format!("{:?}", w.tool))
        )));
    }
    let listed: std::collections::HashSet<&str> =
        manifest.entries.iter().map(|e| e.file.as_str()).collect();
    for name in &names {
        let name = name.to_string_lossy();
        let file = dir.join(name.as_ref());
        let plain_file = std::fs::symlink_metadata(&file).is_ok_and(|m| m.is_file());
        if name != MANIFEST_FILE && !(plain_file && listed.contains(name.as_ref())) {
            return Err(refuse(format!(
                "{not_ours} ({name:?} is not listed in its {MANIFEST_FILE})"
            )));
        }
    }
    Ok(())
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

/// Reads an exr-dir: the manifest and every image it lists, with their directions as given.
///
/// The total size (`entries × channels × width × height` f32) is checked against `limits`
/// before any image is read. A missing image, an image of another size or without one of
/// the manifest's channels, or a bad manifest is an [`Error::Invalid`] naming the file.
pub fn read_exr_dir(dir: &Path, limits: &Limits) -> Result<MeasuredSet> {
    // A folder read is an input: an output of this run must not replace it.
    crate::note_input(dir);
    let manifest = read_manifest(dir, limits)?;
    let source = dir.join(MANIFEST_FILE);
    let (w, h, nc) = (manifest.width, manifest.height, manifest.channels.len());
    limits.check(
        &format!("{} ({} images)", dir.display(), manifest.entries.len()),
        manifest.entries.len() as u128 * nc as u128 * w as u128 * h as u128,
        4,
    )?;
    let read = |e: &ManifestEntry| -> Result<MeasuredImage> {
        let path = dir.join(&e.file);
        if !path.is_file() {
            return Err(Error::invalid(
                &path,
                0,
                format!("missing: listed in {MANIFEST_FILE} but not found"),
            ));
        }
        let img = read_exr_image(&path, limits)?;
        if (img.width(), img.height()) != (w, h) {
            return Err(Error::invalid(
                &path,
                0,
                format!("image is {}×{}, {MANIFEST_FILE} says {w}×{h}", img.width(), img.height()),
            ));
        }
        let mut image = Array3::<f32>::zeros((nc, h, w));
        for (c, name) in manifest.channels.iter().enumerate() {
            let src = img.channel_index(name).ok_or_else(|| {
                Error::invalid(&path, 0, format!("no channel {name:?} (has {:?})", img.channels))
            })?;
            image.index_axis_mut(Axis(0), c).assign(&img.data.index_axis(Axis(0), src));
        }
        Ok(MeasuredImage {
            file: e.file.clone(),
            light: Direction::from_degrees(e.light[0], e.light[1]),
            view: Direction::from_degrees(e.view[0], e.view[1]),
            light_index: e.light_index,
            view_index: e.view_index,
            image,
        })
    };
    // Independent files, read in parallel; the first failure in manifest order is reported.
    let read: Vec<Result<MeasuredImage>> = manifest.entries.par_iter().map(read).collect();
    let entries = read.into_iter().collect::<Result<Vec<_>>>()?;
    Ok(MeasuredSet {
        source,
        width: w,
        height: h,
        channels: manifest.channels,
        light_sampling: manifest.light_sampling,
        view_sampling: manifest.view_sampling,
        writer: manifest.writer,
        entries,
    })
}

/// Reads a full exr-dir into a [`Btf`] (see [`MeasuredSet::into_btf`]).
pub fn read_exr_dir_btf(dir: &Path, limits: &Limits) -> Result<Btf> {
    read_exr_dir(dir, limits)?.into_btf(limits)
}

/// Distinct directions in order of first appearance; returns the list and each input's index.
fn cluster(dirs: impl Iterator<Item = Direction>) -> (Vec<Direction>, Vec<usize>) {
    let mut distinct: Vec<Direction> = Vec::new();
    let mut index = Vec::new();
    for d in dirs {
        let i = match distinct.iter().position(|x| x.angle_to(&d) <= SAME_DIRECTION) {
            Some(i) => i,
            None => {
                distinct.push(d);
                distinct.len() - 1
            }
        };
        index.push(i);
    }
    (distinct, index)
}

/// The samplings of a full light × view product of measured images
/// ([`MeasuredSet::product`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Product {
    /// The light sampling.
    pub lights: Sampling,
    /// The view sampling.
    pub views: Sampling,
    /// Each entry's `(light, view)` indices, in entry order.
    pub indices: Vec<(usize, usize)>,
}

impl MeasuredSet {
    /// The light and view samplings of a full light × view product and each entry's
    /// `(light, view)` indices.
    ///
    /// With indices in the manifest (on every entry) those order the samplings, and entries
    /// sharing an index must share the direction; without any, distinct directions (closer
    /// than 1e-6 rad count as one) are numbered in order of first appearance. Every pair
    /// must occur exactly once, else [`Error::Invalid`] naming the manifest and a missing or
    /// repeated pair.
    pub fn product(&self) -> Result<Product> {
        let bad = |what: String| Error::invalid(&self.source, 0, what);
        let with = self
            .entries
            .iter()
            .filter(|e| e.light_index.is_some() && e.view_index.is_some())
            .count();
        let (lights, views, idx): (Vec<Direction>, Vec<Direction>, Vec<(usize, usize)>) = if with
            == self.entries.len()
        {
            let idx: Vec<(usize, usize)> = self
                .entries
                .iter()
                .map(|e| (e.light_index.unwrap_or(0), e.view_index.unwrap_or(0)))
                .collect();
            let nl = idx.iter().map(|p| p.0).max().unwrap_or(0) + 1;
            let nv = idx.iter().map(|p| p.1).max().unwrap_or(0) + 1;
            if nl as u128 * nv as u128 > self.entries.len() as u128 {
                return Err(bad(format!(
                    "not a full light × view product: indices up to light {} and view {} need {} images, the manifest lists {}",
                    nl - 1,
                    nv - 1,
                    nl as u128 * nv as u128,
                    self.entries.len()
                )));
            }
            let mut lights: Vec<Option<(Direction, &str)>> = vec![None; nl];
            let mut views: Vec<Option<(Direction, &str)>> = vec![None; nv];
            for (e, &(l, v)) in self.entries.iter().zip(&idx) {
                for (slot, d, kind, i) in
                    [(&mut lights[l], e.light, "light", l), (&mut views[v], e.view, "view", v)]
                {
                    match slot {
                        None => *slot = Some((d, e.file.as_str())),
                        Some((first, file)) if first.angle_to(&d) > SAME_DIRECTION => {
                            return Err(bad(format!(
                                "{kind} index {i} has different directions in {file} and {} ({:.3}° apart)",
                                e.file,
                                first.angle_to(&d).to_degrees()
                            )));
                        }
                        Some(_) => {}
                    }
                }
            }
            // nl·nv ≤ entries and every index 0..max is then checked by the pair grid below.
            let lights =
                lights.into_iter().map(|s| s.map(|s| s.0).unwrap_or(Direction::NORMAL)).collect();
            let views =
                views.into_iter().map(|s| s.map(|s| s.0).unwrap_or(Direction::NORMAL)).collect();
            (lights, views, idx)
        } else if with == 0
            && self.entries.iter().all(|e| e.light_index.is_none() && e.view_index.is_none())
        {
            let (lights, li) = cluster(self.entries.iter().map(|e| e.light));
            let (views, vi) = cluster(self.entries.iter().map(|e| e.view));
            (lights, views, li.into_iter().zip(vi).collect())
        } else {
            return Err(bad(
                "light_index and view_index must be given on every entry or on none".into()
            ));
        };
        let (nl, nv) = (lights.len(), views.len());
        let mut grid: Vec<Option<usize>> = vec![None; nl * nv];
        for (k, &(l, v)) in idx.iter().enumerate() {
            if let Some(prev) = grid[v * nl + l].replace(k) {
                return Err(bad(format!(
                    "not a full light × view product: (light {l}, view {v}) occurs twice ({} and {})",
                    self.entries[prev].file, self.entries[k].file
                )));
            }
        }
        if let Some(missing) = grid.iter().position(|g| g.is_none()) {
            let (l, v) = (missing % nl, missing / nl);
            let (ld, vd) = (lights[l].degrees(), views[v].degrees());
            return Err(bad(format!(
                "not a full light × view product: {} images for {nl} lights × {nv} views; (light {l} [{:.2}°, {:.2}°], view {v} [{:.2}°, {:.2}°]) is missing",
                self.entries.len(),
                ld[0],
                ld[1],
                vd[0],
                vd[1]
            )));
        }
        let name = |given: &Option<String>, kind: &str| {
            given.clone().unwrap_or_else(|| {
                format!("{} {kind}", self.source.parent().unwrap_or(Path::new("")).display())
            })
        };
        Ok(Product {
            lights: Sampling::new(name(&self.light_sampling, "lights"), lights),
            views: Sampling::new(name(&self.view_sampling, "views"), views),
            indices: idx,
        })
    }

    /// Turns a full light × view product of images into a [`Btf`] (see
    /// [`MeasuredSet::product`]); the channel names are the manifest's.
    pub fn into_btf(self, limits: &Limits) -> Result<Btf> {
        let Product { lights, views, indices: idx } = self.product()?;
        let (w, h) = (self.width, self.height);
        let mut btf = Btf::zeros(w, h, self.channels.clone(), lights, views, limits)?;
        // Gather per texel (its ABRDF is contiguous) rather than scatter per image: each
        // image is then read sequentially and each ABRDF written once, in parallel.
        let n = btf.pairs();
        let nl = btf.lights().len();
        let mut by_pair: Vec<&[f32]> = vec![&[]; n];
        for (e, &(l, v)) in self.entries.iter().zip(&idx) {
            by_pair[v * nl + l] = e.image.as_slice().expect("images are in standard layout");
        }
        btf.data_mut().par_chunks_mut(n).with_min_len(256).enumerate().for_each(|(ct, abrdf)| {
            for (dst, img) in abrdf.iter_mut().zip(&by_pair) {
                *dst = img[ct];
            }
        });
        Ok(btf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_btf() -> Btf {
        let lights = Sampling::regular_hemisphere(1, 4);
        let views = Sampling::regular_hemisphere(1, 3);
        let mut btf =
            Btf::zeros(4, 3, Btf::rgb_names(), lights, views, &Limits::default()).unwrap();
        for (i, v) in btf.data_mut().iter_mut().enumerate() {
            *v = 0.25 + (i as f32 * 0.7311).sin() * 0.2 + (i % 5) as f32;
        }
        btf
    }

    #[test]
    fn full_round_trip_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        let btf = sample_btf();
        let m = write_exr_dir(dir.path(), &btf, None).unwrap();
        assert_eq!(m.entries.len(), btf.pairs());
        let text = std::fs::read_to_string(dir.path().join(MANIFEST_FILE)).unwrap();
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(json["format_version"], 1);
        assert_eq!(json["writer"]["tool"], "btf-io");
        assert_eq!(json["writer"]["parameters"]["pixel"], "f32");
        assert_eq!(json["entries"][1]["light_index"], 1);
        let back = read_exr_dir_btf(dir.path(), &Limits::default()).unwrap();
        assert_eq!(back.data(), btf.data());
        assert!(back.lights().same_directions(btf.lights(), 1e-12));
        assert!(back.views().same_directions(btf.views(), 1e-12));
        assert_eq!(back.lights().name(), btf.lights().name());
    }

    /// The folder a writer would replace: refused unless empty or its own exr-dir, and
    /// never touched before the new output is complete.
    #[test]
    fn folder_outputs_never_destroy_what_they_did_not_write() {
        let root = tempfile::tempdir().unwrap();
        let btf = sample_btf();
        let out = root.path().join("out");
        let refused = |err: Error, needle: &str| match &err {
            Error::Refused { path, what } => {
                assert_eq!(path, &out, "{err}");
                assert!(what.contains(needle), "{err}");
                assert!(err.to_string().contains("out: refused"), "{err}");
            }
            other => panic!("expected Refused, got {other:?}"),
        };
        // An unrelated folder, with or without a manifest of its own.
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("notes.txt"), b"mine").unwrap();
        refused(write_exr_dir(&out, &btf, None).unwrap_err(), "no manifest.json");
        std::fs::write(out.join(MANIFEST_FILE), b"{}").unwrap();
        refused(write_exr_dir(&out, &btf, None).unwrap_err(), "did not write");
        assert_eq!(std::fs::read(out.join(MANIFEST_FILE)).unwrap(), b"{}", "manifest kept");
        std::fs::remove_dir_all(&out).unwrap();
        // A lab's measurement.
        write_exr_dir(&out, &btf, Some(&[(0, 0)])).unwrap();
        let mut lab = read_manifest(&out, &Limits::default()).unwrap();
        lab.writer.as_mut().unwrap().tool = "dome-capture".into();
        std::fs::write(out.join(MANIFEST_FILE), serde_json::to_vec(&lab).unwrap()).unwrap();
        refused(write_exr_dir(&out, &btf, None).unwrap_err(), "\"dome-capture\"");
        lab.writer.as_mut().unwrap().tool = "btf-io".into();
        std::fs::write(out.join(MANIFEST_FILE), serde_json::to_vec(&lab).unwrap()).unwrap();
        // Our own exr-dir with a stranger inside.
        std::fs::write(out.join("extra.exr"), b"x").unwrap();
        refused(write_exr_dir(&out, &btf, None).unwrap_err(), "\"extra.exr\" is not listed");
        std::fs::remove_file(out.join("extra.exr")).unwrap();
        // Our own exr-dir is replaced; a failed rewrite leaves it whole and no temporary.
        let before = read_exr_dir(&out, &Limits::default()).unwrap();
        let err = build_exr_dir(&out, |tmp| {
            std::fs::write(tmp.join("l000_v000.exr"), b"half").unwrap();
            Err::<Manifest, Error>(Error::Argument("interrupted".into()))
        })
        .unwrap_err();
        assert!(matches!(err, Error::Argument(_)));
        assert_eq!(read_exr_dir(&out, &Limits::default()).unwrap().entries.len(), 1);
        assert_eq!(before.entries.len(), 1);
        assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 1, "temporary left");
        write_exr_dir(&out, &btf, None).unwrap();
        assert_eq!(read_exr_dir_btf(&out, &Limits::default()).unwrap().data(), btf.data());
        assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 1, "old folder left");
        // A file where the folder should go.
        let file = root.path().join("file");
        std::fs::write(&file, b"x").unwrap();
        let err = write_exr_dir(&file, &btf, None).unwrap_err();
        assert!(matches!(&err, Error::Refused { path, .. } if path == &file), "{err}");
    }

    #[test]
    fn subset_reads_as_measured_set_but_not_as_btf() {
        let dir = tempfile::tempdir().unwrap();
        let btf = sample_btf();
        let pairs = [(0, 0), (3, 1), (2, 3)];
        write_exr_dir(dir.path(), &btf, Some(&pairs)).unwrap();
        let set = read_exr_dir(dir.path(), &Limits::default()).unwrap();
        assert_eq!(set.entries.len(), 3);
        for (e, &(l, v)) in set.entries.iter().zip(&pairs) {
            assert!(e.light.angle_to(&btf.lights().direction(l)) < 1e-12);
            assert!(e.view.angle_to(&btf.views().direction(v)) < 1e-12);
            for c in 0..3 {
                assert_eq!(e.image.index_axis(Axis(0), c), btf.texture(c, l, v));
            }
        }
        let err = set.into_btf(&Limits::default()).unwrap_err();
        assert!(err.to_string().contains("not a full light × view product"), "{err}");
    }

    #[test]
    fn lab_manifest_without_indices_is_ordered_by_first_appearance() {
        let dir = tempfile::tempdir().unwrap();
        let btf = sample_btf();
        write_exr_dir(dir.path(), &btf, None).unwrap();
        // Rewrite the manifest as a lab might: no indices, views outer in reverse order.
        let mut m = read_manifest(dir.path(), &Limits::default()).unwrap();
        m.writer = None;
        m.light_sampling = None;
        for e in &mut m.entries {
            e.light_index = None;
            e.view_index = None;
        }
        m.entries.reverse();
        std::fs::write(dir.path().join(MANIFEST_FILE), serde_json::to_vec(&m).unwrap()).unwrap();
        let back = read_exr_dir_btf(dir.path(), &Limits::default()).unwrap();
        let (nl, nv) = (btf.lights().len(), btf.views().len());
        // Reversed: first-appearance index i is original index n−1−i.
        for l in 0..nl {
            assert!(
                back.lights().direction(l).angle_to(&btf.lights().direction(nl - 1 - l)) < 1e-12
            );
        }
        for v in 0..nv {
            for l in 0..nl {
                assert_eq!(back.value(1, 2, 1, l, v), btf.value(1, 2, 1, nl - 1 - l, nv - 1 - v));
            }
        }
    }

    fn assert_invalid_naming(err: Error, file: &str, what: &str) {
        match &err {
            Error::Invalid { path, what: w, .. } => {
                assert!(path.ends_with(file), "{err} should name {file}");
                assert!(w.contains(what), "{err} should say {what:?}");
            }
            _ => panic!("expected Invalid, got {err}"),
        }
    }

    #[test]
    fn bad_folders_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let btf = sample_btf();
        let limits = Limits::default();
        assert_invalid_naming(
            read_exr_dir(dir.path(), &limits).unwrap_err(),
            MANIFEST_FILE,
            "missing",
        );
        write_exr_dir(dir.path(), &btf, None).unwrap();
        let manifest_path = dir.path().join(MANIFEST_FILE);
        let good = std::fs::read_to_string(&manifest_path).unwrap();

        std::fs::remove_file(dir.path().join("l001_v002.exr")).unwrap();
        assert_invalid_naming(
            read_exr_dir(dir.path(), &limits).unwrap_err(),
            "l001_v002.exr",
            "missing",
        );

        // An image of another size.
        let small = btf.crop(0, 0, 2, 3).unwrap();
        crate::write_texture_exr(
            &dir.path().join("l001_v002.exr"),
            &small,
            1,
            2,
            &ExrOptions::default(),
        )
        .unwrap();
        assert_invalid_naming(
            read_exr_dir(dir.path(), &limits).unwrap_err(),
            "l001_v002.exr",
            "2×3",
        );

        // Bad JSON: the offset points at the error.
        std::fs::write(&manifest_path, "{\n  \"format\": \"sparse-btf exr-dir\",\n  oops\n}")
            .unwrap();
        match read_exr_dir(dir.path(), &limits).unwrap_err() {
            Error::Invalid { path, offset, .. } => {
                assert!(path.ends_with(MANIFEST_FILE));
                assert_eq!(offset, 38, "offset of `oops`");
            }
            e => panic!("{e}"),
        }
        let bad_version = good.replace("\"format_version\": 1", "\"format_version\": 7");
        std::fs::write(&manifest_path, bad_version).unwrap();
        assert_invalid_naming(
            read_exr_dir(dir.path(), &limits).unwrap_err(),
            MANIFEST_FILE,
            "format_version 7",
        );
        let escape = good.replace("\"l000_v000.exr\"", "\"../l000_v000.exr\"");
        std::fs::write(&manifest_path, escape).unwrap();
        assert_invalid_naming(
            read_exr_dir(dir.path(), &limits).unwrap_err(),
            MANIFEST_FILE,
            "relative path",
        );
        let wrong_channel = good.replace("\"G\"", "\"Z\"");
        std::fs::write(&manifest_path, wrong_channel).unwrap();
        assert_invalid_naming(
            read_exr_dir(dir.path(), &limits).unwrap_err(),
            "l000_v000.exr",
            "no channel \"Z\"",
        );

        // Limits refuse before reading images (the images need not exist):
        // 5 lights × 4 views = 20 images × 3 channels × 32×32 × 4 bytes = 245760; the
        // manifest itself is ~5 kB.
        let big = good
            .replace("\"width\": 4", "\"width\": 32")
            .replace("\"height\": 3", "\"height\": 32");
        std::fs::write(&manifest_path, big).unwrap();
        std::fs::remove_file(dir.path().join("l001_v002.exr")).unwrap();
        assert!(matches!(
            read_exr_dir(dir.path(), &Limits { max_bytes: 245759 }),
            Err(Error::TooLarge { needed: 245760, .. })
        ));
    }

    #[test]
    fn inconsistent_indices_are_rejected() {
        let dir = tempfile::tempdir().unwrap();
        let btf = sample_btf();
        write_exr_dir(dir.path(), &btf, None).unwrap();
        let mut m = read_manifest(dir.path(), &Limits::default()).unwrap();
        m.entries[1].light = [40.0, 10.0];
        std::fs::write(dir.path().join(MANIFEST_FILE), serde_json::to_vec(&m).unwrap()).unwrap();
        let set = read_exr_dir(dir.path(), &Limits::default()).unwrap();
        let err = set.product().unwrap_err();
        assert!(err.to_string().contains("light index 1 has different directions"), "{err}");
        m.entries[1].light_index = None;
        std::fs::write(dir.path().join(MANIFEST_FILE), serde_json::to_vec(&m).unwrap()).unwrap();
        let err = read_exr_dir_btf(dir.path(), &Limits::default()).unwrap_err();
        assert!(err.to_string().contains("on every entry or on none"), "{err}");
    }
}
