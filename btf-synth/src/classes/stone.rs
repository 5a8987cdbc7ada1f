//! Stone: fractal relief with mineral speckles, rough diffuse with a faint gloss. Kinds by
//! member: granite (1, 5, 12), sandstone (2, 11), slate (3, 10), a pebble conglomerate from
//! the gravel photo (4), basalt (6), marble (7), masonry from the brick photo (8),
//! limestone (9).

use super::{Member, srgb, to_linear, vary};
use crate::Result;
use crate::maps::{MaterialMaps, Surface};
use crate::noise::{Cell, fbm, lerp3, ridged, smoothstep, unit_k, worley};
use crate::photo::{PhotoName, PhotoTile, photo};

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Granite,
    Sandstone,
    Slate,
    Conglomerate,
    Basalt,
    Marble,
    Masonry,
    Limestone,
}

/// A mineral: albedo, roughness, probability weight.
type Mineral = ([f32; 3], f32, f32);

pub(crate) fn build(m: &mut Member) -> Result<MaterialMaps> {
    use Kind::*;
    let kind = [
        Granite,
        Sandstone,
        Slate,
        Conglomerate,
        Granite,
        Basalt,
        Marble,
        Masonry,
        Limestone,
        Slate,
        Sandstone,
        Granite,
    ][m.index - 1];
    match kind {
        Conglomerate => return conglomerate(m),
        Masonry => return masonry(m),
        _ => {}
    }
    let stone = Rock::new(m, kind);
    m.maps(move |x, y| stone.point(x, y))
}

/// A fractal-relief stone of minerals (every kind but the photographic ones).
struct Rock {
    kind: Kind,
    /// Relief amplitude, fbm feature size and gain.
    amp: f32,
    feature: f32,
    gain: f32,
    gloss: f32,
    minerals: Vec<Mineral>,
    /// The minerals' weights, summed.
    total: f32,
    /// Marble's vein colour.
    vein: [f32; 3],
    seed: u64,
    period: f32,
    grain_cells: usize,
    pore_cells: usize,
    /// Slate's terrace height.
    layers: f32,
}

impl Rock {
    /// Draws the parameters of `kind` (in the order the member's generator has always
    /// drawn them: the material depends on it).
    fn new(m: &mut Member, kind: Kind) -> Self {
        use Kind::*;
        let amp = match kind {
            Slate => m.range(1.5, 2.5),
            Marble => m.range(0.4, 0.9),
            Basalt => m.range(2.0, 3.5),
            _ => m.range(2.5, 4.5),
        };
        let feature = m.range(14.0, 32.0);
        let gain = m.range(0.45, 0.6);
        let grain = if kind == Granite { m.range(1.2, 2.8) } else { m.range(0.8, 2.2) };
        let gloss = match kind {
            Marble => m.range(0.12, 0.2),
            _ => m.range(0.35, 0.6),
        };
        let warm = m.range(0.0, 1.0);
        let minerals = minerals(kind, warm, gloss);
        let total: f32 = minerals.iter().map(|m| m.2).sum();
        let vein = srgb(60, 75, 70);
        let (seed, period) = (m.sub(8), m.period);
        let grain_cells = m.cells(grain, 1, 4);
        let pore_cells = m.rcells(3.0, 6.0, 1, 4);
        let layers = m.range(1.5, 3.0);
        Self {
            kind,
            amp,
            feature,
            gain,
            gloss,
            minerals,
            total,
            vein,
            seed,
            period,
            grain_cells,
            pore_cells,
            layers,
        }
    }

