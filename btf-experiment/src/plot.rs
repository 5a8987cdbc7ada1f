//! Drawing through plotters with one embedded font: the shared pieces of every figure
//! (font, palette, round ticks, legends beside the plot, raster panels, colour bars, and
//! writing SVG and PNG).
//!
//! The font is DejaVu Sans, embedded with `include_bytes!` and registered with plotters'
//! `ab_glyph` text renderer once per process, so PNGs look the same on every machine and
//! every label may hold θ, φ, °, × and |Δ|. SVGs name the same family and carry their
//! labels as text; PNG text is laid out by `png_text`.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

use crate::{Error, Result};

pub(crate) use crate::font::font;

/// Series colours: the Okabe–Ito palette (distinguishable with the common colour-vision
/// deficiencies), then a grey.
pub(crate) const PALETTE: [RGBColor; 9] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
    RGBColor(128, 128, 128),
];

/// What drawing returns; plotters' errors are kept as text in [`Error::Figure`].
pub(crate) type Drawn = std::result::Result<(), Box<dyn std::error::Error + Send + Sync>>;

/// A figure that can be drawn on any plotters backend.
pub(crate) trait Figure {
    /// Width and height in pixels (SVG user units).
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static;
}

fn figure_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Figure { path: path.display().to_string(), what: e.to_string() }
}

/// Draws `fig` once as SVG text and once as an RGB PNG, both written atomically.
pub(crate) fn save_svg_png(fig: &impl Figure, svg: &Path, png: &Path) -> Result<()> {
    save_svg(fig, svg)?;
    save_png(fig, png)
}

/// Draws `fig` as SVG (text kept as text), written atomically.
pub(crate) fn save_svg(fig: &impl Figure, svg: &Path) -> Result<()> {
    let (w, h) = fig.size();
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
        fig.draw(&root).map_err(|e| figure_error(svg, e))?;
        root.present().map_err(|e| figure_error(svg, e))?;
    }
    btf_core::write_atomic(svg, text.as_bytes())?;
    Ok(())
}

/// Draws `fig` as an RGB PNG, written atomically.
pub(crate) fn save_png(fig: &impl Figure, png: &Path) -> Result<()> {
    let pixels = draw_rgb(fig).map_err(|e| figure_error(png, e))?;
    let (w, h) = fig.size();
    btf_io::write_png(png, w, h, btf_io::PngColor::Rgb, &pixels)?;
    Ok(())
}

/// Draws `fig` into an RGB buffer (row-major, row 0 on top).
pub(crate) fn draw_rgb(
    fig: &impl Figure,
) -> std::result::Result<Vec<u8>, Box<dyn std::error::Error + Send + Sync>> {
    let (w, h) = fig.size();
    let mut pixels = vec![255u8; w as usize * h as usize * 3];
    {
        let root = crate::png_text::PngBackend(BitMapBackend::with_buffer(&mut pixels, (w, h)))
            .into_drawing_area();
        fig.draw(&root)?;
        root.present()?;
    }
    Ok(pixels)
}

/// Round tick values for an axis from 0 to at least `max`: steps of 1, 2 or 5 × 10ⁿ,
/// chosen so that there are at most `target` intervals; the last tick is the axis end
/// (≥ `max`). A non-positive or non-finite `max` gives `[0, 1]`. The charts end their
/// linear axes at the last tick and ask plotters for as many labels as there are ticks;
/// plotters' own 1-2-5 search then lands on exactly these values.
pub fn nice_ticks(max: f64, target: usize) -> Vec<f64> {
    if !(max.is_finite() && max > 0.0) {
        return vec![0.0, 1.0];
    }
    let step = nice_step(max / target.max(1) as f64);
    let n = (max / step - 1e-9).ceil().max(1.0) as usize;
    (0..=n).map(|i| round_to_step(i as f64 * step, step)).collect()
}

