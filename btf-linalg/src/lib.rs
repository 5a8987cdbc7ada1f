//! Dense linear algebra for sparse-btf: the one edge behind which faer lives.
//!
//! Every other crate passes `ndarray` matrices: views in (`ArrayView2<T>`, any strides,
//! so `a.t()` costs nothing), owned column-major (`.f()`) arrays out, and never names
//! faer. The key design decision is the backend: faer 0.24, pure Rust, so the default
//! build needs no system library; its decompositions are within ±25% of LAPACK on this
//! project's shapes and its symmetric eigensolver is ~7× faster than `?syev` (see
//! ARCHITECTURE.md, "Linear algebra backend"). The opt-in `openblas` feature routes only
//! [`matmul`]/[`matmul_into`] through ndarray's BLAS `.dot()` on the system OpenBLAS.
//!
//! All functions are generic over [`Real`] (`f32`, `f64`). Decompositions check their
//! input for NaN/∞ and return [`Error::NonFinite`] instead of iterating on garbage;
//! shape mismatches panic (programmer errors).
//!
//! Threads: faer runs on rayon's global pool (`Par::rayon(0)`), so calls compose with
//! callers' own `par_iter`. With `openblas`, Debian's pthreads OpenBLAS starts its own
//! threads per GEMM: keep one level of parallelism (big GEMMs from one thread, or
//! `OPENBLAS_NUM_THREADS=1` inside rayon loops).
//!
//! ```
//! use ndarray::array;
//! let a = array![[3.0_f64, 0.0], [0.0, -2.0], [0.0, 0.0]];
//! let svd = btf_linalg::thin_svd(a.view()).unwrap();
//! assert!((svd.s[0] - 3.0).abs() < 1e-12 && (svd.s[1] - 2.0).abs() < 1e-12);
//! let ata = btf_linalg::matmul(a.t(), a.view());
//! assert_eq!(ata, array![[9.0, 0.0], [0.0, 4.0]]);
//! ```

#[cfg(feature = "openblas")]
extern crate blas_src;

mod decomp;
mod error;
mod gemm;
mod indefinite;
mod randomized;
mod real;
mod solve;
mod view;

pub use decomp::{
    ThinSvd, condition_number, orthonormalize, singular_values, symmetric_eigen,
    symmetric_eigenvalues, thin_qr, thin_svd, well_conditioned_basis,
};
pub use error::{Error, Result};
pub use gemm::{
    TALL_ROW_MAJOR_FROM, matmul, matmul_into, matmul_lower_into, matmul_symmetric, matmul_tall,
};
pub use indefinite::{Inertia, SymmetricFactor};
pub use randomized::truncated_svd_randomized;
pub use real::Real;
pub use solve::{pseudo_inverse, solve_least_squares};
