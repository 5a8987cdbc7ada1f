//! The image-based forms: reading a UBO2003 zip of JPEGs (or Radiance HDRs) and writing /
//! reading an exr-dir folder.
//!
//! Archives of 9 lights × 9 views = 81 images (a 1/81 slice of a real UBO2003 archive, which
//! has 6561) at 64² and 256² pixels (UBO2003's size), smooth seeded content; throughput is
//! in texel values (`3·W·H` per image), so the full 6561-image archive takes
//! `6561·3·256² / rate`. The exr-dir benches write and read all pairs of a 9 × 9-direction
//! BTF of the same sizes as f32 EXRs.

use std::fs::File;
use std::hint::black_box;
use std::io::Write;
use std::path::Path;

use btf_io::{Btf, Direction, Limits, Sampling, Ubo2003Options};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

const SIDE_LIST: [usize; 2] = [64, 256];

/// Nine directions: θ ∈ {0, 30, 60}° at three azimuths (the pole repeated at distinct φ,
/// as the archives name it).
fn angles() -> Vec<(u16, u16)> {
    [0u16, 30, 60].iter().flat_map(|&t| [0u16, 120, 240].map(|p| (t, p))).collect()
}

fn write_archive(path: &Path, side: usize, hdr: bool) {
    let dirs = angles();
    let mut zip = zip::ZipWriter::new(File::create(path).unwrap());
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (vi, v) in dirs.iter().enumerate() {
        for (li, l) in dirs.iter().enumerate() {
            let ext = if hdr { "hdr" } else { "jpg" };
            let name = format!("M/tl{:03} pl{:03} tv{:03} pv{:03}.{ext}", l.0, l.1, v.0, v.1);
            let value = |c: usize, x: usize, y: usize| {
                let s = ((x + 3 * y + 7 * c) as f32 * 0.05 + (li * 9 + vi) as f32 * 0.3).sin();
                0.5 + 0.4 * s
            };
            let mut bytes = Vec::new();
            if hdr {
                let px: Vec<image::Rgb<f32>> = (0..side * side)
                    .map(|i| image::Rgb([0, 1, 2].map(|c| 2.0 * value(c, i % side, i / side))))
                    .collect();
                image::codecs::hdr::HdrEncoder::new(&mut bytes).encode(&px, side, side).unwrap();
            } else {
                let rgb: Vec<u8> = (0..side * side * 3)
                    .map(|i| (255.0 * value(i % 3, (i / 3) % side, i / 3 / side)) as u8)
                    .collect();
                image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 90)
                    .encode(&rgb, side as u32, side as u32, image::ExtendedColorType::Rgb8)
                    .unwrap();
            }
            zip.start_file(name, opts).unwrap();
            zip.write_all(&bytes).unwrap();
        }
    }
    zip.finish().unwrap();
}

fn ubo2003(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut group = c.benchmark_group("ubo2003_read");
    group.sample_size(10);
    for side in SIDE_LIST {
        for hdr in [false, true] {
            let path = dir.path().join(format!("a{side}{hdr}.zip"));
            write_archive(&path, side, hdr);
            group.throughput(Throughput::Elements((81 * 3 * side * side) as u64));
            let kind = if hdr { "hdr" } else { "jpeg" };
            group.bench_with_input(BenchmarkId::new(kind, side), &path, |b, path| {
                b.iter(|| {
                    black_box(btf_io::read_ubo2003(path, &Ubo2003Options::default()).unwrap())
                })
            });
        }
    }
    group.finish();
}

fn exr_dir(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let dirs = Sampling::new(
        "nine",
        angles().iter().map(|&(t, p)| Direction::from_degrees(t as f64, p as f64)).collect(),
    );
    let mut group = c.benchmark_group("exr_dir");
    group.sample_size(10);
    for side in SIDE_LIST {
        let mut btf = Btf::zeros(
            side,
            side,
            Btf::rgb_names(),
            dirs.clone(),
            dirs.clone(),
            &Limits::default(),
        )
        .unwrap();
        for (i, v) in btf.data_mut().iter_mut().enumerate() {
            *v = 0.5 + 0.4 * (i as f32 * 1e-3).sin();
        }
        let out = dir.path().join(format!("d{side}"));
        group.throughput(Throughput::Elements((81 * 3 * side * side) as u64));
        group.bench_with_input(BenchmarkId::new("write", side), &btf, |b, btf| {
            b.iter(|| btf_io::write_exr_dir(&out, btf, None).unwrap())
        });
        group.bench_with_input(BenchmarkId::new("read", side), &out, |b, out| {
            b.iter(|| black_box(btf_io::read_exr_dir_btf(out, &Limits::default()).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, ubo2003, exr_dir);
criterion_main!(benches);
