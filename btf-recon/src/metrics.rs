//! Error measures: relative Frobenius error per channel, RGB PSNR, a per-texel error map
//! and the paper's 20× absolute-difference image.

use btf_core::Btf;
use ndarray::Array2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// One number per colour-model-11 channel (the JSON keys of `btf eval`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChannelErrors {
    /// `ln(Y + ε)`: the channel the paper's tables report.
    pub log_y: f64,
    /// `U / (Y + ε)`.
    pub u_over_y: f64,
    /// `V / (Y + ε)`.
    pub v_over_y: f64,
}

impl ChannelErrors {
    /// From values in channel order.
    pub fn from_array(v: [f64; 3]) -> Self {
        ChannelErrors { log_y: v[0], u_over_y: v[1], v_over_y: v[2] }
    }

    /// In channel order.
    pub fn to_array(self) -> [f64; 3] {
        [self.log_y, self.u_over_y, self.v_over_y]
    }
}

/// `‖estimate − reference‖_F / ‖reference‖_F`, accumulated in f64 (0 when both are zero,
/// ∞ when only the reference is).
///
/// # Panics
/// If the lengths differ.
#[track_caller]
pub fn relative_error(reference: &[f32], estimate: &[f32]) -> f64 {
    assert_eq!(reference.len(), estimate.len(), "relative_error: lengths differ");
    let (num, den) = reference
        .par_chunks(1 << 16)
        .zip(estimate.par_chunks(1 << 16))
        .map(|(r, e)| {
            r.iter().zip(e).fold((0.0f64, 0.0f64), |(n, d), (&r, &e)| {
                let (r, e) = (f64::from(r), f64::from(e));
                (n + (e - r) * (e - r), d + r * r)
            })
        })
        .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    if den > 0.0 {
        (num / den).sqrt()
    } else if num == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

fn check_same(reference: &Btf, estimate: &Btf) -> Result<()> {
    if reference.width() != estimate.width()
        || reference.height() != estimate.height()
        || reference.channel_names() != estimate.channel_names()
        || reference.pairs() != estimate.pairs()
    {
        let describe = |b: &Btf| {
            format!(
                "{}×{} texels of {:?} at {} pairs",
                b.width(),
                b.height(),
                b.channel_names(),
                b.pairs()
            )
        };
        return Err(Error::mismatch(
            "compared BTFs (the reference's shape)",
            describe(reference),
            describe(estimate),
        ));
    }
    Ok(())
}

/// Relative Frobenius error of each colour-model-11 channel (both BTFs in model 11).
///
/// # Errors
/// [`Error::Mismatch`] if the BTFs differ in shape or are not colour model 11.
pub fn channel_errors(reference: &Btf, estimate: &Btf) -> Result<ChannelErrors> {
    check_same(reference, estimate)?;
    if !reference.is_model11() {
        return Err(Error::mismatch(
            "channel_errors: channels",
            "colour model 11",
            format!("{:?}", reference.channel_names()),
        ));
    }
    let plane = reference.texels() * reference.pairs();
    let e = |c: usize| {
        relative_error(
            &reference.data()[c * plane..(c + 1) * plane],
            &estimate.data()[c * plane..(c + 1) * plane],
        )
    };
    Ok(ChannelErrors::from_array([e(0), e(1), e(2)]))
}

/// The reference's range `[min, max]` over all values.
fn range(values: &[f32]) -> (f32, f32) {
    values
        .par_iter()
        .map(|&v| (v, v))
        .reduce(|| (f32::INFINITY, f32::NEG_INFINITY), |a, b| (a.0.min(b.0), a.1.max(b.1)))
}

fn psnr_with(reference: &Btf, estimate: &Btf, clamp: bool) -> Result<f64> {
    check_same(reference, estimate)?;
    let (r, e) = (reference.data(), estimate.data());
    if r.is_empty() {
        return Ok(f64::INFINITY);
    }
    let (lo, hi) = range(r);
    let peak = f64::from(lo.abs().max(hi.abs()));
    let se: f64 = r
        .par_iter()
        .zip(e.par_iter())
        .map(|(&a, &b)| {
            let b = if clamp { b.clamp(lo, hi) } else { b };
            (f64::from(a) - f64::from(b)).powi(2)
        })
        .sum();
    let mse = se / r.len() as f64;
    Ok(if mse == 0.0 { f64::INFINITY } else { 10.0 * (peak * peak / mse).log10() })
}

/// PSNR in dB over all values of all channels: `10 log10(peak² / MSE)` with `peak` the
/// reference's largest absolute value (HDR data have no fixed white); ∞ for identical
/// data. The estimate is taken as it is, so a few values far outside the material's range
/// dominate it, as they would dominate a rendering.
///
/// # Errors
/// [`Error::Mismatch`] for BTFs of different shapes.
pub fn psnr(reference: &Btf, estimate: &Btf) -> Result<f64> {
    psnr_with(reference, estimate, false)
}

/// [`psnr`] of the estimate clamped to the reference's range `[min, max]`, as a display
/// that clips would show it: overshoots count only up to the range's end. An extra figure
/// beside [`psnr`], never instead of it.
///
/// # Errors
/// [`Error::Mismatch`] for BTFs of different shapes.
pub fn psnr_clamped(reference: &Btf, estimate: &Btf) -> Result<f64> {
    psnr_with(reference, estimate, true)
}

/// `‖estimate − reference‖_F / ‖reference‖_F` over every value of every channel (for
/// linear-RGB BTFs: the error a renderer sees), accumulated in f64.
///
/// # Errors
/// [`Error::Mismatch`] for BTFs of different shapes.
pub fn btf_relative_error(reference: &Btf, estimate: &Btf) -> Result<f64> {
    check_same(reference, estimate)?;
    Ok(relative_error(reference.data(), estimate.data()))
}

/// The fraction of the estimate's values outside the range a renderer can trust for this
/// material: below 0, above twice the reference's maximum, or not finite.
///
/// # Errors
/// [`Error::Mismatch`] for BTFs of different shapes.
pub fn out_of_range_fraction(reference: &Btf, estimate: &Btf) -> Result<f64> {
    check_same(reference, estimate)?;
    let e = estimate.data();
    if e.is_empty() {
        return Ok(0.0);
    }
    let hi = 2.0 * range(reference.data()).1;
    let outside = e.par_iter().filter(|&&v| !(v >= 0.0 && v <= hi)).count();
    Ok(outside as f64 / e.len() as f64)
}

/// How a linear-RGB estimate compares with its reference, all values at once.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RgbComparison {
    /// `‖estimate − reference‖_F / ‖reference‖_F` ([`btf_relative_error`]).
    pub relative_error: f64,
    /// [`psnr`] of the estimate as it is.
    pub psnr: f64,
    /// [`psnr_clamped`].
    pub psnr_clamped: f64,
    /// [`out_of_range_fraction`].
    pub out_of_range: f64,
}