    /// Height and surface at `(x, y)`.
    fn point(&self, x: f32, y: f32) -> (f32, Surface) {
        let (kind, seed, period) = (self.kind, self.seed, self.period);
        let (z, cracks) = self.relief(x, y);
        let w = self.cell(seed ^ 4, x, y, self.grain_cells, 1.0);
        let mut pick = unit_k(w.id, 1) * self.total;
        let mut mineral = self.minerals[0];
        for mm in &self.minerals {
            if pick < mm.2 {
                mineral = *mm;
                break;
            }
            pick -= mm.2;
        }
        let mut albedo = vary(mineral.0, 0.9 + 0.2 * unit_k(w.id, 2), mineral.0, 0.0);
        if kind == Kind::Marble {
            let v = (0.15 * x + 0.05 * y + 5.0 * fbm(seed ^ 5, x, y, period, 24.0, 5, 0.55))
                .sin()
                .abs();
            let veins = 1.0 - smoothstep(0.0, 0.12, v);
            albedo = lerp3(albedo, self.vein, 0.8 * veins);
        }
        albedo = vary(albedo, 1.0 - 0.3 * smoothstep(0.75, 1.0, cracks), albedo, 0.0);
        let r = mineral.1 * if kind == Kind::Marble { 1.0 } else { self.gloss / 0.45 };
        (
            z,
            Surface {
                albedo,
                specular: [0.04; 3],
                roughness: [r.min(0.9), r.min(0.9)],
                ..Surface::default()
            },
        )
    }

    /// The Worley cell of `(x, y)` on a lattice of `cells` per tile.
    fn cell(&self, seed: u64, x: f32, y: f32, cells: usize, jitter: f32) -> Cell {
        let period = self.period;
        worley(seed, x * cells as f32 / period, y * cells as f32 / period, cells as i64, jitter)
    }

    /// Height at `(x, y)`, and the crack field (which also darkens the albedo).
    fn relief(&self, x: f32, y: f32) -> (f32, f32) {
        let (kind, seed, period, amp) = (self.kind, self.seed, self.period, self.amp);
        let mut z = amp * fbm(seed, x, y, period, self.feature, 6, self.gain);
        let cracks = ridged(seed ^ 1, x, y, period, self.feature * 0.7, 3, 0.5);
        z -= 0.35 * amp * smoothstep(0.75, 1.0, cracks);
        match kind {
            Kind::Slate => {
                // Cleavage terraces: quantised relief with soft risers.
                let layers = self.layers;
                let t = z / layers * 0.5;
                let f = t - t.floor();
                z = layers * 2.0 * (t.floor() + smoothstep(0.7, 1.0, f))
                    + 0.15 * fbm(seed ^ 2, x, y, period, 2.0, 2, 0.5);
            }
            Kind::Basalt | Kind::Limestone => {
                let w = self.cell(seed ^ 3, x, y, self.pore_cells, 0.9);
                let r = if kind == Kind::Basalt { 0.3 } else { 0.18 };
                z -= (if kind == Kind::Basalt { 1.4 } else { 0.7 })
                    * (1.0 - smoothstep(r * 0.6, r, w.f1));
            }
            _ => {}
        }
        (z, cracks)
    }
}

/// The minerals of `kind`; `warm` shifts the base colours toward red, marble takes `gloss`.
fn minerals(kind: Kind, warm: f32, gloss: f32) -> Vec<Mineral> {
    use Kind::*;
    match kind {
        Granite => vec![
            (srgb(200, 200, 196), 0.25, 0.35),
            (lerp3(srgb(210, 150, 130), srgb(220, 215, 205), warm), 0.45, 0.35),
            (srgb(20, 20, 22), 0.15, 0.2),
            (srgb(60, 70, 60), 0.3, 0.1),
        ],
        Sandstone => {
            let base = lerp3(srgb(200, 170, 120), srgb(170, 100, 70), warm);
            vec![
                (base, 0.7, 0.6),
                (vary(base, 0.85, base, 0.0), 0.7, 0.3),
                (srgb(235, 230, 215), 0.4, 0.1),
            ]
        }
        Slate => {
            let base = lerp3(srgb(60, 65, 72), srgb(70, 60, 55), warm);
            vec![(base, 0.5, 0.9), (vary(base, 1.4, base, 0.0), 0.15, 0.1)]
        }
        Basalt => vec![
            (srgb(50, 50, 52), 0.55, 0.8),
            (srgb(80, 70, 65), 0.5, 0.15),
            (srgb(140, 140, 130), 0.3, 0.05),
        ],
        Marble => {
            let base = lerp3(srgb(235, 232, 225), srgb(225, 215, 200), warm);
            vec![(base, gloss, 0.8), (vary(base, 0.92, base, 0.0), gloss, 0.2)]
        }
        _ => {
            let base = lerp3(srgb(215, 205, 180), srgb(200, 190, 170), warm);
            vec![
                (base, 0.6, 0.75),
                (srgb(180, 165, 140), 0.55, 0.2),
                (srgb(120, 110, 95), 0.5, 0.05),
            ]
        }
    }
}

