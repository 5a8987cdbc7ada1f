//! OpenEXR images of a BTF: one texture at a (light, view) pair, one texel's ABRDF, and
//! reading an image back into a texture.
//!
//! Values are written as they are in linear light, never tone-mapped or gamma-encoded.
//! A BTF held in colour model 11 (`log_y`, `u_over_y`, `v_over_y`) is decoded to linear
//! RGB with the exact inverse before writing, and re-encoded when an RGB image is read
//! into it, so EXR files always carry linear values. Any other channel set (RGB, spectral
//! bands) is written under its own channel names.
//!
//! Orientation: EXR row 0 is the top row, and so is stored row 0 of a BTF (docs/formats.md §11); no
//! flip happens in either direction.
//!
//! ABRDF images: a `nL × nV` grid, **one row per view, one column per light**: pixel
//! `(row v, column l)` holds the value of pair `v·nL + l`, so the image's row-major pixel
//! order is the BTF's pair order.

use std::io::{BufReader, Seek};
use std::path::Path;

use ::exr::prelude::{
    AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes, ReadChannels,
    ReadLayers, SmallVec, Text, WritableImage, f16,
};
use ndarray::Array3;

use crate::{Btf, Error, Limits, Result, write_atomic_with};

/// Sample type of the written EXR channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ExrPixel {
    /// 32-bit float (exact).
    #[default]
    F32,
    /// 16-bit half float: relative error ≤ 2⁻¹¹, range ±65504, half the file size.
    F16,
}

/// Options of the EXR writers.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExrOptions {
    /// Sample type.
    pub pixel: ExrPixel,
    /// Free text stored in the EXR `comments` attribute (e.g. the directions of a texture).
    pub comment: Option<String>,
}

/// A multi-channel float image: `data[[c, y, x]]`, row `y = 0` at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarImage {
    /// Channel names, in the order of the first axis of `data`.
    pub channels: Vec<String>,
    /// Values, shape `(channels, height, width)`.
    pub data: Array3<f32>,
}

impl PlanarImage {
    /// Width (columns).
    pub fn width(&self) -> usize {
        self.data.dim().2
    }

    /// Height (rows).
    pub fn height(&self) -> usize {
        self.data.dim().1
    }

