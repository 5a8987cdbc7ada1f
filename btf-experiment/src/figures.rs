//! Pictures: figure 3b (samplings on the parabolic disk), figure 4 (renderings of the
//! held-out material and its reconstructions, 20× difference images) and error plots.
//! Drawn with the `image` crate (PNG) and as plain SVG text, so no font or plotting
//! backend is needed.

use std::fmt::Write as _;
use std::path::Path;

use btf_core::{Btf, Progress, Sampling};
use btf_render::{Camera, Light, Scene, Shape};
use btf_sampling::SampleSet;
use image::{Rgb, RgbImage};

use crate::{Error, Result};

fn save_png(path: &Path, img: &RgbImage) -> Result<()> {
    btf_recon::write_png(path, img)?;
    Ok(())
}

fn disc(img: &mut RgbImage, cx: f64, cy: f64, r: f64, colour: [u8; 3]) {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let r2 = r * r;
    for y in (cy - r).floor() as i64..=(cy + r).ceil() as i64 {
        for x in (cx - r).floor() as i64..=(cx + r).ceil() as i64 {
            let (dx, dy) = (x as f64 - cx, y as f64 - cy);
            if x >= 0 && y >= 0 && x < w && y < h && dx * dx + dy * dy <= r2 {
                img.put_pixel(x as u32, y as u32, Rgb(colour));
            }
        }
    }
}

fn circle(img: &mut RgbImage, cx: f64, cy: f64, r: f64, colour: [u8; 3]) {
    let steps = (r * 8.0) as usize;
    for i in 0..steps {
        let a = i as f64 / steps as f64 * std::f64::consts::TAU;
        let (x, y) = (cx + r * a.cos(), cy + r * a.sin());
        if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, Rgb(colour));
        }
    }
}

/// Figure 3b: the light (left) and view (right) directions of `set` on the parabolic
/// disk, marker area proportional to how often each direction is used; the sampling's
/// other directions as grey dots. PNG.
pub fn plot_samples(
    path: &Path,
    set: &SampleSet,
    lights: &Sampling,
    views: &Sampling,
) -> Result<()> {
    let r = 150.0;
    let (w, h) = (2 * 340, 340);
    let mut img = RgbImage::from_pixel(w, h, Rgb([255, 255, 255]));
    let mut light_use = vec![0usize; lights.len()];
    let mut view_use = vec![0usize; views.len()];
    for &(l, v) in &set.pairs {
        light_use[l] += 1;
        view_use[v] += 1;
    }
    for (panel, (sampling, uses, colour)) in
        [(lights, &light_use, [200u8, 60, 20]), (views, &view_use, [20u8, 80, 200])]
            .into_iter()
            .enumerate()
    {
        let (cx, cy) = (170.0 + panel as f64 * 340.0, 170.0);
        circle(&mut img, cx, cy, r, [0, 0, 0]);
        let max = uses.iter().copied().max().unwrap_or(1).max(1) as f64;
        for (i, d) in sampling.directions().iter().enumerate() {
            let [u, v] = d.to_parabolic();
            // Image rows grow downwards; the disk's +y points up.
            let (x, y) = (cx + u * r, cy - v * r);
            disc(&mut img, x, y, 1.5, [170, 170, 170]);
            if uses[i] > 0 {
                disc(&mut img, x, y, 2.5 + 6.0 * (uses[i] as f64 / max).sqrt(), colour);
            }
        }
    }
    save_png(path, &img)
}

