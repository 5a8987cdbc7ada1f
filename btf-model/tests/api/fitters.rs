//! The fitters against the exact SVD.

use btf_model::{EmPcaParams, Fitter, RandomizedSvdParams};
use proptest::prelude::*;

use crate::common::*;

fn decaying(r: usize, ratio: f64) -> Vec<f64> {
    (0..r).map(|i| 10.0 * ratio.powi(i as i32)).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// A matrix of exact rank r ≤ k: EM-PCA's basis contains its column space. One
    /// EM step already spans `D·Dᵀ·U = col(D)`; what remains is rounding, with σ in
    /// [1, 10] so κ(D) ≤ 10 amplifies it at most tenfold.
    #[test]
    fn em_pca_recovers_a_low_rank_subspace(
        n in 8usize..48, m in 8usize..40, r in 1usize..6, extra in 0usize..3, seed in any::<u64>(),
    ) {
        let sigma: Vec<f64> = (0..r).map(|i| 10.0 - 9.0 * i as f64 / r as f64).collect();
        let d = spectrum_matrix(n, m, &sigma, 0.0, seed);
        let k = r + extra;
        let space = EmPcaParams::default().fit(d.view(), k, seed).unwrap();
        prop_assert_eq!(space.components(), k.min(n).min(m));
        let err = projection_error(space.basis.view(), d.view());
        prop_assert!(err < 10.0 * f32_tol(n.max(m)), "projection error {err}");
        // The leading singular values are the data's.
        let (_, s) = exact(d.view());
        for i in 0..r {
            prop_assert!((f64::from(space.singular_values[i]) - s[i]).abs() < 10.0 * f32_tol(n.max(m)) * s[0]);
        }
        prop_assert!(orthonormality_error(space.basis.view()) < f32_tol(n));
    }

    /// Low rank plus noise, k inside the decaying part or at its edge: EM-PCA and the
    /// randomized SVD reach the Eckart–Young optimum of the projection error within 1 %
    /// (the bound this test asserts), with orthonormal bases.
    #[test]
    fn em_pca_and_randomized_reach_the_optimum(
        n in 20usize..64, m in 16usize..48, r in 2usize..10, cut in 0usize..4, seed in any::<u64>(),
    ) {
        let sigma = decaying(r, 0.7);
        let d = spectrum_matrix(n, m, &sigma, 0.01, seed);
        let k = r.saturating_sub(cut).max(1);
        let (_, s) = exact(d.view());
        let best = optimal_error(&s, k);
        for fitter in [
            Fitter::EmPca(EmPcaParams::default()),
            Fitter::RandomizedSvd(RandomizedSvdParams::default()),
            Fitter::ExactSvd,
        ] {
            let space = fitter.fit(d.view(), k, seed).unwrap();
            let err = projection_error(space.basis.view(), d.view());
            prop_assert!(err <= 1.01 * best + f32_tol(n), "{}: {err} vs optimum {best}", fitter.name());
            prop_assert!(err >= best * (1.0 - 1e-3) - f32_tol(n), "{} beats Eckart–Young: {err} < {best}", fitter.name());
            prop_assert!(orthonormality_error(space.basis.view()) < f32_tol(n), "{}", fitter.name());
            // Singular values descending and each at most the true one (interlacing:
            // σ_i(UᵀD) ≤ σ_i(D) for orthonormal U).
            for i in 0..k {
                let si = f64::from(space.singular_values[i]);
                prop_assert!(si <= s[i] * (1.0 + f32_tol(n)));
                if i > 0 {
                    prop_assert!(space.singular_values[i] <= space.singular_values[i - 1]);
                }
            }
        }
    }
}

#[test]
fn the_exact_fitter_matches_the_svd_and_clamps_k() {
    let d = spectrum_matrix(30, 12, &decaying(12, 0.8), 0.0, 7);
    let space = Fitter::ExactSvd.fit(d.view(), 50, 0).unwrap();
    assert_eq!(space.components(), 12, "k clamps to min(n, m)");
    assert_eq!(space.samples, 12);
    let (_, s) = exact(d.view());
    for i in 0..12 {
        assert!((f64::from(space.singular_values[i]) - s[i]).abs() < f32_tol(30) * s[0]);
    }
    assert!(Fitter::ExactSvd.fit(d.view(), 0, 0).is_err());
}

#[test]
fn em_pca_reports_convergence_and_is_reproducible() {
    let d = spectrum_matrix(60, 40, &decaying(8, 0.6), 0.001, 3);
    let params = EmPcaParams::default();
    let (a, report) = params.fit_with_report(d.view(), 6, 11).unwrap();
    assert!(report.converged && report.iterations < params.max_iterations, "{report:?}");
    let (b, _) = params.fit_with_report(d.view(), 6, 11).unwrap();
    assert_eq!(a, b, "same seed, same result");
    // The reported error is the measured one (energy bookkeeping in f64 vs a direct f64
    // residual: they differ by rounding of the f32 basis only).
    let measured = projection_error(a.basis.view(), d.view());
    assert!((report.projection_error - measured).abs() < f32_tol(60), "{report:?} vs {measured}");
    let stopped = EmPcaParams { max_iterations: 1, tolerance: 0.0 }
        .fit_with_report(d.view(), 6, 11)
        .unwrap()
        .1;
    assert!(!stopped.converged && stopped.iterations == 1);
    assert!(EmPcaParams { max_iterations: 5, tolerance: f64::NAN }.fit(d.view(), 6, 1).is_err());
}

#[test]
fn fitters_round_trip_through_json_and_names() {
    for name in Fitter::NAMES {
        let f = Fitter::by_name(name).unwrap();
        assert_eq!(f.name(), name);
        let json = serde_json::to_string(&f).unwrap();
        assert_eq!(serde_json::from_str::<Fitter>(&json).unwrap(), f, "{json}");
    }
    assert_eq!(
        serde_json::to_value(Fitter::default()).unwrap(),
        serde_json::json!({"method": "randomized_svd", "oversample": 20, "power_iterations": 3})
    );
}

#[test]
fn centred_fit_carries_the_mean() {
    // Columns = a common offset + rank-2 variation: centred, 2 components capture it.
    let base = spectrum_matrix(20, 15, &[3.0, 1.0], 0.0, 5);
    let offset: Vec<f32> = (0..20).map(|i| 5.0 + i as f32).collect();
    let mut d = base.clone();
    for mut c in d.columns_mut() {
        for (x, o) in c.iter_mut().zip(&offset) {
            *x += o;
        }
    }
    let space = Fitter::ExactSvd.fit_centered(d.view(), 3, 0).unwrap();
    let mean = space.mean.as_ref().unwrap();
    let (_, sb) = exact(base.view());
    // The base columns are not centred themselves, so compare with the SVD of the
    // centred data computed independently.
    let mut centred = d.mapv(f64::from);
    let mu = centred.mean_axis(ndarray::Axis(1)).unwrap();
    for mut c in centred.columns_mut() {
        c -= &mu;
    }
    for (a, b) in mean.iter().zip(&mu) {
        assert!((f64::from(*a) - b).abs() < f32_tol(15) * 25.0);
    }
    let s = btf_linalg::singular_values(centred.view()).unwrap();
    assert!(s[2] < f32_tol(20) * 25.0 * s[0], "centred data have rank 2: {s}");
    assert!(sb[0] > 0.0);
    assert!(space.projection_error(d.view()).unwrap() < f32_tol(20) * 25.0);
}
