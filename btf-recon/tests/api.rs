//! API tests of btf-recon: the reconstruction's properties on random
//! orthonormal models over a small sampling (`Sampling::regular_hemisphere(2, 6)`:
//! 11 directions, n = 121 pairs) and tiny textures.

use btf_color::ModelChannel;
use btf_core::{Btf, Limits, NoProgress, Sampling};
use btf_model::{ChannelModel, LinearModel, ModelKind};
use btf_recon::{
    ChannelModels, CrossValidation, Error, Guard, Noise, PatchGrid, ReconParams, ReconTile,
    Reconstructor, Solver, TILE_MAGIC, assemble, choose_model, cross_validate, evaluate,
    evaluate_with_projection, project_into, projection_errors, reconstruct_material,
    reconstruct_material_rows, relative_error, tile_rows,
};
use ndarray::{Array1, Array2, ShapeBuilder};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

const EPS: f64 = f32::EPSILON as f64;

fn hemi() -> Sampling {
    Sampling::regular_hemisphere(2, 6)
}

fn gaussian(rows: usize, cols: usize, rng: &mut ChaCha8Rng) -> Array2<f64> {
    Array2::from_shape_fn((rows, cols).f(), |_| rng.sample::<f64, _>(StandardNormal))
}

/// A model with a random orthonormal basis (QR of a Gaussian matrix, in f64, stored f32)
/// and singular values `σ_j = decay^j`. With `constant`, the first basis vector is the
/// normalised constant vector, so constants lie in the span.
fn random_model(
    kind: ModelKind,
    channel: ModelChannel,
    k: usize,
    decay: f64,
    constant: bool,
    seed: u64,
) -> ChannelModel {
    let s = hemi();
    let rows = kind.texels_per_column() * s.len() * s.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut g = gaussian(rows, k, &mut rng);
    if constant {
        g.column_mut(0).fill(1.0);
    }
    let q = btf_linalg::orthonormalize(g.view());
    let basis = q.mapv(|v| v as f32);
    let sv = Array1::from_shape_fn(k, |j| decay.powi(j as i32) as f32);
    ChannelModel::new(kind, channel, s.clone(), s, basis, sv).unwrap()
}

/// The model centred on a random mean `μ` (entries N(0, 1)).
fn with_random_mean(model: ChannelModel, seed: u64) -> ChannelModel {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let rows = model.basis().nrows();
    model.with_mean(Array1::from_shape_fn(rows, |_| rng.sample::<f32, _>(StandardNormal))).unwrap()
}

/// An ABTF model whose basis is `I_{p²} ⊗ U₁` for an ABRDF basis `U₁` (column
/// `t·k₁ + j` is `u_j` placed at texel `t`): orthonormal, and every patch of a texture
/// whose texels lie in span(U₁) lies in its span, so whole overlapping textures are
/// exactly representable.
fn kron_model(abrdf: &ChannelModel, patch: usize) -> ChannelModel {
    let (n, k1) = abrdf.basis().dim();
    let p2 = patch * patch;
    let mut basis = Array2::<f32>::zeros((p2 * n, p2 * k1).f());
    for t in 0..p2 {
        for j in 0..k1 {
            basis
                .column_mut(t * k1 + j)
                .slice_mut(ndarray::s![t * n..(t + 1) * n])
                .assign(&abrdf.basis().column(j));
        }
    }
    let sv = Array1::from_shape_fn(p2 * k1, |c| abrdf.singular_values()[c % k1]);
    let s = abrdf.lights().clone();
    let model =
        ChannelModel::new(ModelKind::Abtf { patch }, abrdf.channel(), s.clone(), s, basis, sv)
            .unwrap();
    match abrdf.mean() {
        // The patch mean is the texel mean at every texel of the patch.
        Some(mu) => model.with_mean(Array1::from_shape_fn(p2 * n, |i| mu[i % n])).unwrap(),
        None => model,
    }
}

/// `count` distinct random pairs of the hemisphere sampling.
fn random_pairs(count: usize, seed: u64) -> Vec<(usize, usize)> {
    use rand::seq::SliceRandom;
    let nl = hemi().len();
    let mut all: Vec<(usize, usize)> = (0..nl * nl).map(|r| (r % nl, r / nl)).collect();
    all.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
    all.truncate(count);
    all
}

/// `m` random columns `μ + U c` in the (affine) span of the model (patch columns for an
/// ABTF model).
fn span_texture(model: &dyn LinearModel, m: usize, seed: u64) -> Array2<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let c = gaussian(model.components(), m, &mut rng).mapv(|v| v as f32);
    let mut x = btf_linalg::matmul(model.basis(), c.view());
    if let Some(mu) = model.mean() {
        for mut col in x.columns_mut() {
            col += &mu;
        }
    }
    x
}

