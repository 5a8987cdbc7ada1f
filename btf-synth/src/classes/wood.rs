//! Wood: boards along x with growth rings (flat- to quarter-sawn), pores elongated along the
//! grain, seams between boards; clear coat over grain-aligned anisotropic gloss.

use std::f32::consts::TAU;

use super::{Member, srgb, vary};
use crate::Result;
use crate::maps::{MaterialMaps, Surface};
use crate::noise::{fbm, hash2, lerp3, smoothstep, tile_noise_aniso, unit_k, worley2};

/// (earlywood, latewood) sRGB.
const SPECIES: [([u8; 3], [u8; 3]); 9] = [
    ([200, 160, 110], [150, 105, 60]),  // oak
    ([120, 80, 55], [70, 45, 30]),      // walnut
    ([180, 100, 65], [130, 65, 40]),    // cherry
    ([225, 200, 160], [200, 165, 120]), // maple
    ([225, 190, 130], [180, 120, 60]),  // pine
    ([150, 70, 45], [100, 40, 25]),     // mahogany
    ([170, 120, 70], [120, 80, 40]),    // teak
    ([215, 195, 160], [160, 130, 90]),  // ash
    ([60, 48, 40], [28, 22, 20]),       // ebony
];

pub(crate) fn build(m: &mut Member) -> Result<MaterialMaps> {
    let (e, l) = SPECIES[(m.rng_index(SPECIES.len()) + m.index) % SPECIES.len()];
    let (early, late) = (srgb(e[0], e[1], e[2]), srgb(l[0], l[1], l[2]));
    let boards = m.rcells(16.0, 48.0, 1, 1);
    let bw = m.period / boards as f32;
    let ring = m.range(3.0, 7.0);
    let ring_porous = m.chance(0.5);
    let pore_depth = m.range(0.12, 0.3);
    let pore_x = m.rcells(3.0, 6.0, 1, 4) as i64;
    let pore_y = m.rcells(0.9, 1.5, 1, 4) as i64;
    let seam_depth = if m.chance(0.75) { m.range(0.5, 1.2) } else { 0.0 };
    let seam_w = m.range(0.5, 1.0);
    let brushed = m.range(0.0, 0.3);
    let coat = if m.chance(0.2) {
        (m.range(0.15, 0.3), m.range(0.2, 0.35))
    } else {
        (m.range(0.6, 1.0), m.range(0.03, 0.12))
    };
    let board_var = m.range(0.05, 0.2);
    let (seed, period) = (m.sub(13), m.period);
    m.maps(move |x, y| {
        let bi = (y / bw).floor();
        let ly = y - bi * bw;
        let id = hash2(seed, (bi as i64).rem_euclid(boards as i64), 0);
        let u = |k| unit_k(id, k);
        // Log axis below the board: depth small → cathedral arches, large → straight lines.
        let depth = 12.0 + 100.0 * u(1) * u(1);
        let y0 = bw * (u(2) - 0.5) * 2.0;
        let bulge = (0.3 + 0.9 * u(3)) * ring * (TAU * x / period + TAU * u(4)).sin();
        let warp = 0.5 * ring * fbm(seed ^ id, x, y, period, 32.0, 3, 0.45);
        let r = ((ly - y0).powi(2) + (depth + bulge).powi(2)).sqrt() + warp;
        let phase = (r / ring).rem_euclid(1.0);
        let latewood = smoothstep(0.5, 0.8, phase) * (1.0 - smoothstep(0.88, 1.0, phase));
        let streak = tile_noise_aniso(seed ^ 7, x, y, period, 32.0, 0.6);
        let fibres = tile_noise_aniso(seed ^ 8, x, y, period, 12.0, 0.35);
        let tone = 1.0 + board_var * (2.0 * u(5) - 1.0) + 0.12 * streak + 0.1 * fibres;
        let albedo = vary(lerp3(early, late, latewood), tone, late, 0.0);
        let pw = worley2(
            seed ^ 9,
            x * pore_x as f32 / period,
            y * pore_y as f32 / period,
            pore_x,
            pore_y,
            0.9,
        );
        let pore =
            (1.0 - smoothstep(0.15, 0.32, pw.f1)) * if ring_porous { 1.0 - latewood } else { 0.5 };
        let edge = ly.min(bw - ly);
        let seam = 1.0 - smoothstep(0.0, seam_w, edge);
        let z = brushed * latewood - pore_depth * pore - seam_depth * seam + 0.04 * streak;
        let albedo = vary(albedo, 1.0 - 0.5 * pore - 0.5 * seam, late, 0.0);
        let tangent = 0.12 * tile_noise_aniso(seed ^ 11, x, y, period, 24.0, 6.0);
        (
            z,
            Surface {
                albedo,
                specular: [0.03; 3],
                roughness: [0.15, 0.45],
                tangent,
                coat: [coat.0 * (1.0 - smoothstep(0.0, 0.3, pore)), coat.1],
                sheen: [0.0; 3],
            },
        )
    })
}
