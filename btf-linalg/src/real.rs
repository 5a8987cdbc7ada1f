//! The scalar trait: `f32` and `f64`.

use std::fmt::{Debug, Display};

use ndarray::{ArrayView2, LinalgScalar, ScalarOperand};

use crate::{Error, Result};

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// A real floating-point scalar this crate can decompose: implemented for `f32` and
/// `f64` only (sealed).
///
/// The supertraits are what faer and ndarray need; callers only ever name `Real` as a
/// bound and never need to import faer.
pub trait Real:
    sealed::Sealed
    + faer::traits::RealField
    + LinalgScalar
    + ScalarOperand
    + PartialOrd
    + Send
    + Sync
    + Debug
    + Display
    + 'static
{
    /// Machine epsilon of the type (distance from 1 to the next larger value), as f64.
    const EPS: f64;
    /// Widens (or keeps) the value to f64.
    fn to_f64(self) -> f64;
    /// Rounds an f64 to this type.
    fn from_f64(v: f64) -> Self;
    /// `true` unless NaN or ±∞.
    fn finite(self) -> bool;
}

impl Real for f32 {
    const EPS: f64 = f32::EPSILON as f64;
    #[inline]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    #[inline]
    fn finite(self) -> bool {
        self.is_finite()
    }
}

impl Real for f64 {
    const EPS: f64 = f64::EPSILON;
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline]
    fn finite(self) -> bool {
        self.is_finite()
    }
}

/// Checks every entry for NaN/∞ and returns the Frobenius norm (accumulated in f64).
///
/// `what` names the operation and argument for the error message.
pub(crate) fn check_finite<T: Real>(a: &ArrayView2<'_, T>, what: &'static str) -> Result<f64> {
    // Fast path over contiguous memory: eight independent f64 sums, which the compiler
    // vectorises (one serial sum runs at an add's latency, ~1 GB/s: 3 % of a randomized
    // SVD). A NaN or ∞ anywhere makes the sum non-finite; only then is it located.
    if let Some(values) = a.as_slice_memory_order() {
        let mut lanes = [0.0f64; 8];
        let mut chunks = values.chunks_exact(8);
        for chunk in &mut chunks {
            for (lane, &x) in lanes.iter_mut().zip(chunk) {
                let x = x.to_f64();
                *lane += x * x;
            }
        }
        for (lane, &x) in lanes.iter_mut().zip(chunks.remainder()) {
            let x = x.to_f64();
            *lane += x * x;
        }
        let sum_sq: f64 = lanes.iter().sum();
        if sum_sq.is_finite() {
            return Ok(sum_sq.sqrt());
        }
        // Not finite: a NaN/∞ entry, or finite entries whose squares overflow f64
        // (|x| > 1e154, only possible for f64 input); the slow path tells them apart.
    }
    let mut sum_sq = 0.0f64;
    // Column by column, so the common column-major case walks memory in order.
    for (col, column) in a.columns().into_iter().enumerate() {
        for (row, &x) in column.iter().enumerate() {
            if !x.finite() {
                return Err(Error::NonFinite { what, row, col, value: x.to_f64() });
            }
            let x = x.to_f64();
            sum_sq += x * x;
        }
    }
    Ok(sum_sq.sqrt())
}
