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
use std::fs::File;
use std::io::{BufReader, Cursor, Read};
use std::path::Path;

use rayon::prelude::*;

use crate::{Btf, Crop, Direction, Error, Flow, Limits, NoProgress, Progress, Result, Sampling};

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

/// The four angles `[θl, φl, θv, φv]` (integer degrees) of a member name, or `None` if the
/// name is not an archive image (`… tlNNN?plNNN?tvNNN?pvNNN.jpg|.hdr`).
pub fn parse_member_name(name: &str) -> Option<([u16; 4], Ubo2003Kind)> {
    let file = name.rsplit(['/', '\\']).next()?;
    if file.starts_with("._") || name.contains("__MACOSX/") {
        return None;
    }
    let (stem, ext) = file.rsplit_once('.')?;
    let kind = match ext.to_ascii_lowercase().as_str() {
        "jpg" | "jpeg" => Ubo2003Kind::Jpeg,
        "hdr" => Ubo2003Kind::Hdr,
        _ => return None,
    };
    let b = stem.as_bytes();
    // The last 23 bytes: tlNNN?plNNN?tvNNN?pvNNN (btf-extractor slices from the end too).
    if b.len() < 23 {
        return None;
    }
    let s = &b[b.len() - 23..];
    let mut out = [0u16; 4];
    for (k, tag) in ["tl", "pl", "tv", "pv"].iter().enumerate() {
        let f = &s[6 * k..6 * k + 5];
        if !f[..2].eq_ignore_ascii_case(tag.as_bytes()) || !f[2..].iter().all(u8::is_ascii_digit) {
            return None;
        }
        out[k] = f[2..].iter().fold(0u16, |a, &d| a * 10 + (d - b'0') as u16);
    }
    Some((out, kind))
}

struct Member {
    index: usize,
    name: String,
    offset: u64,
    light: (u16, u16),
    view: (u16, u16),
}

struct Listing {
    kind: Ubo2003Kind,
    members: Vec<Member>,
    lights: Vec<(u16, u16)>,
    views: Vec<(u16, u16)>,
}

fn zip_error(path: &Path, e: zip::result::ZipError) -> Error {
    match e {
        zip::result::ZipError::Io(source) => Error::io(path, source),
        other => Error::invalid(path, 0, format!("not a readable zip archive: {other}")),
    }
}

fn open(path: &Path) -> Result<zip::ZipArchive<BufReader<File>>> {
    let file = crate::open_input(path)?;
    zip::ZipArchive::new(BufReader::new(file)).map_err(|e| zip_error(path, e))
}

/// Lists the images, checks the light × view product, and sorts the directions.
fn list(path: &Path, archive: &mut zip::ZipArchive<BufReader<File>>) -> Result<Listing> {
    let mut kind = None;
    let mut members: Vec<Member> = Vec::new();
    let mut seen: BTreeMap<[u16; 4], usize> = BTreeMap::new();
    for index in 0..archive.len() {
        let file = archive.by_index_raw(index).map_err(|e| zip_error(path, e))?;
        if file.is_dir() {
            continue;
        }
        let name = file.name().to_string();
        let Some((a, k)) = parse_member_name(&name) else {
            log::debug!("{}: ignoring member {name:?}", path.display());
            continue;
        };
        let offset = file.header_start();
        match kind {
            None => kind = Some(k),
            Some(prev) if prev != k => {
                return Err(Error::invalid(
                    path,
                    offset,
                    format!("member {name:?} mixes {k:?} with {prev:?} images in one archive"),
                ));
            }
            Some(_) => {}
        }
        if let Some(&prev) = seen.get(&a) {
            return Err(Error::invalid(
                path,
                offset,
                format!(
                    "members {:?} and {name:?} have the same directions {a:?}",
                    members[prev].name
                ),
            ));
        }
        seen.insert(a, members.len());
        members.push(Member { index, name, offset, light: (a[0], a[1]), view: (a[2], a[3]) });
    }
    let kind = kind.ok_or_else(|| {
        Error::invalid(
            path,
            0,
            "no image members named like `tl000 pl000 tv000 pv000.jpg` or `.hdr`",
        )
    })?;
    let mut lights: Vec<(u16, u16)> = members.iter().map(|m| m.light).collect();
    let mut views: Vec<(u16, u16)> = members.iter().map(|m| m.view).collect();
    lights.sort_unstable();
    lights.dedup();
    views.sort_unstable();
    views.dedup();
    if lights.len() * views.len() != members.len() {
        // Names are unique, so a short count means some pair is missing: name the first.
        let missing = views
            .iter()
            .flat_map(|v| lights.iter().map(move |l| (*l, *v)))
            .find(|(l, v)| !seen.contains_key(&[l.0, l.1, v.0, v.1]))
            .unwrap_or_default();
        return Err(Error::invalid(
            path,
            0,
            format!(
                "the {} images do not form a full light × view product: {} lights × {} views need {}; e.g. tl{:03} pl{:03} tv{:03} pv{:03} is missing",
                members.len(),
                lights.len(),
                views.len(),
                lights.len() * views.len(),
                missing.0.0,
                missing.0.1,
                missing.1.0,
                missing.1.1
            ),
        ));
    }
    Ok(Listing { kind, members, lights, views })
}

