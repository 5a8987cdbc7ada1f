//! Eigenspace merging against the SVD of the concatenated data.

use btf_model::{EigenSpace, Fitter, TreeMerge, merge_tree};
use proptest::prelude::*;

use crate::common::*;

/// The exact, untruncated model of `d`.
fn full(d: &ndarray::Array2<f32>) -> EigenSpace {
    Fitter::ExactSvd.fit(d.view(), usize::MAX, 0).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Nothing truncated: the merge has the singular values of `[D₁ D₂]` and spans its
    /// columns, to rounding.
    #[test]
    fn untruncated_merge_is_the_svd_of_the_union(
        d in 10usize..40, m1 in 1usize..12, m2 in 1usize..12, rank in 1usize..15, seed in any::<u64>(),
    ) {
        let m = m1 + m2;
        let sigma: Vec<f64> = (0..rank.min(m)).map(|i| 5.0 * 0.8f64.powi(i as i32)).collect();
        let data = spectrum_matrix(d, m, &sigma, 0.0, seed);
        let (a, b) = (cols(data.view(), 0, m1), cols(data.view(), m1, m));
        let merged = full(&a).merge(&full(&b), usize::MAX).unwrap();
        prop_assert_eq!(merged.samples, m as u64);
        let (_, s) = exact(data.view());
        let tol = f32_tol(d.max(m));
        for (i, &si) in s.iter().enumerate() {
            let mi = merged.singular_values.get(i).map_or(0.0, |&x| f64::from(x));
            prop_assert!((mi - si).abs() < tol * s[0], "σ{i}: merged {mi}, exact {si}");
        }
        prop_assert!(projection_error(merged.basis.view(), data.view()) < tol);
        prop_assert!(orthonormality_error(merged.basis.view()) < tol);
    }

    /// Truncated models and a truncated merge: the projection error of the union is at
    /// most the Eckart–Young optimum plus twice the root of the energy discarded before
    /// the merge (`‖(I−UUᵀ)D‖ ≤ E_k(D̂) + ‖D − D̂‖ ≤ E_k(D) + 2‖D − D̂‖`, `D̂` the union of
    /// the truncated blocks; E_k is 1-Lipschitz in the Frobenius norm), and never below it.
    #[test]
    fn truncated_merge_is_bounded_by_the_discarded_energy(
        d in 16usize..48, m1 in 4usize..20, m2 in 4usize..20, k1 in 1usize..8, k2 in 1usize..8,
        keep in 1usize..10, seed in any::<u64>(),
    ) {
        let m = m1 + m2;
        let sigma: Vec<f64> = (0..12).map(|i| 5.0 * 0.7f64.powi(i)).collect();
        let data = spectrum_matrix(d, m, &sigma, 0.02, seed);
        let (a, b) = (cols(data.view(), 0, m1), cols(data.view(), m1, m));
        let (mut fa, mut fb) = (full(&a), full(&b));
        let discarded = |f: &EigenSpace, k: usize| -> f64 {
            f.singular_values.iter().skip(k).map(|&x| f64::from(x).powi(2)).sum()
        };
        let delta = (discarded(&fa, k1) + discarded(&fb, k2)).sqrt();
        fa.truncate(k1);
        fb.truncate(k2);
        let merged = fa.merge(&fb, keep).unwrap();
        let k = merged.components();
        prop_assert_eq!(k, keep.min(k1.min(m1) + k2.min(m2)));
        let (_, s) = exact(data.view());
        let norm = s.iter().map(|x| x * x).sum::<f64>().sqrt();
        let best = optimal_error(&s, k);
        let err = projection_error(merged.basis.view(), data.view());
        let tol = f32_tol(d.max(m));
        prop_assert!(err <= best + 2.0 * delta / norm + tol, "{err} > {best} + 2·{}", delta / norm);
        prop_assert!(err >= best - tol);
        prop_assert!(orthonormality_error(merged.basis.view()) < tol);
    }

    /// With means (Hall et al.'s mean update): the merge of two centred models is the
    /// centred model of the union.
    #[test]
    fn merge_with_means_is_the_centred_svd_of_the_union(
        d in 10usize..30, m1 in 2usize..10, m2 in 2usize..10, seed in any::<u64>(),
    ) {
        let m = m1 + m2;
        let mut data = spectrum_matrix(d, m, &[4.0, 2.0, 1.0, 0.5], 0.01, seed);
        // Different offsets per block, so the mean-difference term matters.
        for j in 0..m {
            let off = if j < m1 { 1.0 } else { -2.0 };
            data.column_mut(j).mapv_inplace(|x| x + off);
        }
        let (a, b) = (cols(data.view(), 0, m1), cols(data.view(), m1, m));
        let fa = Fitter::ExactSvd.fit_centered(a.view(), usize::MAX, 0).unwrap();
        let fb = Fitter::ExactSvd.fit_centered(b.view(), usize::MAX, 0).unwrap();
        let merged = fa.merge(&fb, usize::MAX).unwrap();
        let truth = Fitter::ExactSvd.fit_centered(data.view(), usize::MAX, 0).unwrap();
        let tol = f32_tol(d.max(m)) * 4.0; // values up to ~4× the spectrum's scale
        let scale = f64::from(truth.singular_values[0]);
        for (x, y) in merged.mean.as_ref().unwrap().iter().zip(truth.mean.as_ref().unwrap()) {
            prop_assert!((x - y).abs() as f64 <= tol);
        }
        for i in 0..truth.components() {
            let mi = merged.singular_values.get(i).map_or(0.0, |&x| f64::from(x));
            prop_assert!((mi - f64::from(truth.singular_values[i])).abs() < tol * scale);
        }
        prop_assert!(merged.projection_error(data.view()).unwrap() < tol);
        prop_assert!(fa.merge(&full(&b), 5).is_err(), "mean and no mean do not merge");
    }

    /// A balanced tree over several blocks, nothing truncated: the SVD of all the data.
    #[test]
    fn tree_merge_of_many_blocks(blocks in 1usize..7, d in 20usize..40, seed in any::<u64>()) {
        let widths: Vec<usize> = (0..blocks).map(|i| 2 + (i * 3 + seed as usize) % 4).collect();
        let m: usize = widths.iter().sum();
        let sigma: Vec<f64> = (0..m.min(d)).map(|i| 3.0 * 0.85f64.powi(i as i32)).collect();
        let data = spectrum_matrix(d, m, &sigma, 0.0, seed);
        let mut spaces = Vec::new();
        let mut lo = 0;
        for w in &widths {
            spaces.push(full(&cols(data.view(), lo, lo + w)));
            lo += w;
        }
        let mut incremental = TreeMerge::new(usize::MAX);
        for s in spaces.clone() {
            incremental.push(s).unwrap();
        }
        prop_assert_eq!(incremental.leaves(), blocks as u64);
        let merged = merge_tree(spaces, usize::MAX).unwrap();
        prop_assert_eq!(&incremental.finish().unwrap(), &merged);
        let tol = f32_tol(d.max(m)) * (blocks as f64).sqrt();
        check_exact_merge(merged.singular_values.view(), merged.basis.view(), data.view(), tol)?;
    }
}

