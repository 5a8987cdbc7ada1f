//! The safeguard of a reconstruction: each colour-model-11 channel is kept within a range
//! that materials of the class actually span.
//!
//! Why: with an ill-conditioned `MU` a few coefficients can be far too large, and a log-Y
//! overshoot of 10 becomes a factor `e¹⁰ ≈ 2·10⁴` in linear RGB: the reconstruction then
//! holds values no material has (a renderer shows white speckles, an f16 file overflows).
//! Clamping in colour model 11 bounds luminance multiplicatively and chromaticity
//! additively, which is what these channels mean; values inside the range are untouched.

use btf_color::ModelChannel;
use btf_core::Btf;
use serde::{Deserialize, Serialize};

/// `[low, high]` of the three colour-model-11 channels (`log_y`, `u_over_y`, `v_over_y`).
pub type ChannelRanges = [[f32; 2]; 3];

/// `ln ε` of colour model 11 (ε = 1e-5): the log Y of a black texel. No bound goes below
/// it, so a guarded luminance never decodes to a negative Y.
const LOG_Y_FLOOR: f32 = -11.512_925;

/// How a reconstruction is bounded.
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub enum Guard {
    /// No bound: the raw solution `U (MU)⁺ B̃`.
    Off,
    /// Each channel within the range of the measured values, widened as
    /// [`Guard::MEASURED_LUMINANCE_FACTOR`] and [`Guard::CHROMA_MARGIN`] say; negative RGB
    /// after decoding set to 0. Works with any model; the measurement sees only some
    /// directions, hence the wider luminance margin than [`Guard::Training`]'s.
    #[default]
    Measured,
    /// Each channel within the range the model's training materials span, widened as
    /// [`Guard::TRAINING_LUMINANCE_FACTOR`] and [`Guard::CHROMA_MARGIN`] say; negative RGB
    /// after decoding set to 0. The default of a model file that records its range.
    Training(ChannelRanges),
}

/// What the guard did, for reports and the output's metadata.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GuardReport {
    /// `off`, `measured` or `training`.
    pub mode: String,
    /// The bounds applied (colour model 11), `None` when off.
    pub bounds: Option<ChannelRanges>,
    /// Values clamped per colour-model-11 channel.
    pub clamped: [u64; 3],
    /// Negative linear-RGB values set to 0 after decoding (only counted where the output
    /// is decoded to RGB).
    pub negative_rgb: u64,
    /// Values per channel (texels × pairs), the denominator of the counts above.
    pub values_per_channel: u64,
    /// For a guard applied per texel ([`crate::reconstruct_factored`]): the texels per
    /// channel pulled towards the reference, `clamped` then counting the values that were
    /// outside the bounds. `None` where single values are clamped.
    #[serde(default)]
    pub shrunk_texels: Option<[u64; 3]>,
}

impl GuardReport {
    /// The fraction of colour-model-11 values the guard changed.
    pub fn clamped_fraction(&self) -> f64 {
        let total = 3 * self.values_per_channel;
        if total == 0 { 0.0 } else { self.clamped.iter().sum::<u64>() as f64 / total as f64 }
    }
}

impl Guard {
    /// Luminance margin over the training range: up to twice the brightest and half the
    /// darkest training value.
    pub const TRAINING_LUMINANCE_FACTOR: f32 = 2.0;
    /// Luminance margin over the measured range: the measurement misses directions (a
    /// narrow highlight between samples), so four times the brightest measured value.
    pub const MEASURED_LUMINANCE_FACTOR: f32 = 4.0;
    /// Chromaticity margin: a tenth of the range's span on either side, and at least
    /// [`Guard::CHROMA_MARGIN_MIN`].
    pub const CHROMA_MARGIN: f32 = 0.1;
    /// The least chromaticity margin, so that a grey material (one chromaticity for every
    /// value, a span of 0) does not pin the reconstruction's colour exactly.
    pub const CHROMA_MARGIN_MIN: f32 = 0.02;

    /// The default guard of reconstructions with `model`: its training range if the file
    /// records one, else the measured range. Fits older than the recorded range give
    /// [`Guard::Measured`]; a caller may want to say so.
    pub fn for_model(model: &btf_model::ClusterModel) -> Guard {
        match model.info().value_range {
            Some(range) => Guard::Training(range),
            None => Guard::Measured,
        }
    }

