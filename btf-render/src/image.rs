//! The rendered picture: linear RGB, and its tone-mapped 8-bit sRGB bytes. Files are
//! written by the callers through btf-io (`write_png`, `write_rgb_exr`), the workspace's
//! one PNG and one EXR writer.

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
    /// clamped to `[0, 1]`, sRGB-encoded and rounded ([`btf_color::srgb8`]). The exposure
    /// is already in the linear values ([`crate::Scene::exposure`]); there is no other
    /// curve, so a PNG pixel is the sRGB encoding of the EXR pixel.
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.rgb.iter().flat_map(|p| p.map(btf_color::srgb8)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_bytes_follow_the_transfer_function() {
        let mut img = Image::new(2, 1);
        img.rgb = vec![[0.0, 0.18, 1.0], [7.0, f32::NAN, 0.002]];
        // 0.18 → 0.461356·255 = 117.6; 0.002 → 12.92·0.002·255 = 6.6.
        assert_eq!(img.to_srgb8(), vec![0, 118, 255, 255, 0, 7]);
    }
}
