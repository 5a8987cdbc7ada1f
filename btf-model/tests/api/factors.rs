//! Eigenspaces of factored matrices (FMF/DFMF channels) against the SVD of the product.

use btf_core::{Btf, Sampling};
use btf_model::{
    PatchLayout, abtf_matrix, eigenspace_of_abtf_factors, eigenspace_of_factors, patch_positions,
};
use ndarray::{Array2, ShapeBuilder};
use proptest::prelude::*;

use crate::common::*;

fn factors(n: usize, kk: usize, m: usize, seed: u64) -> (Array2<f32>, Array2<f32>, Array2<f32>) {
    let f = gaussian(n, kk, seed).mapv(|x| x as f32);
    let g = gaussian(kk, m, seed ^ 77).mapv(|x| x as f32);
    let d64 = btf_linalg::matmul(f.mapv(f64::from).view(), g.mapv(f64::from).view());
    (f, g, d64.mapv(|x| x as f32))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// `D = F·G`: the eigenspace from the factors has the singular values of `D` and the
    /// optimal projection error for every `k ≤ K` (exact in f64, compared after rounding
    /// the basis to f32).
    #[test]
    fn factored_svd_is_the_svd_of_the_product(
        n in 12usize..40, kk in 1usize..8, m in 10usize..40, k in 1usize..9, seed in any::<u64>(),
    ) {
        let (f, g, d) = factors(n, kk, m, seed);
        let space = eigenspace_of_factors(f.view(), g.view(), k).unwrap();
        let (_, s) = exact(d.view());
        let k = k.min(kk);
        prop_assert_eq!(space.components(), k);
        prop_assert_eq!(space.samples, m as u64);
        let tol = f32_tol(n.max(m));
        for i in 0..k {
            prop_assert!((f64::from(space.singular_values[i]) - s[i]).abs() <= tol * s[0]);
        }
        let err = projection_error(space.basis.view(), d.view());
        prop_assert!((err - optimal_error(&s, k)).abs() <= tol, "{err} vs {}", optimal_error(&s, k));
        prop_assert!(orthonormality_error(space.basis.view()) <= tol);
        // The file layout: SxV stored m×K, passed transposed (a view).
        let sxv = g.t().to_owned();
        prop_assert_eq!(eigenspace_of_factors(f.view(), sxv.t(), k).unwrap(), space);
    }
}

/// The ABTF matrix of a factored channel, from the factors alone, against the SVD of the
/// ABTF matrix assembled from the dense BTF.
#[test]
fn factored_abtf_svd_matches_the_dense_abtf_matrix() {
    let s = Sampling::regular_hemisphere(1, 3);
    let n = s.len() * s.len();
    let (w, h, kk, p) = (7, 6, 4, 2);
    let (f, g, d) = factors(n, kk, w * h, 5);
    // The product is n×m column-major: exactly the [texel][pair] layout of one channel.
    let data: Vec<f32> = d.t().iter().copied().collect();
    let btf = Btf::from_data(w, h, vec!["log_y".into()], s.clone(), s, data).unwrap();
    assert_eq!(btf.channel_matrix(0), d.view());
    for grid in [PatchLayout::NonOverlapping, PatchLayout::Every] {
        let dense = abtf_matrix(&btf, 0, p, grid).unwrap();
        let positions = patch_positions(w, h, p, grid);
        let (_, sv) = exact(dense.view());
        for k in [3, 8, 16] {
            let space =
                eigenspace_of_abtf_factors(f.view(), g.view(), w, h, p, &positions, k).unwrap();
            let k = k.min(p * p * kk).min(positions.len());
            assert_eq!(space.components(), k);
            let tol = f32_tol(dense.nrows());
            for i in 0..k {
                assert!(
                    (f64::from(space.singular_values[i]) - sv[i]).abs() <= tol * sv[0],
                    "{grid:?} k={k} σ{i}"
                );
            }
            let err = projection_error(space.basis.view(), dense.view());
            assert!((err - optimal_error(&sv, k)).abs() <= tol, "{grid:?} k={k}: {err}");
            assert!(orthonormality_error(space.basis.view()) <= tol);
        }
    }
    let mut bad = Array2::<f32>::zeros((n, kk + 1).f());
    bad.fill(1.0);
    assert!(eigenspace_of_factors(bad.view(), g.view(), 2).is_err());
    assert!(eigenspace_of_abtf_factors(f.view(), g.view(), w, h, p, &[(6, 0)], 2).is_err());
}
