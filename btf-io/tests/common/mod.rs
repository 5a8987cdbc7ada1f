//! Test helpers shared by the integration tests of btf-io: a seeded generator and small
//! synthetic BTFs.

#![allow(dead_code)]

use btf_io::{Btf, Limits, Sampling};

/// SplitMix64: a tiny seeded generator (tests must be reproducible).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A BTF of independent uniform values in [lo, hi).
#[allow(clippy::too_many_arguments)]
pub fn random_btf(
    w: usize,
    h: usize,
    channels: usize,
    lights: Sampling,
    views: Sampling,
    lo: f64,
    hi: f64,
    seed: u64,
) -> Btf {
    let names = if channels == 3 {
        Btf::rgb_names()
    } else {
        (0..channels).map(|c| format!("{}", 400 + 50 * c)).collect()
    };
    let mut btf = Btf::zeros(w, h, names, lights, views, &Limits::default()).unwrap();
    let mut rng = Rng::new(seed);
    for v in btf.data_mut() {
        *v = rng.uniform(lo, hi) as f32;
    }
    btf
}

/// A small light set (7 directions) and view set (4 directions): nV ≠ nL on purpose.
pub fn small_samplings() -> (Sampling, Sampling) {
    (Sampling::regular_hemisphere(1, 6), Sampling::regular_hemisphere(1, 3))
}

/// `offset + Σ_k s_k a_k(p) b_k(t)` with `a, b` uniform in [−1, 1): a matrix of rank
/// `1 + scales.len()` at most, as `[texel][pair]` values (f64).
pub fn low_rank(n: usize, m: usize, offset: f64, scales: &[f64], seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    let a: Vec<Vec<f64>> =
        scales.iter().map(|_| (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect()).collect();
    let b: Vec<Vec<f64>> =
        scales.iter().map(|_| (0..m).map(|_| rng.uniform(-1.0, 1.0)).collect()).collect();
    let mut out = vec![offset; n * m];
    for t in 0..m {
        for p in 0..n {
            for (k, s) in scales.iter().enumerate() {
                out[t * n + p] += s * a[k][p] * b[k][t];
            }
        }
    }
    out
}

/// Euclidean norm of one texel's ABRDF in one channel.
pub fn abrdf_norm(values: &[f32]) -> f64 {
    values.iter().map(|&v| (v as f64) * (v as f64)).sum::<f64>().sqrt()
}
