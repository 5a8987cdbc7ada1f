//! Pictures: figure 3b (samplings on the parabolic disk), figure 4 (renderings of the
//! held-out material and its reconstructions, difference images with a colour bar), and
//! the error charts. Everything is drawn through plotters in the embedded font
//! ([`crate::plot`]); charts are written as SVG and PNG, raster figures as PNG.

use std::path::Path;

use btf_core::{Btf, Direction, Progress, Sampling};
use btf_render::{Camera, Light, Scene, Shape};
use image::{Rgb, RgbImage};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::Result;
use crate::plot::{
    Drawn, Figure, LegendEntry, PALETTE, blit, draw_colour_bar, draw_legend, enlarge, font, heat,
    log_ticks, nice_ticks, save_png, save_svg, save_svg_png, tick_label, zoom_for,
};

/// Marker colours of figure 3b: lights red, cameras blue (as in the paper).
const LIGHT_COLOUR: RGBColor = RGBColor(213, 94, 0);
const VIEW_COLOUR: RGBColor = RGBColor(0, 114, 178);

/// Figure 3b: a sample set's light directions (left) and camera directions (right) on the
/// parabolic disk (the normal at the centre, the horizon on the outer circle, thin circles
/// at θ = 30° and 60°, φ = 0° to the right and 90° up). A direction's marker area is
/// proportional to the number of pairs that use it (a legend gives the scale); the
/// sampling's unused directions are small grey dots. Written as SVG to `svg` and as PNG to
/// `png`, each where given.
///
/// `pairs` are `(light, view)` indices into `lights` and `views`. Returns the figure's
/// size in pixels (the PNG's).
///
/// # Errors
/// Drawing and writing errors; [`crate::Error::Parameter`] for an index out of range.
pub fn plot_samples(
    svg: Option<&Path>,
    png: Option<&Path>,
    title: &str,
    pairs: &[(usize, usize)],
    lights: &Sampling,
    views: &Sampling,
) -> Result<(u32, u32)> {
    let mut light_use = vec![0usize; lights.len()];
    let mut view_use = vec![0usize; views.len()];
    for &(l, v) in pairs {
        if l >= lights.len() || v >= views.len() {
            return Err(crate::Error::Parameter(format!(
                "pair ({l}, {v}) outside the {}×{} directions",
                lights.len(),
                views.len()
            )));
        }
        light_use[l] += 1;
        view_use[v] += 1;
    }
    let fig = SamplesFigure {
        title,
        panels: [
            Panel { name: "lights", colour: LIGHT_COLOUR, sampling: lights, uses: light_use },
            Panel { name: "cameras", colour: VIEW_COLOUR, sampling: views, uses: view_use },
        ],
        pairs: pairs.len(),
    };
    if let Some(svg) = svg {
        save_svg(&fig, svg)?;
    }
    if let Some(png) = png {
        save_png(&fig, png)?;
    }
    Ok(fig.size())
}

struct Panel<'a> {
    name: &'static str,
    colour: RGBColor,
    sampling: &'a Sampling,
    uses: Vec<usize>,
}

struct SamplesFigure<'a> {
    title: &'a str,
    panels: [Panel<'a>; 2],
    pairs: usize,
}

/// Largest marker radius (pixels) of figure 3b, for the most used direction.
const MAX_MARKER: f64 = 11.0;

impl SamplesFigure<'_> {
    fn max_use(&self) -> usize {
        self.panels.iter().flat_map(|p| p.uses.iter().copied()).max().unwrap_or(1).max(1)
    }

    /// Marker radius for `n` uses: area ∝ n, shared by both panels.
    fn radius(&self, n: usize) -> f64 {
        MAX_MARKER * (n as f64 / self.max_use() as f64).sqrt()
    }
}

