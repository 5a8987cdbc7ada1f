//! The decode steps after the matrix product (colour model, dynamic-range restoration,
//! cosine division) and the thread helper they run on.

use std::path::Path;

use btf_color::{ColorModel, EPSILON};

use crate::Btf;

/// Runs `f` on about equal parts of `data` on fresh scoped threads, one per rayon thread.
///
/// Not on the rayon pool: after a faer GEMM its workers run libm's `exp` about 15–100×
/// slower on an AVX-512 machine (docs/measurements.md, "Decoding threads"; plain
/// arithmetic is unaffected), consistent with upper vector-register state left dirty
/// by the AVX-512 kernels, which penalises the SSE code in libm. New threads start clean.
/// Below [`PARALLEL_MIN_VALUES`] the work runs on the calling thread: a thread costs more
/// than the values take.
fn per_part<T: Send>(data: &mut [T], f: impl Fn(&mut [T]) + Sync) {
    let parts = parts_for(data.len());
    if parts == 1 {
        f(data);
        return;
    }
    let len = data.len().div_ceil(parts).max(1);
    std::thread::scope(|scope| {
        for part in data.chunks_mut(len) {
            let f = &f;
            scope.spawn(move || f(part));
        }
    });
}

/// Values below which a decode step is not split across threads.
const PARALLEL_MIN_VALUES: usize = 1 << 16;

/// Parts to split `len` values into: one per thread of the pool, or 1 for small data.
fn parts_for(len: usize) -> usize {
    if len < PARALLEL_MIN_VALUES { 1 } else { rayon::current_num_threads().max(1) }
}

pub(crate) fn apply_color_model(btf: &mut Btf, model: &ColorModel) {
    match model {
        ColorModel::Rgb => {}
        ColorModel::SimpleLog => restore_range(btf),
        model => {
            let plane = btf.texels() * btf.pairs();
            let (a, rest) = btf.data_mut().split_at_mut(plane);
            let (b, c) = rest.split_at_mut(plane);
            let decode = |a: &mut [f32], b: &mut [f32], c: &mut [f32]| {
                let mut out = [0f32; 3];
                for ((x, y), z) in a.iter_mut().zip(b.iter_mut()).zip(c.iter_mut()) {
                    model.decode(&[*x, *y, *z], &mut out);
                    (*x, *y, *z) = (out[0], out[1], out[2]);
                }
            };
            // One part per thread of the three planes, zipped (see per_part).
            let parts = parts_for(plane);
            if parts == 1 {
                decode(a, b, c);
                return;
            }
            let len = plane.div_ceil(parts).max(1);
            std::thread::scope(|scope| {
                for ((a, b), c) in a.chunks_mut(len).zip(b.chunks_mut(len)).zip(c.chunks_mut(len)) {
                    let decode = &decode;
                    scope.spawn(move || decode(a, b, c));
                }
            });
        }
    }
}

/// `v ← exp(v) − ε` (FMF dynamic-range reduction, docs/formats.md §6.3).
pub(crate) fn restore_range(btf: &mut Btf) {
    per_part(btf.data_mut(), |part| {
        for v in part {
            *v = ((*v as f64).exp() - EPSILON) as f32;
        }
    });
}

/// Divides every value by the `z` of its light direction (docs/formats.md §6.4). Lights at or below
/// the horizon (`z ≤ 0`) are left undivided, with a warning.
pub(crate) fn divide_by_cosine(btf: &mut Btf, path: &Path) {
    let nl = btf.lights().len();
    let z: Vec<f64> = btf.lights().directions().iter().map(|d| d.vector()[2]).collect();
    if z.iter().any(|&z| z <= 0.0) {
        log::warn!("{}: lights at or below the horizon are not divided by cos θ", path.display());
    }
    let factor: Vec<f32> = (0..btf.pairs())
        .map(|p| {
            let z = z[p % nl];
            if z > 0.0 { (1.0 / z) as f32 } else { 1.0 }
        })
        .collect();
    let n = btf.pairs();
    for abrdf in btf.data_mut().chunks_mut(n) {
        for (v, f) in abrdf.iter_mut().zip(&factor) {
            *v *= f;
        }
    }
    btf.metadata.cosine = false;
}