/// Measured rows `(I ⊗ M) x` of patch columns `x` (`p²n × cols`).
fn measure_columns(
    model: &dyn LinearModel,
    pairs: &[(usize, usize)],
    x: &Array2<f32>,
) -> Array2<f32> {
    let (p2, n, nl, ns) =
        (model.kind().texels_per_column(), model.pairs(), model.lights().len(), pairs.len());
    Array2::from_shape_fn((p2 * ns, x.ncols()).f(), |(row, j)| {
        let (t, i) = (row / ns, row % ns);
        let (l, v) = pairs[i];
        x[[t * n + v * nl + l, j]]
    })
}

fn frob(a: &Array2<f32>, b: &Array2<f32>) -> f64 {
    let a: Vec<f32> = a.iter().copied().collect();
    let b: Vec<f32> = b.iter().copied().collect();
    relative_error(&a, &b)
}

/// Error bound for a reconstruction through an f32 operator of a `rows×k` system with
/// condition κ: backward error of the f32 products (≤ dims·ε each, two products and the
/// rounding of P and of the data) amplified by κ. The classic worst-case γ_n = nε.
fn bound(kappa: f64, rows: usize, k: usize, n_rows: usize) -> f64 {
    4.0 * (kappa + 1.0) * EPS * (rows + k + n_rows) as f64
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// B in span(U) and MU of full column rank ⇒ the reconstruction is exact (to the
    /// rounding bound), for ABRDF and ABTF patch columns.
    #[test]
    fn span_data_are_reconstructed_exactly(
        patch in 1usize..=2, k in 3usize..=16, extra in 0usize..=6, seed in 0u64..1000, centred: bool,
    ) {
        let kind = if patch == 1 { ModelKind::Abrdf } else { ModelKind::Abtf { patch } };
        let mut model = random_model(kind, ModelChannel::LogY, k, 0.8, false, seed);
        if centred {
            model = with_random_mean(model, seed + 3);
        }
        let ns = k.div_ceil(patch * patch) + extra;
        let pairs = random_pairs(ns, seed + 1);
        let rec = Reconstructor::pseudo_inverse(&model, &pairs, None).unwrap();
        let info = rec.info().clone();
        prop_assert_eq!(info.rank, k);
        let x = span_texture(&model, 7, seed + 2);
        let got = rec.reconstruct_columns(measure_columns(&model, &pairs, &x).view());
        let err = frob(&x, &got);
        prop_assert!(err <= bound(info.condition, info.rows, k, model.basis().nrows()), "error {err:e}, κ {}", info.condition);
        // The explicit operator U (MU)⁺ gives the same columns (μ + U(MU)⁺(b̃ − Mμ) if centred).
        let full = rec.full_operator();
        let mut b = measure_columns(&model, &pairs, &x);
        if let Some(mu) = model.mean() {
            let mu = Array2::from_shape_vec((mu.len(), 1).f(), mu.to_vec()).unwrap();
            let mmu = measure_columns(&model, &pairs, &mu);
            for mut col in b.columns_mut() {
                col -= &mmu.column(0);
            }
        }
        let mut again = btf_linalg::matmul(full.view(), b.view());
        if let Some(mu) = model.mean() {
            for mut col in again.columns_mut() {
                col += &mu;
            }
        }
        prop_assert!(frob(&got, &again) <= bound(info.condition, info.rows, k, model.basis().nrows()));
    }

    /// Every pair measured (M = I) ⇒ the reconstruction equals the projection U(UᵀB) on
    /// the same blended patch layout, for arbitrary data (not in the span).
    #[test]
    fn all_pairs_measured_equals_projection(patch in 1usize..=3, k in 2usize..=12, seed in 0u64..1000, centred: bool) {
        let kind = if patch == 1 { ModelKind::Abrdf } else { ModelKind::Abtf { patch } };
        let mut model = random_model(kind, ModelChannel::UOverY, k, 0.9, false, seed);
        if centred {
            model = with_random_mean(model, seed + 3);
        }
        let n = model.pairs();
        let nl = model.lights().len();
        let pairs: Vec<(usize, usize)> = (0..n).map(|r| (r % nl, r / nl)).collect();
        let (w, h) = (patch + 2, patch + 1);
        let grid = PatchGrid::new(w, h, patch).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let data: Vec<f32> = (0..w * h * n).map(|_| rng.sample::<f64, _>(StandardNormal) as f32).collect();
        let rec = Reconstructor::pseudo_inverse(&model, &pairs, None).unwrap();
        let mut a = vec![0.0; w * h * n];
        let mut b = vec![0.0; w * h * n];
        rec.reconstruct_into(&data, grid, &mut a, 1 << 16, &NoProgress).unwrap();
        project_into(&model, &data, grid, &mut b, 1 << 16, &NoProgress).unwrap();
        // (U)⁺ − Uᵀ is of the order of U's orthonormality error (f32 storage, ≈ √n'·ε),
        // κ(U) ≈ 1; relative to the projection's norm.
        let e = relative_error(&b, &a);
        prop_assert!(e <= bound(1.0, p2(patch) * n, k, p2(patch) * n), "error {e:e}");
    }

    /// Ridge with λ → 0 tends to the pseudo-inverse: the operators differ by about
    /// λ_rel·κ(MUΣ)² (first-order expansion of s/(s² + λ) = (1/s)(1 − λ/s² + …)), plus
    /// f32 rounding of both operators.
    #[test]
    fn ridge_tends_to_pseudo_inverse(patch in 1usize..=2, k in 3usize..=10, seed in 0u64..1000) {
        let kind = if patch == 1 { ModelKind::Abrdf } else { ModelKind::Abtf { patch } };
        let model = random_model(kind, ModelChannel::VOverY, k, 0.7, false, seed);
        let pairs = random_pairs(k.div_ceil(p2(patch)) + 3, seed + 5);
        let pinv = Reconstructor::pseudo_inverse(&model, &pairs, None).unwrap();
        let p0 = pinv.operator().to_owned();
        let mut last = f64::INFINITY;
        for rel in [1e-2, 1e-4, 1e-6, 1e-8] {
            let ridge = Reconstructor::ridge(&model, &pairs, rel).unwrap();
            let kappa = ridge.info().condition;
            let d = frob(&p0, &ridge.operator().to_owned());
            let rounding = bound(kappa.max(pinv.info().condition), pinv.info().rows, k, k);
            prop_assert!(d <= 2.0 * rel * kappa * kappa + rounding, "λ {rel}: {d:e} (κ {kappa})");
            prop_assert!(d <= last + rounding, "not decreasing: {d:e} after {last:e}");
            last = d;
        }
    }
}