impl Figure for SamplesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(self.title, font(24.0))?;
        let (disks, key) = root.split_vertically(root.dim_in_pixel().1 - 60);
        let halves = disks.split_evenly((1, 2));
        for (panel, area) in self.panels.iter().zip(&halves) {
            let used = panel.uses.iter().filter(|&&n| n > 0).count();
            let caption =
                format!("{} ({used} of {} directions used)", panel.name, panel.sampling.len());
            let mut chart = ChartBuilder::on(area)
                .caption(caption, font(18.0))
                .margin(12)
                .build_cartesian_2d(-1.2..1.2, -1.2..1.2)?;
            for (theta, colour) in [(30.0f64, 200u8), (60.0, 200), (90.0, 0)] {
                let r = (theta.to_radians() / 2.0).tan();
                let ring = (0..=180).map(|i| {
                    let a = i as f64 / 180.0 * std::f64::consts::TAU;
                    (r * a.cos(), r * a.sin())
                });
                chart.draw_series(LineSeries::new(ring, RGBColor(colour, colour, colour)))?;
                // Ring labels along the lower right diagonal, where no direction is drawn
                // over them in the common samplings' sparse outer rings.
                let a = -std::f64::consts::FRAC_PI_4;
                chart.draw_series(std::iter::once(Text::new(
                    format!("θ = {theta:.0}°"),
                    (r * a.cos() + 0.02, r * a.sin() - 0.02),
                    font(13.0).color(&RGBColor(90, 90, 90)),
                )))?;
            }
            chart.draw_series([
                Text::new("φ = 0°", (1.04, 0.03), font(13.0).color(&RGBColor(90, 90, 90))),
                Text::new("φ = 90°", (0.03, 1.16), font(13.0).color(&RGBColor(90, 90, 90))),
            ])?;
            let points: Vec<(f64, f64)> = panel
                .sampling
                .directions()
                .iter()
                .map(|d| {
                    let [u, v] = d.to_parabolic();
                    (u, v)
                })
                .collect();
            chart.draw_series(
                points.iter().map(|&p| Circle::new(p, 2, RGBColor(170, 170, 170).filled())),
            )?;
            chart.draw_series(points.iter().zip(&panel.uses).filter(|(_, n)| **n > 0).map(
                |(&p, &n)| Circle::new(p, self.radius(n).max(2.0), panel.colour.mix(0.8).filled()),
            ))?;
        }
        // The marker scale: the same area law as the disks, at a few round use counts.
        let max = self.max_use();
        let mut counts = vec![1, max];
        for t in nice_ticks(max as f64, 3) {
            let t = t as usize;
            if t > 1 && t < max {
                counts.push(t);
            }
        }
        counts.sort_unstable();
        counts.dedup();
        let mut x = 20;
        let y = 28;
        key.draw(&Text::new(
            format!("marker area ∝ pairs using the direction ({} pairs in all):", self.pairs),
            (x, y - 8),
            font(15.0),
        ))?;
        x += 470;
        for n in counts {
            let r = self.radius(n).max(2.0);
            key.draw(&Circle::new((x, y), r as i32, RGBColor(90, 90, 90).filled()))?;
            key.draw(&Text::new(format!("{n}"), (x + r as i32 + 4, y - 8), font(15.0)))?;
            x += 2 * r as i32 + 50;
        }
        key.draw(&Circle::new((x, y), 2, RGBColor(170, 170, 170).filled()))?;
        key.draw(&Text::new("unused", (x + 8, y - 8), font(15.0)))?;
        Ok(())
    }
}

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
fn rank(label: &str) -> usize {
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
        // One exposure for the whole row, from the truth: its 99th-percentile luminance → 0.85.
        let mut lum: Vec<f32> = truth_img
            .rgb
            .iter()
            .map(|[r, g, b]| 0.2126 * r + 0.7152 * g + 0.0722 * b)
            .filter(|v| *v > 0.0)
            .collect();
        lum.sort_by(f32::total_cmp);
        let gain = 0.85 / lum.get(lum.len() * 99 / 100).copied().unwrap_or(1.0).max(1e-6);
        let tone = |img: &btf_render::Image| {
            RgbImage::from_fn(img.width as u32, img.height as u32, |x, y| {
                Rgb(img.pixel(x as usize, y as usize).map(|v| btf_color::srgb8(v * gain)))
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

/// The texture of `btf` at one (light, view) pair, exposed so its 99th percentile is 0.85,
/// sRGB-encoded.
fn texture_image(btf: &Btf, light: usize, view: usize) -> RgbImage {
    let (w, h) = (btf.width(), btf.height());
    let mut values: Vec<f32> =
        (0..w * h).map(|i| btf.value(1, i % w, i / w, light, view)).filter(|v| *v > 0.0).collect();
    values.sort_by(f32::total_cmp);
    let gain = 0.85 / values.get(values.len() * 99 / 100).copied().unwrap_or(1.0).max(1e-6);
    RgbImage::from_fn(w as u32, h as u32, |x, y| {
        Rgb(std::array::from_fn(|c| {
            btf_color::srgb8(btf.value(c, x as usize, y as usize, light, view) * gain)
        }))
    })
}

/// The direction of a sampling closest to inclination `theta_deg` at azimuth 0.
fn nearest_index(sampling: &Sampling, theta_deg: f64) -> usize {
    sampling.nearest(&Direction::from_degrees(theta_deg, 0.0)).map_or(0, |(i, _)| i)
}

/// A grouped bar chart of errors (percent) per class: one group per class, one bar per
/// series, round ticks on the y axis, the legend beside the plot; SVG and PNG. `series`
/// are `(name, values per class)`; non-finite values are left out.
///
/// # Errors
/// Drawing and writing errors.
pub fn plot_errors(
    svg_path: &Path,
    png_path: &Path,
    title: &str,
    y_label: &str,
    classes: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<()> {
    save_svg_png(&BarChart { title, y_label, classes, series }, svg_path, png_path)
}

struct BarChart<'a> {
    title: &'a str,
    y_label: &'a str,
    classes: &'a [String],
    series: &'a [(String, Vec<f64>)],
}

/// Width of the legend column beside a chart.
const LEGEND_WIDTH: u32 = 200;

/// Fills `root` white, titles it, draws the legend of `names` (palette colours in order)
/// in a column on the right and returns the area left for the plot, so the legend never
/// covers data.
fn chart_area<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    names: &[&str],
) -> std::result::Result<DrawingArea<DB, Shift>, Box<dyn std::error::Error + Send + Sync>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled(title, font(22.0))?;
    let (w, _) = root.dim_in_pixel();
    let (plot, legend) = root.split_horizontally(w - LEGEND_WIDTH);
    let entries: Vec<LegendEntry<'_>> = names
        .iter()
        .enumerate()
        .map(|(s, name)| LegendEntry { colour: PALETTE[s % PALETTE.len()], name })
        .collect();
    draw_legend(&legend, None, &entries)?;
    Ok(plot)
}

impl Figure for BarChart<'_> {
    fn size(&self) -> (u32, u32) {
        ((120 + 100 * self.classes.len() as u32).max(600) + LEGEND_WIDTH, 520)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let names: Vec<&str> = self.series.iter().map(|(name, _)| name.as_str()).collect();
        let plot = chart_area(root, self.title, &names)?;
        let max = self
            .series
            .iter()
            .flat_map(|(_, v)| v.iter().copied())
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let ticks = nice_ticks(max, 6);
        let (top, step) = (*ticks.last().unwrap_or(&1.0), ticks.get(1).copied().unwrap_or(1.0));
        let n = self.classes.len().max(1);
        let mut chart = ChartBuilder::on(&plot)
            .margin(12)
            .x_label_area_size(56)
            .y_label_area_size(72)
            // Groups centred on the integers, so plotters' integer ticks name the classes.
            .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..top)?;
        let classes = self.classes;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n)
            .y_labels(ticks.len())
            .x_desc("class (held-out member 12)")
            .y_desc(self.y_label)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    classes.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&|v| tick_label(*v, step))
            .label_style(font(15.0))
            .axis_desc_style(font(17.0))
            .draw()?;
        let k = self.series.len().max(1) as f64;
        let bar = 0.8 / k;
        for (s, (_, values)) in self.series.iter().enumerate() {
            let colour = PALETTE[s % PALETTE.len()];
            chart.draw_series(values.iter().enumerate().filter(|(_, v)| v.is_finite()).map(
                |(c, &v)| {
                    let x0 = c as f64 - 0.4 + s as f64 * bar;
                    Rectangle::new([(x0, 0.0), (x0 + bar * 0.9, v)], colour.filled())
                },
            ))?;
        }
        Ok(())
    }
}

