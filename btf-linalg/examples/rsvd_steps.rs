//! Where the randomized SVD's time goes: each step timed at one shape.
//!
//! `cargo run --release -p btf-linalg --example rsvd_steps -- [ROWS COLS L]`
//! (default 59049 1764 220, the scikit-learn comparison's shape).
#![allow(clippy::print_stdout)]

use std::time::Instant;

use btf_linalg::{matmul, orthonormalize, thin_svd};
use ndarray::{Array2, ShapeBuilder};

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).map(|a| a.parse().expect("integer")).collect();
    let (m, n, l) = match args[..] {
        [m, n, l] => (m, n, l),
        _ => (59049, 1764, 220),
    };
    let mut state = 1u32;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state as f32 / u32::MAX as f32 - 0.5
    };
    let a = Array2::<f32>::from_shape_simple_fn((m, n).f(), &mut next);
    let omega = Array2::<f32>::from_shape_simple_fn((n, l).f(), &mut next);
    let gf = |secs: f64, flops: f64| flops / secs / 1e9;
    let time = |name: &str, flops: f64, f: &mut dyn FnMut()| {
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t = Instant::now();
            f();
            best = best.min(t.elapsed().as_secs_f64());
        }
        if flops > 0.0 {
            println!("{name:<28} {best:8.3} s  {:6.1} GFLOP/s", gf(best, flops));
        } else {
            println!("{name:<28} {best:8.3} s");
        }
    };
    if std::env::var_os("RSVD_ONLY").is_some() {
        // For a profiler: only the whole randomized SVD, five times.
        for _ in 0..5 {
            let t = Instant::now();
            drop(btf_linalg::truncated_svd_randomized(a.view(), l - 20, 20, 3, 1).unwrap());
            println!("truncated_svd_randomized {:.3} s", t.elapsed().as_secs_f64());
        }
        return;
    }
    let prod = 2.0 * (m * n * l) as f64;
    let y = matmul(a.view(), omega.view());
    let q = orthonormalize(y.view());
    time("A·Ω (m×n·n×l)", prod, &mut || drop(matmul(a.view(), omega.view())));
    time("(Ωᵀ·Aᵀ)ᵀ (l×n·n×m)", prod, &mut || drop(matmul(omega.t(), a.t())));
    let mut c = Array2::<f32>::zeros((m, l).f());
    time("Ωᵀ·Aᵀ into (A·Ω)ᵀ view", prod, &mut || {
        btf_linalg::matmul_into(1.0, omega.t(), a.t(), 0.0, c.view_mut().reversed_axes())
    });
    let a_row = {
        let mut r = Array2::<f32>::zeros((m, n));
        r.assign(&a);
        r
    };
    time("A·Ω, A row-major", prod, &mut || drop(matmul(a_row.view(), omega.view())));
    time("Aᵀ·Q (n×m·m×l)", prod, &mut || drop(matmul(a.t(), q.view())));
    time("Qᵀ·A (l×m·m×n)", prod, &mut || drop(matmul(q.t(), a.view())));
    time("orthonormalize m×l", 0.0, &mut || drop(orthonormalize(y.view())));
    let z = matmul(a.t(), q.view());
    time("orthonormalize n×l", 0.0, &mut || drop(orthonormalize(z.view())));
    let b = matmul(q.t(), a.view());
    time("thin_svd l×n", 0.0, &mut || drop(thin_svd(b.view()).unwrap()));
    let w = thin_svd(b.view()).unwrap();
    time("truncated_svd_randomized", 0.0, &mut || {
        drop(btf_linalg::truncated_svd_randomized(a.view(), l - 20, 20, 3, 1).unwrap())
    });
    time("Q·W (m×l·l×l)", 2.0 * (m * l * l) as f64, &mut || drop(matmul(q.view(), w.u.view())));
}