/// Texels per block of [`compare_rgb`]: a block of a colour-model-11 reference is decoded
/// into three scratch planes of about 16 MiB each.
fn block_texels(pairs: usize) -> usize {
    ((4usize << 20) / pairs.max(1)).max(1)
}

/// Calls `f(reference_rgb_planes, estimate_planes)` for consecutive blocks of texels; a
/// colour-model-11 reference is decoded block by block into scratch planes.
fn for_rgb_blocks(reference: &Btf, estimate: &Btf, mut f: impl FnMut([&[f32]; 3], [&[f32]; 3])) {
    let (n, m) = (reference.pairs(), reference.texels());
    let plane = n * m;
    let step = block_texels(n);
    let (r, e) = (reference.data(), estimate.data());
    let mut scratch: [Vec<f32>; 3] = Default::default();
    for t0 in (0..m).step_by(step) {
        let range = t0 * n..(t0 + step).min(m) * n;
        let est = [0, 1, 2].map(|c| &e[c * plane + range.start..c * plane + range.end]);
        if reference.is_model11() {
            for (c, buf) in scratch.iter_mut().enumerate() {
                buf.clear();
                buf.extend_from_slice(&r[c * plane + range.start..c * plane + range.end]);
            }
            let [a, b, c] = &mut scratch;
            btf_color::decode_model11_planar(a, b, c);
            f([&scratch[0], &scratch[1], &scratch[2]], est);
        } else {
            f([0, 1, 2].map(|c| &r[c * plane + range.start..c * plane + range.end]), est);
        }
    }
}

