//! Deterministic, periodic procedural noise: integer hashing, gradient noise, fBm and
//! Worley (cellular) noise. Every function is a pure function of its arguments, so maps can
//! be evaluated in any order on any thread and give bit-identical values.

/// SplitMix64 finaliser: a good 64-bit mixing function.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Hash of a seed and two lattice coordinates.
#[inline]
pub fn hash2(seed: u64, a: i64, b: i64) -> u64 {
    mix64(
        mix64(seed ^ (a as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
            ^ (b as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F),
    )
}

/// Hash of a seed and a string (FNV-1a then mixed), for deriving seeds from names.
pub fn hash_str(seed: u64, s: &str) -> u64 {
    let mut h = 0xCBF2_9CE4_8422_2325u64 ^ seed;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01B3);
    }
    mix64(h)
}

/// Uniform in `[0, 1)` from the top 24 bits of a hash.
#[inline]
pub fn unit(h: u64) -> f32 {
    (h >> 40) as f32 * (1.0 / 16_777_216.0)
}

/// `k`-th uniform in `[0, 1)` derived from one hash.
#[inline]
pub fn unit_k(h: u64, k: u64) -> f32 {
    unit(mix64(h ^ k.wrapping_mul(0xD6E8_FEB8_6659_FD93)))
}

/// `⌊x⌋` as an integer without a libm call (the baseline x86-64 target has no SSE4.1
/// `roundss`, so `f32::floor` is a function call in hot loops). Exact for |x| < 2³¹.
#[inline(always)]
pub fn floor_i(x: f32) -> i64 {
    let t = x as i64;
    t - ((t as f32) > x) as i64
}

/// Hermite smoothstep of `x` between `a` and `b` (0 below `a`, 1 above `b`).
#[inline]
pub fn smoothstep(a: f32, b: f32, x: f32) -> f32 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Linear interpolation.
#[inline]
pub fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}

/// Linear interpolation of colours.
#[inline]
pub fn lerp3(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    [lerp(a[0], b[0], t), lerp(a[1], b[1], t), lerp(a[2], b[2], t)]
}

/// Scales a colour.
#[inline]
pub fn scale3(a: [f32; 3], s: f32) -> [f32; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline]
fn fade(t: f32) -> f32 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// Periodic 2-D gradient noise (Perlin style), values roughly in `[-0.7, 0.7]`.
///
/// `(x, y)` are in lattice units; the lattice wraps with period `(px, py)` cells, so the
/// noise is periodic with that period.
pub fn gradient(seed: u64, x: f32, y: f32, px: i64, py: i64) -> f32 {
    let (ix, iy) = (floor_i(x), floor_i(y));
    let (tx, ty) = (x - ix as f32, y - iy as f32);
    let g = |cx: i64, cy: i64, dx: f32, dy: f32| {
        let h = hash2(seed, cx.rem_euclid(px), cy.rem_euclid(py));
        let a = unit(h) * std::f32::consts::TAU;
        let (s, c) = a.sin_cos();
        c * dx + s * dy
    };
    let n00 = g(ix, iy, tx, ty);
    let n10 = g(ix + 1, iy, tx - 1.0, ty);
    let n01 = g(ix, iy + 1, tx, ty - 1.0);
    let n11 = g(ix + 1, iy + 1, tx - 1.0, ty - 1.0);
    let (u, v) = (fade(tx), fade(ty));
    lerp(lerp(n00, n10, u), lerp(n01, n11, u), v)
}

/// Periodic noise over a tile of `period` texels: features about `feature` texels apart
/// (rounded so that an integer number of cells fits the tile). `(x, y)` in texels.
pub fn tile_noise(seed: u64, x: f32, y: f32, period: f32, feature: f32) -> f32 {
    let cells = (period / feature).round().max(1.0);
    let s = cells / period;
    gradient(seed, x * s, y * s, cells as i64, cells as i64)
}

/// Periodic anisotropic noise: features about `fx` texels apart along x and `fy` along y.
pub fn tile_noise_aniso(seed: u64, x: f32, y: f32, period: f32, fx: f32, fy: f32) -> f32 {
    let cx = (period / fx).round().max(1.0);
    let cy = (period / fy).round().max(1.0);
    gradient(seed, x * cx / period, y * cy / period, cx as i64, cy as i64)
}