/// The smallest of 1, 2, 5 × 10ⁿ that is at least `raw` (> 0).
fn nice_step(raw: f64) -> f64 {
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&s| s >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// `v` rounded to the decimals of `step`, so that 3 × 0.1 prints as 0.3.
fn round_to_step(v: f64, step: f64) -> f64 {
    let d = decimals(step) as i32;
    let f = 10f64.powi(d);
    (v * f).round() / f
}

/// Decimals needed to print multiples of `step` exactly (0 for steps ≥ 1).
fn decimals(step: f64) -> usize {
    if step >= 1.0 { 0 } else { (-step.log10().floor()) as usize }
}

/// A tick label: the value with as many decimals as the tick step needs.
pub fn tick_label(v: f64, step: f64) -> String {
    format!("{v:.*}", decimals(step))
}

/// Round ticks of a logarithmic axis over `[lo, hi]` (both > 0): 1, 2 and 5 × 10ⁿ, or
/// only the powers of ten when the range spans more than two decades, or every 1…9 × 10ⁿ
/// when the range is too narrow for two of those.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi >= lo && hi.is_finite()) {
        return vec![];
    }
    let mantissas: &[f64] = if hi / lo > 100.0 { &[1.0] } else { &[1.0, 2.0, 5.0] };
    let ticks = log_ticks_with(lo, hi, mantissas);
    if ticks.len() >= 2 {
        return ticks;
    }
    log_ticks_with(lo, hi, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
}

/// The ticks `m × 10ⁿ` in `[lo, hi]` for the given mantissas.
fn log_ticks_with(lo: f64, hi: f64, mantissas: &[f64]) -> Vec<f64> {
    let mut ticks = Vec::new();
    let mut p = 10f64.powf(lo.log10().floor());
    while p <= hi {
        for &m in mantissas {
            let t = m * p;
            if t >= lo * (1.0 - 1e-12) && t <= hi * (1.0 + 1e-12) {
                ticks.push(t);
            }
        }
        p *= 10.0;
    }
    ticks
}

/// One legend entry: a colour and its name, drawn as a filled square or a marker.
pub(crate) struct LegendEntry<'a> {
    pub colour: RGBColor,
    pub name: &'a str,
}

/// Draws a legend as a column of entries at the top left of `area`, its own region beside
/// the plot, so it can never cover data.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    heading: Option<&str>,
    entries: &[LegendEntry<'_>],
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let (x, mut y) = (8, 40);
    if let Some(h) = heading {
        area.draw(&Text::new(h.to_string(), (x, y), font(16.0)))?;
        y += 26;
    }
    for e in entries {
        area.draw(&Rectangle::new([(x, y + 2), (x + 16, y + 18)], e.colour.filled()))?;
        area.draw(&Text::new(e.name.to_string(), (x + 24, y + 1), font(16.0)))?;
        y += 26;
    }
    Ok(())
}

/// An RGB raster (row-major, row 0 on top) enlarged by an integer factor with
/// nearest-neighbour sampling, so that each data pixel stays a visible square.
pub(crate) fn enlarge(rgb: &image::RgbImage, zoom: u32) -> image::RgbImage {
    let zoom = zoom.max(1);
    image::imageops::resize(
        rgb,
        rgb.width() * zoom,
        rgb.height() * zoom,
        image::imageops::FilterType::Nearest,
    )
}

/// The smallest integer zoom that brings the longer side of `w×h` to at least `min`.
pub(crate) fn zoom_for(w: u32, h: u32, min: u32) -> u32 {
    min.div_ceil(w.max(h).max(1)).max(1)
}

/// Blits an RGB raster at `(x, y)` of `area` (bitmap backends; an SVG backend without
/// bitmap support reports an error).
pub(crate) fn blit<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    img: &image::RgbImage,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let element = BitMapElement::with_owned_buffer((x, y), img.dimensions(), img.as_raw().clone())
        .ok_or("raster buffer smaller than its size")?;
    area.draw(&element)?;
    Ok(())
}

/// The colour map of difference images: viridis (perceptually uniform, dark = small).
pub(crate) fn heat(value: f32, max: f32) -> [u8; 3] {
    let t = if max > 0.0 && value.is_finite() { (value / max).clamp(0.0, 1.0) } else { 0.0 };
    let c = ViridisRGB.get_color(t);
    [c.0, c.1, c.2]
}

