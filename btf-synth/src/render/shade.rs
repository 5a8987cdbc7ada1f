//! The shading pass, parallel over texels: per view, the lobes for all lights in one
//! vectorisable loop, averaged over the footprint's sub-samples, then sensor noise.

use std::f32::consts::TAU;
use std::sync::atomic::{AtomicBool, Ordering};

use btf_core::{Btf, Flow, Progress};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::{HitData, Lobes, SensorNoise, dot};
use crate::noise::hash2;

/// Everything the shading loop reads.
pub(super) struct Kernel<'a> {
    pub(super) nl: usize,
    pub(super) nv: usize,
    pub(super) ns: usize,
    pub(super) stride: usize,
    pub(super) hits: &'a [u32],
    pub(super) hit_data: &'a [HitData],
    pub(super) table: &'a [f32],
    pub(super) halves: &'a [f32],
    pub(super) view_dirs: &'a [[f32; 3]],
}

impl Kernel<'_> {
    fn texel<const COAT: bool, const SHEEN: bool>(
        &self,
        texel: usize,
        acc: &mut [f32],
        out: [&mut [f32]; 3],
    ) {
        let nl = self.nl;
        let inv_ns = 1.0 / self.ns as f32;
        let [out_r, out_g, out_b] = out;
        for v in 0..self.nv {
            acc.fill(0.0);
            let (ar, rest) = acc.split_at_mut(nl);
            let (ag, ab) = rest.split_at_mut(nl);
            let ab = &mut ab[..nl];
            let hv = &self.halves[v * 4 * nl..(v + 1) * 4 * nl];
            let (hx, hy, hz, fw) =
                (&hv[..nl], &hv[nl..2 * nl], &hv[2 * nl..3 * nl], &hv[3 * nl..4 * nl]);
            let o = self.view_dirs[v];
            for j in 0..self.ns {
                let p = self.hits[(texel * self.nv + v) * self.ns + j] as usize;
                let hd = &self.hit_data[p];
                let row = &self.table[p * self.stride * nl..(p + 1) * self.stride * nl];
                let (dr, dg, db, gs) =
                    (&row[..nl], &row[nl..2 * nl], &row[2 * nl..3 * nl], &row[3 * nl..4 * nl]);
                let gc = if COAT { &row[4 * nl..5 * nl] } else { gs };
                let ed = if SHEEN {
                    let k = 4 + COAT as usize;
                    &row[k * nl..(k + 1) * nl]
                } else {
                    gs
                };
                let on = dot(o, hd.n);
                let (g1o, g1oc) = if on > 1e-3 {
                    let ot = dot(o, hd.t);
                    let ob = dot(o, hd.b);
                    let on2 = on * on;
                    let lam = ((1.0 + (ot * ot * hd.a2[0] + ob * ob * hd.a2[1]) / on2).sqrt()
                        - 1.0)
                        * 0.5;
                    let lamc = ((1.0 + (1.0 - on2) * hd.coat_a2 / on2).sqrt() - 1.0) * 0.5;
                    (1.0 / ((1.0 + lam) * 4.0 * on), hd.coat_w / ((1.0 + lamc) * 4.0 * on))
                } else {
                    (0.0, 0.0)
                };
                let sv = (1.0 - on.clamp(0.0, 1.0)).powi(3);
                let [t0, t1, t2] = hd.t;
                let [b0, b1, b2] = hd.b;
                let [n0, n1, n2] = hd.n;
                let [axi, ayi] = hd.ai2;
                let sdn = hd.dnorm * g1o;
                let [f0r, f0g, f0b] = hd.f0;
                let [f9r, f9g, f9b] = [hd.f90[0] - f0r, hd.f90[1] - f0g, hd.f90[2] - f0b];
                let cdn = hd.coat_norm * g1oc;
                let cai = 1.0 / hd.coat_a2;
                let [shr, shg, shb] = [hd.sheen[0] * sv, hd.sheen[1] * sv, hd.sheen[2] * sv];
                // Equal lengths let the compiler drop bounds checks and vectorise.
                assert!(
                    hx.len() == nl
                        && hy.len() == nl
                        && hz.len() == nl
                        && fw.len() == nl
                        && dr.len() == nl
                        && dg.len() == nl
                        && db.len() == nl
                        && gs.len() == nl
                        && gc.len() == nl
                        && ed.len() == nl
                        && ar.len() == nl
                        && ag.len() == nl
                        && ab.len() == nl
                );
                for l in 0..nl {
                    let (x, y, z) = (hx[l], hy[l], hz[l]);
                    let ht = x * t0 + y * t1 + z * t2;
                    let hb = x * b0 + y * b1 + z * b2;
                    let hn = x * n0 + y * n1 + z * n2;
                    let q = ht * ht * axi + hb * hb * ayi + hn * hn;
                    let d = if hn > 0.0 { sdn / (q * q) } else { 0.0 };
                    let s = d * gs[l];
                    let w = fw[l];
                    let mut vr = dr[l] + s * (f0r + f9r * w);
                    let mut vg = dg[l] + s * (f0g + f9g * w);
                    let mut vb = db[l] + s * (f0b + f9b * w);
                    if COAT {
                        let hn2 = hn * hn;
                        let qc = hn2 + (1.0 - hn2) * cai;
                        // A select on one division vectorises; a branch around the whole
                        // product did not.
                        let dc = if hn > 0.0 { cdn / (qc * qc) } else { 0.0 };
                        let c = dc * gc[l] * (0.04 + 0.96 * w);
                        vr += c;
                        vg += c;
                        vb += c;
                    }
                    if SHEEN {
                        let e = ed[l];
                        vr += shr * e;
                        vg += shg * e;
                        vb += shb * e;
                    }
                    ar[l] += vr;
                    ag[l] += vg;
                    ab[l] += vb;
                }
            }
            let range = v * nl..(v + 1) * nl;
            for (o, a) in out_r[range.clone()].iter_mut().zip(ar.iter()) {
                *o = a * inv_ns;
            }
            for (o, a) in out_g[range.clone()].iter_mut().zip(ag.iter()) {
                *o = a * inv_ns;
            }
            for (o, a) in out_b[range].iter_mut().zip(ab.iter()) {
                *o = a * inv_ns;
            }
        }
    }
}