/// The paper's plain method, unguarded: these tests check its numerics.
fn raw() -> ReconParams {
    ReconParams::default().guard(Guard::Off)
}

fn p2(p: usize) -> usize {
    p * p
}

fn constant_btf(w: usize, h: usize, rgb: [f32; 3]) -> Btf {
    let s = hemi();
    let mut btf = Btf::zeros(w, h, Btf::rgb_names(), s.clone(), s, &Limits::default()).unwrap();
    let plane = btf.texels() * btf.pairs();
    for (c, &value) in rgb.iter().enumerate() {
        btf.data_mut()[c * plane..(c + 1) * plane].fill(value);
    }
    btf
}

/// A constant BTF (every texel, every pair) is in the span of models holding the
/// constant vector; measured sparsely, reconstructed and blended over all overlapping
/// 3×3 patches (border texels covered by 1–8 patches), and decoded back to RGB, it must
/// come back as the constant everywhere.
#[test]
fn blending_a_constant_btf_returns_the_constant() {
    let kind = ModelKind::Abtf { patch: 3 };
    let models: Vec<ChannelModel> = ModelChannel::ALL
        .iter()
        .enumerate()
        .map(|(i, &c)| random_model(kind, c, 20, 0.9, true, 40 + i as u64))
        .collect();
    let refs: ChannelModels<'_> = [&models[0], &models[1], &models[2]];
    let rgb = [0.3f32, 0.5, 0.2];
    let full = constant_btf(5, 4, rgb);
    let pairs = random_pairs(6, 3); // 54 rows for 20 vectors
    let meas = btf_recon::Measurement::simulate(&full, &pairs, None).unwrap();
    // Unguarded: the measured range of a constant is the constant itself, so a guard would
    // clamp the very blending this test is about.
    let (out, report) = reconstruct_material(&refs, &meas, &raw(), &NoProgress).unwrap();
    let kappa = report.channels.iter().map(|r| r.solve.condition).fold(0.0, f64::max);
    // Model-11 values are O(1) (ln 0.43 ≈ −0.85), so an absolute bound of the relative
    // reconstruction bound, then the colour inverse (exp, 3×3 matrix): factor ≤ 4.
    let tol = 4.0 * bound(kappa, 54, 20, models[0].basis().nrows()) as f32;
    for (c, &want) in rgb.iter().enumerate() {
        for y in 0..4 {
            for x in 0..5 {
                for &v in out.abrdf(c, x, y) {
                    assert!((v - want).abs() <= tol, "channel {c} ({x},{y}): {v} vs {want}");
                }
            }
        }
    }
}

