//! What does not depend on the view: per (hit point, light) the shadowed diffuse term and
//! the light's microfacet shadowing, and per (view, light) the half vector and Fresnel
//! weight shared by all texels.

use std::f32::consts::{PI, TAU};

use rayon::prelude::*;

use super::bounce::Bounce;
use super::{HitData, Lobes, dot};
use crate::noise::{floor_i, smoothstep};

/// How the lights are shadowed at the hit points.
pub(super) struct Shadowing<'a> {
    /// `K` horizon elevations per hit point.
    pub(super) horizons: &'a [f32],
    pub(super) k_az: usize,
    /// Half-width of the penumbra (radians); `None` without cast shadows.
    pub(super) penumbra: Option<f32>,
}

/// Per (hit point, light): `[diffuse R, G, B, G1(l)·V, (coat G1·V), (E_direct)] × lights`,
/// `lobes.stride()` rows of `lights.len()` per point. `points` are the grid indices
/// (`nx` wide) of the hit points `hit_data` describes.
pub(super) fn light_table(
    hit_data: &[HitData],
    points: &[u32],
    nx: usize,
    lights: &[[f32; 3]],
    shadowing: &Shadowing,
    bounce: Option<&Bounce>,
    lobes: Lobes,
) -> Vec<f32> {
    let (nl, k_az, stride) = (lights.len(), shadowing.k_az, lobes.stride());
    let light_az: Vec<(f32, f32)> = lights
        .iter()
        .map(|l| {
            let az = l[1].atan2(l[0]).rem_euclid(TAU) / TAU * k_az as f32;
            (az, l[2].clamp(-1.0, 1.0).asin())
        })
        .collect();
    let mut table = vec![0f32; points.len() * stride * nl];
    table.par_chunks_mut(stride * nl).enumerate().for_each(|(p, row)| {
        let hd = &hit_data[p];
        let g = points[p] as usize;
        let hor = &shadowing.horizons[p * k_az..(p + 1) * k_az];
        let (gx, gy) = ((g % nx) as f32, (g / nx) as f32);
        for (l, ld) in lights.iter().enumerate() {
            let vis = if let Some(pen) = shadowing.penumbra {
                let (az, elev) = light_az[l];
                let k0 = (floor_i(az) as usize) % k_az;
                let k1 = (k0 + 1) % k_az;
                let w = az - floor_i(az) as f32;
                let e = hor[k0] * (1.0 - w) + hor[k1] * w;
                smoothstep(e - pen, e + pen, elev)
            } else {
                1.0
            };
            let ln = dot(*ld, hd.n);
            let direct = ln.max(0.0) * vis;
            let mut diff = [0f32; 3];
            let indirect = bounce.map(|b| b.sample(l, gx, gy));
            for c in 0..3 {
                let ind = indirect.map_or(0.0, |i| i[c] * hd.occlusion);
                diff[c] = hd.albedo[c] / PI * (direct + ind);
                row[c * nl + l] = diff[c];
            }
            let (gs, gc) = if ln > 1e-4 && vis > 0.0 {
                let lt = dot(*ld, hd.t);
                let lb = dot(*ld, hd.b);
                let ln2 = ln * ln;
                let lam =
                    ((1.0 + (lt * lt * hd.a2[0] + lb * lb * hd.a2[1]) / ln2).sqrt() - 1.0) * 0.5;
                let lamc = ((1.0 + (1.0 - ln2) * hd.coat_a2 / ln2).sqrt() - 1.0) * 0.5;
                (vis / (1.0 + lam), vis / (1.0 + lamc))
            } else {
                (0.0, 0.0)
            };
            row[3 * nl + l] = gs;
            let mut k = 4;
            if lobes.coat {
                row[k * nl + l] = gc;
                k += 1;
            }
            if lobes.sheen {
                row[k * nl + l] = direct;
            }
        }
    });
    table
}

/// Per (view, light): half vector and Schlick weight `(1 − l·h)⁵`, as four rows of
/// `lights.len()` per view.
pub(super) fn half_vectors(lights: &[[f32; 3]], views: &[[f32; 3]]) -> Vec<f32> {
    let nl = lights.len();
    let mut halves = vec![0f32; views.len() * 4 * nl];
    halves.par_chunks_mut(4 * nl).enumerate().for_each(|(v, out)| {
        let o = views[v];
        for (l, ld) in lights.iter().enumerate() {
            let h = [ld[0] + o[0], ld[1] + o[1], ld[2] + o[2]];
            let len = dot(h, h).sqrt();
            let h = if len > 1e-6 { [h[0] / len, h[1] / len, h[2] / len] } else { [0.0, 0.0, 1.0] };
            let lh = dot(*ld, h).clamp(0.0, 1.0);
            out[l] = h[0];
            out[nl + l] = h[1];
            out[2 * nl + l] = h[2];
            out[3 * nl + l] = (1.0 - lh).powi(5);
        }
    });
    halves
}