    /// The index of a channel by name.
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c == name)
    }

    /// The texture of `btf` at pair (`light`, `view`) as linear values (colour model 11
    /// decoded to RGB, see the module docs).
    ///
    /// # Panics
    /// If an index is out of range.
    #[track_caller]
    pub fn from_texture(btf: &Btf, light: usize, view: usize) -> Self {
        assert!(
            light < btf.lights().len() && view < btf.views().len(),
            "direction index out of range"
        );
        let (w, h, nc) = (btf.width(), btf.height(), btf.channel_count());
        let pair = btf.pair_index(light, view);
        let mut data = Array3::from_shape_fn((nc, h, w), |(c, y, x)| btf.abrdf(c, x, y)[pair]);
        let channels = if btf.is_model11() {
            for y in 0..h {
                for x in 0..w {
                    let rgb = btf_color::decode_model11([
                        data[[0, y, x]],
                        data[[1, y, x]],
                        data[[2, y, x]],
                    ]);
                    for (c, v) in rgb.into_iter().enumerate() {
                        data[[c, y, x]] = v;
                    }
                }
            }
            Btf::rgb_names()
        } else {
            btf.channel_names().to_vec()
        };
        PlanarImage { channels, data }
    }

    /// The ABRDF of texel (`x`, `y`) as an image of `nV` rows and `nL` columns (pixel
    /// `(v, l)` = pair `v·nL + l`), linear values as [`PlanarImage::from_texture`].
    ///
    /// # Panics
    /// If the texel is out of range.
    #[track_caller]
    pub fn from_abrdf(btf: &Btf, x: usize, y: usize) -> Self {
        let (nl, nv, nc) = (btf.lights().len(), btf.views().len(), btf.channel_count());
        let mut data = Array3::from_shape_fn((nc, nv, nl), |(c, v, l)| {
            btf.abrdf(c, x, y)[btf.pair_index(l, v)]
        });
        let channels = if btf.is_model11() {
            for v in 0..nv {
                for l in 0..nl {
                    let rgb = btf_color::decode_model11([
                        data[[0, v, l]],
                        data[[1, v, l]],
                        data[[2, v, l]],
                    ]);
                    for (c, val) in rgb.into_iter().enumerate() {
                        data[[c, v, l]] = val;
                    }
                }
            }
            Btf::rgb_names()
        } else {
            btf.channel_names().to_vec()
        };
        PlanarImage { channels, data }
    }

    /// Stores this image as the texture of `btf` at pair (`light`, `view`).
    ///
    /// The image must have the BTF's size and every channel the BTF needs (extra channels,
    /// such as alpha, are ignored). For a colour-model-11 BTF an image with `R`, `G`, `B`
    /// is encoded to model 11 first.
    pub fn store_texture(&self, btf: &mut Btf, light: usize, view: usize) -> Result<()> {
        if light >= btf.lights().len() || view >= btf.views().len() {
            return Err(Error::invalid_parameter(
                "EXR image",
                format!(
                    "pair (light {light}, view {view}) outside the BTF's {}×{} directions",
                    btf.lights().len(),
                    btf.views().len()
                ),
            ));
        }
        if self.width() != btf.width() || self.height() != btf.height() {
            return Err(Error::invalid_parameter(
                "EXR image",
                format!(
                    "a {}×{} image does not fit the {}×{} BTF",
                    self.width(),
                    self.height(),
                    btf.width(),
                    btf.height()
                ),
            ));
        }
        let model11 = btf.is_model11();
        let wanted: Vec<String> =
            if model11 { Btf::rgb_names() } else { btf.channel_names().to_vec() };
        let src: Vec<usize> = wanted
            .iter()
            .map(|name| {
                self.channel_index(name).ok_or_else(|| {
                    Error::invalid_parameter(
                        "EXR image",
                        format!(
                            "the image has channels {:?}, the BTF needs {wanted:?}",
                            self.channels
                        ),
                    )
                })
            })
            .collect::<Result<_>>()?;
        let pair = btf.pair_index(light, view);
        for y in 0..btf.height() {
            for x in 0..btf.width() {
                let mut px: Vec<f32> = src.iter().map(|&c| self.data[[c, y, x]]).collect();
                if model11 {
                    px = btf_color::encode_model11([px[0], px[1], px[2]]).to_vec();
                }
                for (c, v) in px.into_iter().enumerate() {
                    btf.abrdf_mut(c, x, y)[pair] = v;
                }
            }
        }
        Ok(())
    }
}

fn exr_error(path: &Path, e: ::exr::error::Error) -> Error {
    match e {
        ::exr::error::Error::Io(source) => Error::io(path, source),
        other => Error::invalid(path, 0, format!("not a readable OpenEXR image: {other}")),
    }
}

/// Writes `image` to `path` as a single-layer scan-line EXR (ZIP compression), atomically.
pub fn write_exr_image(path: &Path, image: &PlanarImage, options: &ExrOptions) -> Result<()> {
    let (nc, h, w) = image.data.dim();
    if nc == 0 || w == 0 || h == 0 || nc != image.channels.len() {
        return Err(Error::invalid_parameter(
            "EXR image",
            format!(
                "{}: cannot write a {w}×{h} image with {nc} planes and channels {:?}",
                path.display(),
                image.channels
            ),
        ));
    }
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for (c, name) in image.channels.iter().enumerate() {
        let text = Text::new_or_none(name).filter(|_| !name.is_empty()).ok_or_else(|| {
            Error::invalid_parameter(
                "EXR image",
                format!("channel name {name:?} cannot be an EXR channel name"),
            )
        })?;
        let plane = image.data.index_axis(ndarray::Axis(0), c);
        let samples = match options.pixel {
            ExrPixel::F32 => FlatSamples::F32(plane.iter().copied().collect()),
            ExrPixel::F16 => FlatSamples::F16(plane.iter().map(|&v| f16::from_f32(v)).collect()),
        };
        list.push(AnyChannel::new(text, samples));
    }
    let mut attributes = LayerAttributes::default();
    if let Some(comment) = &options.comment {
        attributes.comments = Text::new_or_none(comment);
    }
    let layer = Layer::new((w, h), attributes, Encoding::SMALL_LOSSLESS, AnyChannels::sort(list));
    let exr_image = Image::from_layer(layer);
    write_atomic_with(path, |out| {
        exr_image.write().non_parallel().to_buffered(out).map_err(std::io::Error::other)
    })
}