    /// The name used in reports: `off`, `measured` or `training`.
    pub fn mode(&self) -> &'static str {
        match self {
            Guard::Off => "off",
            Guard::Measured => "measured",
            Guard::Training(_) => "training",
        }
    }

    /// The bounds for one reconstruction, given the measured values per channel (colour
    /// model 11); `None` when off.
    pub fn bounds(&self, measured: [&[f32]; 3]) -> Option<ChannelRanges> {
        match self {
            Guard::Off => None,
            Guard::Measured => Some(widen(
                measured.map(value_range),
                Self::MEASURED_LUMINANCE_FACTOR,
                Self::CHROMA_MARGIN,
            )),
            Guard::Training(r) => {
                Some(widen(*r, Self::TRAINING_LUMINANCE_FACTOR, Self::CHROMA_MARGIN))
            }
        }
    }
}

/// `[min, max]` of finite values (`[0, 0]` for none).
pub fn value_range(values: &[f32]) -> [f32; 2] {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if lo > hi { [0.0, 0.0] } else { [lo, hi] }
}

/// Widens colour-model-11 ranges: log Y by `ln(luminance_factor)` on both sides (never below
/// `ln ε`), the chroma channels by `chroma_margin` times their span on both sides, at least
/// by [`Guard::CHROMA_MARGIN_MIN`].
pub fn widen(ranges: ChannelRanges, luminance_factor: f32, chroma_margin: f32) -> ChannelRanges {
    let mut out = ranges;
    let ln = luminance_factor.ln();
    out[ModelChannel::LogY.index()] =
        [(ranges[0][0] - ln).max(LOG_Y_FLOOR), (ranges[0][1] + ln).max(LOG_Y_FLOOR)];
    for c in [ModelChannel::UOverY.index(), ModelChannel::VOverY.index()] {
        let [lo, hi] = ranges[c];
        let m = (chroma_margin * (hi - lo)).max(Guard::CHROMA_MARGIN_MIN);
        out[c] = [lo - m, hi + m];
    }
    out
}

/// Clamps `values` to `[lo, hi]` (NaN becomes `lo`), returning how many changed.
pub fn clamp_values(values: &mut [f32], [lo, hi]: [f32; 2]) -> u64 {
    let mut changed = 0u64;
    for v in values {
        if !(*v >= lo && *v <= hi) {
            *v = if *v > hi { hi } else { lo };
            changed += 1;
        }
    }
    changed
}

/// Sets negative values of a linear-RGB BTF to 0, returning how many there were.
pub fn zero_negative_rgb(btf: &mut Btf) -> u64 {
    let mut changed = 0u64;
    for v in btf.data_mut() {
        if *v < 0.0 {
            *v = 0.0;
            changed += 1;
        }
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widening_is_multiplicative_in_luminance_and_additive_in_chroma() {
        let r = widen([[-4.0, -1.0], [0.2, 0.6], [-0.5, 0.5]], 2.0, 0.1);
        assert!((r[0][0] - (-4.0 - 2f32.ln())).abs() < 1e-6);
        assert!((r[0][1] - (-1.0 + 2f32.ln())).abs() < 1e-6);
        assert!((r[1][0] - 0.16).abs() < 1e-6 && (r[1][1] - 0.64).abs() < 1e-6);
        assert!((r[2][0] + 0.6).abs() < 1e-6 && (r[2][1] - 0.6).abs() < 1e-6);
        // A single chromaticity gets the least margin.
        let grey = widen([[0.0; 2], [0.3, 0.3], [0.1, 0.1]], 2.0, 0.1);
        assert!((grey[1][0] - 0.28).abs() < 1e-6 && (grey[2][1] - 0.12).abs() < 1e-6);
        // A black floor stays at ln ε, never below.
        assert_eq!(widen([[LOG_Y_FLOOR, 0.0], [0.0; 2], [0.0; 2]], 2.0, 0.1)[0][0], LOG_Y_FLOOR);
    }

    #[test]
    fn clamping_counts_what_it_changes_and_catches_nan() {
        let mut v = [0.5, 2.0, -3.0, f32::NAN, 1.0];
        assert_eq!(clamp_values(&mut v, [0.0, 1.0]), 3);
        assert_eq!(v, [0.5, 1.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn value_range_ignores_non_finite_values() {
        assert_eq!(value_range(&[1.0, f32::INFINITY, -2.0, f32::NAN]), [-2.0, 1.0]);
        assert_eq!(value_range(&[]), [0.0, 0.0]);
    }
}
