//! The block merge against the SVD of the concatenated data and against the tree merge.

use btf_model::{BlockMerge, EigenSpace, Fitter, merge_tree};
use ndarray::Array2;
use proptest::prelude::*;

use crate::common::*;

/// The exact, untruncated model of `d`.
fn full(d: &Array2<f32>) -> EigenSpace {
    Fitter::ExactSvd.fit(d.view(), usize::MAX, 0).unwrap()
}

/// `data` cut into column blocks of the given widths, each as its exact model.
fn leaves(data: &Array2<f32>, widths: &[usize], centred: bool) -> Vec<EigenSpace> {
    let mut lo = 0;
    widths
        .iter()
        .map(|&w| {
            let block = cols(data.view(), lo, lo + w);
            lo += w;
            if centred {
                Fitter::ExactSvd.fit_centered(block.view(), usize::MAX, 0).unwrap()
            } else {
                full(&block)
            }
        })
        .collect()
}

fn block_merge(spaces: Vec<EigenSpace>, merge: BlockMerge) -> EigenSpace {
    let mut merge = merge;
    for s in spaces {
        merge.push(s).unwrap();
    }
    merge.finish().unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Nothing truncated: the singular values of all the data and a basis that spans it,
    /// as the tree merge gives.
    #[test]
    fn untruncated_block_merge_is_the_svd_of_the_union(
        blocks in 1usize..7, d in 20usize..40, seed in any::<u64>(),
    ) {
        let widths: Vec<usize> = (0..blocks).map(|i| 2 + (i * 3 + seed as usize) % 4).collect();
        let m: usize = widths.iter().sum();
        let sigma: Vec<f64> = (0..m.min(d)).map(|i| 3.0 * 0.85f64.powi(i as i32)).collect();
        let data = spectrum_matrix(d, m, &sigma, 0.0, seed);
        let spaces = leaves(&data, &widths, false);
        let mut merge = BlockMerge::new(usize::MAX);
        for s in spaces.clone() {
            merge.push(s).unwrap();
        }
        prop_assert_eq!(merge.leaves(), blocks as u64);
        let merged = merge.finish().unwrap();
        prop_assert_eq!(merged.samples, m as u64);
        let tol = f32_tol(d.max(m)) * (blocks as f64).sqrt();
        let s1 =
            check_exact_merge(merged.singular_values.view(), merged.basis.view(), data.view(), tol)?;
        prop_assert!(orthonormality_error(merged.basis.view()) < tol);
        // The tree's model of the same leaves: the same singular values, the same span.
        let tree = merge_tree(spaces, usize::MAX).unwrap();
        for (i, (&a, &b)) in merged.singular_values.iter().zip(&tree.singular_values).enumerate() {
            prop_assert!(f64::from((a - b).abs()) < 2.0 * tol * s1, "σ{i}: {a} vs tree {b}");
        }
    }

    /// Compressing before every model but the first (width 0), data of rank at most
    /// `keep`: every truncation discards only rounding, so the result is still the SVD of
    /// all the data.
    #[test]
    fn compressions_of_low_rank_data_lose_nothing(
        blocks in 2usize..6, rank in 1usize..6, extra in 0usize..3, seed in any::<u64>(),
    ) {
        let d = 30;
        let widths: Vec<usize> = (0..blocks).map(|i| 3 + (i + seed as usize) % 3).collect();
        let m: usize = widths.iter().sum();
        let sigma: Vec<f64> = (0..rank).map(|i| 2.0 * 0.7f64.powi(i as i32)).collect();
        let data = spectrum_matrix(d, m, &sigma, 0.0, seed);
        let keep = rank + extra;
        let merged = block_merge(leaves(&data, &widths, false), BlockMerge::with_width(keep, 0));
        let (_, s) = exact(data.view());
        let tol = f32_tol(d.max(m)) * blocks as f64;
        prop_assert!(merged.components() <= keep);
        for i in 0..rank {
            let mi = f64::from(merged.singular_values[i]);
            prop_assert!((mi - s[i]).abs() < tol * s[0], "σ{i}: {mi} vs {}", s[i]);
        }
        prop_assert!(projection_error(merged.basis.view(), data.view()) < tol);
        prop_assert!(orthonormality_error(merged.basis.view()) < tol);
    }

    /// Truncating compressions before every model but the first: with `e_i` the error of
    /// the represented data after compression `i` and `E` the optimum `E_keep(D)`, each
    /// compression discards at most `E + e_{i−1}` (Eckart–Young is 1-Lipschitz), so
    /// `e_L ≤ (2^L − 1)·E` after `L` compressions and the final basis errs by at most
    /// `E + 2·e_L ≤ (2^{L+1} − 1)·E`; never below the optimum.
    #[test]
    fn truncating_compressions_are_bounded(
        blocks in 2usize..5, keep in 1usize..8, seed in any::<u64>(),
    ) {
        let d = 32;
        let widths: Vec<usize> = (0..blocks).map(|i| 4 + (i + seed as usize) % 4).collect();
        let m: usize = widths.iter().sum();
        let sigma: Vec<f64> = (0..12).map(|i| 5.0 * 0.7f64.powi(i)).collect();
        let data = spectrum_matrix(d, m, &sigma, 0.02, seed);
        let merged = block_merge(leaves(&data, &widths, false), BlockMerge::with_width(keep, 0));
        prop_assert_eq!(merged.components(), keep);
        let (_, s) = exact(data.view());
        let best = optimal_error(&s, keep);
        let err = projection_error(merged.basis.view(), data.view());
        let tol = f32_tol(d.max(m)) * blocks as f64;
        let factor = f64::from((1u32 << blocks) - 1); // 2^{L+1} − 1 with L = blocks − 1
        prop_assert!(err <= factor * best + tol, "{err} > {factor}·{best}");
        prop_assert!(err >= best - tol);
        prop_assert!(orthonormality_error(merged.basis.view()) < tol);
    }

    /// With means: the centred model of the union, mean included.
    #[test]
    fn block_merge_with_means_is_the_centred_svd_of_the_union(
        blocks in 2usize..5, d in 10usize..30, seed in any::<u64>(),
    ) {
        let widths: Vec<usize> = (0..blocks).map(|i| 2 + (i + seed as usize) % 5).collect();
        let m: usize = widths.iter().sum();
        let mut data = spectrum_matrix(d, m, &[4.0, 2.0, 1.0, 0.5], 0.01, seed);
        // A different offset per block, so the mean-difference terms matter.
        let mut lo = 0;
        for (b, &w) in widths.iter().enumerate() {
            for j in lo..lo + w {
                data.column_mut(j).mapv_inplace(|x| x + b as f32 - 1.5);
            }
            lo += w;
        }
        let merged = block_merge(leaves(&data, &widths, true), BlockMerge::new(usize::MAX));
        let truth = Fitter::ExactSvd.fit_centered(data.view(), usize::MAX, 0).unwrap();
        let tol = f32_tol(d.max(m)) * 4.0 * blocks as f64; // values up to ~4× the spectrum's scale
        let scale = f64::from(truth.singular_values[0]);
        for (x, y) in merged.mean.as_ref().unwrap().iter().zip(truth.mean.as_ref().unwrap()) {
            prop_assert!(f64::from((x - y).abs()) <= tol, "mean {x} vs {y}");
        }
        for i in 0..truth.components() {
            let mi = merged.singular_values.get(i).map_or(0.0, |&x| f64::from(x));
            prop_assert!((mi - f64::from(truth.singular_values[i])).abs() < tol * scale);
        }
        prop_assert!(merged.projection_error(data.view()).unwrap() < tol);
    }
}