/// Compares a linear-RGB estimate with a reference given in linear RGB or in colour model
/// 11 (decoded a block of texels at a time, so a large reference is never held twice):
/// relative error, PSNR plain and clamped, out-of-range share, in one call.
///
/// # Errors
/// [`Error::Mismatch`] unless both have the same shape and three channels, and the
/// estimate is linear RGB.
pub fn compare_rgb(reference: &Btf, estimate: &Btf) -> Result<RgbComparison> {
    let same = reference.width() == estimate.width()
        && reference.height() == estimate.height()
        && reference.pairs() == estimate.pairs()
        && reference.channel_count() == 3
        && estimate.channel_count() == 3
        && !estimate.is_model11();
    if !same {
        return Err(Error::mismatch(
            "compare_rgb: the estimate",
            format!(
                "linear RGB of {}×{} texels at {} pairs, as the reference of {:?}",
                reference.width(),
                reference.height(),
                reference.pairs(),
                reference.channel_names()
            ),
            format!(
                "{:?} of {}×{} texels at {} pairs",
                estimate.channel_names(),
                estimate.width(),
                estimate.height(),
                estimate.pairs()
            ),
        ));
    }
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for_rgb_blocks(reference, estimate, |r, _| {
        for plane in r {
            let (a, b) = range(plane);
            (lo, hi) = (lo.min(a), hi.max(b));
        }
    });
    let limit = 2.0 * hi;
    // (Σ (e−r)², Σ (clamp(e)−r)², Σ r², values outside [0, 2·max])
    let mut sums = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for_rgb_blocks(reference, estimate, |r, e| {
        for (rp, ep) in r.iter().zip(e) {
            let part = rp
                .par_chunks(1 << 14)
                .zip(ep.par_chunks(1 << 14))
                .map(|(rc, ec)| {
                    let mut acc = (0.0f64, 0.0f64, 0.0f64, 0usize);
                    for (&a, &b) in rc.iter().zip(ec) {
                        let (a64, b64) = (f64::from(a), f64::from(b));
                        acc.0 += (b64 - a64) * (b64 - a64);
                        let c = f64::from(b.clamp(lo, hi));
                        acc.1 += (c - a64) * (c - a64);
                        acc.2 += a64 * a64;
                        acc.3 += usize::from(!(b >= 0.0 && b <= limit));
                    }
                    acc
                })
                .reduce(|| (0.0, 0.0, 0.0, 0), |x, y| (x.0 + y.0, x.1 + y.1, x.2 + y.2, x.3 + y.3));
            sums = (sums.0 + part.0, sums.1 + part.1, sums.2 + part.2, sums.3 + part.3);
        }
    });
    let count = reference.data().len() as f64;
    let peak = f64::from(lo.abs().max(hi.abs()));
    let psnr_of = |se: f64| {
        let mse = se / count;
        if mse == 0.0 { f64::INFINITY } else { 10.0 * (peak * peak / mse).log10() }
    };
    let relative_error = if sums.2 > 0.0 {
        (sums.0 / sums.2).sqrt()
    } else if sums.0 == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    Ok(RgbComparison {
        relative_error,
        psnr: psnr_of(sums.0),
        psnr_clamped: psnr_of(sums.1),
        out_of_range: if count > 0.0 { sums.3 as f64 / count } else { 0.0 },
    })
}

