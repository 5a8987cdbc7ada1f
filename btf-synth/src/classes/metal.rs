//! Metal: brushed (1, 4, 7, 10), hammered (2, 5, 8, 11) and tread plate (3, 6, 9, 12);
//! coloured, strongly anisotropic specular, almost no diffuse, patina on some.

use std::f32::consts::FRAC_PI_2;

use super::Member;
use crate::Result;
use crate::maps::{MaterialMaps, Surface};
use crate::noise::{fbm, ridged, smoothstep, tile_noise_aniso, worley};

/// Linear `F0` of common metals.
const METALS: [[f32; 3]; 9] = [
    [0.56, 0.57, 0.58], // steel
    [0.91, 0.92, 0.92], // aluminium
    [0.95, 0.64, 0.54], // copper
    [1.00, 0.71, 0.29], // gold
    [0.91, 0.78, 0.42], // brass
    [0.54, 0.50, 0.45], // titanium
    [0.66, 0.61, 0.53], // nickel
    [0.80, 0.55, 0.35], // bronze
    [0.55, 0.56, 0.55], // chrome
];

pub(crate) fn build(m: &mut Member) -> Result<MaterialMaps> {
    let k = m.rng_index(METALS.len());
    let f0 = METALS[(k + m.index) % METALS.len()];
    let patina = if f0[0] > f0[2] * 1.5 && m.chance(0.5) { m.range(0.15, 0.4) } else { 0.0 };
    let dirt = m.range(0.01, 0.04);
    let vertical = m.chance(0.4);
    let along = m.range(0.04, 0.1);
    let across = m.range(0.18, 0.4);
    let brush_amp = m.range(0.06, 0.2);
    let scratches = m.range(0.0, 0.35);
    let (seed, period) = (m.sub(7), m.period);
    let kind = m.index % 3;
    let dent_cells = m.rcells(4.5, 10.0, 1, 3);
    let dent_depth = m.range(0.7, 1.8);
    let hammer_rough = m.range(0.07, 0.2);
    let plate_cells = m.rcells(9.0, 15.0, 2, 2);
    let plate_h = m.range(1.0, 2.2);
    m.maps(move |x, y| {
        let (bx, by) = if vertical { (y, x) } else { (x, y) };
        let brush = tile_noise_aniso(seed, bx, by, period, 40.0, 0.6)
            + 0.5 * tile_noise_aniso(seed ^ 1, bx, by, period, 12.0, 0.35);
        let scratch = ridged(seed ^ 2, bx * 0.02, by, period * 0.02, 0.8, 1, 0.5);
        let streaks = brush_amp * brush - scratches * 0.3 * smoothstep(0.85, 1.0, scratch);
        let tangent = if vertical { FRAC_PI_2 } else { 0.0 };
        let (z, rough) = match kind {
            1 => (streaks, [along, across]),
            2 => {
                let w = worley(
                    seed ^ 3,
                    x * dent_cells as f32 / period,
                    y * dent_cells as f32 / period,
                    dent_cells as i64,
                    0.9,
                );
                let z = dent_depth * (w.f1 * w.f1).min(0.7) / 0.7 + 0.3 * streaks;
                let r = hammer_rough * (1.0 + 0.3 * fbm(seed ^ 4, x, y, period, 3.0, 2, 0.5));
                (z, [r, r * 1.3])
            }
            _ => {
                // Tread plate: raised lentils alternating ±45° on a checker of cells.
                let cell = period / plate_cells as f32;
                let (u, v) = (x / cell, y / cell);
                let (i, j) = (u.floor() as i64, v.floor() as i64);
                let (a, b) = (u - i as f32 - 0.5, v - j as f32 - 0.5);
                let s = if (i + j).rem_euclid(2) == 0 { 1.0 } else { -1.0 };
                let (p, q) = (
                    (a + s * b) * std::f32::consts::FRAC_1_SQRT_2,
                    (a - s * b) * std::f32::consts::FRAC_1_SQRT_2,
                );
                let lens = (p / 0.42).powi(2) + (q / 0.09).powi(2);
                let bump = plate_h * (1.0 - smoothstep(0.55, 1.0, lens));
                (bump + 0.5 * streaks, [along * 1.5, across])
            }
        };
        let pat = if patina > 0.0 {
            smoothstep(
                1.0 - patina,
                1.0 - patina + 0.25,
                0.5 + 0.5 * fbm(seed ^ 5, x, y, period, 10.0, 4, 0.55),
            )
        } else {
            0.0
        };
        let spec =
            [f0[0] * (1.0 - 0.9 * pat), f0[1] * (1.0 - 0.9 * pat), f0[2] * (1.0 - 0.9 * pat)];
        let albedo =
            [dirt * f0[0] + pat * 0.08, dirt * f0[1] + pat * 0.25, dirt * f0[2] + pat * 0.18];
        let roughness = [rough[0] + pat * 0.5, rough[1] + pat * 0.3];
        (
            z,
            Surface {
                albedo,
                specular: spec,
                roughness,
                tangent,
                coat: [0.0, 0.1],
                sheen: [0.0; 3],
            },
        )
    })
}
