//! Figure 4: the held-out material and its reconstructions rendered on a draped cloth,
//! their difference images with a colour bar, and the labelled composite of both.

use std::path::Path;

use btf_core::{Btf, Direction, Progress, Sampling};
use btf_render::{Camera, Light, Scene, Shape};
use image::{Rgb, RgbImage};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::Result;
use crate::plot::{Drawn, Figure, blit, draw_colour_bar, enlarge, font, heat, save_png, zoom_for};

/// The composite's column order (the paper's): truth, then these reconstructions.
pub const FIGURE4_ORDER: [&str; 4] = ["abrdf-pmap", "abrdf-alg1", "abtf-alg1", "abtf-pmap"];

/// The caption of a reconstruction label (`abrdf-pmap5` → `ABRDF pmap5`, `alg1` →
/// `optimised`).
pub(crate) fn caption(label: &str) -> String {
    let (model, strategy) = label.split_once('-').unwrap_or((label, ""));
    let strategy = if strategy == "alg1" { "optimised" } else { strategy };
    format!("{} {strategy}", model.to_ascii_uppercase())
}

/// Where `label` sits in [`FIGURE4_ORDER`] (pmapN matches `pmap`).
pub(super) fn rank(label: &str) -> usize {
    FIGURE4_ORDER
        .iter()
        .position(|o| label == *o || (label.starts_with(o) && o.ends_with("pmap")))
        .unwrap_or(FIGURE4_ORDER.len())
}

/// The paper's difference-image scale: |Δ| is shown up to 1/20 (its "20×" images).
pub const DIFFERENCE_SCALE: f32 = 20.0;

/// Figure 4 for one class, built one picture at a time so that no reconstruction has to
/// be kept for it: the held-out material and each reconstruction rendered on a draped
/// cloth under the same light (`<class>-<label>.png`), the absolute difference of one
/// texture (θ_l ≈ 45°, θ_v = 0) per reconstruction with a colour bar
/// (`<class>-<label>-diff20.png`, [`plot_difference`] up to 1/[`DIFFERENCE_SCALE`]), and,
/// from [`Figure4::finish`], a labelled composite (`<class>-figure4.png`): the renderings
/// in the order of [`FIGURE4_ORDER`] after the truth, with one exposure for all, and below
/// them the truth's texture and the difference images, enlarged, with one colour bar.
pub struct Figure4 {
    dir: std::path::PathBuf,
    class: String,
    scene: Scene,
    light: usize,
    view: usize,
    /// The truth's texture at (light, view), per channel, for the difference images.
    truth_texture: [ndarray::Array2<f32>; 3],
    truth: (btf_render::Image, RgbImage),
    /// `(rank, caption, rendering, |Δ| map)` per reconstruction.
    panels: Vec<(usize, String, btf_render::Image, ndarray::Array2<f32>)>,
}

/// Samples per pixel axis of figure 4's renderings (3×3 per pixel).
const FIGURE4_SAMPLES: usize = 3;

impl Figure4 {
    /// Renders the truth (linear RGB) and keeps what the difference images need.
    ///
    /// # Errors
    /// Rendering and writing errors.
    pub fn new(
        dir: &Path,
        class: &str,
        truth: &Btf,
        size: usize,
        progress: &dyn Progress,
    ) -> Result<Self> {
        let scene = Scene {
            // The draped cloth shows the material at many (light, view) pairs at once and,
            // unlike a sphere, does not pinch the texture at poles.
            shape: Shape::Cloth,
            camera: Camera { theta_deg: 40.0, ..Camera::default() },
            light: Light::Directional { theta_deg: 50.0, phi_deg: -30.0, irradiance: 1.0 },
            size: [size, size],
            tiling: 3.0,
            exposure: 1.0,
            samples: FIGURE4_SAMPLES,
        };
        let truth_img = btf_render::render(truth, &scene, progress)?;
        save_rendering(&dir.join(format!("{class}-truth.png")), &truth_img)?;
        let light = nearest_index(truth.lights(), 45.0);
        let view = nearest_index(truth.views(), 0.0);
        Ok(Figure4 {
            dir: dir.to_path_buf(),
            class: class.to_string(),
            scene,
            light,
            view,
            truth_texture: [0, 1, 2].map(|c| truth.texture(c, light, view)),
            truth: (truth_img, texture_image(truth, light, view)),
            panels: Vec::new(),
        })
    }

