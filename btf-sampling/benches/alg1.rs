//! Algorithm 1, naive (f64 SVD of `(I⊗M)U` per step) against fast (eigen-update of the
//! Gram matrix), side by side, on random ABTF models (p = 3) on the 151-direction dome
//! with `ns = 1369` pairs (`ns·9 = 12321` rows), one `BenchmarkId` per `k`.
//!
//! The basis is seeded uniform noise scaled to unit expected column norm, not
//! orthonormalised (a 205209×2048 QR would dominate the bench; κ and the step costs do
//! not depend on exact orthonormality). Each measured iteration is one step of a run that
//! goes on across iterations (the start is random, so early steps accept often:
//! accepted steps cost a rank-`2p²` GEMM update and, every few accepts, an `O(k³)`
//! re-diagonalisation). Sizes: `BTF_ALG1_BENCH_K=512,2048` (default).

#![allow(clippy::print_stderr)]

use std::sync::Arc;
use std::time::{Duration, Instant};

use btf_color::ModelChannel;
use btf_core::Sampling;
use btf_model::{ChannelModel, ModelKind};
use btf_sampling::PairRows;
use btf_sampling::alg1::{Alg1Method, Alg1Run};
use criterion::{
    BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main,
};
use ndarray::{Array1, Array2, ShapeBuilder};
use rand::{Rng, SeedableRng};

fn rows_for(k: usize) -> Arc<PairRows> {
    let dome = Sampling::ubo_dome151();
    let n = 9 * dome.len() * dome.len();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(k as u64);
    let scale = (3.0 / n as f64).sqrt() as f32;
    let mut u = Array2::<f32>::zeros((n, k).f());
    u.mapv_inplace(|_| rng.random_range(-scale..scale));
    let model = ChannelModel::new(
        ModelKind::Abtf { patch: 3 },
        ModelChannel::LogY,
        dome.clone(),
        dome,
        u,
        Array1::ones(k),
    )
    .unwrap_or_else(|e| panic!("model: {e}"));
    Arc::new(PairRows::new(&model))
}

fn bench(c: &mut Criterion) {
    let sizes: Vec<usize> = std::env::var("BTF_ALG1_BENCH_K")
        .unwrap_or_else(|_| "512,2048".into())
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect();
    let ns = 1369;
    let mut group = c.benchmark_group("alg1");
    // Flat: every sample runs the same number of steps, so each covers a like share of
    // the rebases (one per ~16 accepts) instead of the first samples seeing none.
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(12));
    group.throughput(Throughput::Elements(1));
    for k in sizes {
        let rows = rows_for(k);
        for (name, method) in [("naive", Alg1Method::Naive), ("fast", Alg1Method::Fast)] {
            let mut run =
                Alg1Run::new(rows.clone(), ns, 1, method).unwrap_or_else(|e| panic!("{e}"));
            group.bench_function(BenchmarkId::new(name, k), |b| {
                b.iter_custom(|iters| {
                    let start = Instant::now();
                    for _ in 0..iters {
                        run.step().unwrap_or_else(|e| panic!("{e}"));
                    }
                    start.elapsed()
                });
            });
            eprintln!(
                "alg1/{name}/{k}: {} steps run, {} accepted, κ = {:.6}",
                run.steps(),
                run.accepted(),
                run.kappa()
            );
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
