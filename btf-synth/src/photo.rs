//! The CC0 photographs (scikit-image sample data: `brick`, `grass`, `gravel`, 512×512
//! greyscale) embedded in the crate and turned into periodic tiles, so that some members of
//! the database have real-world spatial statistics.

use std::sync::OnceLock;

use crate::{Error, Result};

/// One of the embedded photographs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhotoName {
    /// A brick wall (mortar lines, slight perspective).
    Brick,
    /// Grass (thin blades).
    Grass,
    /// Crushed gravel.
    Gravel,
}

impl PhotoName {
    fn file(self) -> &'static str {
        match self {
            PhotoName::Brick => "brick.png",
            PhotoName::Grass => "grass.png",
            PhotoName::Gravel => "gravel.png",
        }
    }

    fn bytes(self) -> &'static [u8] {
        match self {
            PhotoName::Brick => include_bytes!("../assets/brick.png"),
            PhotoName::Grass => include_bytes!("../assets/grass.png"),
            PhotoName::Gravel => include_bytes!("../assets/gravel.png"),
        }
    }
}

/// A decoded greyscale photograph, values in `[0, 1]` as stored (display-encoded).
#[derive(Debug, Clone)]
pub struct Photo {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Row-major values.
    pub data: Vec<f32>,
}

fn decode(name: PhotoName) -> Result<Photo> {
    let img = image::load_from_memory_with_format(name.bytes(), image::ImageFormat::Png)
        .map_err(|e| Error::Photo { name: name.file(), what: e.to_string() })?
        .into_luma8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    Ok(Photo {
        width: w,
        height: h,
        data: img.into_raw().into_iter().map(|v| v as f32 / 255.0).collect(),
    })
}

/// The decoded photograph (decoded once per process).
pub fn photo(name: PhotoName) -> Result<&'static Photo> {
    static CACHE: [OnceLock<std::result::Result<Photo, String>>; 3] =
        [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    let slot = match name {
        PhotoName::Brick => &CACHE[0],
        PhotoName::Grass => &CACHE[1],
        PhotoName::Gravel => &CACHE[2],
    };
    slot.get_or_init(|| decode(name).map_err(|e| e.to_string()))
        .as_ref()
        .map_err(|what| Error::Photo { name: name.file(), what: what.clone() })
}

/// A `q × q` periodic tile cut from a photograph: the region starting at `(x0, y0)` plus an
/// overlap band, cross-faded so that the right edge continues into the left and the bottom
/// into the top. The blend is variance-preserving (`(w·a + (1−w)·b) / √(w² + (1−w)²)` about
/// the mean), so the band keeps the photo's contrast.
#[derive(Debug, Clone)]
pub struct PhotoTile {
    q: usize,
    data: Vec<f32>,
}

impl PhotoTile {
    /// Cuts the tile; `q + overlap` must fit the photograph from `(x0, y0)`.
    pub fn new(p: &Photo, x0: usize, y0: usize, q: usize, overlap: usize) -> Result<Self> {
        let span = q + overlap;
        if q == 0 || x0 + span > p.width || y0 + span > p.height {
            return Err(Error::invalid_parameter(
                "photograph",
                format!(
                    "photo tile of {q}+{overlap} pixels at ({x0}, {y0}) does not fit a {}×{} photo",
                    p.width, p.height
                ),
            ));
        }
        let mean = p.data.iter().sum::<f32>() / p.data.len() as f32;
        let get = |x: usize, y: usize| p.data[(y0 + y) * p.width + x0 + x];
        let blend = |a: f32, b: f32, w: f32| {
            let s = (w * w + (1.0 - w) * (1.0 - w)).sqrt();
            mean + (w * (a - mean) + (1.0 - w) * (b - mean)) / s
        };
        // Fade in x over rows 0..span.
        let mut tx = vec![0f32; q * span];
        for y in 0..span {
            for x in 0..q {
                tx[y * q + x] = if x < overlap {
                    let w = (x as f32 + 0.5) / overlap as f32;
                    blend(get(x, y), get(x + q, y), w)
                } else {
                    get(x, y)
                };
            }
        }
        let mut data = vec![0f32; q * q];
        for y in 0..q {
            for x in 0..q {
                data[y * q + x] = if y < overlap {
                    let w = (y as f32 + 0.5) / overlap as f32;
                    blend(tx[y * q + x], tx[(y + q) * q + x], w)
                } else {
                    tx[y * q + x]
                };
            }
        }
        Ok(PhotoTile { q, data })
    }