/// Figure 4 for one class, built one picture at a time so that no reconstruction has to
/// be kept for it: the held-out material and each reconstruction rendered on a draped
/// cloth under the same light (`<class>-<label>.png`), the paper's 20× absolute difference
/// of one texture (θ_l ≈ 45°, θ_v = 0) per reconstruction (`<class>-<label>-diff20.png`),
/// and, from [`Figure4::finish`], a labelled composite (`<class>-figure4.png`): the
/// renderings in the paper's order (truth, ABRDF pmap, ABRDF optimised, ABTF optimised,
/// ABTF pmap) with one exposure for all, and below them the texture and the difference
/// images, enlarged.
pub struct Figure4 {
    dir: std::path::PathBuf,
    class: String,
    scene: Scene,
    light: usize,
    view: usize,
    /// The truth's texture at (light, view), per channel, for the difference images.
    truth_texture: [ndarray::Array2<f32>; 3],
    truth: (btf_render::Image, RgbImage),
    /// `(rank, label, rendering, difference image)` per reconstruction.
    panels: Vec<(usize, String, btf_render::Image, RgbImage)>,
}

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
        };
        let truth_img = btf_render::render(truth, &scene, progress)?;
        truth_img.write_png(&dir.join(format!("{class}-truth.png")))?;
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
        img.write_png(&dir.join(format!("{class}-{label}.png")))?;
        let (w, h) = (rec.width(), rec.height());
        let diff = RgbImage::from_fn(w as u32, h as u32, |x, y| {
            Rgb(std::array::from_fn(|c| {
                let (x, y) = (x as usize, y as usize);
                let d = (rec.value(c, x, y, self.light, self.view) - self.truth_texture[c][[y, x]])
                    .abs()
                    * 20.0;
                (d.clamp(0.0, 1.0) * 255.0).round() as u8
            }))
        });
        save_png(&dir.join(format!("{class}-{label}-diff20.png")), &diff)?;
        // The paper's column order.
        let rank = match (label.starts_with("abrdf"), label.contains("pmap")) {
            (true, true) => 0,
            (true, false) => 1,
            (false, false) => 2,
            (false, true) => 3,
        };
        let caption = label.replace('-', " ").replace("alg1", "optimised").to_ascii_uppercase();
        self.panels.push((rank, caption, img, diff));
        Ok(())
    }

    /// Writes the composite `<class>-figure4.png`.
    ///
    /// # Errors
    /// Writing errors.
    pub fn finish(mut self) -> Result<()> {
        self.panels.sort_by_key(|p| p.0);
        let size = self.scene.size[0];
        let (truth_img, truth_texture) = self.truth;
        let mut renders = vec![("TRUTH".to_string(), truth_img)];
        let mut diffs = vec![truth_texture];
        for (_, caption, img, diff) in self.panels {
            renders.push((caption, img));
            diffs.push(diff);
        }
        let (dir, class) = (&self.dir, &self.class);
        // One exposure for the whole row, from the truth: its 99th-percentile luminance → 0.85.
        let mut lum: Vec<f32> = (0..size * size)
            .map(|i| {
                let [r, g, b] = renders[0].1.pixel(i % size, i / size);
                0.2126 * r + 0.7152 * g + 0.0722 * b
            })
            .filter(|v| *v > 0.0)
            .collect();
        lum.sort_by(f32::total_cmp);
        let p99 = lum.get(lum.len() * 99 / 100).copied().unwrap_or(1.0).max(1e-6);
        let gain = 0.85 / p99;

        let (label_h, gap) = (14usize, 4usize);
        let width = renders.len() * (size + gap) + gap;
        let height = 2 * (label_h + size) + 3 * gap + label_h;
        let mut img = RgbImage::from_pixel(width as u32, height as u32, Rgb([24, 24, 24]));
        let white = [230, 230, 230];
        // The 5×7 font advances 6 pixels a character: cut labels to the image width.
        let fit = |text: &str| text.chars().take(size / 6).collect::<String>();
        for (i, (label, render)) in renders.iter().enumerate() {
            let x0 = gap + i * (size + gap);
            btf_synth::sheet::draw_text(&mut img, x0, gap, 1, &fit(label), white);
            for y in 0..size {
                for x in 0..size {
                    let px = render.pixel(x, y).map(|v| {
                        (btf_render::srgb_encode((v * gain).clamp(0.0, 1.0)) * 255.0).round() as u8
                    });
                    img.put_pixel((x0 + x) as u32, (gap + label_h + y) as u32, Rgb(px));
                }
            }
            let caption = if i == 0 { "TEXTURE" } else { "DIFF X20" };
            let y1 = 2 * gap + label_h + size;
            btf_synth::sheet::draw_text(&mut img, x0, y1, 1, &fit(caption), white);
            let small = &diffs[i];
            let (sw, sh) = (small.width() as usize, small.height() as usize);
            for y in 0..size {
                for x in 0..size {
                    let p = small.get_pixel((x * sw / size) as u32, (y * sh / size) as u32);
                    img.put_pixel((x0 + x) as u32, (y1 + label_h + y) as u32, *p);
                }
            }
        }
        save_png(&dir.join(format!("{class}-figure4.png")), &img)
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
            let v = btf.value(c, x as usize, y as usize, light, view) * gain;
            (btf_render::srgb_encode(v.clamp(0.0, 1.0)) * 255.0).round() as u8
        }))
    })
}