    /// Renders one reconstruction (linear RGB, labelled `abrdf-pmap5`, `abtf-alg1`, …) and
    /// writes its rendering and difference image.
    ///
    /// # Errors
    /// Rendering and writing errors.
    pub fn add(&mut self, label: &str, rec: &Btf, progress: &dyn Progress) -> Result<()> {
        let (dir, class) = (&self.dir, &self.class);
        let img = btf_render::render(rec, &self.scene, progress)?;
        save_rendering(&dir.join(format!("{class}-{label}.png")), &img)?;
        let (w, h) = (rec.width(), rec.height());
        let diff = ndarray::Array2::from_shape_fn((h, w), |(y, x)| {
            (0..3)
                .map(|c| {
                    (rec.value(c, x, y, self.light, self.view) - self.truth_texture[c][[y, x]])
                        .abs()
                })
                .sum::<f32>()
                / 3.0
        });
        let caption = caption(label);
        plot_difference(
            &dir.join(format!("{class}-{label}-diff20.png")),
            &diff,
            1.0 / DIFFERENCE_SCALE,
            &format!("{class}, {caption}: |Δ| at θ_l ≈ 45°, θ_v = 0°"),
        )?;
        self.panels.push((rank(label), caption, img, diff));
        Ok(())
    }

    /// Writes the composite `<class>-figure4.png`.
    ///
    /// # Errors
    /// Writing errors.
    pub fn finish(mut self) -> Result<()> {
        self.panels.sort_by_key(|p| p.0);
        let (truth_img, truth_texture) = self.truth;
        // One exposure for the whole row, the truth's (btf_color::auto_exposure).
        let exposure = btf_color::auto_exposure(truth_img.rgb.iter().copied());
        let tone = |img: &btf_render::Image| {
            RgbImage::from_fn(img.width as u32, img.height as u32, |x, y| {
                Rgb(img.pixel(x as usize, y as usize).map(|v| btf_color::display8(v, exposure)))
            })
        };
        let mut columns = vec![("truth".to_string(), tone(&truth_img), truth_texture)];
        for (_, caption, img, diff) in &self.panels {
            columns.push((caption.clone(), tone(img), heat_image(diff, 1.0 / DIFFERENCE_SCALE)));
        }
        let fig =
            Composite { title: format!("{}: truth and reconstructions", self.class), columns };
        save_png(&fig, &self.dir.join(format!("{}-figure4.png", self.class)))
    }
}

/// Writes a rendering as an 8-bit sRGB PNG.
fn save_rendering(path: &Path, img: &btf_render::Image) -> Result<()> {
    let (w, h) = (img.width as u32, img.height as u32);
    btf_io::write_png(path, w, h, btf_io::PngColor::Rgb, &img.to_srgb8())?;
    Ok(())
}

/// Figure 4's composite: per column a caption, a rendering, and below it the truth's
/// texture (first column) or the difference image; a colour bar on the right.
struct Composite {
    title: String,
    /// `(caption, rendering, lower image)`.
    columns: Vec<(String, RgbImage, RgbImage)>,
}

/// Side of figure 4's panels: renderings and textures are enlarged to at least this.
const PANEL: u32 = 256;

impl Composite {
    fn panel(&self) -> u32 {
        let (w, h) = self.columns[0].1.dimensions();
        w.max(h).max(PANEL)
    }
}