/// Pebbles set in mortar, from the gravel photograph at a small scale.
fn conglomerate(m: &mut Member) -> Result<MaterialMaps> {
    let p = photo(PhotoName::Gravel)?;
    let overlap = 48;
    let q = ((m.period * m.range(3.0, 3.4)).round() as usize).min(p.width - overlap - 1);
    let scale = q as f32 / m.period;
    let x0 = m.rng_index(p.width - q - overlap);
    let y0 = m.rng_index(p.height - q - overlap);
    let tile = PhotoTile::new(p, x0, y0, q, overlap)?;
    let (lo, hi) = (tile.percentile(0.05), tile.percentile(0.95));
    let relief = m.range(2.5, 3.5);
    let tint = srgb(190, 175, 150);
    let matrix = srgb(150, 140, 125);
    m.maps(move |x, y| {
        let v = tile.sample(x * scale, y * scale);
        let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
        let stone = smoothstep(0.35, 0.6, t);
        let z = relief * (0.3 * t + 0.7 * stone * t);
        let albedo = lerp3(matrix, vary(tint, 0.5 + 1.0 * to_linear(v), tint, 0.0), stone);
        let r = 0.45 + 0.3 * (1.0 - stone);
        (z, Surface { albedo, specular: [0.04; 3], roughness: [r, r], ..Surface::default() })
    })
}

/// Dressed stone blocks in mortar, from the brick photograph (its mortar lines are bright).
fn masonry(m: &mut Member) -> Result<MaterialMaps> {
    let p = photo(PhotoName::Brick)?;
    let overlap = 40;
    let q = ((m.period * m.range(1.8, 2.4)).round() as usize).min(p.width - overlap - 1);
    let scale = q as f32 / m.period;
    let x0 = m.rng_index(p.width - q - overlap);
    let y0 = m.rng_index(p.height - q - overlap);
    let tile = PhotoTile::new(p, x0, y0, q, overlap)?;
    let (seed, period) = (m.sub(9), m.period);
    let face = lerp3(srgb(190, 170, 140), srgb(150, 150, 145), m.range(0.0, 1.0));
    let mortar_col = srgb(200, 195, 185);
    let relief = m.range(1.0, 2.0);
    let depth = m.range(1.5, 2.5);
    m.maps(move |x, y| {
        let v = tile.sample(x * scale, y * scale);
        let mortar = smoothstep(0.45, 0.58, v);
        let rough_face = relief * fbm(seed, x, y, period, 8.0, 5, 0.55);
        let z = (1.0 - mortar) * rough_face - depth * mortar
            + 0.1 * fbm(seed ^ 1, x, y, period, 1.0, 2, 0.5);
        let speck = 0.85 + 0.3 * (0.5 + 0.5 * fbm(seed ^ 2, x, y, period, 1.5, 2, 0.5));
        let albedo = lerp3(vary(face, speck, face, 0.0), mortar_col, mortar);
        (z, Surface { albedo, specular: [0.04; 3], roughness: [0.6, 0.6], ..Surface::default() })
    })
}
