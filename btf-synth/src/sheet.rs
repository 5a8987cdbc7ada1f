//! Contact sheets: a BTF's texture at a grid of (light, view) pairs — the light going down
//! toward grazing along the columns, the view tilting along the rows — tone-mapped and
//! labelled, so that a person can see shadows lengthen and the surface shift.

use btf_core::{Btf, Direction, Sampling};
use image::{Rgb, RgbImage};

use crate::{Error, Result};

/// Light inclinations of the sheet's columns (degrees), at azimuth [`SHEET_LIGHT_PHI`].
pub const SHEET_LIGHT_THETAS: [f64; 5] = [0.0, 30.0, 45.0, 60.0, 75.0];
/// View inclinations of the sheet's rows (degrees), at azimuth [`SHEET_VIEW_PHI`].
pub const SHEET_VIEW_THETAS: [f64; 4] = [0.0, 30.0, 60.0, 75.0];
/// Light azimuth (degrees): light from the +x side (the right of the image).
pub const SHEET_LIGHT_PHI: f64 = 0.0;
/// View azimuth (degrees): the camera tilts toward +y (down the image), across the light's
/// plane of incidence, so that shadows (along x) and parallax (along y) are easy to tell
/// apart and only the top-left cell sits at the mirror direction of the light.
pub const SHEET_VIEW_PHI: f64 = 90.0;

/// Exactly the light and view directions a sheet shows, for rendering only those.
pub fn sheet_samplings() -> (Sampling, Sampling) {
    let l =
        SHEET_LIGHT_THETAS.iter().map(|&t| Direction::from_degrees(t, SHEET_LIGHT_PHI)).collect();
    let v = SHEET_VIEW_THETAS.iter().map(|&t| Direction::from_degrees(t, SHEET_VIEW_PHI)).collect();
    (Sampling::new("sheet-lights", l), Sampling::new("sheet-views", v))
}

/// Renders the contact sheet of `btf` (three linear RGB channels) with a title line.
/// Each cell is the texture at the sampling's directions nearest to the sheet's; its label
/// gives the inclinations actually used. Tone mapping: one exposure for the whole sheet,
/// Reinhard `L/(1+L)` of `L = k·v` then sRGB, with `k` putting the log-average over all
/// cells at 0.3 but at most 6.
pub fn contact_sheet(btf: &Btf, title: &str) -> Result<RgbImage> {
    if btf.channel_count() != 3 || btf.is_model11() {
        return Err(Error::Spec(format!(
            "a contact sheet needs linear RGB, this BTF has channels {:?}",
            btf.channel_names()
        )));
    }
    let (w, h) = (btf.width(), btf.height());
    let zoom = (160 / w.max(h)).max(1);
    let (cw, ch) = (w * zoom, h * zoom);
    let nearest = |s: &Sampling, t: f64, p: f64| {
        s.nearest(&Direction::from_degrees(t, p)).map(|(i, _)| i).unwrap_or(0)
    };
    let lights: Vec<usize> =
        SHEET_LIGHT_THETAS.iter().map(|&t| nearest(btf.lights(), t, SHEET_LIGHT_PHI)).collect();
    let views: Vec<usize> =
        SHEET_VIEW_THETAS.iter().map(|&t| nearest(btf.views(), t, SHEET_VIEW_PHI)).collect();
    // Exposure from the log-average over all cells.
    let mut log_sum = 0f64;
    let mut count = 0usize;
    for &l in &lights {
        for &v in &views {
            for t in 0..w * h {
                let (x, y) = (t % w, t / w);
                let lum = (0..3).map(|c| btf.value(c, x, y, l, v)).sum::<f32>() / 3.0;
                log_sum += (lum.max(0.0) as f64 + 1e-4).ln();
                count += 1;
            }
        }
    }
    let key = (log_sum / count as f64).exp() as f32;
    // Capped, so that dark materials stay dark instead of being brightened to mid-grey.
    let k = (0.3 / key.max(1e-6)).min(6.0);
    let (scale, gap, left, top) = (2usize, 6usize, 104usize, 40usize);
    let width = left + lights.len() * (cw + gap);
    let height = top + 20 + views.len() * (ch + gap);
    let mut img = RgbImage::from_pixel(width as u32, height as u32, Rgb([24, 24, 24]));
    draw_text(&mut img, 6, 6, scale, &title.to_ascii_uppercase(), [235, 235, 235]);
    for (col, &l) in lights.iter().enumerate() {
        let th = btf.lights().direction(l).degrees()[0];
        draw_text(
            &mut img,
            left + col * (cw + gap),
            top,
            scale,
            &format!("LIGHT {:.0}", th),
            [255, 210, 120],
        );
    }
    for (row, &v) in views.iter().enumerate() {
        let y0 = top + 20 + row * (ch + gap);
        let th = btf.views().direction(v).degrees()[0];
        draw_text(&mut img, 6, y0 + ch / 2 - 7, scale, &format!("VIEW {:.0}", th), [140, 200, 255]);
        for (col, &l) in lights.iter().enumerate() {
            let x0 = left + col * (cw + gap);
            for y in 0..h {
                for x in 0..w {
                    let px: [u8; 3] = std::array::from_fn(|c| {
                        let v = k * btf.value(c, x, y, l, v).max(0.0);
                        encode(v / (1.0 + v))
                    });
                    for dy in 0..zoom {
                        for dx in 0..zoom {
                            img.put_pixel(
                                (x0 + x * zoom + dx) as u32,
                                (y0 + y * zoom + dy) as u32,
                                Rgb(px),
                            );
                        }
                    }
                }
            }
        }
    }
    Ok(img)
}

