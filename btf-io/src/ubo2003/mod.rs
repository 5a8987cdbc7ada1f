//! UBO2003 and ATRIUM image archives (docs/formats.md §9): a zip of one image per (light, view) pair.
//!
//! Member names (in any folder) end in `tl{θl:03} pl{φl:03} tv{θv:03} pv{φv:03}.jpg`
//! (UBO2003, ATRIUM LDR) or `.hdr` (ATRIUM HDR, Radiance RGBE): integer degrees, one
//! separator character between the fields. The direction sets come from the names alone:
//! the distinct `(θl, φl)` sorted by θ then φ are the light sampling, the distinct
//! `(θv, φv)` likewise the view sampling, and the archive must hold exactly one image for
//! every light × view pair (otherwise an error names a missing or repeated pair). Other
//! members (folders, read-me files, macOS `__MACOSX/` and `._*` resource forks) are ignored.
//!
//! Values: Radiance images are linear floats and are kept as decoded (RGBE mantissa and
//! exponent, so exact to the format's 8-bit mantissa). JPEG images are 8-bit; **the source
//! does not say whether they are gamma-encoded** (docs/formats.md §9), so the default decodes `v/255`
//! (values kept as captured, no assumption added), and [`Ubo2003Options::srgb`] applies the
//! sRGB inverse transfer function instead, for archives known to be sRGB-encoded.
//!
//! Orientation: image row 0 (the top) is stored row 0. The Radiance resolution line is
//! honoured in all eight forms (the ATRIUM files say `+X 256 -Y 256`, i.e. stored column by
//! column: pixel `j` of scan line `i` is at column `i`, row `j`).

use std::collections::BTreeMap;
use std::path::Path;

use rayon::prelude::*;

use crate::selection::Selection;
use crate::{Btf, Crop, Error, Flow, Limits, NoProgress, Progress, Result, Sampling};

use archive::{Member, list, open, read_member, sampling};
use decode::{decode, image_limits};

/// Options of [`read_ubo2003`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Ubo2003Options {
    /// Decode 8-bit JPEG values with the sRGB inverse transfer function instead of `v/255`
    /// (default off: the archives do not say they are sRGB). Ignored for HDR archives.
    pub srgb: bool,
    /// Only these texels of each image.
    pub crop: Option<Crop>,
    /// Memory limits, checked before the BTF is allocated and before each image is decoded.
    pub limits: Limits,
}

/// The image type of an archive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ubo2003Kind {
    /// 8-bit JPEG (UBO2003, ATRIUM LDR).
    Jpeg,
    /// Radiance RGBE (ATRIUM HDR).
    Hdr,
}

/// What an archive holds, from its member names and one image header.
#[derive(Debug, Clone, PartialEq)]
pub struct Ubo2003Info {
    /// Image type.
    pub kind: Ubo2003Kind,
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
    /// Light directions (sorted by θ, then φ).
    pub lights: Sampling,
    /// View directions (sorted by θ, then φ).
    pub views: Sampling,
}

mod archive;
mod decode;
#[cfg(test)]
mod tests;

pub use archive::parse_member_name;

fn stem(path: &Path) -> String {
    path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "ubo2003".into())
}

/// Lists an archive: image type, size (from the first image) and the direction sets.
pub fn inspect_ubo2003(path: &Path, limits: &Limits) -> Result<Ubo2003Info> {
    let mut archive = open(path)?;
    let listing = list(path, &mut archive)?;
    let first = &listing.members[0];
    let bytes = read_member(path, &mut archive, first, limits)?;
    let img = decode(&bytes, listing.kind, None, &image_limits(limits, None))
        .map_err(|e| Error::invalid(path, first.offset, format!("member {:?}: {e}", first.name)))?;
    Ok(Ubo2003Info {
        kind: listing.kind,
        width: img.width,
        height: img.height,
        lights: sampling(format!("{} lights", stem(path)), &listing.lights),
        views: sampling(format!("{} views", stem(path)), &listing.views),
    })
}

/// Reads a UBO2003 / ATRIUM archive into a linear-RGB [`Btf`] (see the module docs).
pub fn read_ubo2003(path: &Path, options: &Ubo2003Options) -> Result<Btf> {
    read_ubo2003_with(path, options, &NoProgress)
}

/// Images decoded in parallel per batch (bounded memory: compressed bytes of one batch).
const BATCH: usize = 32;

/// [`read_ubo2003`] reporting one progress unit per image; [`Flow::Stop`] aborts the read
/// with an [`Error::InvalidParameter`].
pub fn read_ubo2003_with(
    path: &Path,
    options: &Ubo2003Options,
    progress: &dyn Progress,
) -> Result<Btf> {
    read_ubo2003_selected(path, options, None, None, progress)
}

