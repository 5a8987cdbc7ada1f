//! Fitting benchmarks: EM-PCA vs randomized vs exact SVD on a per-material data matrix
//! scaled to this machine (the paper's 205209×1764 ABTF matrix with the row count cut to
//! 59049 and to 4096, and a quarter-size problem), the backend GEMM at the same shapes for reference
//! (throughput in elements = flops, so criterion prints GFLOP/s), and the eigenspace merge.
//!
//! Group `dfmf_fit`: [`fit_material`] of one DFMF material from its file, the
//! factored path (`FileSource`, which offers the stored factors) against the dense path (a
//! source that hides them: read, decode, fit), at 32×32 texels and the 81-direction UBO2003
//! sampling, with all and with 128 stored components per channel.
//!
//! Besides the timings, the bench writes a table to stderr once per size: each fitter's
//! projection error against the Eckart–Young optimum (f64 SVD), its best-of-3 time and the
//! rate of its large products next to the GEMM's, timed alternately in the same process
//! (minutes of work that a criterion filter does not skip: set `FIT_BENCH_NO_TABLE=1` to
//! leave it out, e.g. `FIT_BENCH_NO_TABLE=1 cargo bench -p btf-model --bench fit dfmf_fit`;
//! the test suite's pass over the benches skips it and the largest size).
//! Benches are binaries, not libraries, so the print lints are lifted here.
#![allow(clippy::print_stderr)]

use std::time::{Duration, Instant};

use btf_core::{Btf, ChannelFactors, DfmfFactors, MaterialSource, Metadata, Sampling};
use btf_io::{FileSource, ReadOptions};
use btf_model::{
    ClusterFitParams, EigenSpace, EmPcaParams, Fitter, ModelKind, RandomizedSvdParams, fit_material,
};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use ndarray::{Array1, Array2, ShapeBuilder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// (rows, columns, components): two small problems, and the ABTF shape of the UBO2003
/// 81-direction sampling (`9·81² = 59049` rows) with the paper's 1764 patches per
/// material and 200 components (the paper's 205209 rows are the 151-direction dome's).
const SIZES: [(usize, usize, usize); 3] = [(1024, 441, 50), (4096, 1764, 200), (59049, 1764, 200)];

/// Whether this is a benchmark run (`cargo bench` passes `--bench`) rather than the test
/// suite's single pass over every bench (`cargo test --all-targets`).
fn benchmarking() -> bool {
    std::env::args().any(|a| a == "--bench")
}

/// The sizes of this run: under `cargo test` only the two small ones (the large one is
/// minutes of work that proves nothing a small one does not).
fn sizes() -> &'static [(usize, usize, usize)] {
    if benchmarking() { &SIZES } else { &SIZES[..2] }
}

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

/// The fitters compared: the defaults, and the randomized SVD's neighbours.
fn fitters() -> Vec<(String, Fitter)> {
    let rnd =
        |q, os| Fitter::RandomizedSvd(RandomizedSvdParams { oversample: os, power_iterations: q });
    vec![
        ("em-pca".to_string(), Fitter::EmPca(EmPcaParams::default())),
        (
            "em-pca-tol1e-4".to_string(),
            Fitter::EmPca(EmPcaParams { tolerance: 1e-4, ..EmPcaParams::default() }),
        ),
        ("randomized".to_string(), Fitter::default()),
        ("randomized-q2-os10".to_string(), rnd(2, 10)),
        ("randomized-q2-os50".to_string(), rnd(2, 50)),
        ("randomized-q4-os20".to_string(), rnd(4, 20)),
    ]
}

/// The relative projection error of `d` on `u`, all in f64 (the f32 products would
/// limit it to ~0.1 % at these sizes, about the differences being measured).
fn error64(u: &Array2<f32>, d: &Array2<f64>) -> f64 {
    let u = u.mapv(f64::from);
    let c = btf_linalg::matmul(u.t(), d.view());
    let r = d - &btf_linalg::matmul(u.view(), c.view());
    (r.iter().map(|x| x * x).sum::<f64>() / d.iter().map(|x| x * x).sum::<f64>()).sqrt()
}

/// Shortest of `runs` timings (the least disturbed one on a shared machine).
fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("runs >= 1"))
}