/// Adds seeded shot and read noise to one texel's three ABRDFs.
fn add_noise(noise: &SensorNoise, texel: usize, out: [&mut [f32]; 3]) {
    let mut rng = ChaCha8Rng::seed_from_u64(hash2(noise.seed, texel as i64, 0x005E_450F));
    let mut spare: Option<f32> = None;
    let mut gauss = move || {
        if let Some(z) = spare.take() {
            return z;
        }
        let u1: f32 = rng.random::<f32>().max(1e-12);
        let u2: f32 = rng.random::<f32>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (TAU * u2).sin_cos();
        spare = Some(r * s);
        r * c
    };
    for ch in out {
        for v in ch.iter_mut() {
            let sigma = (noise.shot * v.max(0.0) + noise.read * noise.read).sqrt();
            *v += sigma * gauss();
        }
    }
}

/// Shades every texel of `btf` (its three channel planes) with `kernel`, adding `noise`;
/// `false` when `progress` asked to stop (the remaining texels are left as they were).
pub(super) fn shade(
    btf: &mut Btf,
    kernel: &Kernel,
    lobes: Lobes,
    noise: Option<SensorNoise>,
    progress: &dyn Progress,
) -> bool {
    let nl = kernel.nl;
    let n_pairs = nl * kernel.nv;
    let texels = btf.width() * btf.height();
    let plane = texels * n_pairs;
    let cancelled = AtomicBool::new(false);
    progress.begin("rendering texels", texels as u64);
    {
        let data = btf.data_mut();
        let (r, rest) = data.split_at_mut(plane);
        let (g, b) = rest.split_at_mut(plane);
        r.par_chunks_mut(n_pairs)
            .zip(g.par_chunks_mut(n_pairs))
            .zip(b.par_chunks_mut(n_pairs))
            .enumerate()
            .for_each_init(
                || vec![0f32; 3 * nl],
                |acc, (texel, ((or, og), ob))| {
                    if cancelled.load(Ordering::Relaxed) {
                        return;
                    }
                    match (lobes.coat, lobes.sheen) {
                        (false, false) => kernel.texel::<false, false>(texel, acc, [or, og, ob]),
                        (true, false) => kernel.texel::<true, false>(texel, acc, [or, og, ob]),
                        (false, true) => kernel.texel::<false, true>(texel, acc, [or, og, ob]),
                        (true, true) => kernel.texel::<true, true>(texel, acc, [or, og, ob]),
                    }
                    if let Some(noise) = noise {
                        add_noise(&noise, texel, [or, og, ob]);
                    }
                    if progress.advance(1) == Flow::Stop {
                        cancelled.store(true, Ordering::Relaxed);
                    }
                },
            );
    }
    progress.finish();
    !cancelled.load(Ordering::Relaxed)
}
