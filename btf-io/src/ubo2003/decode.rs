//! Decoding one member: JPEG or Radiance RGBE to interleaved linear RGB, every Radiance
//! orientation mapped to row 0 on top.

use std::io::Cursor;

use crate::Limits;

use super::Ubo2003Kind;

/// A decoded image: interleaved RGB f32, row 0 on top.
pub(super) struct Decoded {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) rgb: Vec<f32>,
}

/// Radiance resolution line, normalised: the orientation of the stored scan lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct HdrOrientation {
    /// Scan lines run along x (`±Y` first) when false, along y (`±X` first) when true.
    pub(super) major_x: bool,
    /// Sign of the major axis (`+` = increasing coordinate).
    pub(super) major_plus: bool,
    /// Sign of the minor axis.
    pub(super) minor_plus: bool,
}

/// Rewrites the resolution line of a Radiance file to the standard `-Y n1 +X n2` (which the
/// `image` decoder reads) and returns the stored orientation.
pub(super) fn normalise_hdr(
    bytes: &[u8],
) -> std::result::Result<(Vec<u8>, HdrOrientation), String> {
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
pub(super) fn reorient(data: &[f32], n_major: usize, n_minor: usize, o: HdrOrientation) -> Decoded {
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

pub(super) fn decode(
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

pub(super) fn image_limits(limits: &Limits, dims: Option<(usize, usize)>) -> image::Limits {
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