/// The full colour path with a complete basis (k = n, ABRDF, every pair measured):
/// RGB → model 11 → reconstruct → exact inverse returns the input; evaluate reports
/// zero projection and reconstruction error.
#[test]
fn complete_basis_round_trips_rgb_and_evaluates_to_zero() {
    let s = Sampling::regular_hemisphere(1, 3); // 4 directions, 16 pairs
    let n = s.len() * s.len();
    let models: Vec<ChannelModel> = ModelChannel::ALL
        .iter()
        .map(|&c| {
            ChannelModel::new(
                ModelKind::Abrdf,
                c,
                s.clone(),
                s.clone(),
                Array2::eye(n),
                Array1::ones(n),
            )
            .unwrap()
        })
        .collect();
    let refs: ChannelModels<'_> = [&models[0], &models[1], &models[2]];
    let mut full =
        Btf::zeros(3, 2, Btf::rgb_names(), s.clone(), s.clone(), &Limits::default()).unwrap();
    for (i, v) in full.data_mut().iter_mut().enumerate() {
        *v = 0.05 + ((i * 37) % 19) as f32 * 0.05;
    }
    let pairs: Vec<(usize, usize)> = (0..n).map(|r| (r % 4, r / 4)).collect();
    let (eval, rec) = evaluate(&refs, &full, &pairs, None, &raw(), &NoProgress).unwrap();
    // Identity basis: every product is exact, only the colour transform rounds (values ≤ 1).
    for (a, b) in rec.data().iter().zip(full.data()) {
        assert!((a - b).abs() < 4e-6, "{a} vs {b}");
    }
    for e in
        eval.reconstruction_error.to_array().into_iter().chain(eval.projection_error.to_array())
    {
        assert!(e < 1e-6, "{eval:?}");
    }
    assert!(eval.psnr_rgb > 100.0 && eval.psnr_rgb_clamped >= eval.psnr_rgb, "{eval:?}");
    assert!(eval.rgb_error < 1e-5 && eval.out_of_range == 0.0, "{eval:?}");
    let json = serde_json::to_value(&eval).unwrap();
    for key in ["projection_error", "reconstruction_error"] {
        for ch in ["log_y", "u_over_y", "v_over_y"] {
            assert!(json[key][ch].is_number(), "{key}.{ch} in {json}");
        }
    }
}

#[test]
fn too_few_or_badly_placed_pairs_say_how_many_are_needed() {
    let model = random_model(ModelKind::Abtf { patch: 2 }, ModelChannel::LogY, 18, 0.9, false, 9);
    let err = Reconstructor::pseudo_inverse(&model, &random_pairs(4, 1), None).unwrap_err();
    match &err {
        Error::RankDeficient { pairs_needed, rows, rank, .. } => {
            assert_eq!((*pairs_needed, *rows, *rank), (5, 16, 16));
        }
        other => panic!("{other}"),
    }
    assert!(err.to_string().contains("at least 5 pairs"), "{err}");
    // A basis that vanishes on the rows of light 0: pairs with light 0 see nothing.
    let s = hemi();
    let nl = s.len();
    let mut basis =
        random_model(ModelKind::Abrdf, ModelChannel::LogY, 4, 0.9, false, 2).basis().to_owned();
    for v in 0..nl {
        basis.row_mut(v * nl).fill(0.0);
    }
    let m = ChannelModel::new(
        ModelKind::Abrdf,
        ModelChannel::LogY,
        s.clone(),
        s,
        basis,
        Array1::ones(4),
    )
    .unwrap();
    let pairs: Vec<(usize, usize)> = (0..6).map(|v| (0, v)).collect();
    let err = Reconstructor::pseudo_inverse(&m, &pairs, None).unwrap_err();
    assert!(matches!(err, Error::RankDeficient { rank: 0, .. }), "{err}");
    assert!(err.to_string().contains("badly placed"), "{err}");
    // Ridge cannot help either: MUΣ is zero, which it reports instead of returning zeros.
    assert!(matches!(Reconstructor::ridge(&m, &pairs, 1e-3), Err(Error::InvalidParameter { .. })));
    assert!(matches!(
        Reconstructor::pseudo_inverse(&m, &[(0, 0), (0, 0)], None),
        Err(Error::DuplicatePair { .. })
    ));
}

