//! Fitting benchmarks: EM-PCA vs randomized vs exact SVD on a per-material data matrix
//! scaled to this machine (the paper's 205209×1764 ABTF matrix with the row count cut to
//! 4096, and a quarter-size problem), the backend GEMM at the same shapes for reference
//! (throughput in elements = flops, so criterion prints GFLOP/s), and the eigenspace merge.
//!
//! Besides the timings, the bench writes an accuracy table to stderr once per size: each
//! fitter's projection error against the exact truncated SVD's (Eckart–Young optimum).
//! Benches are binaries, not libraries, so the print lints are lifted here.
#![allow(clippy::print_stderr)]

use std::time::Instant;

use btf_model::{EigenSpace, EmPcaParams, Fitter, RandomizedSvdParams};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use ndarray::{Array2, ShapeBuilder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// (rows, columns, components).
const SIZES: [(usize, usize, usize); 2] = [(1024, 441, 50), (4096, 1764, 200)];

/// A seeded `n×m` matrix with a BTF-like spectrum: one dominant component (the data are
/// not centred, method.md §3) and a slowly decaying power law, `σ₀ = 30`,
/// `σ_i = (i + 1)^(−0.8)`, full rank.
fn data(n: usize, m: usize, seed: u64) -> Array2<f32> {
    let r = n.min(m);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut g = |rows: usize| {
        let a = Array2::<f32>::from_shape_simple_fn((rows, r).f(), || rng.sample(StandardNormal));
        btf_linalg::orthonormalize(a.view())
    };
    let (mut q1, q2) = (g(n), g(m));
    for (i, mut c) in q1.columns_mut().into_iter().enumerate() {
        c *= if i == 0 { 30.0 } else { (i as f32 + 1.0).powf(-0.8) };
    }
    btf_linalg::matmul(q1.view(), q2.t())
}

fn fitters() -> Vec<(String, Fitter)> {
    let mut v = vec![("em-pca".to_string(), Fitter::EmPca(EmPcaParams::default()))];
    for q in [1, 2, 3] {
        v.push((
            format!("randomized-q{q}"),
            Fitter::RandomizedSvd(RandomizedSvdParams { oversample: 10, power_iterations: q }),
        ));
    }
    v
}

/// The relative projection error of `d` on `u`, all in f64 (the f32 products would
/// limit it to ~0.1 % at these sizes, about the differences being measured).
fn error64(u: &Array2<f32>, d: &Array2<f64>) -> f64 {
    let u = u.mapv(f64::from);
    let c = btf_linalg::matmul(u.t(), d.view());
    let r = d - &btf_linalg::matmul(u.view(), c.view());
    (r.iter().map(|x| x * x).sum::<f64>() / d.iter().map(|x| x * x).sum::<f64>()).sqrt()
}

/// The Eckart–Young optimum from the f64 singular values, then each fitter's error.
fn accuracy_table(d: &Array2<f32>, k: usize) {
    let d64 = d.mapv(f64::from);
    let s = btf_linalg::singular_values(d64.view()).unwrap();
    let total: f64 = s.iter().map(|x| x * x).sum();
    let best = (s.iter().skip(k).map(|x| x * x).sum::<f64>() / total).sqrt();
    eprintln!(
        "accuracy {}×{} → {k}: optimum projection error {best:.6} (f64 SVD)",
        d.nrows(),
        d.ncols()
    );
    let mut all = fitters();
    all.push((
        "em-pca-tol1e-4".into(),
        Fitter::EmPca(EmPcaParams { tolerance: 1e-4, ..EmPcaParams::default() }),
    ));
    all.push(("exact".into(), Fitter::ExactSvd));
    for (name, fitter) in all {
        let t = Instant::now();
        let space = fitter.fit(d.view(), k, 1).unwrap();
        let secs = t.elapsed().as_secs_f64();
        let err = error64(&space.basis, &d64);
        let extra = match fitter {
            Fitter::EmPca(p) => {
                format!(", {} iterations", p.fit_with_report(d.view(), k, 1).unwrap().1.iterations)
            }
            _ => String::new(),
        };
        eprintln!(
            "  {name:>15}: {secs:.3} s, error {err:.6} ({:+.3} % vs optimum){extra}",
            100.0 * (err / best - 1.0)
        );
    }
}

fn bench_fit(c: &mut Criterion) {
    let mut group = c.benchmark_group("fit");
    group.sample_size(10);
    for (n, m, k) in SIZES {
        let d = data(n, m, 42);
        accuracy_table(&d, k);
        let id = format!("{n}x{m}->{k}");
        if n * m <= 1 << 20 {
            group.bench_with_input(BenchmarkId::new("exact", &id), &d, |b, d| {
                b.iter(|| Fitter::ExactSvd.fit(d.view(), k, 0).unwrap())
            });
        }
        for (name, fitter) in fitters() {
            group.bench_with_input(BenchmarkId::new(name, &id), &d, |b, d| {
                b.iter(|| fitter.fit(d.view(), k, 1).unwrap())
            });
        }
    }
    group.finish();
}

/// EM-PCA with 1 and 6 M-steps (tolerance 0): the difference over 5 is one iteration.
/// Its useful work is the two GEMMs `UᵀD` and `D·Q_C`, `4nmk` flops; the two thin QRs and
/// the f64 stopping check are overhead, so GFLOP/s = 4nmk / time is the hot path's rate
/// to compare with the `gemm` group.
fn bench_em_iteration(c: &mut Criterion) {
    let mut group = c.benchmark_group("em_pca_iterations");
    group.sample_size(10);
    for (n, m, k) in SIZES {
        let d = data(n, m, 42);
        let flops = (4 * n * m * k) as u64;
        eprintln!("EM-PCA iteration {n}×{m}→{k}: {flops} flops");
        for iters in [1usize, 6] {
            let p = EmPcaParams { max_iterations: iters, tolerance: 0.0 };
            group.bench_with_input(
                BenchmarkId::new(format!("{iters}-steps"), format!("{n}x{m}->{k}")),
                &d,
                |b, d| b.iter(|| p.fit(d.view(), k, 1).unwrap()),
            );
        }
    }
    group.finish();
}

/// The backend's GEMM at the EM-PCA shapes: `D·Cᵀ` (n×m·m×k) and `UᵀD` (k×n·n×m).
fn bench_gemm(c: &mut Criterion) {
    let mut group = c.benchmark_group("gemm");
    group.sample_size(10);
    for (n, m, k) in SIZES {
        let d = data(n, m, 42);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let ct = Array2::<f32>::from_shape_simple_fn((m, k).f(), || rng.sample(StandardNormal));
        let u = Array2::<f32>::from_shape_simple_fn((n, k).f(), || rng.sample(StandardNormal));
        group.throughput(Throughput::Elements((2 * n * m * k) as u64));
        let id = format!("{n}x{m}x{k}");
        group.bench_with_input(BenchmarkId::new("D*Ct", &id), &d, |b, d| {
            b.iter(|| btf_linalg::matmul(d.view(), ct.view()))
        });
        group.bench_with_input(BenchmarkId::new("Ut*D", &id), &d, |b, d| {
            b.iter(|| btf_linalg::matmul(u.t(), d.view()))
        });
    }
    group.finish();
}

/// Merging two 200-component models of 4096-row data, untruncated and truncated to 200.
fn bench_merge(c: &mut Criterion) {
    let mut group = c.benchmark_group("merge");
    group.sample_size(10);
    let (n, m, k) = (4096, 1764, 200);
    let fit = |seed| -> EigenSpace {
        Fitter::RandomizedSvd(RandomizedSvdParams::default())
            .fit(data(n, m, seed).view(), k, 1)
            .unwrap()
    };
    let (a, b) = (fit(1), fit(2));
    for keep in [200usize, 400] {
        group.bench_with_input(
            BenchmarkId::new(format!("keep{keep}"), format!("{n}x{k}+{n}x{k}")),
            &keep,
            |bch, &keep| bch.iter(|| a.merge(&b, keep).unwrap()),
        );
    }
    group.finish();
}

criterion_group!(benches, bench_gemm, bench_em_iteration, bench_fit, bench_merge);
criterion_main!(benches);