/// [`read_ubo2003_with`] of the pairs `lights × views` only (indices into the archive's
/// samplings, as [`crate::ReadOptions::lights`] and `views`): only their members are
/// decompressed and decoded.
pub(crate) fn read_ubo2003_selected(
    path: &Path,
    options: &Ubo2003Options,
    lights: Option<&[usize]>,
    views: Option<&[usize]>,
    progress: &dyn Progress,
) -> Result<Btf> {
    let limits = &options.limits;
    let mut archive = open(path)?;
    let listing = list(path, &mut archive)?;
    let nl = listing.lights.len();
    let light_pos: BTreeMap<(u16, u16), usize> =
        listing.lights.iter().enumerate().map(|(i, &d)| (d, i)).collect();
    let view_pos: BTreeMap<(u16, u16), usize> =
        listing.views.iter().enumerate().map(|(i, &d)| (d, i)).collect();
    let file_lights = sampling(format!("{} lights", stem(path)), &listing.lights);
    let file_views = sampling(format!("{} views", stem(path)), &listing.views);
    let sel = Selection::new(&file_lights, &file_views, lights, views).map_err(|e| {
        Error::invalid_parameter("UBO2003 archive", format!("{}: {e}", path.display()))
    })?;
    // The member of each result pair, in result pair order (v'·nL' + l'): a batch is then
    // a run of consecutive pairs, which is contiguous in every texel's ABRDF.
    let mut member_of = vec![0; listing.members.len()];
    for (k, m) in listing.members.iter().enumerate() {
        member_of[crate::Pair::new(light_pos[&m.light], view_pos[&m.view]).row(nl)] = k;
    }
    let order: Vec<&Member> =
        sel.file_pairs().iter().map(|&p| &listing.members[member_of[p]]).collect();
    let lut: Option<[f32; 256]> =
        options.srgb.then(|| std::array::from_fn(|v| btf_color::srgb_decode(v as f32 / 255.0)));

    // The first image fixes the size; the crop and the BTF's memory are checked before
    // anything else is decoded.
    let first = order[0];
    let bytes = read_member(path, &mut archive, first, limits)?;
    let first_img = decode(&bytes, listing.kind, lut.as_ref(), &image_limits(limits, None))
        .map_err(|e| Error::invalid(path, first.offset, format!("member {:?}: {e}", first.name)))?;
    let (w, h) = (first_img.width, first_img.height);
    let crop = options.crop.unwrap_or(Crop::full(w, h));
    crop.check(w, h)?;
    let mut btf =
        Btf::zeros(crop.width, crop.height, Btf::rgb_names(), sel.lights, sel.views, limits)?;
    btf.metadata.measurement_setup = match listing.kind {
        Ubo2003Kind::Jpeg => "UBO2003/ATRIUM image archive (JPEG)".into(),
        Ubo2003Kind::Hdr => "ATRIUM image archive (Radiance HDR)".into(),
    };
    let (n, texels) = (btf.pairs(), btf.texels());
    let img_limits = image_limits(limits, Some((w, h)));
    progress.begin("reading UBO2003 images", order.len() as u64);
    let mut first_img = Some(first_img);
    for (b, batch) in order.chunks(BATCH).enumerate() {
        let raw = batch
            .iter()
            .enumerate()
            .map(|(k, m)| {
                if b == 0 && k == 0 {
                    Ok(Vec::new())
                } else {
                    read_member(path, &mut archive, m, limits)
                }
            })
            .collect::<Result<Vec<_>>>()?;
        let decoded: Vec<_> = raw
            .par_iter()
            .enumerate()
            .map(|(k, bytes)| match (b, k) {
                (0, 0) => Ok(None),
                _ => decode(bytes, listing.kind, lut.as_ref(), &img_limits).map(Some),
            })
            .collect();
        let mut images = Vec::with_capacity(batch.len());
        for (m, d) in batch.iter().zip(decoded) {
            let img = d
                .map_err(|e| Error::invalid(path, m.offset, format!("member {:?}: {e}", m.name)))?
                .or_else(|| first_img.take())
                .ok_or_else(|| {
                    Error::invalid_parameter("UBO2003 archive", "the first image was used twice")
                })?;
            if (img.width, img.height) != (w, h) {
                return Err(Error::invalid(
                    path,
                    m.offset,
                    format!(
                        "member {:?} is {}×{}, the first image {:?} is {w}×{h}",
                        m.name, img.width, img.height, first.name
                    ),
                ));
            }
            images.push(img);
        }
        // Gather: every texel's ABRDF gets this batch's consecutive pairs p0.. in one run.
        let p0 = b * BATCH;
        btf.data_mut().par_chunks_mut(n).with_min_len(256).enumerate().for_each(|(ct, abrdf)| {
            let (c, t) = (ct / texels, ct % texels);
            let (y, x) = (t / crop.width, t % crop.width);
            let src = ((crop.y + y) * w + crop.x + x) * 3 + c;
            for (dst, img) in abrdf[p0..p0 + images.len()].iter_mut().zip(&images) {
                *dst = img.rgb[src];
            }
        });
        if progress.advance(batch.len() as u64) == Flow::Stop {
            progress.finish();
            return Err(Error::invalid_parameter(
                "UBO2003 archive",
                format!("{}: reading stopped on request", path.display()),
            ));
        }
    }
    progress.finish();
    Ok(btf)
}
