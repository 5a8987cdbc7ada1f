//! The factored reconstruction against the dense one, and its per-texel guard, on a
//! hand-built ill-conditioned ABRDF case: two measured pairs where the two basis vectors
//! nearly coincide. Texels measured consistently with the basis reconstruct inside any
//! sensible range; one texel measured inconsistently is amplified out of it.

use btf_color::ModelChannel;
use btf_core::{DfmfFactors, NoProgress};
use btf_io::ReadOptions;
use btf_model::{ChannelModel, ModelKind};
use btf_recon::{
    ChannelModels, Error, Guard, Measurement, ReconParams, reconstruct_factored,
    reconstruct_model11,
};
use ndarray::{Array1, Array2, ShapeBuilder};

mod common;
use common::{basis, sampling};

/// Texels of the 3×2 texture; texel [`BAD`] is measured inconsistently.
const TEXELS: usize = 6;
const BAD: usize = 4;

fn models(kind: ModelKind) -> Vec<ChannelModel> {
    let s = sampling();
    let rows = kind.texels_per_column() * 16;
    let u = if rows == 16 {
        basis()
    } else {
        Array2::from_shape_fn((rows, 2).f(), |(i, j)| f32::from(u8::from(i == j)))
    };
    ModelChannel::ALL
        .iter()
        .map(|&c| {
            ChannelModel::new(
                kind,
                c,
                s.clone(),
                s.clone(),
                u.clone(),
                Array1::from(vec![10.0, 1.0]),
            )
            .unwrap()
        })
        .collect()
}

/// Texel `t`'s values at the measured rows 0 and 1 of channel `c`: for a consistent texel,
/// rows 0 and 1 of `U·coef` with modest coefficients (so the whole ABRDF is modest too);
/// the bad texel gets values no small combination fits.
fn measured_values(c: usize, t: usize) -> [f32; 2] {
    if t == BAD {
        return [[-1.0, -2.0], [0.30, 0.20], [-0.10, 0.05]][c];
    }
    let u = basis();
    let base = [-1.5f32, 0.25, -0.05][c];
    let coef = [base / u[[0, 0]] * (1.0 + 0.05 * t as f32), 0.01 * t as f32 - 0.02];
    [0, 1].map(|r| u[[r, 0]] * coef[0] + u[[r, 1]] * coef[1])
}

fn measurement() -> Measurement {
    let s = sampling();
    let data: Vec<f32> =
        (0..3).flat_map(|c| (0..TEXELS).flat_map(move |t| measured_values(c, t))).collect();
    let names = ModelChannel::ALL.iter().map(|c| c.name().to_string()).collect();
    Measurement::from_data(3, 2, s.clone(), s, vec![(0, 0), (1, 0)], names, data).unwrap()
}

/// `U·SxVᵀ` of one channel: 16 values per texel.
fn product(f: &DfmfFactors, c: usize) -> Array2<f32> {
    btf_linalg::matmul(f.planes[c].u.view(), f.planes[c].sxv.t())
}

/// The rounding of one value of `U·c` in f32 with `k` terms: `k·ε·Σ|U_ij c_j|` (the
/// standard bound for a dot product), doubled for the second product the dense path takes.
fn rounding(u: &Array2<f32>, coef: &[f32], row: usize) -> f32 {
    let magnitude: f32 = coef.iter().enumerate().map(|(j, &c)| (u[[row, j]] * c).abs()).sum();
    2.0 * coef.len() as f32 * f32::EPSILON * magnitude
}

#[test]
fn without_the_guard_the_factors_are_the_dense_reconstruction() {
    let m = models(ModelKind::Abrdf);
    let refs: ChannelModels<'_> = [&m[0], &m[1], &m[2]];
    let params = ReconParams::default().guard(Guard::Off);
    let (dense, dense_report) =
        reconstruct_model11(&refs, &measurement(), &params, &NoProgress).unwrap();
    let (f, report) = reconstruct_factored(&refs, &measurement(), &params, &NoProgress).unwrap();
    assert_eq!((f.width, f.height), (3, 2));
    assert_eq!(report.guard.mode, "off");
    assert_eq!(report.guard.shrunk_texels, None);
    assert_eq!(report.channels, dense_report.channels, "the same solves");
    let kappa = report.channels[0].solve.condition;
    assert!(kappa > 100.0, "ill-conditioned, κ = {kappa}");
    for c in 0..3 {
        let p = &f.planes[c];
        assert_eq!(p.u, basis(), "U is the model's basis");
        let got = product(&f, c);
        for t in 0..TEXELS {
            let coef: Vec<f32> = p.sxv.row(t).to_vec();
            for (r, &want) in dense.abrdf(c, t % 3, t / 3).iter().enumerate() {
                // Both paths take the same two f32 products in other shapes: they may round
                // differently, by the bound of each (the coefficients' own rounding, κ-amplified,
                // is the same for both since P is shared).
                let tol = rounding(&p.u, &coef, r) + 4.0 * f32::EPSILON * want.abs();
                assert!(
                    (got[[r, t]] - want).abs() <= tol,
                    "c {c} t {t} r {r}: {} vs {want}",
                    got[[r, t]]
                );
            }
        }
    }
    // The case does what it is for: the bad texel leaves any range a material would have.
    assert!(product(&f, 0).column(BAD).iter().any(|v| !(-6.0..=3.0).contains(v)));
}