#[test]
fn one_model_comes_back_truncated() {
    let data = spectrum_matrix(20, 8, &[3.0, 2.0, 1.0, 0.5], 0.0, 3);
    let f = full(&data);
    let mut merge = BlockMerge::new(3);
    merge.push(f.clone()).unwrap();
    let mut want = f;
    want.truncate(3);
    assert_eq!(merge.finish().unwrap(), want);
}

#[test]
fn a_model_pushed_twice_adds_no_directions() {
    // The residual of the second copy is pure rounding and must not become basis vectors;
    // the union's singular values are √2 σ.
    let data = spectrum_matrix(30, 10, &[3.0, 2.0, 1.0], 0.0, 1);
    let mut f = full(&data);
    f.truncate(3);
    let merged = block_merge(vec![f.clone(), f.clone()], BlockMerge::new(usize::MAX));
    assert!(orthonormality_error(merged.basis.view()) < f32_tol(30));
    for i in 0..3 {
        let want = f64::from(f.singular_values[i]) * 2f64.sqrt();
        assert!((f64::from(merged.singular_values[i]) - want).abs() < f32_tol(30) * 3.0);
    }
    for &s in merged.singular_values.iter().skip(3) {
        assert!(f64::from(s) < f32_tol(30) * 3.0);
    }
}

#[test]
fn bad_merges_are_errors() {
    let a = full(&spectrum_matrix(20, 6, &[2.0, 1.0], 0.0, 1));
    let b = full(&spectrum_matrix(21, 6, &[2.0, 1.0], 0.0, 2));
    let mut merge = BlockMerge::new(4);
    merge.push(a.clone()).unwrap();
    let err = merge.push(b).unwrap_err().to_string();
    assert!(err.contains("dimension 20") && err.contains("dimension 21"), "{err}");
    let centred =
        Fitter::ExactSvd.fit_centered(spectrum_matrix(20, 6, &[2.0], 0.0, 3).view(), 3, 0).unwrap();
    assert!(merge.push(centred).unwrap_err().to_string().contains("mean"));
    assert!(BlockMerge::new(4).finish().is_err(), "nothing pushed");
    assert!(BlockMerge::new(0).push(a).is_err(), "keep 0");
}
