//! Ray marching in the periodic height field: the camera ray to the first surface point it
//! meets, and the horizon seen from a grid point in one azimuth.

use crate::maps::HeightField;
use crate::noise::floor_i;

/// Maximum height per block of `B × B` grid cells (including the samples on the blocks'
/// far edges, which bilinear interpolation inside the block reads), for skipping empty space.
pub(super) struct BlockMax {
    b: usize,
    bx: usize,
    by: usize,
    max: Vec<f32>,
}

impl BlockMax {
    const B: usize = 8;

    pub(super) fn new(hf: &HeightField) -> Self {
        let b = Self::B;
        let (bx, by) = (hf.grid_width().div_ceil(b), hf.grid_height().div_ceil(b));
        let mut max = vec![f32::NEG_INFINITY; bx * by];
        for j in 0..by {
            for i in 0..bx {
                let mut m = f32::NEG_INFINITY;
                for y in j * b..=(j + 1) * b {
                    for x in i * b..=(i + 1) * b {
                        m = m.max(hf.at(x as i64, y as i64));
                    }
                }
                max[j * bx + i] = m;
            }
        }
        BlockMax { b, bx, by, max }
    }
}

/// Traces the camera ray through grid position `(x0, y0)` on the reference plane toward the
/// camera direction `o` (unit, `o_z > 0`) and returns the grid position of the first surface
/// point it meets coming from the camera. `zmin`, `zmax` bound the heights.
///
/// The ray is marched downward from the highest point of the relief in steps of one grid
/// cell horizontally; the crossing is refined with the Illinois variant of regula falsi.
pub fn trace_view_ray(
    hf: &HeightField,
    x0: f32,
    y0: f32,
    o: [f32; 3],
    zmin: f32,
    zmax: f32,
) -> (f32, f32) {
    trace(hf, None, x0, y0, o, zmin, zmax)
}

/// [`trace_view_ray`], skipping blocks whose highest point lies below the ray.
pub(super) fn trace(
    hf: &HeightField,
    blocks: Option<&BlockMax>,
    x0: f32,
    y0: f32,
    o: [f32; 3],
    zmin: f32,
    zmax: f32,
) -> (f32, f32) {
    let res = hf.res() as f32;
    let (sx, sy) = (o[0] / o[2] * res, o[1] / o[2] * res);
    let horiz = (sx * sx + sy * sy).sqrt();
    if horiz < 1e-6 {
        return (x0, y0);
    }
    let f = |z: f32| z - hf.sample_grid(x0 + z * sx, y0 + z * sy);
    let step = (1.0 / horiz).min(zmax - zmin).max(1e-4);
    let (mut za, mut fa) = (zmax, f(zmax));
    loop {
        let mut zb = (za - step).max(zmin);
        if let Some(bm) = blocks {
            // Above the block's highest point: jump to where the ray leaves the block or
            // comes down to that height, whichever is first.
            let (x, y) = (x0 + za * sx, y0 + za * sy);
            let (fx, fy) = (floor_i(x), floor_i(y));
            let b = bm.b as i64;
            let (ix, iy) = (fx.div_euclid(b), fy.div_euclid(b));
            let m = bm.max[(iy.rem_euclid(bm.by as i64) as usize) * bm.bx
                + ix.rem_euclid(bm.bx as i64) as usize];
            if za > m {
                let exit = |p: f32, s: f32, i: i64| {
                    if s > 1e-9 {
                        (p - (i * b) as f32) / s
                    } else if s < -1e-9 {
                        (((i + 1) * b) as f32 - p) / -s
                    } else {
                        f32::INFINITY
                    }
                };
                let dz = exit(x, sx, ix).min(exit(y, sy, iy)) + 0.05 / horiz;
                zb = (za - dz.min(za - m).max(step.min(0.5 / horiz))).max(zmin);
            }
        }
        let fb = f(zb);
        if fb <= 0.0 || zb <= zmin {
            // Root between za (fa > 0) and zb (fb ≤ 0).
            let (mut a, mut b, mut fa, mut fb) = (za, zb, fa, fb);
            let mut side = 0;
            for _ in 0..6 {
                if (fa - fb).abs() < 1e-9 {
                    break;
                }
                let z = (a * fb - b * fa) / (fb - fa);
                let fz = f(z);
                if fz > 0.0 {
                    a = z;
                    fa = fz;
                    if side == 1 {
                        fb *= 0.5;
                    }
                    side = 1;
                } else {
                    b = z;
                    fb = fz;
                    if side == -1 {
                        fa *= 0.5;
                    }
                    side = -1;
                }
            }
            let z = if fb.abs() < fa.abs() { b } else { a };
            return (x0 + z * sx, y0 + z * sy);
        }
        za = zb;
        fa = fb;
    }
}

/// Elevation angle (radians) of the horizon seen from grid point `(gx, gy)` in azimuth
/// direction `(c, s)` (unit, grid axes). The march stops when no farther point can rise
/// above `max(horizon, floor_tan)`.
pub fn horizon_elevation(
    hf: &HeightField,
    gx: f32,
    gy: f32,
    c: f32,
    s: f32,
    hmax: f32,
    floor_tan: f32,
) -> f32 {
    let res = hf.res() as f32;
    let h0 = hf.sample_grid(gx, gy);
    let rise = (hmax - h0) * res;
    let limit = (hf.grid_width().max(hf.grid_height())) as f32;
    let mut best = -1.0f32;
    let mut t = 0.5f32;
    while t < limit {
        let h = hf.sample_grid(gx + t * c, gy + t * s);
        best = best.max((h - h0) * res / t);
        if rise / t <= best.max(floor_tan) {
            break;
        }
        t += (0.06 * t).max(0.5);
    }
    best.atan()
}
