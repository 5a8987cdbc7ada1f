//! The rendered picture and its two file forms: linear OpenEXR and tone-mapped PNG.

use std::io::Write;
use std::path::Path;

use btf_core::write_atomic_with;

use crate::{Error, Result};

/// A linear RGB picture, row-major, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `width·height` linear RGB values, index `y·width + x`.
    pub rgb: Vec<[f32; 3]>,
}

/// The sRGB transfer function (IEC 61966-2-1): linear `[0, 1]` → encoded `[0, 1]`;
/// inputs outside `[0, 1]` (and NaN) are clamped first.
pub fn srgb_encode(linear: f32) -> f32 {
    let x = if linear.is_nan() { 0.0 } else { linear.clamp(0.0, 1.0) };
    if x <= 0.003_130_8 { 12.92 * x } else { (1.055 * x.powf(1.0 / 2.4) - 0.055).min(1.0) }
}

impl Image {
    /// A black picture.
    pub fn new(width: usize, height: usize) -> Self {
        Image { width, height, rgb: vec![[0.0; 3]; width * height] }
    }

    /// The pixel at column `x`, row `y`.
    ///
    /// # Panics
    /// If out of range.
    #[track_caller]
    pub fn pixel(&self, x: usize, y: usize) -> [f32; 3] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside {}×{}",
            self.width,
            self.height
        );
        self.rgb[y * self.width + x]
    }

    /// The tone-mapped 8-bit sRGB bytes (`RGBRGB…`, row 0 first): each linear value is
    /// clamped to `[0, 1]`, sRGB-encoded ([`srgb_encode`]) and rounded. The exposure is
    /// already in the linear values ([`crate::Scene::exposure`]); there is no other curve,
    /// so a PNG pixel is the sRGB encoding of the EXR pixel.
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.rgb.iter().flat_map(|p| p.map(|c| (srgb_encode(c) * 255.0).round() as u8)).collect()
    }

    /// Writes the tone-mapped picture as an 8-bit sRGB PNG, atomically.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        use image::ImageEncoder;
        let (w, h) = self.dims()?;
        let bytes = self.to_srgb8();
        write_atomic_with(path, |out| {
            image::codecs::png::PngEncoder::new(out as &mut dyn Write)
                .write_image(&bytes, w, h, image::ExtendedColorType::Rgb8)
                .map_err(std::io::Error::other)
        })?;
        Ok(())
    }

    /// Writes the linear picture as a 32-bit float RGB OpenEXR file, atomically.
    pub fn write_exr(&self, path: &Path) -> Result<()> {
        use exr::prelude::*;
        self.dims()?;
        let (w, rgb) = (self.width, &self.rgb);
        let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
            let p = rgb[y * w + x];
            (p[0], p[1], p[2])
        });
        let picture = exr::prelude::Image::from_channels((self.width, self.height), channels);
        write_atomic_with(path, |out| {
            picture.write().to_buffered(out).map_err(std::io::Error::other)
        })?;
        Ok(())
    }

    /// Writes a PNG or an EXR, chosen by the extension (`.png`, `.exr`, any case).
    pub fn write(&self, path: &Path) -> Result<()> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("png") => self.write_png(path),
            Some("exr") => self.write_exr(path),
            _ => Err(Error::Unsupported {
                what: format!(
                    "{}: the picture's file name must end in .png or .exr",
                    path.display()
                ),
            }),
        }
    }

    fn dims(&self) -> Result<(u32, u32)> {
        if self.rgb.len() != self.width * self.height || self.width == 0 || self.height == 0 {
            return Err(Error::Scene(format!(
                "picture of {}×{} pixels holds {} values",
                self.width,
                self.height,
                self.rgb.len()
            )));
        }
        let w = u32::try_from(self.width).map_err(|_| Error::Scene("picture too wide".into()))?;
        let h = u32::try_from(self.height).map_err(|_| Error::Scene("picture too tall".into()))?;
        Ok((w, h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Image {
        let mut img = Image::new(5, 3);
        for (i, p) in img.rgb.iter_mut().enumerate() {
            *p = [i as f32 / 14.0, 0.25, 2.0 * i as f32];
        }
        img
    }

    #[test]
    fn srgb_closed_forms() {
        assert_eq!(srgb_encode(0.0), 0.0);
        // 1.055·1 − 0.055 in f32: within an ulp of 1.
        assert!((srgb_encode(1.0) - 1.0).abs() <= f32::EPSILON);
        assert_eq!(srgb_encode(7.0), srgb_encode(1.0));
        assert_eq!(srgb_encode(f32::NAN), 0.0);
        // The two pieces meet at 0.0031308 (jump < 1e-7); one step of 1e-7 further the slope
        // ≈ 12.9 adds 1.3e-6, f32 powf a few 1e-8: 3e-6.
        let a = 12.92 * 0.003_130_8f32;
        assert!((srgb_encode(0.003_130_9) - a).abs() < 3e-6);
        // Mid grey 0.18 encodes to 0.4614 (tabulated).
        assert!((srgb_encode(0.18) - 0.461_356).abs() < 1e-5);
    }

    #[test]
    fn png_and_exr_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let img = ramp();
        let png = dir.path().join("a.png");
        img.write(&png).unwrap();
        let back = image::open(&png).unwrap().to_rgb8();
        assert_eq!(back.dimensions(), (5, 3));
        assert_eq!(back.as_raw(), &img.to_srgb8());
        let exr_path = dir.path().join("a.EXR");
        img.write(&exr_path).unwrap();
        let read = exr::prelude::read_first_rgba_layer_from_file(
            &exr_path,
            |size, _| vec![[0f32; 3]; size.width() * size.height()],
            |px: &mut Vec<[f32; 3]>, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                px[pos.y() * 5 + pos.x()] = [r, g, b]
            },
        )
        .unwrap();
        assert_eq!(read.layer_data.channel_data.pixels, img.rgb, "f32 EXR is lossless");
        assert!(matches!(img.write(&dir.path().join("a.jpg")), Err(Error::Unsupported { .. })));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2, "no temporary files left");
    }
}