/// The cross-validation residual from its O(r²)-per-λ expansion equals the brute-force
/// one: solve ridge on the training pairs, predict the held-out pairs, sum squares.
#[test]
fn cv_residual_matches_brute_force() {
    // Centred, so the held-out prediction must also subtract and add the mean.
    let model =
        with_random_mean(random_model(ModelKind::Abrdf, ModelChannel::LogY, 6, 0.8, false, 21), 24);
    let pairs = random_pairs(10, 22);
    let (w, h) = (4, 3);
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let measured: Vec<f32> =
        (0..w * h * pairs.len()).map(|_| rng.sample::<f64, _>(StandardNormal) as f32).collect();
    let lambdas = vec![1e-1, 1e-3];
    let params = CrossValidation { folds: 2, seed: 5, lambdas: lambdas.clone(), max_columns: 1000 };
    let report = cross_validate(&model, &pairs, &measured, w, h, &params).unwrap();

    // The fold assignment, reproduced: shuffle 0..ns with the seed, i-th shuffled → fold i mod K.
    use rand::seq::SliceRandom;
    let ns = pairs.len();
    let mut order: Vec<usize> = (0..ns).collect();
    order.shuffle(&mut ChaCha8Rng::seed_from_u64(5));
    let mut fold_of = vec![0; ns];
    for (pos, &i) in order.iter().enumerate() {
        fold_of[i] = pos % 2;
    }
    // λ is relative to ‖MUΣ‖² of the *full* sample set in every fold; the training-set
    // reconstructor normalises by its own ‖M_trUΣ‖², so convert.
    let smax = |ps: &[(usize, usize)]| {
        let nl = model.lights().len();
        let a = Array2::from_shape_fn((ps.len(), 6).f(), |(i, j)| {
            let (l, v) = ps[i];
            f64::from(model.basis()[[v * nl + l, j]]) * f64::from(model.singular_values()[j])
        });
        btf_linalg::singular_values(a.view()).unwrap()[0]
    };
    let s_full = smax(&pairs);
    for (li, &rel) in lambdas.iter().enumerate() {
        let (mut res, mut tot) = (0.0f64, 0.0f64);
        for fold in 0..2 {
            let train: Vec<usize> = (0..ns).filter(|&i| fold_of[i] != fold).collect();
            let test: Vec<usize> = (0..ns).filter(|&i| fold_of[i] == fold).collect();
            let tp: Vec<(usize, usize)> = train.iter().map(|&i| pairs[i]).collect();
            let rel_tr = rel * s_full * s_full / (smax(&tp) * smax(&tp));
            let rec = Reconstructor::ridge(&model, &tp, rel_tr).unwrap();
            let cols = Array2::from_shape_fn((train.len(), w * h).f(), |(r, t)| {
                measured[t * ns + train[r]]
            });
            let pred = rec.reconstruct_columns(cols.view());
            let nl = model.lights().len();
            for t in 0..w * h {
                for &i in &test {
                    let (l, v) = pairs[i];
                    let d = f64::from(pred[[v * nl + l, t]]) - f64::from(measured[t * ns + i]);
                    res += d * d;
                    tot += f64::from(measured[t * ns + i]).powi(2);
                }
            }
        }
        let brute = (res / tot).sqrt();
        // f32 operator and products against an f64 expansion: errors O(1), relative
        // agreement to ≈ κ·dims·ε (κ ≤ 1e3 here for λ ≥ 1e-3·σmax²).
        assert!(
            (brute - report.errors[li]).abs() <= 1e-4 * brute,
            "λ {rel}: {brute} vs {}",
            report.errors[li]
        );
    }
}

/// Fewer pairs than k/p²: the pseudo-inverse refuses, cross-validated ridge gives a
/// usable answer, and its λ beats both ends of the grid on the (unseen) ground truth.
/// Data follow the ridge prior: coefficients c_j ~ σ_j·N(0,1), plus noise of 5 % of the
/// typical value, so that λ → 0 (interpolating the noise) is measurably worse.
#[test]
fn cross_validated_ridge_below_the_pair_limit() {
    let k = 24;
    let model = random_model(ModelKind::Abrdf, ModelChannel::LogY, k, 0.8, false, 31);
    let (w, h) = (8, 8);
    let m = w * h;
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    let c = Array2::from_shape_fn((k, m).f(), |(j, _)| {
        (0.8f64.powi(j as i32) * rng.sample::<f64, _>(StandardNormal)) as f32
    });
    let truth = btf_linalg::matmul(model.basis(), c.view());
    let pairs = random_pairs(16, 33);
    assert!(matches!(
        Reconstructor::pseudo_inverse(&model, &pairs, None),
        Err(Error::RankDeficient { pairs_needed: 24, .. })
    ));
    let mut measured = measure_columns(&model, &pairs, &truth);
    let scale = (measured.iter().map(|v| f64::from(*v).powi(2)).sum::<f64>()
        / measured.len() as f64)
        .sqrt() as f32;
    measured.mapv_inplace(|v| v + 0.05 * scale * rng.sample::<f32, _>(StandardNormal));
    let cv = CrossValidation::default();
    let (rec, report) =
        Reconstructor::ridge_cv(&model, &pairs, measured.view(), w, h, &cv).unwrap();
    let err_at = |rel: f64| {
        let r = Reconstructor::ridge(&model, &pairs, rel).unwrap();
        frob(&truth, &r.reconstruct_channel(measured.view(), w, h).unwrap())
    };
    let chosen = frob(&truth, &rec.reconstruct_channel(measured.view(), w, h).unwrap());
    let (lo, hi) = (err_at(1e-12), err_at(1.0));
    assert!(
        chosen < lo && chosen < hi,
        "chosen λ {:.1e}: {chosen:.3} vs {lo:.3} (λ→0), {hi:.3} (λ=1)",
        report.best_lambda()
    );
    assert!(chosen < 0.7, "usable: {chosen}");
}

/// Two clusters with unrelated bases: a measurement of a material from either is
/// assigned to its own cluster by the cross-validated residual.
#[test]
fn model_choice_finds_the_generating_cluster() {
    let k1 = 4;
    let a = kron_model(&random_model(ModelKind::Abrdf, ModelChannel::LogY, k1, 0.9, false, 51), 2);
    let b = kron_model(&random_model(ModelKind::Abrdf, ModelChannel::LogY, k1, 0.9, false, 52), 2);
    let (pa, pb) = (abrdf_part(&a, k1), abrdf_part(&b, k1));
    let pairs = random_pairs(8, 53);
    let (w, h) = (5, 5);
    let params = CrossValidation::default();
    for (truth_index, truth) in [(0usize, &pa), (1, &pb)] {
        let texture = span_texture(truth, w * h, 60 + truth_index as u64);
        let measured = measure_columns(truth, &pairs, &texture);
        let cands: [&dyn LinearModel; 2] = [&a, &b];
        let flat: Vec<f32> = measured.t().iter().copied().collect();
        let choice = choose_model(&cands, &pairs, &flat, w, h, &params).unwrap();
        assert_eq!(choice.best, truth_index, "{choice:?}");
        // The wrong cluster leaves a large held-out residual, the right one almost none.
        assert!(
            choice.scores[truth_index] < 1e-3 && choice.scores[1 - truth_index] > 0.1,
            "{choice:?}"
        );
    }
}

