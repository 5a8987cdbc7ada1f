//! Gravel: stones several texels high on dark ground; members 3, 7, 11 from the photo.

use std::f32::consts::TAU;

use super::{Member, srgb, to_linear, vary};
use crate::Result;
use crate::maps::{MaterialMaps, Surface};
use crate::noise::{fbm, hash2, unit_k, worley};
use crate::photo::{PhotoName, PhotoTile, photo};

/// One stone: an irregular ellipsoidal cap.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stone {
    /// Centre in cell units.
    pub c: [f32; 2],
    /// Semi-axes in cell units.
    pub r: [f32; 2],
    /// Orientation cos, sin.
    pub rot: [f32; 2],
    /// Height of the cap in texels and how much of it is buried.
    pub h: f32,
    pub bury: f32,
    /// Outline harmonics (amplitude, phase) for k = 2, 3, 5.
    pub harm: [[f32; 2]; 3],
    /// Hash for colour and detail.
    pub id: u64,
}

/// A periodic lattice of stones, one per cell, searched in a 5×5 neighbourhood.
pub(crate) struct StoneField {
    pub cells: usize,
    pub cell: f32,
    pub stones: Vec<Stone>,
    pub exponent: f32,
    pub reach: f32,
}

impl StoneField {
    /// `radius` and `height_ratio` are means; `angular` scales the outline irregularity.
    pub fn new(
        m: &Member,
        seed: u64,
        cells: usize,
        radius: f32,
        height_ratio: f32,
        angular: f32,
        exponent: f32,
    ) -> Self {
        let cell = m.period / cells as f32;
        let mut stones = Vec::with_capacity(cells * cells);
        let mut reach: f32 = 0.0;
        for j in 0..cells {
            for i in 0..cells {
                let id = hash2(seed, i as i64, j as i64);
                let u = |k| unit_k(id, k);
                let r = radius * (0.6 + 0.75 * u(3) * u(3) + 0.2 * u(14));
                let aspect = 0.6 + 0.4 * u(4);
                let a = TAU * u(5);
                let harm = [
                    [angular * (0.3 + 0.7 * u(8)), TAU * u(9)],
                    [angular * 0.7 * u(10), TAU * u(11)],
                    [angular * 0.4 * u(12), TAU * u(13)],
                ];
                let h = height_ratio * r * cell * (0.7 + 0.6 * u(6));
                stones.push(Stone {
                    c: [i as f32 + 0.5 + 0.8 * (u(1) - 0.5), j as f32 + 0.5 + 0.8 * (u(2) - 0.5)],
                    r: [r, r * aspect],
                    rot: [a.cos(), a.sin()],
                    h,
                    bury: 0.25 * h * u(7),
                    harm,
                    id,
                });
                reach = reach.max(r * (1.0 + angular * 1.4));
            }
        }
        StoneField { cells, cell, stones, exponent, reach }
    }

    /// Highest stone surface at texel coordinates: height (texels), stone, normalised
    /// radial distance² (0 at the centre, 1 at the rim).
    pub fn eval(&self, x: f32, y: f32) -> Option<(f32, &Stone, f32)> {
        let (u, v) = (x / self.cell, y / self.cell);
        let (iu, iv) = (u.floor() as i64, v.floor() as i64);
        let n = self.cells as i64;
        let mut best: Option<(f32, &Stone, f32)> = None;
        for dj in -2..=2 {
            for di in -2..=2 {
                let (ci, cj) = (iu + di, iv + dj);
                let s = &self.stones[(cj.rem_euclid(n) * n + ci.rem_euclid(n)) as usize];
                // Stone centre in this (possibly wrapped) copy of the cell.
                let cx = s.c[0] + (ci - ci.rem_euclid(n)) as f32;
                let cy = s.c[1] + (cj - cj.rem_euclid(n)) as f32;
                let (du, dv) = (u - cx, v - cy);
                if du * du + dv * dv > self.reach * self.reach {
                    continue;
                }
                let a = du * s.rot[0] + dv * s.rot[1];
                let b = -du * s.rot[1] + dv * s.rot[0];
                let ang = b.atan2(a);
                let irr = 1.0
                    + s.harm[0][0] * (2.0 * ang + s.harm[0][1]).sin()
                    + s.harm[1][0] * (3.0 * ang + s.harm[1][1]).sin()
                    + s.harm[2][0] * (5.0 * ang + s.harm[2][1]).sin();
                let d2 = ((a / s.r[0]).powi(2) + (b / s.r[1]).powi(2)) * irr * irr;
                if d2 < 1.0 {
                    let z = s.h * (1.0 - d2).powf(self.exponent) - s.bury;
                    if best.is_none_or(|(bz, _, _)| z > bz) {
                        best = Some((z, s, d2));
                    }
                }
            }
        }
        best
    }
}

