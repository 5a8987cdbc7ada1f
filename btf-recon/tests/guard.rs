//! The reconstruction guard on an ill-conditioned ABRDF case built by hand: two measured
//! pairs, two basis vectors that nearly coincide on them, so `(MU)⁻¹` amplifies the
//! measurement by about 2/δ. The raw solution is checked against `U (MU)⁻¹ b̃` computed here
//! in f64 by the 2×2 closed form; the guarded one must stay within its bounds and agree
//! with the raw one wherever the raw one is inside them.

use btf_color::ModelChannel;
use btf_core::NoProgress;
use btf_model::{ChannelModel, ModelKind};
use btf_recon::{ChannelModels, Guard, Measurement, ReconParams, reconstruct_model11};
use ndarray::{Array1, Array2};

mod common;
use common::{basis, sampling};

fn models() -> Vec<ChannelModel> {
    let s = sampling();
    ModelChannel::ALL
        .iter()
        .map(|&c| {
            ChannelModel::new(
                ModelKind::Abrdf,
                c,
                s.clone(),
                s.clone(),
                basis(),
                Array1::from(vec![10.0, 1.0]),
            )
            .unwrap()
        })
        .collect()
}

/// `U (MU)⁻¹ b` for the measured rows 0 and 1, in f64 (Cramer's rule on the 2×2 `MU`).
fn exact(u: &Array2<f32>, b: [f64; 2]) -> Vec<f64> {
    let m = |i: usize, j: usize| f64::from(u[[i, j]]);
    let det = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
    let c0 = (b[0] * m(1, 1) - m(0, 1) * b[1]) / det;
    let c1 = (m(0, 0) * b[1] - m(1, 0) * b[0]) / det;
    (0..u.nrows()).map(|r| m(r, 0) * c0 + m(r, 1) * c1).collect()
}

/// One texel measured at pairs (light 0, view 0) and (light 1, view 0), rows 0 and 1, with
/// colour-model-11 values that no combination of the two vectors fits closely.
fn measurement() -> (Measurement, [[f64; 2]; 3]) {
    let s = sampling();
    let values = [[-1.0, -2.0], [0.30, 0.20], [-0.10, 0.05]];
    let data: Vec<f32> = values.iter().flat_map(|v| v.map(|x| x as f32)).collect();
    let names = ModelChannel::ALL.iter().map(|c| c.name().to_string()).collect();
    let m = Measurement::from_data(1, 1, s.clone(), s, vec![(0, 0), (1, 0)], names, data).unwrap();
    (m, values)
}

#[test]
fn raw_mode_reproduces_the_unguarded_solution() {
    let models = models();
    let refs: ChannelModels<'_> = [&models[0], &models[1], &models[2]];
    let (meas, values) = measurement();
    let params = ReconParams::default().guard(Guard::Off);
    let (rec, report) = reconstruct_model11(&refs, &meas, &params, &NoProgress).unwrap();
    assert_eq!(report.guard.mode, "off");
    assert_eq!(report.guard.clamped, [0, 0, 0]);
    let u = basis();
    let kappa = report.channels[0].solve.condition;
    assert!(kappa > 100.0, "the case must be ill-conditioned, κ = {kappa}");
    for (c, b) in values.iter().enumerate() {
        let want = exact(&u, *b);
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // The operator is formed in f64 from the same f32 basis and applied in f32: its
        // relative error is κ·ε_f32 at most, times a small factor for the 2-term sums.
        let tol = 4.0 * kappa * f64::from(f32::EPSILON) * scale;
        for (r, &w) in want.iter().enumerate() {
            let got = f64::from(rec.abrdf(c, 0, 0)[r]);
            assert!((got - w).abs() <= tol, "channel {c} row {r}: {got} vs {w} (tol {tol})");
        }
    }
    // The case does what it is for: unguarded, the amplified solution leaves any range a
    // material of log Y in [-3, 0] would have.
    let log_y = rec.abrdf(0, 0, 0);
    assert!(log_y.iter().any(|v| !(-6.0..=3.0).contains(v)), "{log_y:?}");
}

#[test]
fn the_guard_keeps_the_ill_conditioned_solution_in_range() {
    let models = models();
    let refs: ChannelModels<'_> = [&models[0], &models[1], &models[2]];
    let (meas, _) = measurement();
    let raw =
        reconstruct_model11(&refs, &meas, &ReconParams::default().guard(Guard::Off), &NoProgress)
            .unwrap()
            .0;
    let training = [[-3.0, 0.0], [0.1, 0.4], [-0.2, 0.1]];
    let guard = Guard::Training(training);
    let bounds = guard.bounds([&[], &[], &[]]).unwrap();
    // Training bounds widened: log Y by ln 2 (×2 and ½), chroma by a tenth of the span.
    assert!(
        (bounds[0][1] - 2f32.ln()).abs() < 1e-6 && (bounds[0][0] + 3.0 + 2f32.ln()).abs() < 1e-6
    );
    let params = ReconParams::default().guard(guard);
    let (rec, report) = reconstruct_model11(&refs, &meas, &params, &NoProgress).unwrap();
    assert_eq!(report.guard.mode, "training");
    assert_eq!(report.guard.bounds, Some(bounds));
    for (c, &[lo, hi]) in bounds.iter().enumerate() {
        let mut changed = 0;
        for (r, (&g, &w)) in rec.abrdf(c, 0, 0).iter().zip(raw.abrdf(c, 0, 0)).enumerate() {
            assert!(g >= lo && g <= hi, "channel {c} row {r}: {g} outside [{lo}, {hi}]");
            if w >= lo && w <= hi {
                assert_eq!(g, w, "channel {c} row {r}: a value inside the bounds was changed");
            } else {
                assert_eq!(g, if w > hi { hi } else { lo });
                changed += 1;
            }
        }
        assert_eq!(report.guard.clamped[c], changed, "channel {c}");
    }
    assert!(report.guard.clamped[0] > 0, "log Y had values to clamp");
}

#[test]
fn the_measured_guard_bounds_by_the_measurement() {
    let models = models();
    let refs: ChannelModels<'_> = [&models[0], &models[1], &models[2]];
    let (meas, values) = measurement();
    let (rec, report) =
        reconstruct_model11(&refs, &meas, &ReconParams::default(), &NoProgress).unwrap();
    assert_eq!(report.guard.mode, "measured");
    // Measured log Y spans [-2, -1]: bounds [-2 − ln 4, -1 + ln 4].
    let want = [values[0][1] as f32 - 4f32.ln(), values[0][0] as f32 + 4f32.ln()];
    let b = report.guard.bounds.unwrap()[0];
    assert!((b[0] - want[0]).abs() < 1e-6 && (b[1] - want[1]).abs() < 1e-6, "{b:?}");
    assert!(rec.abrdf(0, 0, 0).iter().all(|&v| v >= b[0] && v <= b[1]));
}
