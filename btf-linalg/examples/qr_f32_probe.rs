//! Why btf-linalg runs f32 QR and SVD in f64: faer 0.24's own f32 Householder QR, called
//! directly, on a tall f32 matrix with one dominant component (σ₁ ≈ 2·10⁴, the others
//! 13–40, far above ε_f32·σ₁ ≈ 10⁻³), against the same matrix in f64.
//!
//! ```sh
//! cargo run --release -p btf-linalg --example qr_f32_probe
//! ```
#![allow(clippy::print_stdout)]

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::qr::no_pivoting::factor;
use ndarray::{Array2, ShapeBuilder};

/// The number of nonzero diagonal entries of R from faer's blocked QR of `a`.
fn faer_rank<T: faer::traits::RealField + Copy>(a: &Array2<T>) -> usize {
    let (m, n) = a.dim();
    let mut work = faer::Mat::<T>::from_fn(m, n, |i, j| a[[i, j]]);
    let block = factor::recommended_block_size::<T>(m, n);
    let mut coeff = faer::Mat::<T>::zeros(block, n);
    let par = faer::Par::Seq;
    let mut buf =
        MemBuffer::new(factor::qr_in_place_scratch::<T>(m, n, block, par, Default::default()));
    factor::qr_in_place(
        work.as_mut(),
        coeff.as_mut(),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    );
    (0..n).filter(|&i| work[(i, i)] != T::zero()).count()
}

fn main() {
    let n = 100;
    let mut state = 1u64;
    let mut uniform = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 40) as f32 / (1u64 << 24) as f32 - 0.5
    };
    let full = Array2::<f32>::from_shape_fn((60_000, n).f(), |(i, j)| {
        -5.0 + 0.01 * (i % 7) as f32 + 0.1 * uniform() * (1.0 + j as f32 / 50.0)
    });
    for rows in [1000usize, 5000, 60_000] {
        let a = full.slice(ndarray::s![..rows, ..]).to_owned();
        let a64 = a.mapv(f64::from);
        let (_, r) = btf_linalg::thin_qr(a.view()).expect("finite");
        let ours = (0..n).filter(|&i| r[[i, i]] != 0.0).count();
        println!(
            "{rows:>6}×{n}: faer f32 QR rank {:>3}, faer f64 QR rank {:>3}, btf_linalg::thin_qr (f32 in f64) rank {ours:>3}",
            faer_rank(&a),
            faer_rank(&a64)
        );
    }
}