fn sampling(name: String, dirs: &[(u16, u16)]) -> Sampling {
    Sampling::new(
        name,
        dirs.iter().map(|&(t, p)| Direction::from_degrees(t as f64, p as f64)).collect(),
    )
}

/// A decoded image: interleaved RGB f32, row 0 on top.
struct Decoded {
    width: usize,
    height: usize,
    rgb: Vec<f32>,
}

/// Radiance resolution line, normalised: the orientation of the stored scan lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct HdrOrientation {
    /// Scan lines run along x (`±Y` first) when false, along y (`±X` first) when true.
    major_x: bool,
    /// Sign of the major axis (`+` = increasing coordinate).
    major_plus: bool,
    /// Sign of the minor axis.
    minor_plus: bool,
}

/// Rewrites the resolution line of a Radiance file to the standard `-Y n1 +X n2` (which the
/// `image` decoder reads) and returns the stored orientation.
fn normalise_hdr(bytes: &[u8]) -> std::result::Result<(Vec<u8>, HdrOrientation), String> {
    let head = &bytes[..bytes.len().min(1 << 16)];
    let end =
        head.windows(2).position(|w| w == b"\n\n").ok_or("no end of the Radiance header")? + 2;
    let line_len = bytes[end..].iter().position(|&b| b == b'\n').ok_or("no resolution line")?;
    let line = std::str::from_utf8(&bytes[end..end + line_len])
        .map_err(|_| "resolution line is not text")?;
    let t: Vec<&str> = line.split_whitespace().collect();
    let (a1, a2) = match t.as_slice() {
        [a1, n1, a2, n2] if n1.parse::<u32>().is_ok() && n2.parse::<u32>().is_ok() => {
            ((*a1, *n1), (*a2, *n2))
        }
        _ => return Err(format!("bad resolution line {line:?}")),
    };
    let axis = |s: &str| match s {
        "+X" => Some(('X', true)),
        "-X" => Some(('X', false)),
        "+Y" => Some(('Y', true)),
        "-Y" => Some(('Y', false)),
        _ => None,
    };
    let (Some((ax1, plus1)), Some((ax2, plus2))) = (axis(a1.0), axis(a2.0)) else {
        return Err(format!("bad resolution line {line:?}"));
    };
    if ax1 == ax2 {
        return Err(format!("bad resolution line {line:?}"));
    }
    let mut out = Vec::with_capacity(bytes.len() + 8);
    out.extend_from_slice(&bytes[..end]);
    out.extend_from_slice(format!("-Y {} +X {}\n", a1.1, a2.1).as_bytes());
    out.extend_from_slice(&bytes[end + line_len + 1..]);
    Ok((out, HdrOrientation { major_x: ax1 == 'X', major_plus: plus1, minor_plus: plus2 }))
}