/// Periodic fractional Brownian motion over a tile: `octaves` of [`tile_noise`] starting at
/// feature size `feature` texels, each octave half the size and `gain` times the amplitude.
/// Normalised so the result is roughly in `[-1, 1]`.
pub fn fbm(seed: u64, x: f32, y: f32, period: f32, feature: f32, octaves: u32, gain: f32) -> f32 {
    let (mut sum, mut amp, mut norm, mut f) = (0.0, 1.0, 0.0, feature);
    for o in 0..octaves {
        sum += amp * tile_noise(mix64(seed.wrapping_add(o as u64)), x, y, period, f.max(0.5));
        norm += amp;
        amp *= gain;
        f *= 0.5;
    }
    1.4 * sum / norm
}

/// Ridged fBm in `[0, 1]`: sharp crests where the noise crosses zero.
pub fn ridged(
    seed: u64,
    x: f32,
    y: f32,
    period: f32,
    feature: f32,
    octaves: u32,
    gain: f32,
) -> f32 {
    let (mut sum, mut amp, mut norm, mut f) = (0.0, 1.0, 0.0, feature);
    for o in 0..octaves {
        let n = tile_noise(mix64(seed.wrapping_add(o as u64)), x, y, period, f.max(0.5));
        let r = 1.0 - (n.abs() * 1.6).min(1.0);
        sum += amp * r * r;
        norm += amp;
        amp *= gain;
        f *= 0.5;
    }
    sum / norm
}

/// Result of a Worley (cellular) query.
#[derive(Debug, Clone, Copy)]
pub struct Cell {
    /// Distance to the nearest feature point, in cell units.
    pub f1: f32,
    /// Distance to the second nearest feature point, in cell units.
    pub f2: f32,
    /// Hash identifying the nearest cell (stable per cell, wraps with the period).
    pub id: u64,
    /// Offset from the nearest feature point to the query, in cell units.
    pub delta: [f32; 2],
}

/// Periodic Worley noise: one jittered feature point per cell of a `cells × cells` lattice
/// over the tile; `(x, y)` in cell units; `jitter` in `[0, 1]`.
pub fn worley(seed: u64, x: f32, y: f32, cells: i64, jitter: f32) -> Cell {
    worley2(seed, x, y, cells, cells, jitter)
}

/// Periodic Worley noise on a `cx × cy` lattice (cell units per axis; the caller scales
/// coordinates to make cells anisotropic in texels).
pub fn worley2(seed: u64, x: f32, y: f32, cx: i64, cy: i64, jitter: f32) -> Cell {
    let (ix, iy) = (floor_i(x), floor_i(y));
    let (cells_x, cells_y) = (cx, cy);
    let mut best = Cell { f1: f32::MAX, f2: f32::MAX, id: 0, delta: [0.0; 2] };
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (cx, cy) = (ix + dx, iy + dy);
            let h = hash2(seed, cx.rem_euclid(cells_x), cy.rem_euclid(cells_y));
            let px = cx as f32 + 0.5 + jitter * (unit_k(h, 1) - 0.5);
            let py = cy as f32 + 0.5 + jitter * (unit_k(h, 2) - 0.5);
            let (ddx, ddy) = (x - px, y - py);
            let d = (ddx * ddx + ddy * ddy).sqrt();
            if d < best.f1 {
                best.f2 = best.f1;
                best.f1 = d;
                best.id = h;
                best.delta = [ddx, ddy];
            } else if d < best.f2 {
                best.f2 = d;
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_periodic_and_bounded() {
        for i in 0..50 {
            let (x, y) = (i as f32 * 1.37, i as f32 * 2.11);
            let a = tile_noise(7, x, y, 64.0, 6.0);
            let b = tile_noise(7, x + 64.0, y - 128.0, 64.0, 6.0);
            // Same lattice cell and fractional position up to the rounding of x + 64 in f32.
            assert!((a - b).abs() < 1e-4, "{a} vs {b}");
            assert!(a.abs() <= 1.0);
            let f = fbm(3, x, y, 64.0, 8.0, 4, 0.5);
            assert!(f.abs() <= 1.5);
            let w = worley(5, x * 0.1, y * 0.1, 8, 0.9);
            let w2 = worley(5, x * 0.1 + 8.0, y * 0.1, 8, 0.9);
            assert_eq!(w.id, w2.id);
            assert!(w.f1 <= w.f2);
        }
    }
}