/// Writes a linear RGB picture (`width·height` pixels, row-major, row 0 on top) as a 32-bit
/// float EXR with channels `R`, `G`, `B`, through [`write_exr_image`].
///
/// # Errors
/// [`Error::InvalidParameter`] if `rgb` does not hold `width·height` pixels; I/O errors.
pub fn write_rgb_exr(path: &Path, width: usize, height: usize, rgb: &[[f32; 3]]) -> Result<()> {
    if rgb.len() != width * height {
        return Err(Error::invalid_parameter(
            "EXR image",
            format!(
                "{}: a {width}×{height} picture needs {} pixels, got {}",
                path.display(),
                width * height,
                rgb.len()
            ),
        ));
    }
    let data = Array3::from_shape_fn((3, height, width), |(c, y, x)| rgb[y * width + x][c]);
    let image = PlanarImage { channels: ["R", "G", "B"].map(String::from).to_vec(), data };
    write_exr_image(path, &image, &ExrOptions::default())
}

/// Writes the texture of `btf` at pair (`light`, `view`) as a linear EXR (see the module
/// docs); the directions go into the `comments` attribute unless `options` sets one.
pub fn write_texture_exr(
    path: &Path,
    btf: &Btf,
    light: usize,
    view: usize,
    options: &ExrOptions,
) -> Result<()> {
    if light >= btf.lights().len() || view >= btf.views().len() {
        return Err(Error::invalid_parameter(
            "EXR image",
            format!(
                "pair (light {light}, view {view}) outside the BTF's {}×{} directions",
                btf.lights().len(),
                btf.views().len()
            ),
        ));
    }
    let mut options = options.clone();
    if options.comment.is_none() {
        let (l, v) =
            (btf.lights().direction(light).degrees(), btf.views().direction(view).degrees());
        options.comment = Some(format!(
            "light {light} (theta {:.4}, phi {:.4} deg), view {view} (theta {:.4}, phi {:.4} deg)",
            l[0], l[1], v[0], v[1]
        ));
    }
    write_exr_image(path, &PlanarImage::from_texture(btf, light, view), &options)
}

/// Writes the ABRDF of texel (`x`, `y`) as an EXR of `nV` rows × `nL` columns (pixel
/// `(v, l)` = pair `v·nL + l`).
pub fn write_abrdf_exr(
    path: &Path,
    btf: &Btf,
    x: usize,
    y: usize,
    options: &ExrOptions,
) -> Result<()> {
    if x >= btf.width() || y >= btf.height() {
        return Err(Error::invalid_parameter(
            "EXR image",
            format!("texel ({x}, {y}) outside the {}×{} texture", btf.width(), btf.height()),
        ));
    }
    let mut options = options.clone();
    if options.comment.is_none() {
        options.comment =
            Some(format!("ABRDF of texel x {x}, y {y}: row = view index, column = light index"));
    }
    write_exr_image(path, &PlanarImage::from_abrdf(btf, x, y), &options)
}

/// Canonical channel order on read: `R`, `G`, `B`, `A` first (EXR stores channels sorted by
/// name, so `B, G, R` on disk), then the rest in file order.
fn channel_rank(name: &str) -> usize {
    match name {
        "R" => 0,
        "G" => 1,
        "B" => 2,
        "A" => 3,
        _ => 4,
    }
}

