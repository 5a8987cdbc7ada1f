//! Carpet: cut pile (1, 5, 9, 12), shag (2, 6, 10), loop pile (4, 8) and grass-photo pile
//! (3, 7, 11). Tall tufts with deep gaps, saturated rough diffuse, fibre sheen.

use super::{Member, srgb, to_linear, vary};
use crate::Result;
use crate::maps::{MaterialMaps, Surface};
use crate::noise::{fbm, hash2, unit_k};
use crate::photo::{PhotoName, PhotoTile, photo};

const PALETTE: [[u8; 3]; 12] = [
    [160, 20, 35],
    [30, 50, 150],
    [30, 100, 45],
    [90, 30, 110],
    [200, 90, 20],
    [20, 110, 110],
    [200, 150, 30],
    [70, 70, 78],
    [190, 170, 130],
    [110, 20, 40],
    [40, 160, 170],
    [170, 30, 110],
];

fn fibre(albedo: [f32; 3], tangent: f32, sheen: f32) -> Surface {
    Surface {
        albedo,
        specular: [0.03; 3],
        roughness: [0.35, 0.8],
        tangent,
        coat: [0.0, 0.1],
        sheen: [albedo[0].sqrt() * sheen, albedo[1].sqrt() * sheen, albedo[2].sqrt() * sheen],
    }
}

pub(crate) fn build(m: &mut Member) -> Result<MaterialMaps> {
    let c = m.pick(&PALETTE);
    let base = srgb(c[0], c[1], c[2]);
    let c2 = m.pick(&PALETTE);
    let second = srgb(c2[0], c2[1], c2[2]);
    let heather = if m.chance(0.4) { m.range(0.05, 0.25) } else { 0.0 };
    let sheen = m.range(0.1, 0.25);
    match m.index {
        3 | 7 | 11 => photo_member(m, base, sheen),
        4 | 8 => loop_pile(m, base, second, heather, sheen),
        2 | 6 | 10 => tufts(m, base, second, heather, sheen, true),
        _ => tufts(m, base, second, heather, sheen, false),
    }
}

/// Cut pile or shag: a jittered lattice of tufts, each a steep dome of fibres.
fn tufts(
    m: &mut Member,
    base: [f32; 3],
    second: [f32; 3],
    heather: f32,
    sheen: f32,
    shag: bool,
) -> Result<MaterialMaps> {
    let spacing = if shag { m.range(5.0, 7.0) } else { m.range(3.2, 4.5) };
    let cells = m.cells(spacing, 1, 4);
    let cell = m.period / cells as f32;
    let height = if shag { m.range(7.0, 10.0) } else { m.range(5.0, 8.0) };
    let radius = if shag { m.range(0.7, 0.85) } else { m.range(0.6, 0.75) };
    let expo = if shag { 0.45 } else { 0.25 };
    let var = m.range(0.08, 0.25);
    let (period, seed) = (m.period, m.sub(3));
    let n = cells as i64;
    m.maps(move |x, y| {
        let (u, v) = (x / cell, y / cell);
        let (iu, iv) = (u.floor() as i64, v.floor() as i64);
        let mut best: Option<(f32, u64, f32, f32)> = None;
        for dj in -2..=2 {
            for di in -2..=2 {
                let (ci, cj) = (iu + di, iv + dj);
                let id = hash2(seed, ci.rem_euclid(n), cj.rem_euclid(n));
                let cx = ci as f32 + 0.5 + 0.7 * (unit_k(id, 1) - 0.5);
                let cy = cj as f32 + 0.5 + 0.7 * (unit_k(id, 2) - 0.5);
                let r = radius * (0.85 + 0.3 * unit_k(id, 3));
                let (du, dv) = (u - cx, v - cy);
                let d2 = (du * du + dv * dv) / (r * r);
                if d2 < 1.0 {
                    let h = height * (1.0 - var + 2.0 * var * unit_k(id, 4));
                    let z = h * (1.0 - d2).powf(expo);
                    if best.is_none_or(|b| z > b.0) {
                        best = Some((z, id, d2, dv.atan2(du)));
                    }
                }
            }
        }
        let fib = fbm(seed ^ 9, x, y, period, 1.0, 2, 0.5);
        match best {
            Some((z, id, d2, ang)) => {
                let t = if unit_k(id, 5) < heather { 1.0 } else { 0.15 * unit_k(id, 6) };
                let albedo = vary(base, 0.85 + 0.3 * unit_k(id, 7) + 0.1 * fib, second, t);
                let z = z * (1.0 + 0.08 * fib * (1.0 - d2));
                (z, fibre(albedo, ang, sheen))
            }
            None => (0.0, fibre(vary(base, 0.5, second, 0.0), 0.0, sheen)),
        }
    })
}