#[test]
fn merging_a_model_with_itself_adds_no_directions() {
    // U₂ = U₁: the residual is pure rounding and must not become extra basis vectors
    // that break orthonormality; the union's singular values are √2 σ.
    let data = spectrum_matrix(30, 10, &[3.0, 2.0, 1.0], 0.0, 1);
    let mut f = full(&data);
    f.truncate(3);
    let merged = f.merge(&f, usize::MAX).unwrap();
    assert!(orthonormality_error(merged.basis.view()) < f32_tol(30));
    for i in 0..3 {
        let want = f64::from(f.singular_values[i]) * 2f64.sqrt();
        assert!((f64::from(merged.singular_values[i]) - want).abs() < f32_tol(30) * 3.0);
    }
    for &s in merged.singular_values.iter().skip(3) {
        assert!(f64::from(s) < f32_tol(30) * 3.0);
    }
    assert!(f.merge(&f, 0).is_err());
}

/// A tall merge whose new directions span a wide range (one at 1000, the rest at 1): all
/// are kept. (A rank floor that grew with the row count once dropped the small ones at this
/// height, 60000 · ε_f32 = 0.7 % of the largest: most of a log Y basis at paper scale.)
#[test]
fn tall_merge_keeps_directions_far_below_the_largest() {
    let (d, m) = (60_000, 12);
    let mut sigma = vec![1000.0];
    sigma.extend(std::iter::repeat_n(1.0, m - 1));
    let a = spectrum_matrix(d, m, &sigma, 0.0, 1);
    let b = spectrum_matrix(d, m, &sigma, 0.0, 2);
    let merged = full(&a).merge(&full(&b), usize::MAX).unwrap();
    assert_eq!(
        merged.components(),
        2 * m,
        "two random 12-dim subspaces of R^60000 are independent"
    );
    let mut data = ndarray::Array2::<f32>::zeros((d, 2 * m));
    data.slice_mut(ndarray::s![.., ..m]).assign(&a);
    data.slice_mut(ndarray::s![.., m..]).assign(&b);
    // Everything kept: the union is represented to f32 rounding.
    assert!(projection_error(merged.basis.view(), data.view()) < f32_tol(d));
}