/// The ABRDF model `U₁` inside a [`kron_model`] (its first `k₁` columns, first block).
fn abrdf_part(m: &ChannelModel, k1: usize) -> ChannelModel {
    let n = m.pairs();
    let basis = m.basis().slice(ndarray::s![..n, ..k1]).to_owned();
    let basis = Array2::from_shape_vec((n, k1).f(), basis.t().iter().copied().collect()).unwrap();
    let s = m.lights().clone();
    ChannelModel::new(
        ModelKind::Abrdf,
        m.channel(),
        s.clone(),
        s,
        basis,
        m.singular_values().slice(ndarray::s![..k1]).to_owned(),
    )
    .unwrap()
}

/// A whole texture in the span of an ABTF model (texels in span(U₁) under a
/// `I ⊗ U₁` basis), sparsely measured, reconstructed over all overlapping patches and
/// blended: exact, border texels included.
#[test]
fn whole_abtf_texture_in_the_span_is_exact() {
    for centred in [false, true] {
        let k1 = 3;
        let mut one = random_model(ModelKind::Abrdf, ModelChannel::LogY, k1, 0.9, false, 81);
        if centred {
            one = with_random_mean(one, 84);
        }
        let model = kron_model(&one, 3);
        let (w, h) = (5, 4);
        let texture = span_texture(&one, w * h, 82); // n × m
        let pairs = random_pairs(5, 83); // 45 rows for 27 vectors
        let measured = measure_columns(&one, &pairs, &texture); // ns × m
        let rec = Reconstructor::pseudo_inverse(&model, &pairs, None).unwrap();
        let out = rec.reconstruct_channel(measured.view(), w, h).unwrap();
        let info = rec.info();
        let err = frob(&texture, &out);
        let tol = bound(info.condition, info.rows, info.components, model.basis().nrows());
        assert!(err <= tol, "centred {centred}: {err:e} {info:?}");
    }
}

#[test]
fn noise_and_solver_plumbing() {
    let kind = ModelKind::Abrdf;
    let models: Vec<ChannelModel> = ModelChannel::ALL
        .iter()
        .enumerate()
        .map(|(i, &c)| random_model(kind, c, 6, 0.9, true, 70 + i as u64))
        .collect();
    let refs: ChannelModels<'_> = [&models[0], &models[1], &models[2]];
    let full = constant_btf(3, 3, [0.4, 0.4, 0.4]);
    let pairs = random_pairs(12, 71);
    let noise = Noise { shot: 0.0, read: 1e-3, seed: 1 };
    let params = raw().solver(Solver::RidgeCv(CrossValidation::default()));
    let (eval, _) = evaluate(&refs, &full, &pairs, Some(&noise), &params, &NoProgress).unwrap();
    assert!(eval.channels.iter().all(|c| c.cross_validation.is_some() && c.solve.lambda.is_some()));
    // Read noise 1e-3 on 0.4: the log-Y error is of the order 1e-3/0.4 relative to
    // |ln 0.4| ≈ 0.9, far below 1 %.
    assert!(eval.reconstruction_error.log_y < 1e-2, "{eval:?}");
    // The projection of a constant onto models containing it is exact.
    assert!(eval.projection_error.log_y < 1e-5, "{eval:?}");
}

/// Projection errors handed to `evaluate_with_projection` are what `evaluate` computes:
/// `projection_errors` on the colour-model-11 truth (checked on a material the models do not
/// contain, so the errors are far from zero); the rest of the evaluation is unchanged.
#[test]
fn known_projection_errors_are_the_computed_ones() {
    let models: Vec<ChannelModel> = ModelChannel::ALL
        .iter()
        .enumerate()
        .map(|(i, &c)| random_model(ModelKind::Abrdf, c, 8, 0.9, false, 90 + i as u64))
        .collect();
    let refs: ChannelModels<'_> = [&models[0], &models[1], &models[2]];
    let mut full = constant_btf(3, 3, [0.4, 0.3, 0.2]);
    for (i, v) in full.data_mut().iter_mut().enumerate() {
        *v *= 1.0 + 0.5 * ((i * 13) % 7) as f32 / 7.0;
    }
    let pairs = random_pairs(12, 91);
    let (eval, rec) = evaluate(&refs, &full, &pairs, None, &raw(), &NoProgress).unwrap();
    let mut model11 = full.clone();
    model11.encode_model11().unwrap();
    let direct =
        projection_errors(&refs, &model11, ReconParams::default().batch_bytes, &NoProgress)
            .unwrap();
    assert_eq!(direct, eval.projection_error);
    assert!(direct.log_y > 1e-3, "{direct:?}");
    let (known, rec2) =
        evaluate_with_projection(&refs, &full, &pairs, None, &raw(), Some(direct), &NoProgress)
            .unwrap();
    assert_eq!(known.projection_error, direct);
    assert_eq!(known.reconstruction_error, eval.reconstruction_error);
    assert_eq!(rec2.data(), rec.data());
}