/// Places decoded scan lines (`n_major` lines of `n_minor` RGB pixels) into an image with
/// row 0 on top, following the Radiance orientation (+Y points up, +X right).
fn reorient(data: &[f32], n_major: usize, n_minor: usize, o: HdrOrientation) -> Decoded {
    let (width, height) = if o.major_x { (n_major, n_minor) } else { (n_minor, n_major) };
    let mut rgb = vec![0.0f32; width * height * 3];
    for i in 0..n_major {
        for j in 0..n_minor {
            let (x, y) = if o.major_x {
                let x = if o.major_plus { i } else { width - 1 - i };
                let y = if o.minor_plus { height - 1 - j } else { j };
                (x, y)
            } else {
                let y = if o.major_plus { height - 1 - i } else { i };
                let x = if o.minor_plus { j } else { width - 1 - j };
                (x, y)
            };
            let (s, d) = ((i * n_minor + j) * 3, (y * width + x) * 3);
            rgb[d..d + 3].copy_from_slice(&data[s..s + 3]);
        }
    }
    Decoded { width, height, rgb }
}

fn decode(
    bytes: &[u8],
    kind: Ubo2003Kind,
    srgb_lut: Option<&[f32; 256]>,
    limits: &image::Limits,
) -> std::result::Result<Decoded, String> {
    match kind {
        Ubo2003Kind::Jpeg => {
            let mut reader =
                image::ImageReader::with_format(Cursor::new(bytes), image::ImageFormat::Jpeg);
            reader.limits(limits.clone());
            let img = reader.decode().map_err(|e| format!("JPEG: {e}"))?.into_rgb8();
            let (w, h) = (img.width() as usize, img.height() as usize);
            let rgb = match srgb_lut {
                Some(lut) => img.as_raw().iter().map(|&v| lut[v as usize]).collect(),
                None => img.as_raw().iter().map(|&v| v as f32 / 255.0).collect(),
            };
            Ok(Decoded { width: w, height: h, rgb })
        }
        Ubo2003Kind::Hdr => {
            let (fixed, o) = normalise_hdr(bytes).map_err(|e| format!("Radiance HDR: {e}"))?;
            let mut reader =
                image::ImageReader::with_format(Cursor::new(&fixed[..]), image::ImageFormat::Hdr);
            reader.limits(limits.clone());
            let img = reader.decode().map_err(|e| format!("Radiance HDR: {e}"))?.into_rgb32f();
            let (n_minor, n_major) = (img.width() as usize, img.height() as usize);
            Ok(reorient(img.as_raw(), n_major, n_minor, o))
        }
    }
}

fn read_member(
    path: &Path,
    archive: &mut zip::ZipArchive<BufReader<File>>,
    m: &Member,
    limits: &Limits,
) -> Result<Vec<u8>> {
    let mut file = archive.by_index(m.index).map_err(|e| zip_error(path, e))?;
    let size = file.size();
    // The size comes from the archive's directory: checked, reserved fallibly.
    let mut bytes = limits
        .try_with_capacity::<u8>(&format!("{} member {:?}", path.display(), m.name), size.into())?;
    // Never trust the declared size beyond the limit: read at most one byte more than it.
    (&mut file).take(size + 1).read_to_end(&mut bytes).map_err(|e| {
        Error::invalid(path, m.offset, format!("member {:?} cannot be decompressed: {e}", m.name))
    })?;
    if bytes.len() as u64 != size {
        return Err(Error::invalid(
            path,
            m.offset,
            format!("member {:?} holds {} bytes, its header says {size}", m.name, bytes.len()),
        ));
    }
    Ok(bytes)
}

