//! Leather: cellular grain (domed cells between wrinkle grooves), larger creases, a glossy
//! coat over a dark diffuse base.

use super::{Member, srgb, vary};
use crate::Result;
use crate::maps::{MaterialMaps, Surface};
use crate::noise::{fbm, ridged, smoothstep, unit_k, worley};

const PALETTE: [[u8; 3]; 9] = [
    [25, 22, 22],   // black
    [70, 40, 25],   // dark brown
    [140, 90, 50],  // tan
    [90, 25, 25],   // oxblood
    [30, 35, 60],   // navy
    [70, 70, 40],   // olive
    [100, 95, 90],  // grey
    [160, 110, 70], // saddle
    [50, 30, 20],   // chocolate
];

pub(crate) fn build(m: &mut Member) -> Result<MaterialMaps> {
    // Pebbled members (3, 6, 9, 12) have larger, domed cells; the others a fine grain
    // dominated by a network of wrinkles.
    let pebbled = m.index.is_multiple_of(3);
    let cells = if pebbled { m.rcells(3.5, 6.0, 1, 4) } else { m.rcells(1.6, 3.0, 1, 4) };
    let cell = m.period / cells as f32;
    let groove_w = if pebbled { m.range(0.08, 0.14) } else { m.range(0.1, 0.2) };
    let depth = if pebbled { m.range(0.5, 0.9) } else { m.range(0.25, 0.5) };
    let dome = if pebbled { m.range(0.3, 0.6) } else { m.range(0.1, 0.2) };
    let crease = if pebbled { m.range(0.3, 0.7) } else { m.range(0.8, 1.6) };
    let crease_size = m.range(12.0, 24.0);
    let c = m.pick(&PALETTE);
    let base = srgb(c[0], c[1], c[2]);
    let gloss = if m.index == 6 { 0.07 } else { m.range(0.12, 0.3) };
    let spread = m.range(0.03, 0.1);
    let (seed, period) = (m.sub(6), m.period);
    m.maps(move |x, y| {
        // Domain warp so the cells are irregular rather than a cobblestone lattice.
        let wx = x + 0.6 * cell * fbm(seed ^ 7, x, y, period, 6.0, 2, 0.5);
        let wy = y + 0.6 * cell * fbm(seed ^ 8, x, y, period, 6.0, 2, 0.5);
        let w = worley(seed, wx / cell, wy / cell, cells as i64, 0.9);
        let edge = w.f2 - w.f1;
        let groove = 1.0 - smoothstep(0.0, groove_w, edge);
        let r = ridged(seed ^ 1, x, y, period, crease_size, 4, 0.55);
        let wrinkle = smoothstep(0.55, 0.95, r);
        let fine = fbm(seed ^ 2, x, y, period, 1.0, 2, 0.5);
        let z = dome * (1.0 - (w.f1 * w.f1 * 1.6).min(1.0)) - depth * groove - crease * wrinkle
            + 0.3 * crease * fbm(seed ^ 3, x, y, period, crease_size, 2, 0.5)
            + 0.04 * fine;
        let b =
            (1.0 - spread + 2.0 * spread * unit_k(w.id, 1)) * (1.0 - 0.3 * groove - 0.35 * wrinkle);
        let albedo = vary(base, b, [0.0; 3], 0.0);
        let rough = (gloss * (1.0 + 1.2 * groove + 1.0 * wrinkle)).min(0.8);
        (
            z,
            Surface {
                albedo,
                specular: [0.045; 3],
                roughness: [rough, rough],
                ..Surface::default()
            },
        )
    })
}