/// Flops of the large products a fitter does (QRs and small SVDs not counted):
/// randomized `(2 + 2q)·2nml`, EM-PCA `(4t + 2)·nmk` for `t` iterations.
fn useful_flops(fitter: &Fitter, n: usize, m: usize, k: usize, iterations: usize) -> Option<f64> {
    let (n, m, k) = (n as f64, m as f64, k as f64);
    match fitter {
        Fitter::RandomizedSvd(p) => {
            let l = (k + p.oversample as f64).min(m);
            Some((2.0 + 2.0 * p.power_iterations as f64) * 2.0 * n * m * l)
        }
        Fitter::EmPca(_) => Some((4.0 * iterations as f64 + 2.0) * n * m * k),
        Fitter::ExactSvd => None,
    }
}

/// The Eckart–Young optimum from the f64 singular values, then each fitter's error, its
/// best-of-3 time, and the rate of its large products next to the backend GEMM's
/// (`D·B`, n×m·m×k, best of 5, timed in between so both see the same machine load).
fn accuracy_table(d: &Array2<f32>, k: usize) {
    let (n, m) = d.dim();
    let d64 = d.mapv(f64::from);
    let s = btf_linalg::singular_values(d64.view()).unwrap();
    let total: f64 = s.iter().map(|x| x * x).sum();
    let best = (s.iter().skip(k).map(|x| x * x).sum::<f64>() / total).sqrt();
    let b = data(m, k, 3);
    // The GEMM at its best: the faster of the two output layouts (D·B and (BᵀDᵀ)ᵀ).
    let gemm = || {
        let (t, _) = best_of(5, || btf_linalg::matmul(d.view(), b.view()));
        let (t_row, _) = best_of(5, || btf_linalg::matmul(b.t(), d.t()));
        2.0 * (n * m * k) as f64 / t.min(t_row) / 1e9
    };
    eprintln!("accuracy {n}×{m} → {k}: optimum projection error {best:.6} (f64 SVD)");
    let mut all = fitters();
    all.push(("exact".into(), Fitter::ExactSvd));
    for (name, fitter) in all {
        let gemm_before = gemm();
        let (secs, space) = best_of(3, || fitter.fit(d.view(), k, 1).unwrap());
        let gemm_rate = gemm_before.max(gemm());
        let err = error64(&space.basis, &d64);
        let iterations = match fitter {
            Fitter::EmPca(p) => p.fit_with_report(d.view(), k, 1).unwrap().1.iterations,
            _ => 0,
        };
        let rate = useful_flops(&fitter, n, m, k, iterations)
            .map(|f| {
                format!(
                    ", {:.1} GFLOP/s = {:.0} % of GEMM {gemm_rate:.1}",
                    f / secs / 1e9,
                    100.0 * f / secs / 1e9 / gemm_rate
                )
            })
            .unwrap_or_default();
        let its = if iterations > 0 { format!(", {iterations} iterations") } else { String::new() };
        eprintln!(
            "  {name:>19}: {secs:.3} s, error {err:.6} ({:+.3} % vs optimum){its}{rate}",
            100.0 * (err / best - 1.0)
        );
    }
}