fn image_limits(limits: &Limits, dims: Option<(usize, usize)>) -> image::Limits {
    let mut l = image::Limits::default();
    l.max_alloc = Some(limits.max_bytes);
    // Every image must match the first one's size; the stored scan lines of a Radiance
    // file may run either way, so both axes get the larger side.
    if let Some((w, h)) = dims {
        let side = w.max(h).min(u32::MAX as usize) as u32;
        l.max_image_width = Some(side);
        l.max_image_height = Some(side);
    }
    l
}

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
/// with an [`Error::Argument`].
pub fn read_ubo2003_with(
    path: &Path,
    options: &Ubo2003Options,
    progress: &dyn Progress,
) -> Result<Btf> {
    let limits = &options.limits;
    let mut archive = open(path)?;
    let mut listing = list(path, &mut archive)?;
    let nl = listing.lights.len();
    let light_pos: BTreeMap<(u16, u16), usize> =
        listing.lights.iter().enumerate().map(|(i, &d)| (d, i)).collect();
    let view_pos: BTreeMap<(u16, u16), usize> =
        listing.views.iter().enumerate().map(|(i, &d)| (d, i)).collect();
    // Members in pair order (v·nL + l): a batch is then a run of consecutive pairs, which
    // is contiguous in every texel's ABRDF.
    let pair_of = |m: &Member| view_pos[&m.view] * nl + light_pos[&m.light];
    listing.members.sort_by_key(pair_of);
    let lut: Option<[f32; 256]> =
        options.srgb.then(|| std::array::from_fn(|v| btf_color::srgb_decode(v as f32 / 255.0)));

    // The first image fixes the size; the crop and the BTF's memory are checked before
    // anything else is decoded.
    let first = &listing.members[0];
    let bytes = read_member(path, &mut archive, first, limits)?;
    let first_img = decode(&bytes, listing.kind, lut.as_ref(), &image_limits(limits, None))
        .map_err(|e| Error::invalid(path, first.offset, format!("member {:?}: {e}", first.name)))?;
    let (w, h) = (first_img.width, first_img.height);
    let crop = options.crop.unwrap_or(Crop::full(w, h));
    crop.check(w, h)?;
    let mut btf = Btf::zeros(
        crop.width,
        crop.height,
        Btf::rgb_names(),
        sampling(format!("{} lights", stem(path)), &listing.lights),
        sampling(format!("{} views", stem(path)), &listing.views),
        limits,
    )?;
    btf.metadata.measurement_setup = match listing.kind {
        Ubo2003Kind::Jpeg => "UBO2003/ATRIUM image archive (JPEG)".into(),
        Ubo2003Kind::Hdr => "ATRIUM image archive (Radiance HDR)".into(),
    };
    let (n, texels) = (btf.pairs(), btf.texels());
    let img_limits = image_limits(limits, Some((w, h)));
    progress.begin("reading UBO2003 images", listing.members.len() as u64);
    let mut first_img = Some(first_img);
    for (b, batch) in listing.members.chunks(BATCH).enumerate() {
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
                .ok_or_else(|| Error::Argument("the first image was used twice".into()))?;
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
        let p0 = pair_of(&batch[0]);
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
            return Err(Error::Argument(format!("{}: reading stopped on request", path.display())));
        }
    }
    progress.finish();
    Ok(btf)
}

#[cfg(test)]
mod tests {
    use super::*;

    use std::io::Write;

    const LIGHTS: [(u16, u16); 3] = [(0, 0), (30, 0), (30, 90)];
    const VIEWS: [(u16, u16); 2] = [(0, 0), (45, 180)];
    const W: usize = 16;
    const H: usize = 8;

    fn name(l: (u16, u16), v: (u16, u16), ext: &str) -> String {
        format!("MAT/tl{:03} pl{:03} tv{:03} pv{:03}.{ext}", l.0, l.1, v.0, v.1)
    }

    /// Smooth 8-bit content, distinct per (light, view), row and column (W ≠ H catches a
    /// transposition): a gentle ramp JPEG keeps to within a few levels at quality 100.
    fn ldr_truth(li: usize, vi: usize, c: usize, x: usize, y: usize) -> u8 {
        (20 + 30 * c + 6 * x + 4 * y + 5 * (vi * LIGHTS.len() + li)) as u8
    }

