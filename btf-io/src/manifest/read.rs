//! Reading an exr-dir: the manifest and every image it lists.

use std::path::Path;

use ndarray::{Array3, Axis};
use rayon::prelude::*;

use crate::{Btf, Direction, Error, Limits, Result, read_exr_image};

use super::schema::*;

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
