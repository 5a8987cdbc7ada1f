//! Benchmarks of the linear-algebra edge on the project's shapes.
//!
//! * GEMM f32, the EM-PCA step on a 4096-row block: `A·B` (4096×1764)·(1764×200) and
//!   `Aᵀ·Y` (4096×1764)ᵀ·(4096×200), through `btf_linalg::matmul` (faer by default,
//!   system OpenBLAS with `--features openblas`) against ndarray's own `.dot()`
//!   (matrixmultiply; BLAS as well when the `openblas` feature turns ndarray's `blas` on).
//!   Throughput is in FLOP (`2·m·k·n`), so criterion's "elem/s" reads as FLOP/s.
//! * Thin SVD 4096×400 f32, singular values 2048×512 f32, symmetric eigen 512² f64.
//!
//! Inputs are uniform in [-1, 1), column-major, from a fixed seed.
//! Run: `MATMUL_NUM_THREADS=2 cargo bench -p btf-linalg -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use ndarray::{Array2, ShapeBuilder};

/// The GEMM backend behind `btf_linalg::matmul` in this build.
const BACKEND: &str = if cfg!(feature = "openblas") { "openblas" } else { "faer" };
/// What ndarray's `.dot()` runs in this build.
const NDARRAY: &str =
    if cfg!(feature = "openblas") { "ndarray_dot_blas" } else { "ndarray_dot_matrixmultiply" };

/// Uniform [-1, 1) column-major matrix from a SplitMix64 stream.
fn random(m: usize, n: usize, seed: u64) -> Array2<f32> {
    let mut state = seed;
    Array2::from_shape_simple_fn((m, n).f(), || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    })
}

fn gemm(c: &mut Criterion) {
    let (m, k, n) = (4096, 1764, 200);
    let a = random(m, k, 1);
    let b = random(k, n, 2);
    let y = random(m, n, 3);
    let flops = 2 * (m * k * n) as u64;
    let mut group = c.benchmark_group("gemm_f32");
    group.sample_size(10);
    group.throughput(Throughput::Elements(flops));
    let ab = format!("AB_{m}x{k}x{n}");
    let aty = format!("AtY_{m}x{k}x{n}");
    group.bench_function(BenchmarkId::new(BACKEND, &ab), |bch| {
        bch.iter(|| black_box(btf_linalg::matmul(a.view(), b.view())))
    });
    group.bench_function(BenchmarkId::new(NDARRAY, &ab), |bch| bch.iter(|| black_box(a.dot(&b))));
    group.bench_function(BenchmarkId::new(BACKEND, &aty), |bch| {
        bch.iter(|| black_box(btf_linalg::matmul(a.t(), y.view())))
    });
    group.bench_function(BenchmarkId::new(NDARRAY, &aty), |bch| {
        bch.iter(|| black_box(a.t().dot(&y)))
    });
    group.finish();
}

fn decompositions(c: &mut Criterion) {
    let mut group = c.benchmark_group("decomp");
    group.sample_size(10);

    let (m, n) = (4096, 400);
    let a = random(m, n, 4);
    group.bench_function(BenchmarkId::new("thin_svd_f32", format!("{m}x{n}")), |bch| {
        bch.iter(|| black_box(btf_linalg::thin_svd(a.view()).unwrap()))
    });

    let (m, n) = (2048, 512);
    let a = random(m, n, 5);
    group.bench_function(BenchmarkId::new("singular_values_f32", format!("{m}x{n}")), |bch| {
        bch.iter(|| black_box(btf_linalg::singular_values(a.view()).unwrap()))
    });

    let n = 512;
    let g = random(n, n, 6).mapv(f64::from);
    let sym = &g + &g.t();
    group.bench_function(BenchmarkId::new("symmetric_eigen_f64", format!("{n}x{n}")), |bch| {
        bch.iter(|| black_box(btf_linalg::symmetric_eigen(sym.view()).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, gemm, decompositions);
criterion_main!(benches);