fn encode(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let s = if v <= 0.003_130_8 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

/// 5×7 glyphs, one row per string, `#` set.
fn glyph(c: char) -> [&'static str; 7] {
    match c {
        '0' => [" ### ", "#   #", "#  ##", "# # #", "##  #", "#   #", " ### "],
        '1' => ["  #  ", " ##  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### "],
        '2' => [" ### ", "#   #", "    #", "   # ", "  #  ", " #   ", "#####"],
        '3' => ["#####", "   # ", "  #  ", "   # ", "    #", "#   #", " ### "],
        '4' => ["   # ", "  ## ", " # # ", "#  # ", "#####", "   # ", "   # "],
        '5' => ["#####", "#    ", "#### ", "    #", "    #", "#   #", " ### "],
        '6' => ["  ## ", " #   ", "#    ", "#### ", "#   #", "#   #", " ### "],
        '7' => ["#####", "    #", "   # ", "  #  ", " #   ", " #   ", " #   "],
        '8' => [" ### ", "#   #", "#   #", " ### ", "#   #", "#   #", " ### "],
        '9' => [" ### ", "#   #", "#   #", " ####", "    #", "   # ", " ##  "],
        'A' => [" ### ", "#   #", "#   #", "#####", "#   #", "#   #", "#   #"],
        'B' => ["#### ", "#   #", "#   #", "#### ", "#   #", "#   #", "#### "],
        'C' => [" ### ", "#   #", "#    ", "#    ", "#    ", "#   #", " ### "],
        'D' => ["#### ", "#   #", "#   #", "#   #", "#   #", "#   #", "#### "],
        'E' => ["#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#####"],
        'F' => ["#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#    "],
        'G' => [" ### ", "#   #", "#    ", "# ###", "#   #", "#   #", " ####"],
        'H' => ["#   #", "#   #", "#   #", "#####", "#   #", "#   #", "#   #"],
        'I' => [" ### ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### "],
        'J' => ["  ###", "   # ", "   # ", "   # ", "   # ", "#  # ", " ##  "],
        'K' => ["#   #", "#  # ", "# #  ", "##   ", "# #  ", "#  # ", "#   #"],
        'L' => ["#    ", "#    ", "#    ", "#    ", "#    ", "#    ", "#####"],
        'M' => ["#   #", "## ##", "# # #", "# # #", "#   #", "#   #", "#   #"],
        'N' => ["#   #", "#   #", "##  #", "# # #", "#  ##", "#   #", "#   #"],
        'O' => [" ### ", "#   #", "#   #", "#   #", "#   #", "#   #", " ### "],
        'P' => ["#### ", "#   #", "#   #", "#### ", "#    ", "#    ", "#    "],
        'Q' => [" ### ", "#   #", "#   #", "#   #", "# # #", "#  # ", " ## #"],
        'R' => ["#### ", "#   #", "#   #", "#### ", "# #  ", "#  # ", "#   #"],
        'S' => [" ####", "#    ", "#    ", " ### ", "    #", "    #", "#### "],
        'T' => ["#####", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  "],
        'U' => ["#   #", "#   #", "#   #", "#   #", "#   #", "#   #", " ### "],
        'V' => ["#   #", "#   #", "#   #", "#   #", "#   #", " # # ", "  #  "],
        'W' => ["#   #", "#   #", "#   #", "# # #", "# # #", "# # #", " # # "],
        'X' => ["#   #", "#   #", " # # ", "  #  ", " # # ", "#   #", "#   #"],
        'Y' => ["#   #", "#   #", " # # ", "  #  ", "  #  ", "  #  ", "  #  "],
        'Z' => ["#####", "    #", "   # ", "  #  ", " #   ", "#    ", "#####"],
        '-' => ["     ", "     ", "     ", "#####", "     ", "     ", "     "],
        '.' => ["     ", "     ", "     ", "     ", "     ", " ##  ", " ##  "],
        ',' => ["     ", "     ", "     ", "     ", " ##  ", "  #  ", " #   "],
        ':' => ["     ", " ##  ", " ##  ", "     ", " ##  ", " ##  ", "     "],
        '=' => ["     ", "     ", "#####", "     ", "#####", "     ", "     "],
        '/' => ["    #", "    #", "   # ", "  #  ", " #   ", "#    ", "#    "],
        '(' => ["   # ", "  #  ", " #   ", " #   ", " #   ", "  #  ", "   # "],
        ')' => [" #   ", "  #  ", "   # ", "   # ", "   # ", "  #  ", " #   "],
        '_' => ["     ", "     ", "     ", "     ", "     ", "     ", "#####"],
        '%' => ["##   ", "##  #", "   # ", "  #  ", " #   ", "#  ##", "   ##"],
        '+' => ["     ", "  #  ", "  #  ", "#####", "  #  ", "  #  ", "     "],
        _ => ["     "; 7],
    }
}

/// Draws `s` (upper-case letters, digits and a little punctuation of a built-in 5×7 font)
/// with its top-left corner at `(x, y)`, each font pixel `scale × scale`.
pub fn draw_text(img: &mut RgbImage, x: usize, y: usize, scale: usize, s: &str, colour: [u8; 3]) {
    for (k, c) in s.chars().enumerate() {
        let g = glyph(c);
        for (row, bits) in g.iter().enumerate() {
            for (col, b) in bits.bytes().enumerate() {
                if b != b'#' {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let (px, py) = (x + (k * 6 + col) * scale + dx, y + row * scale + dy);
                        if px < img.width() as usize && py < img.height() as usize {
                            img.put_pixel(px as u32, py as u32, Rgb(colour));
                        }
                    }
                }
            }
        }
    }
}