#[test]
fn the_texel_guard_pulls_only_the_bad_texel_and_keeps_it_in_bounds() {
    let m = models(ModelKind::Abrdf);
    let refs: ChannelModels<'_> = [&m[0], &m[1], &m[2]];
    let off = ReconParams::default().guard(Guard::Off);
    let (raw, _) = reconstruct_factored(&refs, &measurement(), &off, &NoProgress).unwrap();
    let guard = Guard::Training([[-3.0, 0.0], [0.1, 0.4], [-0.2, 0.1]]);
    let bounds = guard.bounds([&[], &[], &[]]).unwrap();
    let params = ReconParams::default().guard(guard);
    let (f, report) = reconstruct_factored(&refs, &measurement(), &params, &NoProgress).unwrap();
    assert_eq!(report.guard.mode, "training");
    let shrunk = report.guard.shrunk_texels.expect("a per-texel guard");
    for (c, &[lo, hi]) in bounds.iter().enumerate() {
        let (x, x_raw) = (product(&f, c), product(&raw, c));
        let outside: Vec<usize> =
            (0..TEXELS).filter(|&t| x_raw.column(t).iter().any(|&v| v < lo || v > hi)).collect();
        assert_eq!(shrunk[c], outside.len() as u64, "channel {c}");
        let values = x_raw.iter().filter(|&&v| v < lo || v > hi).count() as u64;
        assert_eq!(report.guard.clamped[c], values, "channel {c}");
        assert!(outside.iter().all(|&t| t == BAD), "channel {c}: {outside:?}");
        for t in 0..TEXELS {
            let coef: Vec<f32> = f.planes[c].sxv.row(t).to_vec();
            if !outside.contains(&t) {
                assert_eq!(
                    f.planes[c].sxv.row(t),
                    raw.planes[c].sxv.row(t),
                    "c {c} t {t} untouched"
                );
                continue;
            }
            // Inside the bounds up to the rounding of evaluating it, and as close to the raw
            // solution as that allows: some value sits on a bound.
            let mut nearest = f32::INFINITY;
            for r in 0..16 {
                let tol = rounding(&f.planes[c].u, &coef, r);
                let v = x[[r, t]];
                assert!(
                    v >= lo - tol && v <= hi + tol,
                    "c {c} t {t} r {r}: {v} outside [{lo}, {hi}]"
                );
                nearest = nearest.min((v - lo).abs().min((v - hi).abs()) - tol);
            }
            assert!(nearest <= 1e-5, "c {c} t {t}: pulled further than needed ({nearest})");
        }
    }
    assert!(shrunk[0] == 1, "log Y of the bad texel was out of bounds: {shrunk:?}");
}

#[test]
fn the_factors_survive_a_dfmf_file() {
    let m = models(ModelKind::Abrdf);
    let refs: ChannelModels<'_> = [&m[0], &m[1], &m[2]];
    let guard = Guard::Training([[-3.0, 0.0], [0.1, 0.4], [-0.2, 0.1]]);
    let params = ReconParams::default().guard(guard);
    let (f, _) = reconstruct_factored(&refs, &measurement(), &params, &NoProgress).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.btf");
    btf_io::write_dfmf_factors(&path, &f).unwrap();
    let back = btf_io::read_dfmf_factors(&path, &ReadOptions::default()).unwrap();
    assert_eq!(back.color_model, f.color_model);
    for (a, b) in f.planes.iter().zip(&back.planes) {
        // f16 planes: a relative rounding of 2⁻¹¹ at most, and half the subnormal step
        // 2⁻²⁴ below 2⁻¹⁴.
        for (x, y) in a.u.iter().chain(a.sxv.iter()).zip(b.u.iter().chain(b.sxv.iter())) {
            let tol = (x.abs() * 2f32.powi(-11)).max(2f32.powi(-25));
            assert!((x - y).abs() <= tol, "{x} vs {y}");
        }
    }
}

#[test]
fn abtf_models_are_refused() {
    let m = models(ModelKind::Abtf { patch: 2 });
    let refs: ChannelModels<'_> = [&m[0], &m[1], &m[2]];
    let err = reconstruct_factored(&refs, &measurement(), &ReconParams::default(), &NoProgress)
        .unwrap_err();
    assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
    assert!(err.to_string().contains("ABRDF"), "{err}");
}
