//! Reconstruction of one material channel: ABTF p = 3 on a hemisphere sampling of 28
//! directions (n = 784 pairs, n' = 7056), k = 256, twice the minimum pair count
//! (58 pairs, 522 rows). Reported: building the operator (SVD of MU), the blended
//! reconstruction of whole textures (texels/s), and the two products per batch
//! (coefficients `P B̃`, reconstruction `U C`) as FLOP/s next to a square GEMM of the
//! same backend, all in one run.

use btf_color::ModelChannel;
use btf_core::{NoProgress, Sampling};
use btf_model::{ChannelModel, LinearModel, ModelKind};
use btf_recon::{DEFAULT_BATCH_BYTES, PatchGrid, Reconstructor};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use ndarray::{Array1, Array2, ShapeBuilder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

const PATCH: usize = 3;
const K: usize = 256;

fn gaussian(rows: usize, cols: usize, rng: &mut ChaCha8Rng) -> Array2<f32> {
    Array2::from_shape_fn((rows, cols).f(), |_| rng.sample::<f32, _>(StandardNormal))
}

fn setup() -> (ChannelModel, Vec<(usize, usize)>) {
    let s = Sampling::regular_hemisphere(3, 12);
    let n = s.len() * s.len();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let basis = btf_linalg::orthonormalize(gaussian(PATCH * PATCH * n, K, &mut rng).view());
    let sv = Array1::from_shape_fn(K, |j| 0.99f32.powi(j as i32));
    let model = ChannelModel::new(
        ModelKind::Abtf { patch: PATCH },
        ModelChannel::LogY,
        s.clone(),
        s.clone(),
        basis,
        sv,
    )
    .unwrap();
    let ns = 2 * K.div_ceil(PATCH * PATCH);
    let nl = s.len();
    let pairs = (0..ns).map(|i| (i * 7919) % n).map(|r| (r % nl, r / nl)).collect::<Vec<_>>();
    (model, pairs)
}

fn bench(c: &mut Criterion) {
    let (model, pairs) = setup();
    let ns = pairs.len();
    let n = model.lights().len() * model.views().len();
    let mut group = c.benchmark_group("reconstruct");
    group.sample_size(10);

    group.bench_function(
        BenchmarkId::new("operator_svd", format!("{}x{K}", PATCH * PATCH * ns)),
        |b| b.iter(|| Reconstructor::pseudo_inverse(&model, &pairs, None).unwrap()),
    );

    let rec = Reconstructor::pseudo_inverse(&model, &pairs, None).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for side in [16usize, 32] {
        let grid = PatchGrid::new(side, side, PATCH).unwrap();
        let measured: Vec<f32> =
            (0..side * side * ns).map(|_| rng.sample::<f32, _>(StandardNormal)).collect();
        let mut out = vec![0.0f32; side * side * n];
        group.throughput(Throughput::Elements((side * side) as u64));
        group.bench_function(BenchmarkId::new("texture_texels", format!("{side}x{side}")), |b| {
            b.iter(|| {
                rec.reconstruct_into(&measured, grid, &mut out, DEFAULT_BATCH_BYTES, &NoProgress)
                    .unwrap()
            })
        });
    }

    // One batch of 900 patch columns (a whole 32×32 texture), FLOP counted as 2mnk.
    let cols = 900;
    let gathered = gaussian(PATCH * PATCH * ns, cols, &mut rng);
    let coefs = rec.coefficients(gathered.view());
    group.throughput(Throughput::Elements((2 * K * PATCH * PATCH * ns * cols) as u64));
    group.bench_function(
        BenchmarkId::new("gemm_coefficients_flop", format!("{K}x{}x{cols}", PATCH * PATCH * ns)),
        |b| b.iter(|| rec.coefficients(gathered.view())),
    );
    let rows = PATCH * PATCH * n;
    group.throughput(Throughput::Elements((2 * rows * K * cols) as u64));
    group.bench_function(
        BenchmarkId::new("gemm_reconstruction_flop", format!("{rows}x{K}x{cols}")),
        |b| b.iter(|| btf_linalg::matmul(model.basis(), coefs.view())),
    );
    let sq = 1024;
    let a = gaussian(sq, sq, &mut rng);
    let bm = gaussian(sq, sq, &mut rng);
    group.throughput(Throughput::Elements((2 * sq * sq * sq) as u64));
    group.bench_function(BenchmarkId::new("gemm_square_flop", sq), |b| {
        b.iter(|| btf_linalg::matmul(a.view(), bm.view()))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