    /// Tile size in pixels.
    pub fn size(&self) -> usize {
        self.q
    }

    /// Bilinear, periodic sample at pixel coordinates.
    pub fn sample(&self, x: f32, y: f32) -> f32 {
        let q = self.q as i64;
        let (fx, fy) = (x.floor(), y.floor());
        let (tx, ty) = (x - fx, y - fy);
        let x0 = (fx as i64).rem_euclid(q) as usize;
        let y0 = (fy as i64).rem_euclid(q) as usize;
        let (x1, y1) = ((x0 + 1) % self.q, (y0 + 1) % self.q);
        let g = |x: usize, y: usize| self.data[y * self.q + x];
        let a = g(x0, y0) + (g(x1, y0) - g(x0, y0)) * tx;
        let b = g(x0, y1) + (g(x1, y1) - g(x0, y1)) * tx;
        a + (b - a) * ty
    }

    /// A box-blurred copy (radius `r` pixels, periodic), e.g. to turn brightness into a
    /// smooth height.
    pub fn blurred(&self, r: usize) -> PhotoTile {
        let q = self.q;
        let mut tmp = vec![0f32; q * q];
        let mut out = vec![0f32; q * q];
        let n = (2 * r + 1) as f32;
        for y in 0..q {
            for x in 0..q {
                tmp[y * q + x] = (0..=2 * r)
                    .map(|d| self.data[y * q + (x + q * (r + 1) + d - r) % q])
                    .sum::<f32>()
                    / n;
            }
        }
        for y in 0..q {
            for x in 0..q {
                out[y * q + x] =
                    (0..=2 * r).map(|d| tmp[((y + q * (r + 1) + d - r) % q) * q + x]).sum::<f32>()
                        / n;
            }
        }
        PhotoTile { q, data: out }
    }

    /// Percentile `p ∈ [0, 1]` of the values.
    pub fn percentile(&self, p: f32) -> f32 {
        let mut v = self.data.clone();
        v.sort_by(f32::total_cmp);
        v[((v.len() - 1) as f32 * p.clamp(0.0, 1.0)).round() as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn photos_decode_and_tiles_wrap() {
        for name in [PhotoName::Brick, PhotoName::Grass, PhotoName::Gravel] {
            let p = photo(name).unwrap();
            assert_eq!((p.width, p.height), (512, 512));
            let t = PhotoTile::new(p, 10, 20, 200, 40).unwrap();
            // Periodic: sampling one period apart gives the same value.
            for i in 0..20 {
                let (x, y) = (i as f32 * 9.3, i as f32 * 4.1);
                assert!((t.sample(x, y) - t.sample(x + 200.0, y - 200.0)).abs() < 1e-4);
            }
            // Seam continuity: across the wrap the step is no larger than typical steps.
            let seam: f32 = (0..200)
                .map(|y| (t.sample(0.0, y as f32) - t.sample(199.0, y as f32)).abs())
                .sum::<f32>()
                / 200.0;
            let inner: f32 = (0..200)
                .map(|y| (t.sample(100.0, y as f32) - t.sample(99.0, y as f32)).abs())
                .sum::<f32>()
                / 200.0;
            assert!(seam < 2.5 * inner + 0.02, "{name:?}: seam {seam} vs inner {inner}");
        }
        assert!(PhotoTile::new(photo(PhotoName::Brick).unwrap(), 400, 0, 100, 20).is_err());
    }
}