    /// Values exactly representable in RGBE with the shared exponent 2 (max channel in
    /// [2, 4), all multiples of 1/64), so the HDR round trip is exact.
    fn hdr_truth(li: usize, vi: usize, c: usize, x: usize, y: usize) -> f32 {
        let p = vi * LIGHTS.len() + li;
        match c {
            0 => (128 + (7 * x + 3 * y + 5 * p) % 128) as f32 / 64.0,
            1 => ((11 * (x + y) + 13 * p) % 256) as f32 / 64.0,
            _ => ((x * y + p) % 200) as f32 / 64.0,
        }
    }

    fn jpeg(li: usize, vi: usize) -> Vec<u8> {
        let mut rgb = Vec::new();
        for y in 0..H {
            for x in 0..W {
                rgb.extend((0..3).map(|c| ldr_truth(li, vi, c, x, y)));
            }
        }
        let mut out = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 100)
            .encode(&rgb, W as u32, H as u32, image::ExtendedColorType::Rgb8)
            .unwrap();
        out
    }

    fn hdr(li: usize, vi: usize, transposed: bool) -> Vec<u8> {
        let px = |x, y| image::Rgb([0, 1, 2].map(|c| hdr_truth(li, vi, c, x, y)));
        let mut pixels = Vec::new();
        let mut out = Vec::new();
        if transposed {
            // ATRIUM's `+X W -Y H`: scan line i is column x = i, pixel j is row y = j.
            for x in 0..W {
                for y in 0..H {
                    pixels.push(px(x, y));
                }
            }
            image::codecs::hdr::HdrEncoder::new(&mut out).encode(&pixels, H, W).unwrap();
            let std_line = format!("-Y {W} +X {H}\n");
            let at = out.windows(std_line.len()).position(|w| w == std_line.as_bytes()).unwrap();
            out.splice(at..at + std_line.len(), format!("+X {W} -Y {H}\n").bytes());
        } else {
            for y in 0..H {
                for x in 0..W {
                    pixels.push(px(x, y));
                }
            }
            image::codecs::hdr::HdrEncoder::new(&mut out).encode(&pixels, W, H).unwrap();
        }
        out
    }

    /// Writes a zip of `members` in the given order (plus a folder and a read-me to ignore).
    fn archive(dir: &Path, file: &str, members: &[(String, Vec<u8>)]) -> std::path::PathBuf {
        let path = dir.join(file);
        let mut zip = zip::ZipWriter::new(File::create(&path).unwrap());
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        zip.add_directory("MAT/", opts).unwrap();
        zip.start_file("MAT/readme.txt", opts).unwrap();
        zip.write_all(b"not an image").unwrap();
        for (name, bytes) in members {
            zip.start_file(name.as_str(), opts).unwrap();
            zip.write_all(bytes).unwrap();
        }
        zip.finish().unwrap();
        path
    }

    /// A tiny archive whose directory declares members of about 4 GiB each (the largest a
    /// zip without zip64 can say): refused against the limit before anything is reserved,
    /// naming the file and the member.
    #[test]
    fn declared_member_sizes_are_checked_before_allocation() {
        let dir = tempfile::tempdir().unwrap();
        let path = archive(
            dir.path(),
            "bomb.zip",
            &members(|l, v| (name(LIGHTS[l], VIEWS[v], "jpg"), jpeg(l, v))),
        );
        let mut bytes = std::fs::read(&path).unwrap();
        let declared = 0xFFFF_0000u32;
        // Uncompressed size: +22 in a local header (PK 3 4), +24 in a central one (PK 1 2).
        for (sig, at) in [(b"PK\x03\x04", 22), (b"PK\x01\x02", 24)] {
            let starts: Vec<usize> =
                bytes.windows(4).enumerate().filter(|(_, w)| w == sig).map(|(i, _)| i).collect();
            for i in starts {
                bytes[i + at..i + at + 4].copy_from_slice(&declared.to_le_bytes());
            }
        }
        std::fs::write(&path, &bytes).unwrap();
        assert!(bytes.len() < 64 << 10);
        let options =
            Ubo2003Options { limits: Limits { max_bytes: 1 << 30 }, ..Default::default() };
        for err in [
            read_ubo2003(&path, &options).unwrap_err(),
            inspect_ubo2003(&path, &options.limits).unwrap_err(),
        ] {
            match &err {
                Error::TooLarge { context, needed, limit } => {
                    assert_eq!((*needed, *limit), (u64::from(declared), 1 << 30));
                    assert!(
                        context.contains("bomb.zip member") && context.contains(".jpg"),
                        "{err}"
                    );
                }
                other => panic!("expected TooLarge, got {other:?}"),
            }
            assert!(err.to_string().contains("--crop"), "{err}");
        }
    }

    /// All pairs, views outer, in a scrambled order (the reader must not rely on order).
    fn members(make: impl Fn(usize, usize) -> (String, Vec<u8>)) -> Vec<(String, Vec<u8>)> {
        let mut all: Vec<_> = (0..VIEWS.len())
            .flat_map(|v| (0..LIGHTS.len()).map(move |l| (l, v)))
            .map(|(l, v)| make(l, v))
            .collect();
        all.reverse();
        all.swap(1, 4);
        all
    }

    fn assert_directions(btf: &Btf) {
        assert_eq!(btf.lights().len(), 3);
        assert_eq!(btf.views().len(), 2);
        for (i, &(t, p)) in LIGHTS.iter().enumerate() {
            assert!(
                btf.lights().direction(i).angle_to(&Direction::from_degrees(t as f64, p as f64))
                    < 1e-12
            );
        }
        for (i, &(t, p)) in VIEWS.iter().enumerate() {
            assert!(
                btf.views().direction(i).angle_to(&Direction::from_degrees(t as f64, p as f64))
                    < 1e-12
            );
        }
    }

    #[test]
    fn jpeg_archive_reads_with_directions_from_names() {
        let dir = tempfile::tempdir().unwrap();
        let path = archive(
            dir.path(),
            "ubo.zip",
            &members(|l, v| (name(LIGHTS[l], VIEWS[v], "jpg"), jpeg(l, v))),
        );
        let btf = read_ubo2003(&path, &Ubo2003Options::default()).unwrap();
        assert_eq!((btf.width(), btf.height()), (W, H));
        assert_directions(&btf);
        let info = inspect_ubo2003(&path, &Limits::default()).unwrap();
        assert_eq!((info.kind, info.width, info.height), (Ubo2003Kind::Jpeg, W, H));
        assert!(info.lights.same_directions(btf.lights(), 0.0));
        // JPEG at quality 100 (all-ones quantisation tables) on a linear ramp: only the
        // rounding of the DCT, of YCbCr and of the 4:2:0 chroma upsampling remain, a level
        // or so (measured max 1 level); neighbouring pairs differ by 5 levels, so an image
        // filed under the wrong pair cannot pass 2 levels.
        let tol = 2.0 / 255.0;
        let mut worst = 0.0f32;
        for (li, vi, c, x, y) in itertools_product() {
            let want = ldr_truth(li, vi, c, x, y) as f32 / 255.0;
            let got = btf.value(c, x, y, li, vi);
            worst = worst.max((got - want).abs());
            assert!((got - want).abs() <= tol, "l{li} v{vi} c{c} ({x},{y}): {got} vs {want}");
        }
        log::debug!("worst JPEG error {}", worst * 255.0);

        // sRGB decoding maps each 8-bit level through the curve (same JPEG decode).
        let srgb =
            read_ubo2003(&path, &Ubo2003Options { srgb: true, ..Default::default() }).unwrap();
        let lut: [f32; 256] = std::array::from_fn(|v| btf_color::srgb_decode(v as f32 / 255.0));
        for (a, b) in btf.data().iter().zip(srgb.data()) {
            assert_eq!(lut[(a * 255.0).round() as usize], *b);
        }

        // A crop on read equals the crop of the full read.
        let crop = Crop { x: 3, y: 2, width: 5, height: 4 };
        let part = read_ubo2003(&path, &Ubo2003Options { crop: Some(crop), ..Default::default() })
            .unwrap();
        assert_eq!(part.data(), btf.crop(3, 2, 5, 4).unwrap().data());
        let outside = Crop { x: 14, y: 0, width: 5, height: 1 };
        assert!(
            read_ubo2003(&path, &Ubo2003Options { crop: Some(outside), ..Default::default() })
                .is_err()
        );
    }

    fn itertools_product() -> impl Iterator<Item = (usize, usize, usize, usize, usize)> {
        (0..LIGHTS.len()).flat_map(|l| {
            (0..VIEWS.len()).flat_map(move |v| {
                (0..3).flat_map(move |c| {
                    (0..H).flat_map(move |y| (0..W).map(move |x| (l, v, c, x, y)))
                })
            })
        })
    }

    #[test]
    fn hdr_archive_is_exact_in_both_orientations() {
        let dir = tempfile::tempdir().unwrap();
        for transposed in [false, true] {
            let path = archive(
                dir.path(),
                "atrium.zip",
                &members(|l, v| (name(LIGHTS[l], VIEWS[v], "hdr"), hdr(l, v, transposed))),
            );
            let btf = read_ubo2003(&path, &Ubo2003Options::default()).unwrap();
            assert_eq!((btf.width(), btf.height()), (W, H), "transposed {transposed}");
            assert_directions(&btf);
            for (li, vi, c, x, y) in itertools_product() {
                assert_eq!(
                    btf.value(c, x, y, li, vi),
                    hdr_truth(li, vi, c, x, y),
                    "transposed {transposed}"
                );
            }
        }
    }

    fn assert_invalid(err: Error, what: &str) {
        assert!(
            matches!(&err, Error::Invalid { what: w, .. } if w.contains(what)),
            "{err} should say {what:?}"
        );
    }

    #[test]
    fn bad_archives_give_clear_errors() {
        let dir = tempfile::tempdir().unwrap();
        let all = members(|l, v| (name(LIGHTS[l], VIEWS[v], "jpg"), jpeg(l, v)));
        let opts = Ubo2003Options::default();

        // One pair missing: not a product; the message names it.
        let missing: Vec<_> =
            all.iter().filter(|(n, _)| !n.contains("tl030 pl090 tv045")).cloned().collect();
        let path = archive(dir.path(), "a.zip", &missing);
        assert_invalid(
            read_ubo2003(&path, &opts).unwrap_err(),
            "tl030 pl090 tv045 pv180 is missing",
        );

        // The same directions twice (in two folders).
        let mut twice = all.clone();
        twice.push((format!("OTHER/{}", &all[0].0[4..]), all[0].1.clone()));
        let path = archive(dir.path(), "b.zip", &twice);
        assert_invalid(read_ubo2003(&path, &opts).unwrap_err(), "have the same directions");

        // Mixed JPEG and HDR.
        let mut mixed = all.clone();
        mixed[2] = (mixed[2].0.replace(".jpg", ".hdr"), hdr(0, 0, false));
        let path = archive(dir.path(), "c.zip", &mixed);
        assert_invalid(read_ubo2003(&path, &opts).unwrap_err(), "mixes");

        // One image of another size; one corrupt image: errors name the member.
        let mut sizes = all.clone();
        let mut small = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut small, 90)
            .encode(&[128u8; 4 * 4 * 3], 4, 4, image::ExtendedColorType::Rgb8)
            .unwrap();
        sizes[3].1 = small;
        let path = archive(dir.path(), "d.zip", &sizes);
        let member = format!("{:?}", sizes[3].0);
        let err = read_ubo2003(&path, &opts).unwrap_err();
        assert!(err.to_string().contains(&member), "{err}");
        let mut corrupt = all.clone();
        corrupt[4].1.truncate(40);
        let path = archive(dir.path(), "e.zip", &corrupt);
        let err = read_ubo2003(&path, &opts).unwrap_err();
        assert!(err.to_string().contains(&format!("{:?}", corrupt[4].0)), "{err}");

        // No images at all, and not a zip.
        let path = archive(dir.path(), "f.zip", &[]);
        assert_invalid(read_ubo2003(&path, &opts).unwrap_err(), "no image members");
        let path = dir.path().join("g.zip");
        std::fs::write(&path, b"PK\x03\x04 but nothing else").unwrap();
        assert_invalid(read_ubo2003(&path, &opts).unwrap_err(), "not a readable zip archive");

        // Limits: 16×8 texels × 3 channels × 6 pairs × 4 bytes = 9216 bytes, refused before
        // the BTF is allocated.
        let path = archive(dir.path(), "h.zip", &all);
        let err =
            read_ubo2003(&path, &Ubo2003Options { limits: Limits { max_bytes: 9215 }, ..opts })
                .unwrap_err();
        assert!(matches!(err, Error::TooLarge { needed: 9216, .. }), "{err}");
    }

    #[test]
    fn member_names_parse_like_the_archives() {
        let ([tl, pl, tv, pv], k) =
            parse_member_name("CORDUROY/tl015 pl060 tv075 pv345.jpg").unwrap();
        assert_eq!(([tl, pl, tv, pv], k), ([15, 60, 75, 345], Ubo2003Kind::Jpeg));
        assert_eq!(
            parse_member_name("tl000_pl000_tv030_pv120.HDR").unwrap(),
            ([0, 0, 30, 120], Ubo2003Kind::Hdr)
        );
        assert!(parse_member_name("readme.txt").is_none());
        assert!(parse_member_name("__MACOSX/x/._tl000 pl000 tv000 pv000.jpg").is_none());
        assert!(parse_member_name("tl0x0 pl000 tv000 pv000.jpg").is_none());
        assert!(parse_member_name("pl000 tv000 pv000.jpg").is_none());
    }

    #[test]
    fn radiance_orientations_map_to_top_left_origin() {
        // A 3×2 image stored in each of the eight orientations must come back the same.
        let (w, h) = (3usize, 2usize);
        let truth: Vec<f32> = (0..w * h * 3).map(|i| i as f32).collect();
        for major_x in [false, true] {
            for major_plus in [false, true] {
                for minor_plus in [false, true] {
                    let o = HdrOrientation { major_x, major_plus, minor_plus };
                    let (n_major, n_minor) = if major_x { (w, h) } else { (h, w) };
                    // Build the stored scan lines from the truth (the inverse of `reorient`).
                    let mut stored = vec![0.0f32; w * h * 3];
                    for i in 0..n_major {
                        for j in 0..n_minor {
                            let (x, y) = if major_x {
                                (
                                    if major_plus { i } else { w - 1 - i },
                                    if minor_plus { h - 1 - j } else { j },
                                )
                            } else {
                                (
                                    if minor_plus { j } else { w - 1 - j },
                                    if major_plus { h - 1 - i } else { i },
                                )
                            };
                            let (s, d) = ((y * w + x) * 3, (i * n_minor + j) * 3);
                            stored[d..d + 3].copy_from_slice(&truth[s..s + 3]);
                        }
                    }
                    let back = reorient(&stored, n_major, n_minor, o);
                    assert_eq!((back.width, back.height), (w, h));
                    assert_eq!(back.rgb, truth, "{o:?}");
                }
            }
        }
        // The standard line leaves scan lines as rows, top first.
        let o = normalise_hdr(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 3\nDATA").unwrap().1;
        assert_eq!(o, HdrOrientation { major_x: false, major_plus: false, minor_plus: true });
        let (fixed, o) = normalise_hdr(b"#?RADIANCE\n\n+X 256 -Y 128\nDATA").unwrap();
        assert_eq!(o, HdrOrientation { major_x: true, major_plus: true, minor_plus: false });
        assert!(fixed.ends_with(b"\n\n-Y 256 +X 128\nDATA"));
        assert!(normalise_hdr(b"#?RADIANCE\n\n+X 2 +X 3\n").is_err());
        assert!(normalise_hdr(b"#?RADIANCE\nno blank line").is_err());
    }
}