/// A material of varied positive RGB values on the hemisphere sampling.
fn varied_btf(w: usize, h: usize, seed: u64) -> Btf {
    let mut btf = constant_btf(w, h, [0.3, 0.4, 0.2]);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for v in btf.data_mut() {
        *v *= 0.5 + rng.random::<f32>();
    }
    btf
}

/// Cluster models of one kind (the `v_over_y` one centred, so the offset path is taken).
fn cluster(kind: ModelKind, k: usize, seed: u64) -> Vec<ChannelModel> {
    ModelChannel::ALL
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            let m = random_model(kind, c, k, 0.9, true, seed + i as u64);
            if i == 2 { with_random_mean(m, seed + 10) } else { m }
        })
        .collect()
}

/// Every band of rows, reconstructed alone, holds exactly the bits of those rows of the
/// whole reconstruction: for ABTF (p = 3, bands thinner and thicker than a patch) and
/// ABRDF models, the pseudo-inverse with the measured guard and cross-validated ridge
/// (whose λ and bounds come from the whole measurement), batches smaller than a row of
/// patch positions and the default, and bands computed on one thread against the whole on
/// the default pool. The guard's counts of a partition add up to the whole's.
#[test]
fn bands_are_bit_identical_to_the_whole() {
    let (w, h) = (7, 9);
    let full = varied_btf(w, h, 5);
    let pairs = random_pairs(8, 6);
    let meas = btf_recon::Measurement::simulate(&full, &pairs, None).unwrap();
    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    for (kind, k) in [(ModelKind::Abtf { patch: 3 }, 20), (ModelKind::Abrdf, 6)] {
        let models = cluster(kind, k, 300);
        let refs: ChannelModels<'_> = [&models[0], &models[1], &models[2]];
        let solvers =
            [ReconParams::default(), raw().solver(Solver::RidgeCv(CrossValidation::default()))];
        for base in solvers {
            // A patch column of the ABTF case takes 4·(9·8 + 20 + 9·121) = 4724 bytes: 600
            // bytes make batches of one column, 9448 of two (so a row of 5 positions is cut
            // and, without the row rule, batches would straddle rows and reorder sums of
            // three and more contributions), 47240 of two whole rows (so a band's crop must
            // start on an even row of positions), the default one batch of all 7 rows. An
            // ABRDF column takes 4·(8 + 6 + 121) = 540 bytes: one column, 2 rows of 7, all.
            for batch_bytes in [600, 9448, 47240, ReconParams::default().batch_bytes] {
                let params = base.clone().batch_bytes(batch_bytes);
                let (whole, report) =
                    reconstruct_material(&refs, &meas, &params, &NoProgress).unwrap();
                let row = w * whole.pairs();
                for count in [1, 2, 4, 9] {
                    let mut clamped = [0u64; 3];
                    let mut negative = 0;
                    for index in 0..count {
                        let rows = tile_rows(h, index, count).unwrap();
                        let (band, band_report) = one_thread
                            .install(|| {
                                reconstruct_material_rows(
                                    &refs,
                                    &meas,
                                    rows.clone(),
                                    &params,
                                    &NoProgress,
                                )
                            })
                            .unwrap();
                        assert_eq!((band.width(), band.height()), (w, rows.len()));
                        for c in 0..3 {
                            let plane = whole.texels() * whole.pairs();
                            let want = &whole.data()
                                [c * plane + rows.start * row..c * plane + rows.end * row];
                            let got =
                                &band.data()[c * band.texels() * band.pairs()..][..want.len()];
                            assert!(
                                want.iter().zip(got).all(|(a, b)| a.to_bits() == b.to_bits()),
                                "{kind:?} {:?} batch {batch_bytes}: band {index} of {count} \
                                 differs in channel {c}",
                                params.solver
                            );
                        }
                        for (sum, n) in clamped.iter_mut().zip(band_report.guard.clamped) {
                            *sum += n;
                        }
                        negative += band_report.guard.negative_rgb;
                        assert_eq!(band_report.guard.bounds, report.guard.bounds);
                    }
                    assert_eq!(
                        (clamped, negative),
                        (report.guard.clamped, report.guard.negative_rgb)
                    );
                }
            }
        }
    }
    let models = cluster(ModelKind::Abtf { patch: 3 }, 20, 300);
    let refs: ChannelModels<'_> = [&models[0], &models[1], &models[2]];
    for bad in [0..0, 3..10, 9..9] {
        let err = reconstruct_material_rows(&refs, &meas, bad.clone(), &raw(), &NoProgress);
        assert!(matches!(err, Err(Error::InvalidParameter { .. })), "{bad:?}: {err:?}");
    }
}