/// The direction of a sampling closest to inclination `theta_deg` at azimuth 0.
fn nearest_index(sampling: &Sampling, theta_deg: f64) -> usize {
    sampling.nearest(&btf_core::Direction::from_degrees(theta_deg, 0.0)).map_or(0, |(i, _)| i)
}

/// A grouped bar chart of errors (percent) per class: one group per class, one bar per
/// series, as SVG (with labels) and PNG (bars only, same layout). `series` are
/// `(name, values per class)`.
pub fn plot_errors(
    svg_path: &Path,
    png_path: &Path,
    title: &str,
    classes: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<()> {
    const COLOURS: [[u8; 3]; 6] = [
        [60, 60, 60],
        [220, 80, 40],
        [240, 170, 40],
        [40, 110, 200],
        [90, 180, 230],
        [60, 160, 90],
    ];
    let (w, h, left, bottom, top) = (900.0, 420.0, 60.0, 60.0, 40.0);
    let max = series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .filter(|v| v.is_finite())
        .fold(1e-9, f64::max);
    let max = (max * 1.1).max(1e-6);
    let group = (w - left - 20.0) / classes.len().max(1) as f64;
    let bar = group * 0.8 / series.len().max(1) as f64;
    let y_of = |v: f64| h - bottom - (v / max) * (h - bottom - top);

    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(
        svg,
        r#"<rect width="100%" height="100%" fill="white"/><text x="{}" y="20" font-size="15">{}</text>"#,
        left,
        xml_escape(title)
    );
    let _ = writeln!(
        svg,
        r#"<line x1="{left}" y1="{}" x2="{}" y2="{}" stroke="black"/>"#,
        h - bottom,
        w - 20.0,
        h - bottom
    );
    for t in 0..=4 {
        let v = max * t as f64 / 4.0;
        let _ = writeln!(
            svg,
            r##"<text x="5" y="{:.1}">{:.1}%</text><line x1="{left}" x2="{}" y1="{:.1}" y2="{:.1}" stroke="#ddd"/>"##,
            y_of(v) + 4.0,
            v,
            w - 20.0,
            y_of(v),
            y_of(v)
        );
    }
    let mut png = RgbImage::from_pixel(w as u32, h as u32, Rgb([255, 255, 255]));
    for t in 0..=4 {
        let v = max * t as f64 / 4.0;
        line(&mut png, left, y_of(v), w - 20.0, y_of(v), [221, 221, 221]);
        let label = format!("{v:.1}%");
        btf_synth::sheet::draw_text(
            &mut png,
            5,
            (y_of(v) - 3.0).max(0.0) as usize,
            1,
            &label,
            [0, 0, 0],
        );
    }
    for (c, class) in classes.iter().enumerate() {
        let x0 = left + c as f64 * group + group * 0.1;
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{}" text-anchor="middle">{}</text>"#,
            x0 + group * 0.4,
            h - bottom + 16.0,
            xml_escape(class)
        );
        for (s, (_, values)) in series.iter().enumerate() {
            let v = values.get(c).copied().unwrap_or(f64::NAN);
            if !v.is_finite() {
                continue;
            }
            let (x, y) = (x0 + s as f64 * bar, y_of(v.min(max)));
            let col = COLOURS[s % COLOURS.len()];
            let _ = writeln!(
                svg,
                r#"<rect x="{x:.1}" y="{y:.1}" width="{:.1}" height="{:.1}" fill="rgb({},{},{})"/>"#,
                bar * 0.95,
                h - bottom - y,
                col[0],
                col[1],
                col[2]
            );
            for py in y as u32..(h - bottom) as u32 {
                for px in x as u32..(x + bar * 0.95) as u32 {
                    png.put_pixel(px, py, Rgb(col));
                }
            }
        }
    }
    for (c, class) in classes.iter().enumerate() {
        let x = left + c as f64 * group + group * 0.1;
        let label = class.to_ascii_uppercase();
        btf_synth::sheet::draw_text(
            &mut png,
            x as usize,
            (h - bottom + 8.0) as usize,
            1,
            &label,
            [0, 0, 0],
        );
    }
    btf_synth::sheet::draw_text(
        &mut png,
        left as usize,
        10,
        2,
        &title.to_ascii_uppercase(),
        [0, 0, 0],
    );
    for (s, (name, _)) in series.iter().enumerate() {
        let col = COLOURS[s % COLOURS.len()];
        let lx = (left + s as f64 * 140.0) as u32;
        for py in (h - 24.0) as u32..(h - 12.0) as u32 {
            for px in lx..lx + 12 {
                png.put_pixel(px, py, Rgb(col));
            }
        }
        btf_synth::sheet::draw_text(
            &mut png,
            lx as usize + 16,
            (h - 23.0) as usize,
            1,
            &name.to_ascii_uppercase(),
            [0, 0, 0],
        );
        let x = left + s as f64 * 140.0;
        let _ = writeln!(
            svg,
            r#"<rect x="{x}" y="{}" width="12" height="12" fill="rgb({},{},{})"/><text x="{}" y="{}">{}</text>"#,
            h - 24.0,
            col[0],
            col[1],
            col[2],
            x + 16.0,
            h - 14.0,
            xml_escape(name)
        );
    }
    svg.push_str("</svg>\n");
    btf_core::write_atomic(svg_path, svg.as_bytes())?;
    save_png(png_path, &png)
        .map_err(|e| Error::Figure { path: png_path.display().to_string(), what: e.to_string() })
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Line colours of [`plot_lines`], one per class of the built-in database.
const LINE_COLOURS: [[u8; 3]; 9] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [90, 90, 90],
    [188, 189, 34],
];

