//! Decoding a DFMF crop to f32 against the matrix product it is.
//!
//! A 151×151-direction DFMF (the UBO2014 dome, n = 22801 pairs) with K = 64 components per
//! channel and a 64×64 texture; decoding a crop of `c×c` texels is, per channel,
//! `U (n×K) · SxV_cropᵀ (K×c²)`: 2·n·K·c² flops. Throughput is reported in flops (so
//! "Gelem/s" reads as GFLOP/s), next to `btf_linalg::matmul` of the same three products on
//! f32 matrices already in memory. `read_raw` stops after the products; `read_rgb` adds
//! the colour model 11 inverse (one exp per value, O(n·c²), no K factor).

use std::hint::black_box;
use std::path::Path;

use btf_io::{ChannelFactors, Crop, DfmfFactors, Metadata, ReadOptions, Sampling};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use ndarray::{Array1, Array2};

const K: usize = 64;
const SIDE: usize = 64;

/// SplitMix64, seeded: the same file on every run.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f32, hi: f32) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 40) as f32 / (1u64 << 24) as f32)
    }
}

/// Model-11-like factors: orthonormal-scale `U` entries, `SxV` decaying with k.
fn factors(n: usize, m: usize, seed: u64) -> Vec<ChannelFactors> {
    let mut rng = Rng(seed);
    let scale = 1.0 / (n as f32).sqrt();
    (0..3)
        .map(|_| ChannelFactors {
            s: Array1::from_shape_fn(K, |k| 100.0 / (k + 1) as f32),
            u: Array2::from_shape_fn((n, K), |_| rng.uniform(-2.0, 2.0) * scale),
            sxv: Array2::from_shape_fn((m, K), |(_, k)| {
                rng.uniform(-1.0, 1.0) * 20.0 / (k + 1) as f32
            }),
        })
        .collect()
}

fn write_file(path: &Path, planes: Vec<ChannelFactors>) {
    let dome = Sampling::ubo_dome151();
    let f = DfmfFactors {
        width: SIDE,
        height: SIDE,
        channels: vec!["R".into(), "G".into(), "B".into()],
        lights: dome.clone(),
        views: dome,
        metadata: Metadata::default(),
        color_model: btf_color::ColorModel::YlogUdivYVdivY,
        planes,
    };
    btf_io::write_dfmf_factors(path, &f).expect("bench file written");
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("dome151_k64.btf");
    let n = 151 * 151;
    let planes = factors(n, SIDE * SIDE, 7);
    // The GEMM reference uses the same factors as f32 matrices in memory.
    let us: Vec<Array2<f32>> = planes.iter().map(|p| p.u.clone()).collect();
    let sxvs: Vec<Array2<f32>> = planes.iter().map(|p| p.sxv.clone()).collect();
    write_file(&path, planes);

    let mut group = c.benchmark_group("dfmf_decode");
    group.sample_size(10);
    for crop in [16usize, 32] {
        let texels = crop * crop;
        let flops = 3 * 2 * n * K * texels;
        group.throughput(Throughput::Elements(flops as u64));
        let id = format!("151x151_k{K}_{crop}x{crop}");
        for (name, raw) in [("read_raw", true), ("read_rgb", false)] {
            let options = ReadOptions {
                crop: Some(Crop { x: SIDE - crop, y: 0, width: crop, height: crop }),
                raw,
                ..ReadOptions::default()
            };
            group.bench_with_input(BenchmarkId::new(name, &id), &options, |b, o| {
                b.iter(|| black_box(btf_io::read(&path, o).expect("decodes")));
            });
        }
        // Row-major, as the decoder holds the planes it reads.
        let tiles: Vec<Array2<f32>> =
            sxvs.iter().map(|s| s.slice(ndarray::s![..texels, ..]).to_owned()).collect();
        group.bench_function(BenchmarkId::new("matmul", &id), |b| {
            b.iter(|| {
                for (u, t) in us.iter().zip(&tiles) {
                    black_box(btf_linalg::matmul(u.view(), t.t()));
                }
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
