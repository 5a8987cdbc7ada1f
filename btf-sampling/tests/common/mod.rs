//! Test models: random orthonormal bases on small samplings.
#![allow(dead_code)]

use btf_color::ModelChannel;
use btf_core::Sampling;
use btf_model::{ChannelModel, ModelKind};
use ndarray::{Array1, Array2, ShapeBuilder};
use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A model whose basis is the Q factor of a seeded uniform random matrix: orthonormal
/// columns, no structure a strategy could exploit beyond the random row norms.
pub fn random_model(kind: ModelKind, sampling: Sampling, k: usize, seed: u64) -> ChannelModel {
    let n = kind.texels_per_column() * sampling.len() * sampling.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut a = Array2::<f64>::zeros((n, k).f());
    a.mapv_inplace(|_| rng.random_range(-1.0..1.0));
    let q = btf_linalg::orthonormalize(a.view());
    let basis = q.mapv(|x| x as f32);
    let sv = Array1::from_iter((0..k).map(|i| (k - i) as f32));
    ChannelModel::new(kind, ModelChannel::LogY, sampling.clone(), sampling, basis, sv).unwrap()
}

/// The small hemisphere of the task: `Sampling::regular_hemisphere(3, 8)`.
pub fn hemi() -> Sampling {
    Sampling::regular_hemisphere(3, 8)
}