/// A line plot of `series` (`(name, points (x, y))`) with a logarithmic x axis (x > 0) and a
/// linear y axis from 0, as SVG (with labels) and PNG (same layout, 5×7 pixel font). Used for
/// the sweeps: reconstruction error against the number of samples and the basis size.
pub fn plot_lines(
    svg_path: &Path,
    png_path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<()> {
    let (w, h, left, right, bottom, top) = (900.0, 460.0, 70.0, 150.0, 60.0, 40.0);
    let points = || series.iter().flat_map(|(_, p)| p.iter().copied());
    let finite = |&(x, y): &(f64, f64)| x > 0.0 && x.is_finite() && y.is_finite();
    let (x_min, x_max) = points()
        .filter(finite)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), (x, _)| (lo.min(x), hi.max(x)));
    let (x_min, x_max) =
        if x_min.is_finite() && x_max > x_min { (x_min.ln(), x_max.ln()) } else { (0.0, 1.0) };
    let y_max = points().filter(finite).fold(1e-9f64, |m, (_, y)| m.max(y)) * 1.1;
    let x_of = |x: f64| left + (x.ln() - x_min) / (x_max - x_min) * (w - left - right);
    let y_of = |y: f64| h - bottom - (y.min(y_max) / y_max) * (h - bottom - top);

    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(
        svg,
        r#"<rect width="100%" height="100%" fill="white"/><text x="{left}" y="22" font-size="15">{}</text>"#,
        xml_escape(title)
    );
    let mut png = RgbImage::from_pixel(w as u32, h as u32, Rgb([255, 255, 255]));
    let grey = [220, 220, 220];
    for t in 0..=4 {
        let v = y_max * t as f64 / 4.0;
        let y = y_of(v);
        let _ = writeln!(
            svg,
            r##"<line x1="{left}" x2="{}" y1="{y:.1}" y2="{y:.1}" stroke="#ddd"/><text x="5" y="{:.1}">{v:.1}</text>"##,
            w - right,
            y + 4.0
        );
        line(&mut png, left, y, w - right, y, grey);
        btf_synth::sheet::draw_text(&mut png, 5, y as usize - 3, 1, &format!("{v:.1}"), [0, 0, 0]);
    }
    // x ticks at the distinct x values of the first series (the sweep's own points).
    let mut ticks: Vec<f64> = points().filter(finite).map(|(x, _)| x).collect();
    ticks.sort_by(f64::total_cmp);
    ticks.dedup();
    let mut last_label = f64::NEG_INFINITY;
    for &x in &ticks {
        let px = x_of(x);
        let _ = writeln!(
            svg,
            r##"<line x1="{px:.1}" x2="{px:.1}" y1="{top}" y2="{}" stroke="#eee"/>"##,
            h - bottom
        );
        line(&mut png, px, top, px, h - bottom, [238, 238, 238]);
        if px - last_label >= 36.0 {
            let _ = writeln!(
                svg,
                r#"<text x="{px:.1}" y="{}" text-anchor="middle">{x}</text>"#,
                h - bottom + 16.0
            );
            let label = format!("{x}");
            let lx = (px - 3.0 * label.len() as f64).max(0.0) as usize;
            btf_synth::sheet::draw_text(
                &mut png,
                lx,
                (h - bottom + 8.0) as usize,
                1,
                &label,
                [0, 0, 0],
            );
            last_label = px;
        }
    }
    let _ = writeln!(
        svg,
        r#"<line x1="{left}" y1="{0}" x2="{1}" y2="{0}" stroke="black"/><text x="{2}" y="{3}" text-anchor="middle">{4}</text><text x="14" y="{5}" transform="rotate(-90 14 {5})" text-anchor="middle">{6}</text>"#,
        h - bottom,
        w - right,
        (left + w - right) / 2.0,
        h - 20.0,
        xml_escape(x_label),
        (top + h - bottom) / 2.0,
        xml_escape(y_label)
    );
    line(&mut png, left, h - bottom, w - right, h - bottom, [0, 0, 0]);
    let label = x_label.to_ascii_uppercase();
    btf_synth::sheet::draw_text(
        &mut png,
        ((left + w - right) / 2.0 - 3.0 * label.len() as f64) as usize,
        (h - 28.0) as usize,
        1,
        &label,
        [0, 0, 0],
    );
    btf_synth::sheet::draw_text(
        &mut png,
        left as usize,
        12,
        2,
        &title.to_ascii_uppercase(),
        [0, 0, 0],
    );
    btf_synth::sheet::draw_text(
        &mut png,
        5,
        (top - 12.0) as usize,
        1,
        &y_label.to_ascii_uppercase(),
        [0, 0, 0],
    );

    for (s, (name, pts)) in series.iter().enumerate() {
        let col = LINE_COLOURS[s % LINE_COLOURS.len()];
        let mut pts: Vec<(f64, f64)> = pts.iter().copied().filter(finite).collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let path: Vec<String> =
            pts.iter().map(|&(x, y)| format!("{:.1},{:.1}", x_of(x), y_of(y))).collect();
        let _ = writeln!(
            svg,
            r#"<polyline fill="none" stroke="rgb({},{},{})" stroke-width="2" points="{}"/>"#,
            col[0],
            col[1],
            col[2],
            path.join(" ")
        );
        for pair in pts.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            line(&mut png, x_of(a.0), y_of(a.1), x_of(b.0), y_of(b.1), col);
        }
        for &(x, y) in &pts {
            disc(&mut png, x_of(x), y_of(y), 3.0, col);
            let _ = writeln!(
                svg,
                r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="rgb({},{},{})"/>"#,
                x_of(x),
                y_of(y),
                col[0],
                col[1],
                col[2]
            );
        }
        let ly = top + 8.0 + 18.0 * s as f64;
        let lx = w - right + 12.0;
        let _ = writeln!(
            svg,
            r#"<rect x="{lx}" y="{:.1}" width="12" height="12" fill="rgb({},{},{})"/><text x="{}" y="{:.1}">{}</text>"#,
            ly - 10.0,
            col[0],
            col[1],
            col[2],
            lx + 16.0,
            ly,
            xml_escape(name)
        );
        for py in (ly - 9.0) as u32..(ly + 1.0) as u32 {
            for px in lx as u32..lx as u32 + 10 {
                png.put_pixel(px, py, Rgb(col));
            }
        }
        btf_synth::sheet::draw_text(
            &mut png,
            lx as usize + 16,
            (ly - 8.0) as usize,
            1,
            &name.to_ascii_uppercase(),
            [0, 0, 0],
        );
    }
    svg.push_str("</svg>\n");
    btf_core::write_atomic(svg_path, svg.as_bytes())?;
    save_png(png_path, &png)
        .map_err(|e| Error::Figure { path: png_path.display().to_string(), what: e.to_string() })
}

/// A line of pixels from (x0, y0) to (x1, y1), clipped to the image.
fn line(img: &mut RgbImage, x0: f64, y0: f64, x1: f64, y1: f64, colour: [u8; 3]) {
    let steps = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
    for i in 0..=steps {
        let t = i as f64 / steps as f64;
        let (x, y) = (x0 + t * (x1 - x0), y0 + t * (y1 - y0));
        if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
            img.put_pixel(x as u32, y as u32, Rgb(colour));
        }
    }
}