/// Tiles written to files, given in any order, join into the whole reconstruction with
/// the whole guard report; a missing tile, a repeated one, one of another reconstruction
/// and damaged files are refused, each naming the file and what is wrong.
#[test]
fn tiles_assemble_into_the_whole_and_bad_sets_are_named() {
    let (w, h) = (6, 7);
    let full = varied_btf(w, h, 8);
    let pairs = random_pairs(8, 9);
    let meas = btf_recon::Measurement::simulate(&full, &pairs, None).unwrap();
    let models = cluster(ModelKind::Abtf { patch: 3 }, 20, 310);
    let refs: ChannelModels<'_> = [&models[0], &models[1], &models[2]];
    let params = ReconParams::default();
    let (whole, report) = reconstruct_material(&refs, &meas, &params, &NoProgress).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let run = serde_json::json!({ "model": "m", "pairs": pairs.len() });
    let count = 3;
    let paths: Vec<std::path::PathBuf> =
        (0..count).map(|i| dir.path().join(format!("t{i}.tile"))).collect();
    for (index, path) in paths.iter().enumerate() {
        let rows = tile_rows(h, index, count).unwrap();
        let (band, r) =
            reconstruct_material_rows(&refs, &meas, rows, &params, &NoProgress).unwrap();
        let tile = ReconTile::new(index, count, h, band, r.guard, run.clone()).unwrap();
        tile.write(path).unwrap();
        let back = ReconTile::read(path, &Limits::default()).unwrap();
        assert_eq!(back.header(), tile.header());
        assert_eq!(back.band().data(), tile.band().data());
    }
    let shuffled = vec![paths[2].clone(), paths[0].clone(), paths[1].clone()];
    let joined = assemble(&shuffled, &Limits::default(), &NoProgress).unwrap();
    assert_eq!(joined.btf.data(), whole.data());
    assert_eq!(joined.guard, report.guard);
    assert_eq!(joined.run, run);

    let message =
        |tiles: &[std::path::PathBuf]| match assemble(tiles, &Limits::default(), &NoProgress) {
            Err(e @ Error::Tile { .. }) => e.to_string(),
            other => panic!("expected a tile error, got {other:?}"),
        };
    let missing = message(&[paths[0].clone(), paths[2].clone()]);
    assert!(missing.contains("tile 1 of 3 (rows 2..4) is missing"), "{missing}");
    let twice = message(&[paths[0].clone(), paths[1].clone(), paths[1].clone(), paths[2].clone()]);
    assert!(
        twice.contains("t1.tile: is tile 1 of 3, as") && twice.ends_with("t1.tile is"),
        "{twice}"
    );

    // A tile of another run (another sample set) at the same place.
    let foreign = dir.path().join("foreign.tile");
    let rows = tile_rows(h, 1, count).unwrap();
    let (band, r) = reconstruct_material_rows(&refs, &meas, rows, &params, &NoProgress).unwrap();
    let other_run = serde_json::json!({ "model": "m", "pairs": 9 });
    ReconTile::new(1, count, h, band, r.guard, other_run).unwrap().write(&foreign).unwrap();
    let text = message(&[paths[0].clone(), foreign.clone(), paths[2].clone()]);
    assert!(
        text.contains("foreign.tile: belongs to another reconstruction")
            && text.contains("model, sample set"),
        "{text}"
    );

    // Damaged files: truncated, a wrong magic, a header describing other rows.
    let bytes = std::fs::read(&paths[1]).unwrap();
    let cut = dir.path().join("cut.tile");
    std::fs::write(&cut, &bytes[..bytes.len() - 4]).unwrap();
    let text = message(&[paths[0].clone(), cut.clone(), paths[2].clone()]);
    assert!(text.contains("cut.tile: is") && text.contains("bytes long"), "{text}");
    let junk = dir.path().join("junk.tile");
    std::fs::write(&junk, b"not a tile at all, just text").unwrap();
    assert!(message(&[junk]).contains("junk.tile: is not a tile file"));
    let mut shifted = ReconTile::read(&paths[1], &Limits::default()).unwrap().header().clone();
    shifted.rows = [3, 5];
    let header = serde_json::to_vec(&shifted).unwrap();
    let mut forged = TILE_MAGIC.to_vec();
    forged.extend((header.len() as u64).to_le_bytes());
    forged.extend(&header);
    forged.extend(vec![
        0u8;
        bytes.len()
            - 16
            - (u64::from_le_bytes(bytes[8..16].try_into().unwrap()) as usize)
    ]);
    let forged_path = dir.path().join("forged.tile");
    std::fs::write(&forged_path, forged).unwrap();
    let text = message(&[forged_path]);
    assert!(text.contains("holds rows 3..5, expected 2..4"), "{text}");
}