/// A line chart of `series` (`(name, points (x, y))`) with a logarithmic x axis (x > 0)
/// and a linear y axis from 0, both with round ticks and titled with their quantities and
/// units, the legend beside the plot; SVG and PNG. Used for the sweeps: reconstruction
/// error against the number of samples and the basis size.
///
/// # Errors
/// Drawing and writing errors.
pub fn plot_lines(
    svg_path: &Path,
    png_path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<()> {
    save_svg_png(&LineChart { title, x_label, y_label, series }, svg_path, png_path)
}

struct LineChart<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    series: &'a [(String, Vec<(f64, f64)>)],
}

fn finite_point(&(x, y): &(f64, f64)) -> bool {
    x > 0.0 && x.is_finite() && y.is_finite()
}

impl Figure for LineChart<'_> {
    fn size(&self) -> (u32, u32) {
        (900 + LEGEND_WIDTH, 520)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let names: Vec<&str> = self.series.iter().map(|(name, _)| name.as_str()).collect();
        let plot = chart_area(root, self.title, &names)?;
        let points =
            || self.series.iter().flat_map(|(_, p)| p.iter().copied()).filter(finite_point);
        let (lo, hi) =
            points().fold((f64::INFINITY, 0.0f64), |(lo, hi), (x, _)| (lo.min(x), hi.max(x)));
        let (lo, hi) = if lo.is_finite() && hi > lo { (lo / 1.2, hi * 1.2) } else { (1.0, 10.0) };
        let max = points().fold(0.0f64, |m, (_, y)| m.max(y));
        let ticks = nice_ticks(max, 6);
        let (top, step) = (*ticks.last().unwrap_or(&1.0), ticks.get(1).copied().unwrap_or(1.0));
        let mut chart = ChartBuilder::on(&plot)
            .margin(12)
            .x_label_area_size(56)
            .y_label_area_size(72)
            .build_cartesian_2d(
                (lo..hi).log_scale().with_key_points(log_ticks(lo, hi)),
                0.0..top,
            )?;
        chart
            .configure_mesh()
            .y_labels(ticks.len())
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .x_label_formatter(&|x| format!("{x}"))
            .y_label_formatter(&|v| tick_label(*v, step))
            .label_style(font(15.0))
            .axis_desc_style(font(17.0))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (s, (_, pts)) in self.series.iter().enumerate() {
            let colour = PALETTE[s % PALETTE.len()];
            let mut pts: Vec<(f64, f64)> = pts.iter().copied().filter(finite_point).collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart.draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))?;
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The trimmed contents of an SVG's `<text>` elements.
    fn svg_texts(path: &Path) -> Vec<String> {
        let svg = std::fs::read_to_string(path).unwrap();
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let body = &t[t.find('>')? + 1..t.find("</text>")?];
                Some(body.trim().to_string())
            })
            .collect()
    }

    #[test]
    fn charts_carry_unicode_labels_and_have_the_stated_size() {
        let dir = tempfile::tempdir().unwrap();
        let (svg, png) = (dir.path().join("bars.svg"), dir.path().join("bars.png"));
        let classes = vec!["gravel".to_string(), "cloth".to_string()];
        let series = vec![
            ("ABRDF θ-map".to_string(), vec![8.6, 34.3]),
            ("ABTF".to_string(), vec![f64::NAN, 12.0]),
        ];
        plot_errors(&svg, &png, "Error × 100 at θ = 45°", "log Y error (%)", &classes, &series)
            .unwrap();
        let texts = svg_texts(&svg);
        for label in ["Error × 100 at θ = 45°", "ABRDF θ-map", "log Y error (%)", "gravel", "cloth"]
        {
            assert!(texts.iter().any(|t| t == label), "{label} missing from the SVG: {texts:?}");
        }
        let ticks: Vec<&str> =
            texts.iter().map(String::as_str).filter(|t| t.parse::<f64>().is_ok()).collect();
        assert_eq!(ticks, ["0", "10", "20", "30", "40"], "round ticks up to the maximum 34.3");
        let img = image::open(&png).unwrap();
        assert_eq!(
            (img.width(), img.height()),
            BarChart { title: "", y_label: "", classes: &classes, series: &series }.size()
        );
        // Not blank: the bars' colours are drawn.
        let rgb = img.to_rgb8();
        let c = PALETTE[0];
        assert!(rgb.pixels().any(|p| p.0 == [c.0, c.1, c.2]));

        let (svg, png) = (dir.path().join("lines.svg"), dir.path().join("lines.png"));
        let series = vec![("φ sweep".to_string(), vec![(40.0, 30.0), (80.0, 20.0), (400.0, 9.0)])];
        plot_lines(&svg, &png, "Sweep", "pairs measured", "error (%)", &series).unwrap();
        let texts = svg_texts(&svg);
        for label in ["φ sweep", "pairs measured", "50", "100", "200", "30"] {
            assert!(texts.iter().any(|t| t == label), "{label} missing from the SVG: {texts:?}");
        }
        assert_eq!(image::image_dimensions(&png).unwrap(), (1100, 520));
    }

    #[test]
    fn sample_plot_labels_lights_cameras_and_the_marker_scale() {
        let dir = tempfile::tempdir().unwrap();
        let (svg, png) = (dir.path().join("s.svg"), dir.path().join("s.png"));
        let s = Sampling::regular_hemisphere(3, 8);
        let pairs = [(0, 0), (0, 1), (0, 2), (5, 2)];
        plot_samples(Some(&svg), Some(&png), "pmap on hemi3x8", &pairs, &s, &s).unwrap();
        let text = svg_texts(&svg).join("\n");
        for label in
            ["lights (2 of", "cameras (3 of", "θ = 30°", "φ = 90°", "marker area ∝", "4 pairs"]
        {
            assert!(text.contains(label), "{label} missing from the SVG: {text}");
        }
        assert_eq!(image::image_dimensions(&png).unwrap(), (1000, 600));
        assert!(plot_samples(Some(&svg), None, "", &[(99, 0)], &s, &s).is_err());
    }

    #[test]
    fn difference_images_are_enlarged_and_carry_a_colour_bar() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.png");
        let map = ndarray::Array2::from_shape_fn((12, 12), |(y, x)| (x + y) as f32 * 0.003);
        plot_difference(&path, &map, 0.05, "|Δ| at θ_l = 45°").unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        // 12 texels × 22 = 264 ≥ 256 pixels, plus the colour bar's column.
        assert!(img.width() >= 264 + 120 && img.height() >= 264);
        // The top of the bar's colours (viridis yellow) appears: the bar is drawn.
        let top = heat(1.0, 1.0);
        assert!(img.pixels().any(|p| p.0 == top));
    }

    #[test]
    fn figure4_order_is_the_papers() {
        let mut labels = ["abtf-pmap5", "abrdf-alg1", "abtf-alg1", "abrdf-pmap5"];
        labels.sort_by_key(|l| rank(l));
        assert_eq!(labels, ["abrdf-pmap5", "abrdf-alg1", "abtf-alg1", "abtf-pmap5"]);
        assert_eq!(caption("abrdf-alg1"), "ABRDF optimised");
        assert_eq!(caption("abtf-pmap5"), "ABTF pmap5");
    }
}