/// The per-channel relative error of the projection `U(UᵀB)` of a colour-model-11 BTF onto
/// the models (same patch layout and blending as a reconstruction), holding one extra
/// channel plane only.
///
/// # Errors
/// [`Error::Mismatch`] unless `truth` is colour model 11 on the models' samplings; as
/// [`crate::project_into`].
pub fn projection_errors(
    models: &crate::ChannelModels<'_>,
    truth: &Btf,
    batch_bytes: usize,
    progress: &dyn btf_core::Progress,
) -> Result<ChannelErrors> {
    crate::channels::check_models(models, truth.lights(), truth.views())?;
    let mut errors = [0.0; 3];
    for (c, model) in models.iter().enumerate() {
        errors[c] = projection_error(*model, truth, c, batch_bytes, progress)?;
    }
    Ok(ChannelErrors::from_array(errors))
}

/// The relative error of the projection of one channel of a colour-model-11 BTF onto one
/// model (the model of that channel), as [`projection_errors`] computes it per channel:
/// Table 1 of the paper needs log Y alone.
///
/// # Errors
/// [`Error::Mismatch`] unless `truth` is colour model 11 and `model` describes `channel`
/// on the truth's samplings; as [`crate::project_into`].
pub fn projection_error(
    model: &dyn btf_model::LinearModel,
    truth: &Btf,
    channel: usize,
    batch_bytes: usize,
    progress: &dyn btf_core::Progress,
) -> Result<f64> {
    if !truth.is_model11() || channel >= 3 {
        return Err(Error::mismatch(
            "projection_error: channel",
            "one of the three colour-model-11 channels (0–2)",
            format!("channel {channel} of {:?}", truth.channel_names()),
        ));
    }
    let want = btf_color::ModelChannel::ALL[channel];
    if model.channel() != want
        || !model.lights().same_directions(truth.lights(), 1e-6)
        || !model.views().same_directions(truth.views(), 1e-6)
    {
        return Err(Error::mismatch(
            "projection_error: the model",
            format!(
                "a {} model on {}×{} directions",
                want.name(),
                truth.lights().len(),
                truth.views().len()
            ),
            format!(
                "a {} model on {}×{}",
                model.channel().name(),
                model.lights().len(),
                model.views().len()
            ),
        ));
    }
    let plane = truth.texels() * truth.pairs();
    let mut buf = vec![0.0f32; plane];
    let grid = crate::PatchGrid::new(truth.width(), truth.height(), model.kind().patch())?;
    let src = &truth.data()[channel * plane..(channel + 1) * plane];
    crate::project_into(model, src, grid, &mut buf, batch_bytes, progress)?;
    Ok(relative_error(src, &buf))
}

/// Per texel, the RMS difference over all pairs and channels: an `H×W` map.
///
/// # Errors
/// [`Error::Mismatch`] for BTFs of different shapes.
pub fn error_map(reference: &Btf, estimate: &Btf) -> Result<Array2<f32>> {
    check_same(reference, estimate)?;
    let (w, h, n, m) =
        (reference.width(), reference.height(), reference.pairs(), reference.texels());
    let nc = reference.channel_count();
    let sums: Vec<f64> = (0..m)
        .into_par_iter()
        .map(|t| {
            (0..nc)
                .map(|c| {
                    let o = (c * m + t) * n;
                    reference.data()[o..o + n]
                        .iter()
                        .zip(&estimate.data()[o..o + n])
                        .map(|(&a, &b)| (f64::from(a) - f64::from(b)).powi(2))
                        .sum::<f64>()
                })
                .sum()
        })
        .collect();
    Ok(Array2::from_shape_fn((h, w), |(y, x)| (sums[y * w + x] / (n * nc) as f64).sqrt() as f32))
}

