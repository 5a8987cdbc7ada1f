//! Contact sheets: a BTF's texture at a grid of (light, view) pairs — the light going down
//! toward grazing along the columns, the view tilting along the rows — tone-mapped and
//! labelled in the embedded font, so that a person can see shadows lengthen and the
//! surface shift. The directions are btf-synth's ([`btf_synth::sheet`]).

use std::path::Path;

use btf_core::{Btf, Direction, Sampling};
use btf_synth::sheet::{SHEET_LIGHT_PHI, SHEET_LIGHT_THETAS, SHEET_VIEW_PHI, SHEET_VIEW_THETAS};
use image::{Rgb, RgbImage};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::{Drawn, Figure, blit, enlarge, font, save_png};
use crate::{Error, Result};

/// Writes the contact sheet of `btf` (three linear RGB channels) as PNG, titled `title`,
/// and returns its size in pixels. Each cell is the texture at the sampling's directions
/// nearest to the sheet's; its labels give the inclinations actually used. One exposure
/// for the whole sheet, over all its cells ([`btf_color::auto_exposure`], shown with
/// [`btf_color::display8`] as every picture is), so cells compare. Cells are enlarged by an
/// integer factor (nearest neighbour) to about 160 pixels.
///
/// # Errors
/// [`Error::InvalidParameter`] for a BTF that is not linear RGB; drawing and writing errors.
pub fn write_contact_sheet(path: &Path, btf: &Btf, title: &str) -> Result<(u32, u32)> {
    if btf.channel_count() != 3 || btf.is_model11() {
        return Err(Error::invalid_parameter(
            "contact sheet",
            format!(
                "a contact sheet needs linear RGB, this BTF has channels {:?}",
                btf.channel_names()
            ),
        ));
    }
    let nearest = |s: &Sampling, t: f64, p: f64| {
        s.nearest(&Direction::from_degrees(t, p)).map(|(i, _)| i).unwrap_or(0)
    };
    let lights: Vec<usize> =
        SHEET_LIGHT_THETAS.iter().map(|&t| nearest(btf.lights(), t, SHEET_LIGHT_PHI)).collect();
    let views: Vec<usize> =
        SHEET_VIEW_THETAS.iter().map(|&t| nearest(btf.views(), t, SHEET_VIEW_PHI)).collect();
    let (w, h) = (btf.width(), btf.height());
    let rgb = |t: usize, l: usize, v: usize| -> [f32; 3] {
        std::array::from_fn(|c| btf.value(c, t % w, t / w, l, v))
    };
    let exposure = btf_color::auto_exposure(
        lights
            .iter()
            .flat_map(|&l| views.iter().flat_map(move |&v| (0..w * h).map(move |t| rgb(t, l, v)))),
    );
    let zoom = (160 / w.max(h)).max(1) as u32;
    let cells = views
        .iter()
        .map(|&v| {
            lights
                .iter()
                .map(|&l| {
                    let img = RgbImage::from_fn(w as u32, h as u32, |x, y| {
                        let t = y as usize * w + x as usize;
                        Rgb(rgb(t, l, v).map(|c| btf_color::display8(c, exposure)))
                    });
                    enlarge(&img, zoom)
                })
                .collect()
        })
        .collect();
    let degrees = |s: &Sampling, i: usize| s.direction(i).degrees()[0];
    let sheet = Sheet {
        title,
        light_thetas: lights.iter().map(|&l| degrees(btf.lights(), l)).collect(),
        view_thetas: views.iter().map(|&v| degrees(btf.views(), v)).collect(),
        cells,
    };
    save_png(&sheet, path)?;
    Ok(sheet.size())
}

struct Sheet<'a> {
    title: &'a str,
    light_thetas: Vec<f64>,
    view_thetas: Vec<f64>,
    /// `cells[row][column]`, all of one size.
    cells: Vec<Vec<RgbImage>>,
}

const LEFT: u32 = 130;
const TOP: u32 = 76;
const GAP: u32 = 6;

impl Sheet<'_> {
    fn cell(&self) -> (u32, u32) {
        self.cells[0][0].dimensions()
    }
}

impl Figure for Sheet<'_> {
    fn size(&self) -> (u32, u32) {
        let (cw, ch) = self.cell();
        (
            LEFT + self.light_thetas.len() as u32 * (cw + GAP),
            TOP + self.view_thetas.len() as u32 * (ch + GAP),
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        root.fill(&RGBColor(24, 24, 24))?;
        let (cw, ch) = self.cell();
        let white = font(22.0).color(&RGBColor(235, 235, 235));
        root.draw(&Text::new(self.title.to_string(), (8, 8), white))?;
        let light = font(16.0).color(&RGBColor(255, 210, 120));
        let view = font(16.0).color(&RGBColor(140, 200, 255));
        for (col, t) in self.light_thetas.iter().enumerate() {
            let x = (LEFT + col as u32 * (cw + GAP)) as i32;
            root.draw(&Text::new(
                format!("light θ = {t:.0}°"),
                (x, TOP as i32 - 24),
                light.clone(),
            ))?;
        }
        for (row, t) in self.view_thetas.iter().enumerate() {
            let y = (TOP + row as u32 * (ch + GAP)) as i32;
            root.draw(&Text::new(
                format!("view θ = {t:.0}°"),
                (8, y + ch as i32 / 2 - 8),
                view.clone(),
            ))?;
            for (col, cell) in self.cells[row].iter().enumerate() {
                blit(root, ((LEFT + col as u32 * (cw + GAP)) as i32, y), cell)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use btf_core::Limits;

    #[test]
    fn a_sheet_has_one_cell_per_direction_pair() {
        let (lights, views) = btf_synth::sheet::sheet_samplings();
        let mut btf =
            Btf::zeros(8, 8, Btf::rgb_names(), lights, views, &Limits::default()).unwrap();
        // 0.2 everywhere but under the last (most grazing) light, 0.4: a fifth of the
        // sheet's pixels, so its 99th percentile is 0.4 and the exposure 2.5.
        let (n, nl) = (btf.pairs(), btf.lights().len());
        for (i, x) in btf.data_mut().iter_mut().enumerate() {
            *x = if (i % n) % nl == nl - 1 { 0.4 } else { 0.2 };
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.png");
        let (w, h) = write_contact_sheet(&path, &btf, "flat grey θ").unwrap();
        // 8 texels × 20 = 160 pixels a cell, 5 columns and 4 rows.
        assert_eq!((w, h), (LEFT + 5 * 166, TOP + 4 * 166));
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (w, h));
        // One exposure for every cell: 0.2 · 2.5 = 0.5 linear in the first column, 0.4 · 2.5
        // = 1 (white) in the last.
        let grey = btf_color::srgb8(0.5);
        assert_eq!(img.get_pixel(LEFT + 80, TOP + 80).0, [grey; 3]);
        assert_eq!(img.get_pixel(LEFT + 80, TOP + 3 * 166 + 80).0, [grey; 3]);
        assert_eq!(img.get_pixel(LEFT + 4 * 166 + 80, TOP + 3 * 166 + 80).0, [255; 3]);
    }
}