impl Figure for Composite {
    fn size(&self) -> (u32, u32) {
        let p = self.panel();
        (self.columns.len() as u32 * (p + 8) + 8 + 110, 2 * p + 3 * 30 + 50)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, font(22.0))?;
        let (w, _) = root.dim_in_pixel();
        let (grid, bar) = root.split_horizontally(w - 110);
        let p = self.panel() as i32;
        let fit = |img: &RgbImage| {
            let (w, h) = img.dimensions();
            let big = enlarge(img, zoom_for(w, h, PANEL));
            image::imageops::resize(&big, p as u32, p as u32, image::imageops::FilterType::Nearest)
        };
        for (i, (caption, render, lower)) in self.columns.iter().enumerate() {
            let x = 8 + i as i32 * (p + 8);
            grid.draw(&Text::new(caption.clone(), (x, 4), font(17.0)))?;
            blit(&grid, (x, 26), &fit(render))?;
            let lower_caption =
                if i == 0 { "texture θ_l ≈ 45°, θ_v = 0°" } else { "|Δ| of that texture" };
            grid.draw(&Text::new(lower_caption, (x, p + 34), font(15.0)))?;
            blit(&grid, (x, p + 56), &fit(lower))?;
        }
        let (_, bh) = bar.dim_in_pixel();
        let lower = bar.margin(p as u32 + 40, 0, 0, 0);
        let _ = bh;
        draw_colour_bar(&lower, 1.0 / DIFFERENCE_SCALE, "|Δ|, mean of R, G, B (linear)")
    }
}

/// A |Δ| map coloured by [`heat`] up to `max`.
fn heat_image(map: &ndarray::Array2<f32>, max: f32) -> RgbImage {
    let (h, w) = map.dim();
    RgbImage::from_fn(w as u32, h as u32, |x, y| Rgb(heat(map[[y as usize, x as usize]], max)))
}

/// A difference image with its colour bar as PNG: `map` (`|Δ|` per texel, row 0 on top)
/// coloured with viridis from 0 to `max` (larger values share the top colour), enlarged by
/// nearest-neighbour sampling to at least 256 pixels, titled `title`.
///
/// # Errors
/// Drawing and writing errors.
pub fn plot_difference(
    path: &Path,
    map: &ndarray::Array2<f32>,
    max: f32,
    title: &str,
) -> Result<()> {
    let img = heat_image(map, max);
    let (w, h) = img.dimensions();
    let fig = DifferenceFigure { title, image: enlarge(&img, zoom_for(w, h, PANEL)), max };
    save_png(&fig, path)
}

struct DifferenceFigure<'a> {
    title: &'a str,
    image: RgbImage,
    max: f32,
}

impl Figure for DifferenceFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let (w, h) = self.image.dimensions();
        ((w + 150).max(520), h + 70)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(self.title, font(16.0))?;
        let (w, h) = self.image.dimensions();
        blit(&root, (12, 20), &self.image)?;
        let bar = root.margin(4, 0, w + 24, 0);
        let (bw, _) = bar.dim_in_pixel();
        let bar = bar.margin(0, 0, 0, bw.saturating_sub(120));
        let bar = bar.shrink((0, 0), (120, h + 40));
        draw_colour_bar(&bar, self.max, "|Δ|, mean of R, G, B")
    }
}

/// The texture of `btf` at one (light, view) pair at its own default exposure
/// ([`btf_color::auto_exposure`]).
fn texture_image(btf: &Btf, light: usize, view: usize) -> RgbImage {
    let (w, h) = (btf.width(), btf.height());
    let rgb = |x: usize, y: usize| -> [f32; 3] {
        std::array::from_fn(|c| btf.value(c, x, y, light, view))
    };
    let exposure = btf_color::auto_exposure((0..w * h).map(|i| rgb(i % w, i / w)));
    RgbImage::from_fn(w as u32, h as u32, |x, y| {
        Rgb(rgb(x as usize, y as usize).map(|v| btf_color::display8(v, exposure)))
    })
}

/// The direction of a sampling closest to inclination `theta_deg` at azimuth 0.
fn nearest_index(sampling: &Sampling, theta_deg: f64) -> usize {
    sampling.nearest(&Direction::from_degrees(theta_deg, 0.0)).map_or(0, |(i, _)| i)
}
