//! Wall tile: glossy glazed tiles, each slightly tilted, in matte grout grooves; square,
//! subway or mosaic layouts, straight or running bond; members 3, 7, 11 follow the mortar
//! lines of the brick photograph.

use super::{Member, srgb, vary};
use crate::Result;
use crate::maps::{MaterialMaps, Surface};
use crate::noise::{fbm, hash2, smoothstep, unit_k};
use crate::photo::{PhotoName, PhotoTile, photo};

const GLAZES: [[u8; 3]; 12] = [
    [235, 235, 230], // white
    [230, 220, 195], // cream
    [40, 70, 150],   // cobalt
    [60, 130, 100],  // green
    [190, 90, 50],   // terracotta
    [30, 30, 35],    // black
    [150, 190, 200], // pale blue
    [200, 180, 60],  // yellow
    [120, 40, 50],   // wine
    [110, 150, 150], // celadon
    [170, 170, 175], // grey
    [90, 160, 190],  // turquoise
];

const GROUTS: [[u8; 3]; 4] = [[200, 198, 190], [130, 128, 125], [60, 58, 56], [180, 165, 140]];

fn grout(albedo: [f32; 3]) -> Surface {
    Surface { albedo, specular: [0.02; 3], roughness: [0.9, 0.9], ..Surface::default() }
}

pub(crate) fn build(m: &mut Member) -> Result<MaterialMaps> {
    let g = m.pick(&GLAZES);
    let glaze = srgb(g[0], g[1], g[2]);
    let g2 = m.pick(&GLAZES);
    let glaze2 = srgb(g2[0], g2[1], g2[2]);
    let gr = m.pick(&GROUTS);
    let grout_col = srgb(gr[0], gr[1], gr[2]);
    let gloss = if m.chance(0.15) { m.range(0.25, 0.35) } else { m.range(0.03, 0.1) };
    let depth = m.range(1.5, 3.0);
    if m.index % 4 == 3 {
        return photo_member(m, glaze, grout_col, gloss, depth);
    }
    let layout = m.rng_index(10);
    let (tw, th) = match layout {
        0..=5 => {
            let s = m.range(12.0, 32.0);
            (s, s)
        }
        6..=8 => {
            let s = m.range(8.0, 14.0);
            (2.0 * s, s)
        }
        _ => {
            let s = m.range(6.0, 9.0);
            (s, s)
        }
    };
    let bond = layout >= 6 && m.chance(0.8);
    let cols = m.cells(tw, 1, 1);
    let rows = m.cells(th, 2, 2);
    let (tw, th) = (m.period / cols as f32, m.period / rows as f32);
    let grout_w = m.range(1.2, 2.4).min(tw * 0.25);
    let bevel = m.range(0.6, 1.5);
    let tilt = m.range(0.02, 0.06);
    let colour_var = m.range(0.02, 0.12);
    let two_tone = if m.chance(0.25) { 0.5 } else { 0.0 };
    let (seed, period) = (m.sub(10), m.period);
    m.maps(move |x, y| {
        let row = (y / th).floor();
        let shift = if bond && (row as i64).rem_euclid(2) == 1 { 0.5 * tw } else { 0.0 };
        let xs = x + shift;
        let col = (xs / tw).floor();
        let (lx, ly) = (xs - col * tw, y - row * th);
        let e = lx.min(tw - lx).min(ly).min(th - ly) - grout_w * 0.5;
        let sand = 0.12 * fbm(seed ^ 1, x, y, period, 1.0, 2, 0.5);
        if e <= 0.0 {
            return (-depth + sand, grout(vary(grout_col, 0.9 + sand, grout_col, 0.0)));
        }
        let id =
            hash2(seed, (col as i64).rem_euclid(cols as i64), (row as i64).rem_euclid(rows as i64));
        let u = |k| unit_k(id, k) * 2.0 - 1.0;
        let top = 0.2 * u(1)
            + tilt * (u(2) * (lx - tw * 0.5) + u(3) * (ly - th * 0.5))
            + 0.04 * fbm(seed ^ 2, x, y, period, 6.0, 2, 0.5);
        let t = (e / bevel).min(1.0);
        let prof = (1.0 - (1.0 - t) * (1.0 - t)).sqrt();
        let z = -depth + (depth + top) * prof;
        let base = if two_tone > 0.0 && unit_k(id, 4) < two_tone { glaze2 } else { glaze };
        let albedo = vary(base, 1.0 + colour_var * u(5), [0.5; 3], colour_var * 0.5 * (u(6) + 1.0));
        let r = gloss * (1.0 + 0.2 * u(7));
        (z, Surface { albedo, specular: [0.045; 3], roughness: [r, r], ..Surface::default() })
    })
}

/// Tiles whose grout follows the (bright) mortar lines of the brick photograph.
fn photo_member(
    m: &mut Member,
    glaze: [f32; 3],
    grout_col: [f32; 3],
    gloss: f32,
    depth: f32,
) -> Result<MaterialMaps> {
    let p = photo(PhotoName::Brick)?;
    let overlap = 40;
    let q = ((m.period * m.range(1.4, 2.0)).round() as usize).min(p.width - overlap - 1);
    let scale = q as f32 / m.period;
    let x0 = m.rng_index(p.width - q - overlap);
    let y0 = m.rng_index(p.height - q - overlap);
    let tile = PhotoTile::new(p, x0, y0, q, overlap)?;
    let smooth = tile.blurred(1);
    let (seed, period) = (m.sub(11), m.period);
    let colour_var = m.range(0.03, 0.1);
    m.maps(move |x, y| {
        let v = smooth.sample(x * scale, y * scale);
        let mortar = smoothstep(0.44, 0.56, v);
        let wave = 0.35 * fbm(seed, x, y, period, 24.0, 2, 0.5);
        let z = (1.0 - mortar) * wave - depth * mortar;
        if mortar > 0.5 {
            return (z, grout(grout_col));
        }
        let var = fbm(seed ^ 1, x, y, period, 16.0, 2, 0.5);
        let albedo = vary(glaze, 1.0 + colour_var * var, [0.5; 3], 0.0);
        (
            z,
            Surface {
                albedo,
                specular: [0.045; 3],
                roughness: [gloss, gloss],
                ..Surface::default()
            },
        )
    })
}
