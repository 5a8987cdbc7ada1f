//! What the camera sees: per (texel, view, sub-sample) the grid point the camera ray hits
//! first, the set of distinct hit points, and per hit point its horizon, local frame and
//! reflectance.

use std::f32::consts::{PI, TAU};

use rayon::prelude::*;

use super::march::{BlockMax, horizon_elevation, trace};
use super::{HitData, cross, dot, normalize};
use crate::maps::{HeightField, MaterialMaps};

/// Hit grid index per (texel, view, sub-sample), texel-major, for a crop `width` texels wide.
pub(super) fn camera_hits(
    hf: &HeightField,
    width: usize,
    texels: usize,
    view_dirs: &[[f32; 3]],
    hmin: f32,
    hmax: f32,
) -> Vec<u32> {
    let (nx, ny, res) = (hf.grid_width(), hf.grid_height(), hf.res());
    let (nv, ns) = (view_dirs.len(), res * res);
    let blocks = BlockMax::new(hf);
    let mut hits = vec![0u32; texels * nv * ns];
    hits.par_chunks_mut(nv * ns).enumerate().for_each(|(texel, out)| {
        let (x, y) = (texel % width, texel / width);
        for (v, o) in view_dirs.iter().enumerate() {
            for j in 0..ns {
                let gx = (x * res + j % res) as f32;
                let gy = (y * res + j / res) as f32;
                let (hx, hy) = trace(hf, Some(&blocks), gx, gy, *o, hmin, hmax);
                let ix = (hx.round() as i64).rem_euclid(nx as i64) as usize;
                let iy = (hy.round() as i64).rem_euclid(ny as i64) as usize;
                out[v * ns + j] = (iy * nx + ix) as u32;
            }
        }
    });
    hits
}

/// Replaces each grid index in `hits` by the id of its hit point and returns the points'
/// grid indices. Ids follow grid order, so they do not depend on threads.
pub(super) fn compact_hits(hits: &mut [u32], grid_points: usize) -> Vec<u32> {
    let mut compact = vec![u32::MAX; grid_points];
    for &h in hits.iter() {
        compact[h as usize] = 0;
    }
    let mut points = Vec::new();
    for (g, c) in compact.iter_mut().enumerate() {
        if *c == 0 {
            *c = points.len() as u32;
            points.push(g as u32);
        }
    }
    hits.par_iter_mut().for_each(|h| *h = compact[*h as usize]);
    points
}

/// Horizon elevations in `k_az` azimuths per point, `[point][azimuth]`; all zero unless
/// `needed` (neither shadows nor inter-reflection read them).
pub(super) fn horizons(
    hf: &HeightField,
    points: &[u32],
    k_az: usize,
    hmax: f32,
    floor_tan: f32,
    needed: bool,
) -> Vec<f32> {
    let nx = hf.grid_width();
    let azimuths: Vec<(f32, f32)> =
        (0..k_az).map(|k| (TAU * k as f32 / k_az as f32).sin_cos()).map(|(s, c)| (c, s)).collect();
    let mut horizons = vec![0f32; points.len() * k_az];
    if needed {
        horizons.par_chunks_mut(k_az).zip(points.par_iter()).for_each(|(out, &g)| {
            let (gx, gy) = ((g as usize % nx) as f32, (g as usize / nx) as f32);
            for (o, &(c, s)) in out.iter_mut().zip(&azimuths) {
                *o = horizon_elevation(hf, gx, gy, c, s, hmax, floor_tan);
            }
        });
    }
    horizons
}

/// Local frame and reflectance per point; the occlusion (from `horizons`, `k_az` per point)
/// only with inter-reflection, the one effect that reads it.
pub(super) fn hit_data(
    maps: &MaterialMaps,
    points: &[u32],
    horizons: &[f32],
    k_az: usize,
    interreflection: bool,
) -> Vec<HitData> {
    let hf = &maps.height;
    let nx = hf.grid_width();
    points
        .par_iter()
        .enumerate()
        .map(|(p, &g)| {
            let g = g as usize;
            let s = &maps.surface[g];
            let n = hf.normal(g % nx, g / nx);
            let tau = [s.tangent.cos(), s.tangent.sin(), 0.0];
            let tn = dot(tau, n);
            let mut t = [tau[0] - tn * n[0], tau[1] - tn * n[1], tau[2] - tn * n[2]];
            if dot(t, t) < 1e-8 {
                t = cross([0.0, 1.0, 0.0], n);
            }
            let t = normalize(t);
            let b = cross(n, t);
            let [at, ab] = s.roughness;
            let ca = s.coat[1];
            let occlusion = if interreflection {
                horizons[p * k_az..(p + 1) * k_az]
                    .iter()
                    .map(|e| e.max(0.0).sin().powi(2))
                    .sum::<f32>()
                    / k_az as f32
            } else {
                0.0
            };
            HitData {
                t,
                b,
                n,
                a2: [at * at, ab * ab],
                ai2: [1.0 / (at * at), 1.0 / (ab * ab)],
                dnorm: 1.0 / (PI * at * ab),
                f0: s.specular,
                f90: s.specular.map(|f| (50.0 * f).min(1.0)),
                coat_w: s.coat[0],
                coat_a2: ca * ca,
                coat_norm: 1.0 / (PI * ca * ca),
                sheen: s.sheen,
                albedo: s.albedo,
                occlusion,
            }
        })
        .collect()
}
