//! Zero-copy conversions between ndarray views and faer views.
//!
//! This is the only module with `unsafe` code. Every function here builds a faer view
//! from the pointer, shape and strides of an ndarray view **of the same lifetime**, so:
//!
//! * the pointer is non-null and aligned (ndarray guarantees both, also for empty arrays,
//!   whose pointer is dangling but aligned and never dereferenced);
//! * every element addressed by `ptr + i·row_stride + j·col_stride` for in-bounds `i, j`
//!   lies inside the one allocation the ndarray view borrows (ndarray's own invariant:
//!   its strides are in elements, may be negative or zero, and the pointer is the
//!   address of element `[0, 0]`, which is exactly faer's convention);
//! * aliasing follows the borrow we consume: a `MatRef<'a>` is made from an
//!   `ArrayView<'a>` (shared, read-only, zero strides allowed for reads), a `MatMut<'a>`
//!   from an `ArrayViewMut<'a>` taken by value, which ndarray guarantees addresses each
//!   element at most once and which nobody else can use for `'a`.
#![allow(unsafe_code)]

use faer::{ColMut, MatMut, MatRef};
use ndarray::{ArrayView2, ArrayViewMut1, ArrayViewMut2};

/// A faer view of an ndarray 2-D view, any strides.
#[inline]
pub(crate) fn mat_ref<'a, T>(a: ArrayView2<'a, T>) -> MatRef<'a, T> {
    let (m, n) = a.dim();
    let s = a.strides();
    let (rs, cs) = (s[0], s[1]);
    // SAFETY: see the module documentation; `a` borrows its data for `'a` and is shared.
    unsafe { MatRef::from_raw_parts(a.as_ptr(), m, n, rs, cs) }
}

/// A mutable faer view of a mutable ndarray 2-D view, any strides.
#[inline]
pub(crate) fn mat_mut<'a, T>(mut a: ArrayViewMut2<'a, T>) -> MatMut<'a, T> {
    let (m, n) = a.dim();
    let s = a.strides();
    let (rs, cs) = (s[0], s[1]);
    let ptr = a.as_mut_ptr();
    // SAFETY: see the module documentation; `a` is consumed, so the returned view is the
    // only way to reach these elements for `'a`, and ndarray never lets one mutable view
    // address an element twice.
    unsafe { MatMut::from_raw_parts_mut(ptr, m, n, rs, cs) }
}

/// A mutable faer column view of a mutable ndarray 1-D view, any stride.
#[inline]
pub(crate) fn col_mut<'a, T>(mut a: ArrayViewMut1<'a, T>) -> ColMut<'a, T> {
    let n = a.len();
    let rs = a.strides()[0];
    let ptr = a.as_mut_ptr();
    // SAFETY: as for `mat_mut`, with one dimension.
    unsafe { ColMut::from_raw_parts_mut(ptr, n, rs) }
}

#[cfg(test)]
mod tests {
    use ndarray::{Array2, s};

    use super::*;

    #[test]
    fn views_agree_elementwise_for_any_strides() {
        let a = Array2::from_shape_fn((5, 7), |(i, j)| (10 * i + j) as f64);
        let views = [
            a.view(),
            a.t(),
            a.slice(s![1..;2, ..;3]),
            a.slice(s![..;-1, 2..;-2]),
            a.slice(s![2..2, ..]),
        ];
        for v in views {
            let f = mat_ref(v);
            assert_eq!((f.nrows(), f.ncols()), v.dim());
            for ((i, j), &x) in v.indexed_iter() {
                assert_eq!(f[(i, j)], x);
            }
        }
        let mut b = Array2::<f32>::zeros((4, 6));
        {
            let mut f = mat_mut(b.slice_mut(s![..;-1, 1..;2]));
            f[(0, 0)] = 1.0; // b[3, 1]
            f[(3, 2)] = 2.0; // b[0, 5]
        }
        assert_eq!((b[(3, 1)], b[(0, 5)]), (1.0, 2.0));
        assert_eq!(b.iter().filter(|&&x| x != 0.0).count(), 2);
        let mut c = ndarray::Array1::<f64>::zeros(6);
        col_mut(c.slice_mut(s![..;-2]))[1] = 3.0; // c[3]
        assert_eq!(c[3], 3.0);
    }
}