/// The difference image of one (light, view) pair: per texel `|estimate − reference|`
/// averaged over the first three channels, unscaled, row 0 on top (`map[[y, x]]`). The
/// paper shows it 20× enlarged in value; a figure maps it to colours with a colour bar.
///
/// # Errors
/// [`Error::Mismatch`] for different shapes or fewer than three channels,
/// [`Error::PairOutOfRange`].
pub fn difference_map(
    reference: &Btf,
    estimate: &Btf,
    light: usize,
    view: usize,
) -> Result<Array2<f32>> {
    check_same(reference, estimate)?;
    if reference.channel_count() < 3 {
        return Err(Error::mismatch(
            "difference_map: channels",
            "three",
            reference.channel_count(),
        ));
    }
    let (nl, nv) = (reference.lights().len(), reference.views().len());
    if light >= nl || view >= nv {
        return Err(Error::PairOutOfRange { light, view, lights: nl, views: nv });
    }
    let (w, h) = (reference.width(), reference.height());
    Ok(Array2::from_shape_fn((h, w), |(y, x)| {
        (0..3)
            .map(|c| {
                (estimate.value(c, x, y, light, view) - reference.value(c, x, y, light, view)).abs()
            })
            .sum::<f32>()
            / 3.0
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use btf_core::{Limits, Sampling};

    fn btf(f: impl Fn(usize) -> f32) -> Btf {
        let s = Sampling::regular_hemisphere(1, 3);
        let mut b = Btf::zeros(3, 2, Btf::rgb_names(), s.clone(), s, &Limits::default()).unwrap();
        for (i, v) in b.data_mut().iter_mut().enumerate() {
            *v = f(i);
        }
        b
    }

    #[test]
    fn closed_forms() {
        let r = btf(|i| (i % 5) as f32 * 0.25);
        let e = btf(|i| (i % 5) as f32 * 0.25 + if i == 7 { 0.5 } else { 0.0 });
        // One value off by 0.5: MSE = 0.25/len, peak = 1.
        let len = r.data().len() as f64;
        let want = 10.0 * (1.0 / (0.25 / len)).log10();
        assert!((psnr(&r, &e).unwrap() - want).abs() < 1e-9);
        assert!((psnr_clamped(&r, &e).unwrap() - want).abs() < 1e-9);
        assert_eq!(psnr(&r, &r).unwrap(), f64::INFINITY);
        // Index 7 holds 0.5 (7 % 5 = 2); an overshoot to 1e9 there: the plain PSNR sees
        // the whole error ((1e9)² / len), the clamped one only up to the range's end (1.0,
        // again 0.5 off).
        let wild = btf(|i| (i % 5) as f32 * 0.25 + if i == 7 { 1e9 } else { 0.0 });
        assert!((psnr_clamped(&r, &wild).unwrap() - want).abs() < 1e-9);
        let big = f64::from(0.5f32 + 1e9f32) - 0.5;
        let want_wild = 10.0 * (1.0 / (big * big / len)).log10();
        assert!((psnr(&r, &wild).unwrap() - want_wild).abs() < 1e-9);
        // One value of len above 2·max = 2: the out-of-range fraction is 1/len; a negative
        // one counts too, a value at exactly 2·max does not.
        assert!((out_of_range_fraction(&r, &wild).unwrap() - 1.0 / len).abs() < 1e-15);
        let edge = btf(|i| {
            if i == 3 {
                2.0
            } else if i == 4 {
                -1e-6
            } else {
                0.0
            }
        });
        assert!((out_of_range_fraction(&r, &edge).unwrap() - 1.0 / len).abs() < 1e-15);
        assert_eq!(out_of_range_fraction(&r, &r).unwrap(), 0.0);
        // ‖e − r‖ / ‖r‖ over all values: one value off by 0.5.
        let norm = r.data().iter().map(|&v| f64::from(v).powi(2)).sum::<f64>().sqrt();
        assert!((btf_relative_error(&r, &e).unwrap() - 0.5 / norm).abs() < 1e-12);
        assert_eq!(relative_error(&[3.0, 4.0], &[3.0, 4.0]), 0.0);
        assert!((relative_error(&[3.0, 4.0], &[0.0, 4.0]) - 0.6).abs() < 1e-15);
        // Flat index 7 is channel 0, texel 0, pair 7 = (light 3, view 1) of 4×4 directions.
        assert_eq!(r.pairs(), 16);
        let map = error_map(&r, &e).unwrap();
        let n = r.pairs() as f64;
        assert!((f64::from(map[[0, 0]]) - (0.25 / (3.0 * n)).sqrt()).abs() < 1e-7);
        assert_eq!(map[[0, 1]], 0.0);
        // Texel 0, channel 0 is off by 0.5 at (light 3, view 1): the mean over RGB is 0.5/3.
        let map = difference_map(&r, &e, 3, 1).unwrap();
        assert_eq!(map.dim(), (r.height(), r.width()));
        assert!((map[[0, 0]] - 0.5 / 3.0).abs() < 1e-7);
        assert_eq!(map[[0, 1]], 0.0);
        assert_eq!(difference_map(&r, &e, 3, 0).unwrap()[[0, 0]], 0.0);
    }

    /// The linear-RGB figures of `compare_rgb` against a direct computation written out
    /// here, with the reference given in RGB and in colour model 11 (decoded block-wise).
    #[test]
    fn rgb_comparison_agrees_with_a_direct_computation() {
        let r = btf(|i| 0.05 + ((i * 37) % 23) as f32 * 0.04);
        // Overshoots (one far above 2·max), a negative value and small deviations.
        let e = btf(|i| match i {
            5 => 40.0,
            9 => -0.3,
            _ => 0.05 + ((i * 37) % 23) as f32 * 0.04 + ((i % 7) as f32 - 3.0) * 0.01,
        });
        let (rv, ev) = (r.data(), e.data());
        let (lo, hi) =
            rv.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let n = rv.len() as f64;
        let se: f64 = rv.iter().zip(ev).map(|(&a, &b)| (f64::from(b) - f64::from(a)).powi(2)).sum();
        let se_c: f64 = rv
            .iter()
            .zip(ev)
            .map(|(&a, &b)| (f64::from(b.clamp(lo, hi)) - f64::from(a)).powi(2))
            .sum();
        let norm: f64 = rv.iter().map(|&a| f64::from(a).powi(2)).sum();
        let peak = f64::from(hi);
        let outside = ev.iter().filter(|&&b| b < 0.0 || b > 2.0 * hi).count() as f64;
        let want = RgbComparison {
            relative_error: (se / norm).sqrt(),
            psnr: 10.0 * (peak * peak / (se / n)).log10(),
            psnr_clamped: 10.0 * (peak * peak / (se_c / n)).log10(),
            out_of_range: outside / n,
        };
        assert_eq!(outside, 2.0);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        let got = compare_rgb(&r, &e).unwrap();
        assert!(close(got.relative_error, want.relative_error), "{got:?} vs {want:?}");
        assert!(close(got.psnr, want.psnr) && close(got.psnr_clamped, want.psnr_clamped));
        assert_eq!(got.out_of_range, want.out_of_range);
        // The single-figure functions say the same.
        assert!(close(btf_relative_error(&r, &e).unwrap(), want.relative_error));
        assert!(close(psnr(&r, &e).unwrap(), want.psnr));
        assert!(close(psnr_clamped(&r, &e).unwrap(), want.psnr_clamped));
        assert_eq!(out_of_range_fraction(&r, &e).unwrap(), want.out_of_range);
        // From the colour-model-11 reference: decoding rounds each value by a few f32 ulps
        // (exp and a 3×3 product), so the figures agree to ~1e-6 relative.
        let mut r11 = r.clone();
        r11.encode_model11().unwrap();
        let got11 = compare_rgb(&r11, &e).unwrap();
        assert!((got11.relative_error - want.relative_error).abs() <= 1e-5 * want.relative_error);
        assert!(
            (got11.psnr - want.psnr).abs() < 1e-4
                && (got11.psnr_clamped - want.psnr_clamped).abs() < 1e-4
        );
        assert_eq!(got11.out_of_range, want.out_of_range);
        // The estimate must be RGB.
        assert!(compare_rgb(&r, &r11).is_err());
    }
}
