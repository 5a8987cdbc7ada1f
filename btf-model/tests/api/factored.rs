//! The factored fit of DFMF materials (`MaterialSource::load_factors`) against the dense
//! fit of the same files.
//!
//! Both paths read the same f16 planes, so the f16 storage cancels: the dense path fits
//! `D = P + E`, where `P = U·SxVᵀ` is the exact product of the stored factors (what the
//! factored path fits, exactly) and `E` is the f32 rounding of the dense reader's product,
//! model-11 decode to RGB and the fit's encode back. The tests measure `‖E‖_F` and bound
//! every difference by it (perturbation theorems), plus the f32 rounding of the fits.

use btf_color::ModelChannel;
use btf_core::{Btf, Limits, MaterialSource, NoProgress, Sampling};
use btf_io::{FileSource, Format, ReadOptions, WriteOptions, read_dfmf_factors};
use btf_model::{
    Checkpoint, ClusterFitParams, FitOutcome, Fitter, LinearModel, ModelKind, PatchLayout,
    abtf_matrix, fit_cluster, fit_material,
};
use ndarray::{Array2, ShapeBuilder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common::*;

/// Stored components per channel.
const K: usize = 6;

/// A seeded linear-RGB material, 8×6 texels, 7 lights × 5 views: a few lobes of the
/// directions times texture maps, plus 1 % noise (so the model-11 data have full rank and
/// the truncation to `K` components matters).
fn material(seed: u64) -> Btf {
    let (lights, views) = (Sampling::regular_hemisphere(1, 6), Sampling::regular_hemisphere(1, 4));
    let (nl, nv) = (lights.len(), views.len());
    let (w, h) = (8, 6);
    let mut btf = Btf::zeros(w, h, Btf::rgb_names(), lights, views, &Limits::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let tex: Vec<[f32; 3]> = (0..w * h)
        .map(|_| {
            [rng.random_range(0.2..1.0), rng.random_range(0.0..1.0), rng.random_range(0.0..1.0)]
        })
        .collect();
    for c in 0..3 {
        for y in 0..h {
            for x in 0..w {
                let t = tex[y * w + x];
                let abrdf = btf.abrdf_mut(c, x, y);
                for v in 0..nv {
                    for l in 0..nl {
                        let diffuse = 0.2 + 0.1 * c as f32;
                        let lobe = ((l * 3 + v * 5 + c) % 7) as f32 / 7.0;
                        let gloss = if l == v { 2.0 } else { 0.1 };
                        abrdf[v * nl + l] = t[0] * diffuse
                            + t[1] * lobe
                            + t[2] * gloss
                            + rng.random_range(0.0..0.01);
                    }
                }
            }
        }
    }
    btf
}

/// A source that hides the factors of the files it reads: the dense path.
struct Dense(FileSource);

impl MaterialSource for Dense {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn name(&self, index: usize) -> String {
        self.0.name(index)
    }
    fn load(&self, index: usize) -> btf_core::Result<Btf> {
        self.0.load(index)
    }
}

/// Materials written as DFMF with `K` components, in a temporary folder.
fn files(count: usize) -> (tempfile::TempDir, Vec<std::path::PathBuf>) {
    let dir = tempfile::tempdir().unwrap();
    let paths = (0..count)
        .map(|i| {
            let path = dir.path().join(format!("mat{i}.btf"));
            let options = WriteOptions { format: Format::Dfmf, components: Some(K) };
            btf_io::write(&path, &material(10 + i as u64), &options).unwrap();
            path
        })
        .collect();
    (dir, paths)
}

fn params(kind: ModelKind, k: usize) -> ClusterFitParams {
    ClusterFitParams::new(kind).components([k; 3]).keep(64).fitter(Fitter::ExactSvd)
}

/// The dense path's data matrix of one channel and the exact product of the stored
/// factors in the same layout (f64, rounded to f32 only for the shared helpers).
fn data_and_product(
    path: &std::path::Path,
    kind: ModelKind,
    c: usize,
) -> (Array2<f32>, Array2<f64>) {
    let mut btf = btf_io::read(path, &ReadOptions::default()).unwrap();
    btf.encode_model11().unwrap();
    let f = read_dfmf_factors(path, &ReadOptions::default()).unwrap();
    let p = &f.planes[c];
    let prod = btf_linalg::matmul(p.u.mapv(f64::from).view(), p.sxv.mapv(f64::from).t());
    match kind {
        ModelKind::Abrdf => {
            let mut d = Array2::zeros(btf.channel_matrix(c).raw_dim().f());
            d.assign(&btf.channel_matrix(c));
            (d, prod)
        }
        ModelKind::Abtf { patch } => {
            let d = abtf_matrix(&btf, c, patch, PatchLayout::NonOverlapping).unwrap();
            let pb = Btf::from_data(
                btf.width(),
                btf.height(),
                vec!["p".into()],
                btf.lights().clone(),
                btf.views().clone(),
                prod.t().iter().map(|&x| x as f32).collect(),
            )
            .unwrap();
            // The product's ABTF columns in f64: its f32 copy plus the rounding residual.
            let pf = abtf_matrix(&pb, 0, patch, PatchLayout::NonOverlapping).unwrap();
            let rb = Btf::from_data(
                btf.width(),
                btf.height(),
                vec!["r".into()],
                btf.lights().clone(),
                btf.views().clone(),
                prod.t().iter().map(|&x| (x - f64::from(x as f32)) as f32).collect(),
            )
            .unwrap();
            let rf = abtf_matrix(&rb, 0, patch, PatchLayout::NonOverlapping).unwrap();
            (d, pf.mapv(f64::from) + rf.mapv(f64::from))
        }
    }
}

fn fro(a: &Array2<f64>) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `‖(I − A·Aᵀ)·B‖₂` for orthonormal `A`, `B`: the sine of the largest principal angle
/// between the spans when they have equal dimension (spectral norm via the f64 SVD).
fn sin_largest_angle(a: ndarray::ArrayView2<'_, f32>, b: ndarray::ArrayView2<'_, f32>) -> f64 {
    let (a, b) = (a.mapv(f64::from), b.mapv(f64::from));
    let r = &b - &btf_linalg::matmul(a.view(), btf_linalg::matmul(a.t(), b.view()).view());
    btf_linalg::thin_svd(r.view()).unwrap().s[0]
}

#[test]
fn factored_fit_agrees_with_the_dense_fit() {
    let (_dir, paths) = files(1);
    let factored = FileSource::new(paths.clone(), ReadOptions::default());
    let dense = Dense(FileSource::new(paths.clone(), ReadOptions::default()));
    assert!(factored.load_factors(0).unwrap().is_some());
    for kind in [ModelKind::Abrdf, ModelKind::Abtf { patch: 2 }] {
        // k = K: the whole rank-K range of the product; k = 3 < K: a truncation.
        for k in [K, 3] {
            let pf = params(kind, k);
            let a = fit_material(&factored, 0, &pf).unwrap();
            let b = fit_material(&dense, 0, &pf).unwrap();
            assert_eq!((a.name.as_str(), a.index), (b.name.as_str(), b.index));
            assert!(a.lights.same_directions(&b.lights, 0.0));
            for c in ModelChannel::ALL {
                let (sa, sb) = (&a.channels[c.index()], &b.channels[c.index()]);
                let (d, prod) = data_and_product(&paths[0], kind, c.index());
                let e = fro(&(d.mapv(f64::from) - &prod));
                let dn = fro(&d.mapv(f64::from));
                // The premise: E is f32 rounding of the decode/encode chain, a few ε per
                // element relative to 1 + |d| (|d| ≤ 12 for log Y), so ‖E‖/‖D‖ ≤ 64ε·13.
                assert!(
                    e / dn <= 64.0 * 13.0 * f64::from(f32::EPSILON),
                    "{kind:?} {c:?}: ‖E‖/‖D‖ {}",
                    e / dn
                );
                assert_eq!(sa.components(), k, "{kind:?} {c:?}");
                assert_eq!(sa.components(), sb.components());
                assert_eq!(sa.samples, sb.samples);
                assert!(sa.mean.is_none());
                let tol = f32_tol(d.nrows());
                // Weyl: |σ_i(P) − σ_i(P + E)| ≤ ‖E‖₂ ≤ ‖E‖_F.
                let s0 = f64::from(sb.singular_values[0]);
                for (x, y) in sa.singular_values.iter().zip(&sb.singular_values) {
                    let diff = (f64::from(*x) - f64::from(*y)).abs();
                    assert!(diff <= e + tol * s0, "{kind:?} {c:?} k={k}: σ {x} vs {y}");
                }
                // Projection error of the dense data: the factored basis is optimal for P,
                // so it is at most 2‖E‖/‖D‖ above the optimum (and never below it).
                let ea = projection_error(sa.basis.view(), d.view());
                let eb = projection_error(sb.basis.view(), d.view());
                assert!(ea - eb <= 2.0 * e / dn + tol, "{kind:?} {c:?} k={k}: {ea} vs {eb}");
                assert!(eb - ea <= tol, "{kind:?} {c:?} k={k}: {ea} vs {eb}");
                // The spans agree where the spectrum has a gap. Wedin: with residuals
                // ‖E·Ṽ‖ ≤ ‖E‖₂, sin θ_max ≤ ‖E‖₂ / (σ_k(D) − σ_{k+1}(P)), and by Weyl
                // σ_{k+1}(P) ≤ σ_{k+1}(D) + ‖E‖₂. (ABRDF, k = K: σ_{K+1}(P) = 0.)
                let (_, sv) = exact(d.view());
                let gap = sv[k - 1] - sv.get(k).copied().unwrap_or(0.0) - e;
                if gap > 0.0 {
                    let sin = sin_largest_angle(sb.basis.view(), sa.basis.view());
                    assert!(
                        sin <= e / gap + tol,
                        "{kind:?} {c:?} k={k}: sin θ {sin}, bound {}",
                        e / gap
                    );
                } else {
                    panic!("{kind:?} {c:?} k={k}: no spectral gap to compare spans at");
                }
                assert!(orthonormality_error(sa.basis.view()) <= tol);
            }
        }
    }
}

/// More components than stored: the factored path keeps `K` (the rank of the data).
#[test]
fn factored_fit_keeps_at_most_the_stored_rank() {
    let (_dir, paths) = files(1);
    let factored = FileSource::new(paths, ReadOptions::default());
    let fit = fit_material(&factored, 0, &params(ModelKind::Abrdf, 20)).unwrap();
    for space in &fit.channels {
        assert_eq!(space.components(), K);
        assert_eq!(space.samples, 48);
    }
    let fit = fit_material(&factored, 0, &params(ModelKind::Abtf { patch: 2 }, 20)).unwrap();
    for space in &fit.channels {
        assert_eq!(space.components(), 12); // min(p²K = 24, 4·3 patches)
        assert_eq!(space.samples, 12);
    }
}

/// A centred fit takes the dense path: bit-for-bit the fit of the factor-hiding source.
#[test]
fn centred_fit_uses_the_dense_path() {
    let (_dir, paths) = files(1);
    let factored = FileSource::new(paths.clone(), ReadOptions::default());
    let dense = Dense(FileSource::new(paths, ReadOptions::default()));
    let p = params(ModelKind::Abrdf, 4).mean(true);
    let a = fit_material(&factored, 0, &p).unwrap();
    let b = fit_material(&dense, 0, &p).unwrap();
    assert_eq!(a, b);
    assert!(a.channels[0].mean.is_some());
}

/// Checkpoints of factored fits have the same format: they load back equal, and a cluster
/// fit over factored files merges like the dense one (untruncated merges are exact, so the
/// cluster's singular values differ by at most `‖[E₁ E₂]‖_F` by Weyl).
#[test]
fn factored_checkpoints_and_cluster_fit() {
    let (dir, paths) = files(2);
    let factored = FileSource::new(paths.clone(), ReadOptions::default());
    let dense = Dense(FileSource::new(paths.clone(), ReadOptions::default()));
    let ck_dir = dir.path().join("ck");
    let p = params(ModelKind::Abrdf, K).checkpoint_dir(ck_dir.clone());
    let fit = fit_material(&factored, 1, &p).unwrap();
    for c in ModelChannel::ALL {
        let ck = Checkpoint::load(&ck_dir.join(Checkpoint::file_name(1, "mat1", c))).unwrap();
        assert_eq!(ck.space, fit.channels[c.index()]);
        assert_eq!((ck.index, ck.total), (1, 2));
    }
    let q = params(ModelKind::Abrdf, K);
    let done = |o: FitOutcome| match o {
        FitOutcome::Done(m) => m,
        other => panic!("not done: {other:?}"),
    };
    let a = done(fit_cluster(&factored, &q, &NoProgress).unwrap());
    let b = done(fit_cluster(&dense, &q, &NoProgress).unwrap());
    assert_eq!(a.info().components, [2 * K; 3]);
    assert_eq!(a.info().samples, b.info().samples);
    for c in ModelChannel::ALL {
        let e2: f64 = paths
            .iter()
            .map(|path| {
                let (d, prod) = data_and_product(path, ModelKind::Abrdf, c.index());
                fro(&(d.mapv(f64::from) - &prod)).powi(2)
            })
            .sum();
        let (sa, sb) = (a.channel(c).singular_values(), b.channel(c).singular_values());
        let tol = f32_tol(35) * f64::from(sb[0]);
        for (x, y) in sa.iter().zip(sb) {
            // The dense per-material fits keep the rank-K truncation D_K of a full-rank D,
            // and ‖D_K − P‖ ≤ ‖D_K − D‖ + ‖D − P‖ ≤ 2‖E‖ (Eckart–Young: D_K is at least as
            // close to D as the rank-K P); the merges are exact, so Weyl bounds the rest.
            assert!(
                (f64::from(*x) - f64::from(*y)).abs() <= 2.0 * e2.sqrt() + tol,
                "{c:?}: {x} vs {y}"
            );
        }
    }
}