const PALETTE: [[u8; 3]; 10] = [
    [128, 124, 118], // grey
    [150, 140, 125], // warm grey
    [105, 100, 95],  // dark grey
    [165, 135, 105], // tan
    [185, 180, 170], // light grey
    [80, 78, 76],    // basalt
    [160, 125, 90],  // ochre brown
    [120, 118, 105], // olive grey
    [135, 105, 85],  // reddish brown
    [200, 190, 175], // quartz
];

pub(crate) fn build(m: &mut Member) -> Result<MaterialMaps> {
    if m.index % 4 == 3 {
        return photo_member(m);
    }
    let cell = m.range(6.5, 11.0);
    let cells = m.cells(cell, 1, 2);
    let radius = m.range(0.6, 0.75);
    let height_ratio = m.range(0.5, 0.8);
    let angular = m.range(0.1, 0.3);
    let exponent = m.range(0.35, 0.6);
    let field = StoneField::new(m, m.sub(1), cells, radius, height_ratio, angular, exponent);
    let ncol = 2 + m.rng_index(3);
    let cols: Vec<[f32; 3]> = (0..ncol)
        .map(|_| {
            let c = m.pick(&PALETTE);
            srgb(c[0], c[1], c[2])
        })
        .collect();
    let ground = vary(srgb(70, 62, 52), m.range(0.6, 1.0), srgb(50, 50, 50), 0.5);
    let gloss = m.range(0.3, 0.6);
    let bright_var = m.range(0.25, 0.5);
    let (period, seed) = (m.period, m.sub(2));
    let grit_cells = m.cells(1.6, 1, 4);
    m.maps(move |x, y| {
        let grit = worley(
            seed ^ 3,
            x * grit_cells as f32 / period,
            y * grit_cells as f32 / period,
            grit_cells as i64,
            1.0,
        );
        let g = -0.5
            + 0.25 * fbm(seed, x, y, period, 6.0, 3, 0.5)
            + 0.5 * (1.0 - (grit.f1 * grit.f1 * 2.0).min(1.0));
        match field.eval(x, y) {
            Some((z, s, d2)) if z > g => {
                let u = |k| unit_k(s.id, k);
                let bump = 0.18 * fbm(seed ^ s.id, x, y, period, 2.5, 3, 0.6);
                let base = cols[(s.id % cols.len() as u64) as usize];
                let speck = 1.0
                    + 0.3 * fbm(seed ^ 77, x, y, period, 1.2, 2, 0.6)
                    + 0.15 * fbm(seed ^ s.id, x, y, period, 5.0, 2, 0.5);
                let b = (1.0 - bright_var + 2.0 * bright_var * u(20)) * speck * (1.0 - 0.15 * d2);
                let albedo = vary(base, b, [0.3, 0.3, 0.3], 0.2 * u(21));
                let r = gloss * (0.7 + 0.6 * u(22));
                (
                    z + bump * (1.0 - d2),
                    Surface {
                        albedo,
                        specular: [0.04; 3],
                        roughness: [r, r],
                        ..Surface::default()
                    },
                )
            }
            _ => {
                let n = 0.6 + 0.6 * unit_k(grit.id, 1) * (1.0 - grit.f1.min(1.0));
                (
                    g,
                    Surface {
                        albedo: [ground[0] * n, ground[1] * n, ground[2] * n],
                        specular: [0.02; 3],
                        roughness: [0.9, 0.9],
                        ..Surface::default()
                    },
                )
            }
        }
    })
}

/// Gravel from the photograph: brightness as height (stone tops are lit in the photo, gaps
/// dark), albedo from the photo tinted per member.
fn photo_member(m: &mut Member) -> Result<MaterialMaps> {
    let p = photo(PhotoName::Gravel)?;
    let overlap = 48;
    let scale = m.range(2.0, 2.8);
    let q = ((m.period * scale).round() as usize).min(p.width - overlap - 1);
    let scale = q as f32 / m.period;
    let x0 = m.rng_index(p.width - q - overlap);
    let y0 = m.rng_index(p.height - q - overlap);
    let tile = PhotoTile::new(p, x0, y0, q, overlap)?;
    let smooth = tile.blurred(1);
    let (lo, hi) = (smooth.percentile(0.02), smooth.percentile(0.98));
    let relief = m.range(4.0, 6.0);
    let c = m.pick(&PALETTE);
    let tint = srgb(c[0], c[1], c[2]);
    let gloss = m.range(0.35, 0.6);
    m.maps(move |x, y| {
        let t = ((smooth.sample(x * scale, y * scale) - lo) / (hi - lo)).clamp(0.0, 1.0);
        let raw = to_linear(tile.sample(x * scale, y * scale));
        let a = (0.3 + 1.2 * raw).min(1.6);
        let albedo = [(tint[0] * a).min(0.9), (tint[1] * a).min(0.9), (tint[2] * a).min(0.9)];
        let r = gloss + 0.4 * (1.0 - t);
        (
            relief * t.powf(1.3),
            Surface { albedo, specular: [0.04; 3], roughness: [r, r], ..Surface::default() },
        )
    })
}