/// Loop pile (Berber): rows of yarn loops along x, with flecks.
fn loop_pile(
    m: &mut Member,
    base: [f32; 3],
    second: [f32; 3],
    heather: f32,
    sheen: f32,
) -> Result<MaterialMaps> {
    let rows = m.rcells(4.0, 5.5, 2, 4);
    let loops = m.rcells(3.5, 5.0, 1, 4);
    let (sr, sl) = (m.period / rows as f32, m.period / loops as f32);
    let height = m.range(4.0, 6.0);
    let width = m.range(0.75, 0.92);
    let flecks = m.range(0.1, 0.3).max(heather);
    let (period, seed) = (m.period, m.sub(4));
    m.maps(move |x, y| {
        let j = (y / sr).floor();
        let b = y / sr - j - 0.5;
        let shift = if (j as i64).rem_euclid(2) == 1 { 0.5 } else { 0.0 };
        let i = (x / sl + shift).floor();
        let a = x / sl + shift - i - 0.5;
        let id =
            hash2(seed, (i as i64).rem_euclid(loops as i64), (j as i64).rem_euclid(rows as i64));
        let across = (b / (width * 0.5)).abs();
        let fib = fbm(seed ^ 3, x, y, period, 1.0, 2, 0.5);
        if across < 1.0 {
            let prof = (1.0 - across * across).sqrt();
            let arch = 0.55 + 0.45 * (std::f32::consts::TAU * a).cos();
            let h = height * (0.8 + 0.4 * unit_k(id, 1));
            let z = h * arch * prof * (1.0 + 0.12 * fib);
            let f = unit_k(id, 2);
            let albedo = if f < flecks * 0.5 {
                vary(second, 0.8, base, 0.2)
            } else if f < flecks {
                vary(base, 0.45, second, 0.0)
            } else {
                vary(base, 0.9 + 0.2 * unit_k(id, 3) + 0.1 * fib, second, 0.05)
            };
            (z, fibre(albedo, 0.0, sheen))
        } else {
            (0.0, fibre(vary(base, 0.45, second, 0.0), 0.0, sheen))
        }
    })
}

/// Pile from the grass photograph: bright blades are tall fibres; the tangent follows the
/// blades (perpendicular to the brightness gradient).
fn photo_member(m: &mut Member, base: [f32; 3], sheen: f32) -> Result<MaterialMaps> {
    let p = photo(PhotoName::Grass)?;
    let overlap = 40;
    let scale = m.range(1.3, 1.8);
    let q = ((m.period * scale).round() as usize).min(p.width - overlap - 1);
    let scale = q as f32 / m.period;
    let x0 = m.rng_index(p.width - q - overlap);
    let y0 = m.rng_index(p.height - q - overlap);
    let tile = PhotoTile::new(p, x0, y0, q, overlap)?;
    let smooth = tile.blurred(1);
    let (lo, hi) = (smooth.percentile(0.02), smooth.percentile(0.98));
    let relief = m.range(4.5, 7.0);
    m.maps(move |x, y| {
        let (px, py) = (x * scale, y * scale);
        let t = ((smooth.sample(px, py) - lo) / (hi - lo)).clamp(0.0, 1.0);
        let gx = smooth.sample(px + 1.0, py) - smooth.sample(px - 1.0, py);
        let gy = smooth.sample(px, py + 1.0) - smooth.sample(px, py - 1.0);
        let raw = to_linear(tile.sample(px, py));
        let albedo = vary(base, 0.4 + 1.2 * raw, base, 0.0);
        (relief * t.powf(1.5), fibre(albedo, gy.atan2(gx) + std::f32::consts::FRAC_PI_2, sheen))
    })
}
