//! Rendering throughput: pixels per second of a dome151 BTF on a sphere.

use btf_core::{Btf, Limits, NoProgress, Sampling};
use btf_render::{Scene, Shape, render};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

/// A seeded pseudo-random 8×8-texel BTF on the full dome151 (151×151 directions, 17 MB):
/// the per-pixel work (direction location, 9 lookups per channel) is the same as for a
/// measured material; only the cache footprint of a larger texture is not.
fn btf() -> Btf {
    let dome = Sampling::ubo_dome151();
    let mut btf =
        Btf::zeros(8, 8, Btf::rgb_names(), dome.clone(), dome, &Limits::default()).unwrap();
    let mut state = 0x5eed_u64;
    for v in btf.data_mut() {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        *v = (state >> 40) as f32 / (1u64 << 24) as f32;
    }
    btf
}

fn bench(c: &mut Criterion) {
    let btf = btf();
    let mut group = c.benchmark_group("render_sphere");
    group.sample_size(10);
    for size in [128usize, 512] {
        let scene =
            Scene { shape: Shape::Sphere, size: [size, size], tiling: 4.0, ..Scene::default() };
        group.throughput(Throughput::Elements((size * size) as u64));
        group.bench_with_input(BenchmarkId::from_parameter(size), &scene, |b, scene| {
            b.iter(|| render(&btf, scene, &NoProgress).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
