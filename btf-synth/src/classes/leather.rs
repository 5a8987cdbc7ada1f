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
    let cells = m.rcells(2.5, 6.5, 1, 4);
    let cell = m.period / cells as f32;
    let groove_w = m.range(0.08, 0.2);
    let depth = m.range(0.6, 1.5);
    let dome = m.range(0.25, 0.6);
    let crease = m.range(0.3, 1.1);
    let crease_size = m.range(14.0, 30.0);
    let c = m.pick(&PALETTE);
    let base = srgb(c[0], c[1], c[2]);
    let gloss = if m.index == 6 { 0.07 } else { m.range(0.12, 0.38) };
    let spread = m.range(0.05, 0.2);
    let (seed, period) = (m.sub(6), m.period);
    m.maps(move |x, y| {
        let w = worley(seed, x / cell, y / cell, cells as i64, 0.85);
        let edge = w.f2 - w.f1;
        let groove = 1.0 - smoothstep(0.0, groove_w, edge);
        let r = ridged(seed ^ 1, x, y, period, crease_size, 3, 0.5);
        let fine = fbm(seed ^ 2, x, y, period, 1.0, 2, 0.5);
        let z =
            dome * (1.0 - (w.f1 * w.f1 * 1.6).min(1.0)) - depth * groove - crease * r + 0.05 * fine;
        let b = (1.0 - spread + 2.0 * spread * unit_k(w.id, 1)) * (1.0 - 0.45 * groove - 0.25 * r);
        let albedo = vary(base, b, [0.0; 3], 0.0);
        let rough = (gloss * (1.0 + 1.8 * groove + 0.6 * r)).min(0.8);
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