/// A vertical colour bar for [`heat`] in `area` (its full height minus margins), from 0 to
/// `max` with round ticks, titled `label`; values at and above `max` share the top colour.
pub(crate) fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    max: f32,
    label: &str,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let max = f64::from(max.max(f32::MIN_POSITIVE));
    let ticks = nice_ticks(max, 5);
    let ticks: Vec<f64> = ticks.into_iter().filter(|&t| t <= max * (1.0 + 1e-9)).collect();
    let step = ticks.get(1).copied().unwrap_or(max);
    let mut chart = ChartBuilder::on(area)
        .margin_top(16)
        .margin_bottom(16)
        .margin_right(8)
        // Room on the left for the bar's rotated title.
        .margin_left(24)
        .y_label_area_size(0)
        .right_y_label_area_size(58)
        .build_cartesian_2d(0.0..1.0, 0.0..max)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(ticks.len())
        .y_label_formatter(&|v| tick_label(*v, step))
        .label_style(font(14.0))
        // Tick marks, and the labels their length twice away from the bar.
        .set_tick_mark_size(LabelAreaPosition::Right, 4)
        .draw()?;
    let n = 128;
    chart.draw_series((0..n).map(|i| {
        let (a, b) = (max * i as f64 / n as f64, max * (i + 1) as f64 / n as f64);
        let [r, g, bl] = heat(((a + b) / 2.0) as f32, max as f32);
        Rectangle::new([(0.0, a), (1.0, b)], RGBColor(r, g, bl).filled())
    }))?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(0.0, 0.0), (1.0, max)],
        BLACK.stroke_width(1),
    )))?;
    let (_, h) = area.dim_in_pixel();
    // The bar's title runs up its left side.
    let style = font(14.0).transform(FontTransform::Rotate270);
    area.draw(&Text::new(label.to_string(), (2, h as i32 - 16), style))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_maximum() {
        // The maxima behind the old max/4 ticks (8.6, 17.1, 25.7 for 34.3).
        assert_eq!(nice_ticks(34.3, 5), vec![0.0, 10.0, 20.0, 30.0, 40.0]);
        assert_eq!(nice_ticks(34.3, 8), vec![0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0]);
        assert_eq!(nice_ticks(0.047, 5), vec![0.0, 0.01, 0.02, 0.03, 0.04, 0.05]);
        assert_eq!(nice_ticks(0.3, 3), vec![0.0, 0.1, 0.2, 0.3]);
        assert_eq!(nice_ticks(7.0, 4), vec![0.0, 2.0, 4.0, 6.0, 8.0]);
        assert_eq!(nice_ticks(f64::NAN, 4), vec![0.0, 1.0]);
        for max in [0.013, 0.9, 1.0, 3.7, 12.5, 99.0, 101.0, 4567.0] {
            let t = nice_ticks(max, 5);
            let step = t[1];
            let mantissa = step / 10f64.powf(step.log10().floor());
            assert!([1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-9), "{max}: {t:?}");
            assert!(*t.last().unwrap() >= max && t.len() <= 6, "{max}: {t:?}");
        }
        assert_eq!(tick_label(0.30000000000000004, 0.1), "0.3");
        assert_eq!(tick_label(20.0, 10.0), "20");
    }

    #[test]
    fn log_ticks_are_one_two_five_or_decades() {
        assert_eq!(log_ticks(30.0, 700.0), vec![50.0, 100.0, 200.0, 500.0]);
        assert_eq!(log_ticks(3.0, 5000.0), vec![10.0, 100.0, 1000.0]);
        assert!(log_ticks(0.0, 10.0).is_empty());
        // Too narrow for two of 1, 2, 5: every integer mantissa.
        assert_eq!(log_ticks(22.0, 85.0), vec![30.0, 40.0, 50.0, 60.0, 70.0, 80.0]);
    }

    #[test]
    fn enlarging_keeps_pixels_square() {
        let img = image::RgbImage::from_fn(3, 2, |x, y| image::Rgb([x as u8, y as u8, 7]));
        let big = enlarge(&img, zoom_for(3, 2, 256));
        assert_eq!(big.dimensions(), (3 * 86, 2 * 86));
        assert_eq!(big.get_pixel(85, 85).0, [0, 0, 7]);
        assert_eq!(big.get_pixel(86, 86).0, [1, 1, 7]);
        assert_eq!(big.get_pixel(3 * 86 - 1, 0).0, [2, 0, 7]);
    }
}
