//! Reading an exr-dir: the manifest and every image it lists.

use std::path::Path;

use ndarray::{Array3, Axis, s};
use rayon::prelude::*;

use crate::selection::Selection;
use crate::{Btf, Crop, Direction, Error, Limits, Result, read_exr_image};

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
        let image = read_image(dir, &manifest, e, Crop::full(w, h), limits)?;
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

/// Reads a full exr-dir into a [`Btf`]: the light × view product its manifest lists
/// ([`MeasuredSet::product`]), channels in the manifest's order.
pub fn read_exr_dir_btf(dir: &Path, limits: &Limits) -> Result<Btf> {
    read_exr_dir_selected(dir, None, None, None, limits)
}

/// Images decoded in parallel per batch: bounds the memory beside the result to one
/// batch of (cropped) images.
const BATCH: usize = 64;

/// [`read_exr_dir_btf`] of the pairs `lights × views` only (indices into the product's
/// samplings, as [`crate::ReadOptions::lights`] and `views`) and of the texels in `crop`:
/// only the images of the selected pairs are opened, each cropped as it is read.
pub(crate) fn read_exr_dir_selected(
    dir: &Path,
    lights: Option<&[usize]>,
    views: Option<&[usize]>,
    crop: Option<Crop>,
    limits: &Limits,
) -> Result<Btf> {
    crate::note_input(dir);
    let manifest = read_manifest(dir, limits)?;
    let source = dir.join(MANIFEST_FILE);
    let product = manifest.product(&source)?;
    let (w, h) = (manifest.width, manifest.height);
    let crop = crop.unwrap_or(Crop::full(w, h));
    crop.check(w, h)
        .map_err(|e| Error::invalid_parameter("exr-dir", format!("{}: {e}", dir.display())))?;
    let sel = Selection::new(&product.lights, &product.views, lights, views)
        .map_err(|e| Error::invalid_parameter("exr-dir", format!("{}: {e}", dir.display())))?;
    let nl = product.lights.len();
    let mut entry_of = vec![0; product.indices.len()];
    for (k, &(l, v)) in product.indices.iter().enumerate() {
        entry_of[crate::Pair::new(l, v).row(nl)] = k;
    }
    let wanted: Vec<&ManifestEntry> =
        sel.file_pairs().iter().map(|&p| &manifest.entries[entry_of[p]]).collect();
    let mut btf = Btf::zeros(
        crop.width,
        crop.height,
        manifest.channels.clone(),
        sel.lights,
        sel.views,
        limits,
    )?;
    // Gather per texel (its ABRDF is contiguous, and a batch is a run of consecutive
    // pairs) rather than scatter per image.
    let n = btf.pairs();
    for (b, batch) in wanted.chunks(BATCH).enumerate() {
        // Independent files, read in parallel; the first failure in pair order is reported.
        let images = batch
            .par_iter()
            .map(|e| read_image(dir, &manifest, e, crop, limits))
            .collect::<Vec<_>>();
        let images = images.into_iter().collect::<Result<Vec<_>>>()?;
        let slices: Vec<&[f32]> =
            images.iter().map(|i| i.as_slice().expect("images are in standard layout")).collect();
        let p0 = b * BATCH;
        btf.data_mut().par_chunks_mut(n).with_min_len(256).enumerate().for_each(|(ct, abrdf)| {
            for (dst, img) in abrdf[p0..p0 + slices.len()].iter_mut().zip(&slices) {
                *dst = img[ct];
            }
        });
    }
    Ok(btf)
}

/// The image of entry `e`, the manifest's channels in order, texels `crop` only.
fn read_image(
    dir: &Path,
    manifest: &Manifest,
    e: &ManifestEntry,
    crop: Crop,
    limits: &Limits,
) -> Result<Array3<f32>> {
    let (w, h) = (manifest.width, manifest.height);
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
    let mut image = Array3::<f32>::zeros((manifest.channels.len(), crop.height, crop.width));
    for (c, name) in manifest.channels.iter().enumerate() {
        let src = img.channel_index(name).ok_or_else(|| {
            Error::invalid(&path, 0, format!("no channel {name:?} (has {:?})", img.channels))
        })?;
        let plane = img.data.index_axis(Axis(0), src);
        image
            .index_axis_mut(Axis(0), c)
            .assign(&plane.slice(s![crop.y..crop.y + crop.height, crop.x..crop.x + crop.width]));
    }
    Ok(image)
}