/// Reads the first layer of an EXR file as float planes.
///
/// The header is read first and the pixel count checked against `limits` before any pixel
/// is decoded; any sample type (f16, f32, u32) becomes f32. Channels come in the order
/// `R, G, B, A`, then the others as stored.
pub fn read_exr_image(path: &Path, limits: &Limits) -> Result<PlanarImage> {
    let file = crate::open_input(path)?;
    let mut reader = BufReader::new(file);
    let meta = ::exr::meta::MetaData::read_from_buffered(&mut reader, false)
        .map_err(|e| exr_error(path, e))?;
    let header =
        meta.headers.first().ok_or_else(|| Error::invalid(path, 0, "the EXR file has no layer"))?;
    if header.deep {
        return Err(Error::Unsupported { path: path.into(), what: "deep EXR data".into() });
    }
    let (w, h) = (header.layer_size.width(), header.layer_size.height());
    let nc = header.channels.list.len();
    limits.check(&path.display().to_string(), w as u128 * h as u128 * nc as u128, 4)?;
    if meta.headers.len() > 1 {
        log::debug!("{}: {} layers, reading the first", path.display(), meta.headers.len());
    }
    reader.rewind().map_err(|e| Error::io(path, e))?;
    let image = ::exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .non_parallel()
        .from_buffered(reader)
        .map_err(|e| exr_error(path, e))?;
    let layer = image.layer_data;
    let (w, h) = (layer.size.width(), layer.size.height());
    let mut order: Vec<usize> = (0..layer.channel_data.list.len()).collect();
    order.sort_by_key(|&i| channel_rank(&layer.channel_data.list[i].name.to_string()));
    let nc = order.len();
    limits.check(&path.display().to_string(), w as u128 * h as u128 * nc as u128, 4)?;
    let mut data = Array3::<f32>::zeros((nc, h, w));
    let mut channels = Vec::with_capacity(nc);
    for (c, &i) in order.iter().enumerate() {
        let channel = &layer.channel_data.list[i];
        if channel.sample_data.len() != w * h {
            return Err(Error::invalid(
                path,
                0,
                format!(
                    "channel {} holds {} samples, not {w}×{h} (subsampled channels are not supported)",
                    channel.name,
                    channel.sample_data.len()
                ),
            ));
        }
        channels.push(channel.name.to_string());
        for (dst, v) in data
            .index_axis_mut(ndarray::Axis(0), c)
            .iter_mut()
            .zip(channel.sample_data.values_as_f32())
        {
            *dst = v;
        }
    }
    Ok(PlanarImage { channels, data })
}

