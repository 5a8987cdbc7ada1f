//! Renders a procedural BTF (a woven, two-coloured, glossy material on the dome151
//! sampling) on every shape, under a directional and a point light.
//!
//! `cargo run --release -p btf-render --example procedural -- [OUT_DIR]`
//! (default `target/render-examples`); writes `<shape>.png`, `<shape>.exr` and
//! `cloth-point.png`.

use std::f64::consts::PI;
use std::path::PathBuf;

use btf_core::{Btf, Direction, Limits, NoProgress, Sampling};
use btf_render::{Camera, Light, Scene, Shape, render};

/// A weave: threads along x and y alternate over and under; each texel has a normal
/// tilted along its thread's curvature, a base colour (warp red, weft cream) and a
/// Blinn–Phong lobe. Values carry cos θ_l (the renderer's convention).
fn weave(size: usize) -> Btf {
    let dome = Sampling::ubo_dome151();
    let mut btf =
        Btf::zeros(size, size, Btf::rgb_names(), dome.clone(), dome, &Limits::default()).unwrap();
    let (nl, n) = (btf.lights().len(), btf.pairs());
    let lights: Vec<[f64; 3]> = btf.lights().directions().iter().map(Direction::vector).collect();
    let views: Vec<[f64; 3]> = btf.views().directions().iter().map(Direction::vector).collect();
    let cell = size / 4;
    for y in 0..size {
        for x in 0..size {
            let (cx, cy) = (x / cell, y / cell);
            let warp_on_top = (cx + cy) % 2 == 0;
            // Position within the cell, −1…1, gives the thread's slope.
            let s =
                2.0 * ((if warp_on_top { y } else { x } % cell) as f64 + 0.5) / cell as f64 - 1.0;
            let tilt = 0.6 * s;
            let normal = if warp_on_top { [0.0, tilt, 1.0] } else { [tilt, 0.0, 1.0] };
            let nn = (normal[0] * normal[0] + normal[1] * normal[1] + 1.0f64).sqrt();
            let normal = normal.map(|c| c / nn);
            let colour = if warp_on_top { [0.55, 0.08, 0.06] } else { [0.75, 0.68, 0.5] };
            let gloss = if warp_on_top { 0.25 } else { 0.1 };
            let mut abrdf = vec![[0f32; 3]; n];
            for (v, vd) in views.iter().enumerate() {
                for (l, ld) in lights.iter().enumerate() {
                    let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
                    let cos_l = dot(ld, &normal).max(0.0);
                    let h = [ld[0] + vd[0], ld[1] + vd[1], ld[2] + vd[2]];
                    let hn = dot(&h, &h).sqrt();
                    let spec =
                        (dot(&h, &normal) / hn).max(0.0).powi(24) * gloss * 26.0 / (2.0 * PI);
                    for c in 0..3 {
                        abrdf[v * nl + l][c] = ((colour[c] / PI + spec) * cos_l) as f32;
                    }
                }
            }
            for c in 0..3 {
                for (dst, src) in btf.abrdf_mut(c, x, y).iter_mut().zip(&abrdf) {
                    *dst = src[c];
                }
            }
        }
    }
    btf
}

fn main() {
    let out =
        PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "target/render-examples".into()));
    std::fs::create_dir_all(&out).unwrap();
    let btf = weave(16);
    let light = Light::Directional { theta_deg: 40.0, phi_deg: -50.0, irradiance: 3.0 };
    for shape in Shape::ALL {
        let camera = match shape {
            Shape::Plane | Shape::Cloth => Camera { theta_deg: 50.0, ..Camera::default() },
            _ => Camera::default(),
        };
        let scene = Scene {
            shape,
            camera,
            light,
            size: [384, 384],
            tiling: 4.0,
            exposure: 0.0,
            samples: 3,
        };
        let img = render(&btf, &scene, &NoProgress).unwrap();
        save_png(&out.join(format!("{shape}.png")), &img);
        btf_io::write_rgb_exr(&out.join(format!("{shape}.exr")), img.width, img.height, &img.rgb)
            .unwrap();
    }
    let scene = Scene {
        shape: Shape::Cloth,
        camera: Camera { theta_deg: 55.0, ..Camera::default() },
        light: Light::Point { position: [1.2, -1.6, 1.2], intensity: 8.0 },
        size: [384, 384],
        tiling: 4.0,
        exposure: 0.0,
        samples: 3,
    };
    save_png(&out.join("cloth-point.png"), &render(&btf, &scene, &NoProgress).unwrap());
}

fn save_png(path: &std::path::Path, img: &btf_render::Image) {
    let (w, h) = (img.width as u32, img.height as u32);
    btf_io::write_png(path, w, h, btf_io::PngColor::Rgb, &img.to_srgb8()).unwrap();
}
