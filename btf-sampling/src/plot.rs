//! A picture of a sample set as in the paper's figure 3b: the light directions and the
//! view directions on the parabolic disk (stereographic projection from −z: the normal at
//! the centre, the horizon on the unit circle), one panel each, marker area growing with
//! how many pairs use the direction.
//!
//! The library draws into an RGB buffer itself (filled discs with coverage-based edges);
//! encoding to PNG is the caller's business, so this crate needs no image library.

use std::collections::BTreeMap;

use btf_core::Direction;

use crate::SampleSetFile;

/// An RGB8 image, row-major, top row first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Figure {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width·height·3` bytes.
    pub rgb: Vec<u8>,
}

/// Marker colours: lights red (as the paper's figure), cameras blue.
pub const LIGHT_COLOUR: [u8; 3] = [214, 39, 40];
/// Camera marker colour.
pub const VIEW_COLOUR: [u8; 3] = [31, 119, 180];

impl Figure {
    fn new(width: usize, height: usize) -> Self {
        Figure { width, height, rgb: vec![255; width * height * 3] }
    }

    /// The colour at `(x, y)`.
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * self.width + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    fn blend(&mut self, x: i64, y: i64, colour: [u8; 3], alpha: f64) {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height || alpha <= 0.0 {
            return;
        }
        let i = 3 * (y as usize * self.width + x as usize);
        for (px, &c) in self.rgb[i..i + 3].iter_mut().zip(&colour) {
            let old = f64::from(*px);
            *px = (old + (f64::from(c) - old) * alpha.min(1.0)).round() as u8;
        }
    }

    /// A filled disc, edge anti-aliased by distance.
    fn disc(&mut self, cx: f64, cy: f64, r: f64, colour: [u8; 3]) {
        let (x0, x1) = ((cx - r - 1.0).floor() as i64, (cx + r + 1.0).ceil() as i64);
        let (y0, y1) = ((cy - r - 1.0).floor() as i64, (cy + r + 1.0).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let d = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
                self.blend(x, y, colour, r + 0.5 - d);
            }
        }
    }

    /// A circle outline of the given line width.
    fn ring(&mut self, cx: f64, cy: f64, r: f64, width: f64, colour: [u8; 3]) {
        let (x0, x1) =
            ((cx - r - width - 1.0).floor() as i64, (cx + r + width + 1.0).ceil() as i64);
        let (y0, y1) =
            ((cy - r - width - 1.0).floor() as i64, (cy + r + width + 1.0).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let d = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
                self.blend(x, y, colour, 0.5 * width + 0.5 - (d - r).abs());
            }
        }
    }
}

/// How often each direction (`[θ, φ]` in degrees, as in the file) is used.
fn use_counts(dirs: impl Iterator<Item = [f64; 2]>) -> Vec<([f64; 2], usize)> {
    let mut map: BTreeMap<(u64, u64), ([f64; 2], usize)> = BTreeMap::new();
    for d in dirs {
        map.entry((d[0].to_bits(), d[1].to_bits())).or_insert((d, 0)).1 += 1;
    }
    map.into_values().collect()
}

/// The disk centre and radius (pixels) of panel `i` in a figure of panels `size` wide.
pub fn panel_geometry(size: usize, i: usize) -> (f64, f64, f64) {
    let s = size as f64;
    (s * (i as f64 + 0.5), s * 0.5, s * 0.42)
}

/// Pixel position of a direction in panel `i`.
pub fn to_pixel(size: usize, i: usize, theta_phi_deg: [f64; 2]) -> (f64, f64) {
    let (cx, cy, r) = panel_geometry(size, i);
    let p = Direction::from_degrees(theta_phi_deg[0], theta_phi_deg[1]).to_parabolic();
    // x to the right, y up (image rows grow downwards).
    (cx + r * p[0], cy - r * p[1])
}

/// The two-panel picture (lights left, cameras right), each panel `size×size` pixels.
pub fn plot_sample_set(file: &SampleSetFile, size: usize) -> Figure {
    let size = size.max(64);
    let mut fig = Figure::new(2 * size, size);
    let grey = [120, 120, 120];
    let light_grey = [205, 205, 205];
    for panel in 0..2 {
        let (cx, cy, r) = panel_geometry(size, panel);
        // θ = 30° and 60° (parabolic radius tan(θ/2)), then the horizon.
        for theta in [30f64, 60.0] {
            fig.ring(cx, cy, r * (theta.to_radians() / 2.0).tan(), 1.0, light_grey);
        }
        fig.ring(cx, cy, r, 2.0, grey);
        // Crosshair through the centre (φ = 0° to the right, 90° up).
        for k in 0..(2.0 * r) as i64 {
            let off = k as f64 - r;
            fig.blend((cx + off) as i64, cy as i64, light_grey, 1.0);
            fig.blend(cx as i64, (cy + off) as i64, light_grey, 1.0);
        }
    }
    let panels = [
        (use_counts(file.directions.iter().map(|d| d.light)), LIGHT_COLOUR),
        (use_counts(file.directions.iter().map(|d| d.view)), VIEW_COLOUR),
    ];
    let r_max = size as f64 * 0.03;
    let r_min = size as f64 * 0.008;
    for (panel, (counts, colour)) in panels.iter().enumerate() {
        let most = counts.iter().map(|c| c.1).max().unwrap_or(1) as f64;
        for &(dir, count) in counts {
            let (x, y) = to_pixel(size, panel, dir);
            // Marker area proportional to the use count.
            let rad = r_min + (r_max - r_min) * (count as f64 / most).sqrt();
            fig.disc(x, y, rad, *colour);
        }
    }
    fig
}
