//! 8-bit PNG pictures: the one PNG writer of the workspace (figures, renderings, textures,
//! difference images). Pixels arrive already tone-mapped and encoded (see
//! `btf_color::srgb8`); this module only checks the buffer and encodes it.

use std::io::Write;
use std::path::Path;

use image::ImageEncoder;

use crate::{Error, Result, write_atomic_with};

/// The pixel layout of a PNG buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PngColor {
    /// One byte a pixel.
    Gray,
    /// `R G B`, three bytes a pixel.
    Rgb,
}

impl PngColor {
    /// Bytes per pixel.
    pub fn channels(self) -> usize {
        match self {
            PngColor::Gray => 1,
            PngColor::Rgb => 3,
        }
    }
}

/// Writes `pixels` (row-major, row 0 on top, [`PngColor::channels`] bytes a pixel) as an
/// 8-bit PNG, atomically.
///
/// # Errors
/// [`Error::InvalidParameter`] if the buffer does not hold `width·height` pixels or a side is 0;
/// [`Error::Io`] if encoding or writing fails.
pub fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    color: PngColor,
    pixels: &[u8],
) -> Result<()> {
    let expected = width as usize * height as usize * color.channels();
    if width == 0 || height == 0 || pixels.len() != expected {
        return Err(Error::invalid_parameter(
            "PNG image",
            format!(
                "{}: a {width}×{height} {color:?} PNG needs {expected} bytes, got {}",
                path.display(),
                pixels.len()
            ),
        ));
    }
    let kind = match color {
        PngColor::Gray => image::ExtendedColorType::L8,
        PngColor::Rgb => image::ExtendedColorType::Rgb8,
    };
    write_atomic_with(path, |out| {
        image::codecs::png::PngEncoder::new(out as &mut dyn Write)
            .write_image(pixels, width, height, kind)
            .map_err(std::io::Error::other)
    })
}

/// Writes an 8-bit RGB image as PNG, atomically ([`write_png`]).
///
/// # Errors
/// As [`write_png`].
pub fn write_rgb_png(path: &Path, img: &image::RgbImage) -> Result<()> {
    write_png(path, img.width(), img.height(), PngColor::Rgb, img.as_raw())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_through_the_decoder() {
        let dir = tempfile::tempdir().unwrap();
        let rgb: Vec<u8> = (0..5 * 3 * 3).map(|i| (i * 7 % 256) as u8).collect();
        let path = dir.path().join("a.png");
        write_png(&path, 5, 3, PngColor::Rgb, &rgb).unwrap();
        let back = image::open(&path).unwrap();
        assert_eq!(back.color(), image::ColorType::Rgb8);
        assert_eq!(back.to_rgb8().dimensions(), (5, 3));
        assert_eq!(back.to_rgb8().as_raw(), &rgb);
        let grey: Vec<u8> = (0..4 * 2).map(|i| (i * 31) as u8).collect();
        let path = dir.path().join("g.png");
        write_png(&path, 4, 2, PngColor::Gray, &grey).unwrap();
        let back = image::open(&path).unwrap();
        assert_eq!(back.color(), image::ColorType::L8);
        assert_eq!(back.to_luma8().as_raw(), &grey);
        let img = image::RgbImage::from_raw(5, 3, rgb.clone()).unwrap();
        write_rgb_png(&dir.path().join("b.png"), &img).unwrap();
        assert_eq!(
            std::fs::read(dir.path().join("b.png")).unwrap(),
            std::fs::read(dir.path().join("a.png")).unwrap()
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3, "no temporary files left");
    }

    #[test]
    fn a_buffer_of_the_wrong_size_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png");
        assert!(matches!(
            write_png(&path, 2, 2, PngColor::Rgb, &[0; 11]),
            Err(Error::InvalidParameter { .. })
        ));
        assert!(matches!(
            write_png(&path, 0, 2, PngColor::Gray, &[]),
            Err(Error::InvalidParameter { .. })
        ));
        assert!(!path.exists());
    }
}