fn bench_fit(c: &mut Criterion) {
    let mut group = c.benchmark_group("fit");
    group.sample_size(10);
    for &(n, m, k) in sizes() {
        let d = data(n, m, 42);
        if benchmarking() && std::env::var_os("FIT_BENCH_NO_TABLE").is_none() {
            accuracy_table(&d, k);
        }
        let id = format!("{n}x{m}->{k}");
        if n * m <= 1 << 20 {
            group.bench_with_input(BenchmarkId::new("exact", &id), &d, |b, d| {
                b.iter(|| Fitter::ExactSvd.fit(d.view(), k, 0).unwrap())
            });
        }
        // The defaults and the previous randomized default; the others only in the table.
        for (name, fitter) in fitters()
            .into_iter()
            .filter(|(n, _)| ["em-pca", "randomized", "randomized-q2-os10"].contains(&n.as_str()))
        {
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
    for &(n, m, k) in sizes() {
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

/// The backend's GEMM at the EM-PCA shapes: `D·Cᵀ` (n×m·m×k, written column- and
/// row-major) and `UᵀD` (k×n·n×m).
fn bench_gemm(c: &mut Criterion) {
    let mut group = c.benchmark_group("gemm");
    group.sample_size(10);
    for &(n, m, k) in sizes() {
        let d = data(n, m, 42);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let ct = Array2::<f32>::from_shape_simple_fn((m, k).f(), || rng.sample(StandardNormal));
        let u = Array2::<f32>::from_shape_simple_fn((n, k).f(), || rng.sample(StandardNormal));
        group.throughput(Throughput::Elements((2 * n * m * k) as u64));
        let id = format!("{n}x{m}x{k}");
        group.bench_with_input(BenchmarkId::new("D*Ct", &id), &d, |b, d| {
            b.iter(|| btf_linalg::matmul(d.view(), ct.view()))
        });
        group.bench_with_input(BenchmarkId::new("D*Ct-row-major", &id), &d, |b, d| {
            b.iter(|| btf_linalg::matmul(ct.t(), d.t()))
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

/// A seeded DFMF material of `w×w` texels at the UBO2003 81-direction sampling with `k`
/// components per channel, as factors: Gaussian `U` (entries `N(0, 1/n)`) and `SxV`
/// columns scaled by a power law `27·(i+1)^(−0.8)`, so the model-11 values are about
/// `N(0, 0.5²)`; log Y gets a constant first component (offset −2).
fn dfmf_material(w: usize, k: usize, seed: u64) -> DfmfFactors {
    let s = Sampling::ubo2003_81();
    let (n, m) = (s.len() * s.len(), w * w);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let planes = (0..3)
        .map(|c| {
            let sigma: Vec<f32> = (0..k).map(|i| 27.0 * (i as f32 + 1.0).powf(-0.8)).collect();
            let mut u = Array2::<f32>::from_shape_simple_fn((n, k).f(), || {
                rng.sample::<f32, _>(StandardNormal) / (n as f32).sqrt()
            });
            let mut sxv = Array2::<f32>::from_shape_simple_fn((m, k).f(), || {
                rng.sample::<f32, _>(StandardNormal)
            });
            for (mut col, &sg) in sxv.columns_mut().into_iter().zip(&sigma) {
                col *= sg;
            }
            if c == 0 {
                u.column_mut(0).fill(1.0 / (n as f32).sqrt());
                sxv.column_mut(0).fill(-2.0 * (n as f32).sqrt());
            }
            ChannelFactors { s: Array1::from(sigma), u, sxv }
        })
        .collect();
    DfmfFactors {
        width: w,
        height: w,
        channels: Btf::rgb_names(),
        lights: s.clone(),
        views: s,
        metadata: Metadata::default(),
        color_model: btf_color::ColorModel::YlogUdivYVdivY,
        planes,
    }
}

/// A source that hides the factors of the files it reads: the dense path.
struct Dense(FileSource);

impl MaterialSource for Dense {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn name(&self, index: usize) -> String {
        self.0.name(index)
    }
    fn load(&self, index: usize) -> btf_core::Result<Btf> {
        self.0.load(index)
    }
}

/// `fit_material` end to end from the file (reading included), default parameters
/// (components 200/100/100, the randomized SVD) except the kind; 32×32 texels,
/// n = 81² = 6561 direction pairs, K = 1024 (all components) and K = 128 stored.
fn bench_dfmf_fit(c: &mut Criterion) {
    let mut group = c.benchmark_group("dfmf_fit");
    // Seconds per iteration: the minimum of 10 samples, a short warm-up.
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    let dir = tempfile::tempdir().expect("a temporary folder");
    let w = 32;
    for k in [1024usize, 128] {
        let path = dir.path().join(format!("k{k}.btf"));
        btf_io::write_dfmf_factors(&path, &dfmf_material(w, k, 11)).expect("write the material");
        let factored = FileSource::new(vec![path.clone()], ReadOptions::default());
        let dense = Dense(FileSource::new(vec![path], ReadOptions::default()));
        for kind in [ModelKind::Abrdf, ModelKind::Abtf { patch: 3 }] {
            let params = ClusterFitParams::new(kind);
            let label = match kind {
                ModelKind::Abrdf => "abrdf",
                ModelKind::Abtf { .. } => "abtf3",
            };
            let id = format!("{label}-{w}x{w}-ubo81-K{k}");
            group.bench_function(BenchmarkId::new("factored", &id), |b| {
                b.iter(|| fit_material(&factored, 0, &params).expect("factored fit"))
            });
            group.bench_function(BenchmarkId::new("dense", &id), |b| {
                b.iter(|| fit_material(&dense, 0, &params).expect("dense fit"))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_gemm, bench_em_iteration, bench_fit, bench_merge, bench_dfmf_fit);
criterion_main!(benches);
