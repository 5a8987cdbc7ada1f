//! One-bounce diffuse inter-reflection: per light, the diffusely reflected direct light on a
//! coarse periodic grid, box-filtered, as the radiance a concave point sees from its
//! neighbourhood.

use std::f32::consts::TAU;

use rayon::prelude::*;

use super::dot;
use super::march::horizon_elevation;
use crate::maps::MaterialMaps;
use crate::noise::{floor_i, smoothstep};

/// Spacing of the inter-reflection grid in texels and the radius of its box filter in cells.
const BOUNCE_SPACING: f32 = 2.0;
const BOUNCE_RADIUS: usize = 2;
/// Azimuths of the coarse horizon used for the bounce grid.
const BOUNCE_AZIMUTHS: usize = 8;

/// Diffusely reflected direct light per light on a coarse periodic grid, box-filtered.
pub(super) struct Bounce {
    cx: usize,
    cy: usize,
    /// Grid units per coarse cell.
    sx: f32,
    sy: f32,
    /// `[light][channel][cy][cx]`.
    maps: Vec<f32>,
}

impl Bounce {
    pub(super) fn new(
        maps: &MaterialMaps,
        lights: &[[f32; 3]],
        hmax: f32,
        floor_tan: f32,
        pen: f32,
        shadows: bool,
    ) -> Bounce {
        let hf = &maps.height;
        let (nx, ny) = (hf.grid_width(), hf.grid_height());
        let (px, py) = hf.period();
        let cx = ((px as f32 / BOUNCE_SPACING).round() as usize).max(1);
        let cy = ((py as f32 / BOUNCE_SPACING).round() as usize).max(1);
        let (sx, sy) = (nx as f32 / cx as f32, ny as f32 / cy as f32);
        let cells = cx * cy;
        let az: Vec<(f32, f32)> = (0..BOUNCE_AZIMUTHS)
            .map(|k| (TAU * k as f32 / BOUNCE_AZIMUTHS as f32).sin_cos())
            .map(|(s, c)| (c, s))
            .collect();
        // Per coarse cell: nearest grid point's normal and albedo, coarse horizon.
        let cell_data: Vec<([f32; 3], [f32; 3], Vec<f32>)> = (0..cells)
            .into_par_iter()
            .map(|i| {
                let (gx, gy) = ((i % cx) as f32 * sx, (i / cx) as f32 * sy);
                let (ix, iy) = ((gx.round() as usize) % nx, (gy.round() as usize) % ny);
                let n = hf.normal(ix, iy);
                let alb = maps.surface[iy * nx + ix].albedo;
                let hor = if shadows {
                    az.iter()
                        .map(|&(c, s)| {
                            horizon_elevation(hf, ix as f32, iy as f32, c, s, hmax, floor_tan)
                        })
                        .collect()
                } else {
                    vec![-1.0; BOUNCE_AZIMUTHS]
                };
                (n, alb, hor)
            })
            .collect();
        let mut out = vec![0f32; lights.len() * 3 * cells];
        out.par_chunks_mut(3 * cells).zip(lights.par_iter()).for_each(|(map, l)| {
            let a = (l[1].atan2(l[0]).rem_euclid(TAU)) / TAU * BOUNCE_AZIMUTHS as f32;
            let elev = l[2].clamp(-1.0, 1.0).asin();
            let k0 = (a.floor() as usize) % BOUNCE_AZIMUTHS;
            let k1 = (k0 + 1) % BOUNCE_AZIMUTHS;
            let w = a - a.floor();
            for (i, (n, alb, hor)) in cell_data.iter().enumerate() {
                let e = hor[k0] * (1.0 - w) + hor[k1] * w;
                let vis = smoothstep(e - pen, e + pen, elev);
                let direct = dot(*l, *n).max(0.0) * vis;
                for c in 0..3 {
                    map[c * cells + i] = alb[c] * direct;
                }
            }
            let mut tmp = vec![0f32; cells];
            for c in 0..3 {
                box_blur(&mut map[c * cells..(c + 1) * cells], &mut tmp, cx, cy, BOUNCE_RADIUS);
            }
        });
        Bounce { cx, cy, sx, sy, maps: out }
    }

    /// Neighbourhood radiance × π (i.e. the irradiance a fully enclosed point would get)
    /// for light `l` at grid position `(gx, gy)`, bilinear on the coarse grid.
    pub(super) fn sample(&self, l: usize, gx: f32, gy: f32) -> [f32; 3] {
        let cells = self.cx * self.cy;
        let (u, v) = (gx / self.sx, gy / self.sy);
        let (fu, fv) = (floor_i(u) as f32, floor_i(v) as f32);
        let (tu, tv) = (u - fu, v - fv);
        let x0 = (fu as i64).rem_euclid(self.cx as i64) as usize;
        let y0 = (fv as i64).rem_euclid(self.cy as i64) as usize;
        let (x1, y1) = ((x0 + 1) % self.cx, (y0 + 1) % self.cy);
        let base = l * 3 * cells;
        let mut out = [0f32; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let m = &self.maps[base + c * cells..base + (c + 1) * cells];
            let a = m[y0 * self.cx + x0] * (1.0 - tu) + m[y0 * self.cx + x1] * tu;
            let b = m[y1 * self.cx + x0] * (1.0 - tu) + m[y1 * self.cx + x1] * tu;
            *o = a * (1.0 - tv) + b * tv;
        }
        out
    }
}

/// Periodic separable box filter of radius `r` cells, in place.
fn box_blur(map: &mut [f32], tmp: &mut [f32], w: usize, h: usize, r: usize) {
    let norm = 1.0 / (2 * r + 1) as f32;
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for d in 0..=2 * r {
                let xx = (x + w * (r + 1) + d - r) % w;
                s += map[y * w + xx];
            }
            tmp[y * w + x] = s * norm;
        }
    }
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for d in 0..=2 * r {
                let yy = (y + h * (r + 1) + d - r) % h;
                s += tmp[yy * w + x];
            }
            map[y * w + x] = s * norm;
        }
    }
}