/// Reads an EXR image into the texture of `btf` at pair (`light`, `view`); see
/// [`PlanarImage::store_texture`] for what must match.
pub fn read_texture_exr(
    path: &Path,
    btf: &mut Btf,
    light: usize,
    view: usize,
    limits: &Limits,
) -> Result<()> {
    let image = read_exr_image(path, limits)?;
    image.store_texture(btf, light, view).map_err(|e| match e {
        Error::InvalidParameter { reason, .. } => Error::invalid(path, 0, reason),
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Sampling;

    fn sample_btf() -> Btf {
        let s = Sampling::regular_hemisphere(1, 4);
        let (nl, nv) = (s.len(), s.len());
        let mut btf = Btf::zeros(5, 3, Btf::rgb_names(), s.clone(), s, &Limits::default()).unwrap();
        for c in 0..3 {
            for y in 0..3 {
                for x in 0..5 {
                    for p in 0..nl * nv {
                        // HDR values with a spread of magnitudes, distinct everywhere.
                        btf.abrdf_mut(c, x, y)[p] = 0.01
                            + 0.1 * c as f32
                            + 0.37 * x as f32
                            + 1.3 * y as f32
                            + 0.013 * p as f32;
                    }
                }
            }
        }
        btf
    }

    #[test]
    fn rgb_picture_round_trip_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        let rgb: Vec<[f32; 3]> =
            (0..5 * 3).map(|i| [i as f32 / 14.0, 0.25, 2.0 * i as f32]).collect();
        let path = dir.path().join("a.exr");
        write_rgb_exr(&path, 5, 3, &rgb).unwrap();
        let read = ::exr::prelude::read_first_rgba_layer_from_file(
            &path,
            |size, _| vec![[0f32; 3]; size.width() * size.height()],
            |px: &mut Vec<[f32; 3]>, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.y() * 5 + pos.x()] = [r, g, b]
            },
        )
        .unwrap();
        assert_eq!(read.layer_data.channel_data.pixels, rgb, "f32 EXR is lossless");
        assert!(matches!(write_rgb_exr(&path, 4, 3, &rgb), Err(Error::InvalidParameter { .. })));
    }

    #[test]
    fn texture_round_trip_f32_is_exact_and_f16_to_half_precision() {
        let dir = tempfile::tempdir().unwrap();
        let btf = sample_btf();
        let path = dir.path().join("t.exr");
        write_texture_exr(&path, &btf, 2, 3, &ExrOptions::default()).unwrap();
        let img = read_exr_image(&path, &Limits::default()).unwrap();
        assert_eq!(img.channels, vec!["R", "G", "B"], "R,G,B order restored from the sorted file");
        assert_eq!((img.width(), img.height()), (5, 3));
        for c in 0..3 {
            assert_eq!(img.data.index_axis(ndarray::Axis(0), c), btf.texture(c, 2, 3));
        }
        let mut back = Btf::zeros(
            5,
            3,
            Btf::rgb_names(),
            btf.lights().clone(),
            btf.views().clone(),
            &Limits::default(),
        )
        .unwrap();
        read_texture_exr(&path, &mut back, 2, 3, &Limits::default()).unwrap();
        assert_eq!(back.texture(1, 2, 3), btf.texture(1, 2, 3));

        write_texture_exr(&path, &btf, 1, 0, &ExrOptions { pixel: ExrPixel::F16, comment: None })
            .unwrap();
        let img = read_exr_image(&path, &Limits::default()).unwrap();
        for ((c, y, x), v) in img.data.indexed_iter() {
            let want = btf.value(c, x, y, 1, 0);
            // f16 round to nearest: relative error ≤ 2⁻¹¹ for normal values.
            assert!((v - want).abs() <= want.abs() * 2f32.powi(-11), "{v} vs {want}");
        }
    }

    #[test]
    fn model11_btf_is_written_as_linear_rgb_and_read_back_encoded() {
        let dir = tempfile::tempdir().unwrap();
        let rgb = sample_btf();
        let mut enc = rgb.clone();
        enc.encode_model11().unwrap();
        let path = dir.path().join("t.exr");
        write_texture_exr(&path, &enc, 0, 1, &ExrOptions::default()).unwrap();
        let img = read_exr_image(&path, &Limits::default()).unwrap();
        for ((c, y, x), v) in img.data.indexed_iter() {
            let want = rgb.value(c, x, y, 0, 1);
            // encode (f64, rounded to f32) then decode: a few f32 ulps of values ≤ 5.
            assert!((v - want).abs() <= 4e-6 * want.abs().max(1.0), "{v} vs {want}");
        }
        let mut back = enc.clone();
        back.data_mut().fill(0.0);
        read_texture_exr(&path, &mut back, 0, 1, &Limits::default()).unwrap();
        for y in 0..3 {
            for x in 0..5 {
                for c in 0..3 {
                    let (a, b) = (back.value(c, x, y, 0, 1), enc.value(c, x, y, 0, 1));
                    assert!((a - b).abs() < 1e-5, "channel {c}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn abrdf_image_layout_is_views_by_lights() {
        let dir = tempfile::tempdir().unwrap();
        let btf = sample_btf();
        let path = dir.path().join("a.exr");
        write_abrdf_exr(&path, &btf, 4, 2, &ExrOptions::default()).unwrap();
        let img = read_exr_image(&path, &Limits::default()).unwrap();
        let (nl, nv) = (btf.lights().len(), btf.views().len());
        assert_eq!((img.height(), img.width()), (nv, nl));
        for v in 0..nv {
            for l in 0..nl {
                assert_eq!(img.data[[2, v, l]], btf.value(2, 4, 2, l, v));
            }
        }
        assert!(write_abrdf_exr(&path, &btf, 5, 0, &ExrOptions::default()).is_err());
    }

    #[test]
    fn bad_files_and_limits_give_errors_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.exr");
        std::fs::write(&path, b"not an exr at all").unwrap();
        let err = read_exr_image(&path, &Limits::default()).unwrap_err();
        assert!(matches!(&err, Error::Invalid { path: p, .. } if p == &path), "{err}");
        let missing = dir.path().join("missing.exr");
        assert!(matches!(read_exr_image(&missing, &Limits::default()), Err(Error::Io { .. })));

        write_texture_exr(&path, &sample_btf(), 0, 0, &ExrOptions::default()).unwrap();
        // 5×3×3 f32 = 180 bytes: a limit of 100 refuses before decoding.
        let err = read_exr_image(&path, &Limits { max_bytes: 100 }).unwrap_err();
        assert!(matches!(err, Error::TooLarge { needed: 180, .. }), "{err}");
        // A truncated file is an error, not a panic.
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        assert!(read_exr_image(&path, &Limits::default()).is_err());
    }
}
