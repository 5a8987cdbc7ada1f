//! The Bonn colour model numbers a DFMF file can carry, and their decoders.

use crate::{EPSILON, Error, Result, yuv_to_rgb};

/// A colour model of a DFMF file (docs/formats.md §6.2): how the decoded channel values become RGB.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ColorModel {
    /// 0: the channels are RGB (or any spectral channels) as stored.
    Rgb,
    /// 1: plain YUV.
    Yuv,
    /// 3: a per-file PCA of RGB: `rgb = d · matrix + mean` (row vector convention).
    Pca {
        /// 3×3, row-major: row `i` is the RGB contribution of channel `i`.
        matrix: [[f32; 3]; 3],
        /// Added after the product.
        mean: [f32; 3],
    },
    /// 4: YCoCg.
    YCoCg,
    /// 9: `ln(Y + ε)`, U, V.
    YlogUv,
    /// 10: `ln(Y + ε)` and sign-log U, V.
    YlogUlogVlog,
    /// 11: `ln(Y + ε)`, `U/(Y + ε)`, `V/(Y + ε)`; the model the sparse-BTF method fits in.
    YlogUdivYVdivY,
    /// 12: `ln(c + ε)` per channel.
    SimpleLog,
}

impl ColorModel {
    /// The model for a number in a DFMF header. PCA (3) needs its matrix, so it is built
    /// directly, not through this function.
    pub fn from_number(number: u32) -> Result<Self> {
        Ok(match number {
            0 => ColorModel::Rgb,
            1 => ColorModel::Yuv,
            4 => ColorModel::YCoCg,
            9 => ColorModel::YlogUv,
            10 => ColorModel::YlogUlogVlog,
            11 => ColorModel::YlogUdivYVdivY,
            12 => ColorModel::SimpleLog,
            other => return Err(Error::UnsupportedModel(other)),
        })
    }

    /// The number written in a DFMF header.
    pub fn number(&self) -> u32 {
        match self {
            ColorModel::Rgb => 0,
            ColorModel::Yuv => 1,
            ColorModel::Pca { .. } => 3,
            ColorModel::YCoCg => 4,
            ColorModel::YlogUv => 9,
            ColorModel::YlogUlogVlog => 10,
            ColorModel::YlogUdivYVdivY => 11,
            ColorModel::SimpleLog => 12,
        }
    }

    /// Checks that data with `channels` channels can be decoded by this model.
    pub fn check_channels(&self, channels: usize) -> Result<()> {
        let expected = match self {
            ColorModel::Rgb | ColorModel::SimpleLog => return Ok(()),
            _ => 3,
        };
        if channels == expected {
            Ok(())
        } else {
            Err(Error::ChannelCount { model: self.number(), expected, found: channels })
        }
    }

    /// Decodes one sample: `d` holds the channel values as stored, `out` receives RGB (or
    /// the spectral channels for models 0 and 12). `d` and `out` have the same length,
    /// checked beforehand with [`ColorModel::check_channels`].
    ///
    /// # Panics
    /// If the lengths differ, or a three-channel model gets another count (programmer errors).
    #[track_caller]
    pub fn decode(&self, d: &[f32], out: &mut [f32]) {
        assert_eq!(d.len(), out.len(), "input and output channel counts differ");
        let three = |d: &[f32]| -> [f64; 3] {
            assert_eq!(d.len(), 3, "colour model {} needs three channels", self.number());
            [d[0] as f64, d[1] as f64, d[2] as f64]
        };
        let store = |out: &mut [f32], rgb: [f64; 3]| {
            out[0] = rgb[0] as f32;
            out[1] = rgb[1] as f32;
            out[2] = rgb[2] as f32;
        };
        match self {
            ColorModel::Rgb => out.copy_from_slice(d),
            ColorModel::SimpleLog => {
                for (o, &x) in out.iter_mut().zip(d) {
                    *o = ((x as f64).exp() - EPSILON) as f32;
                }
            }
            ColorModel::Yuv => store(out, yuv_to_rgb(three(d))),
            ColorModel::Pca { matrix, mean } => {
                let v = three(d);
                let mut rgb = [0.0f64; 3];
                for (c, value) in rgb.iter_mut().enumerate() {
                    *value = mean[c] as f64
                        + v[0] * matrix[0][c] as f64
                        + v[1] * matrix[1][c] as f64
                        + v[2] * matrix[2][c] as f64;
                }
                store(out, rgb);
            }
            ColorModel::YCoCg => {
                let [y, co, cg] = three(d);
                store(out, [y + co - cg, y + cg, y - co - cg]);
            }
            ColorModel::YlogUv => {
                let [l, u, v] = three(d);
                store(out, yuv_to_rgb([l.exp() - EPSILON, u, v]));
            }
            ColorModel::YlogUlogVlog => {
                let [l, u, v] = three(d);
                // MATLAB's sign(0) is 0 (Rust's signum(0.0) is 1), so a zero code stays zero.
                let unlog =
                    |x: f64| if x == 0.0 { 0.0 } else { x.signum() * EPSILON * x.abs().exp() };
                store(out, yuv_to_rgb([l.exp() - EPSILON, unlog(u), unlog(v)]));
            }
            ColorModel::YlogUdivYVdivY => {
                let rgb = crate::decode_model11([d[0], d[1], d[2]]);
                out[..3].copy_from_slice(&rgb);
            }
        }
    }
}

/// The three channels of colour model 11, the space in which models are fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ModelChannel {
    /// `ln(Y + ε)`; all errors in the paper's tables are on this channel.
    LogY,
    /// `U / (Y + ε)`.
    UOverY,
    /// `V / (Y + ε)`.
    VOverY,
}

impl ModelChannel {
    /// All three, in storage order.
    pub const ALL: [ModelChannel; 3] =
        [ModelChannel::LogY, ModelChannel::UOverY, ModelChannel::VOverY];

    /// The three channel names in storage order, as data holding colour model 11 is named.
    pub fn names() -> Vec<String> {
        ModelChannel::ALL.iter().map(|c| c.name().to_string()).collect()
    }

    /// Whether `names` are exactly the three of colour model 11, in storage order.
    pub fn are_names(names: &[String]) -> bool {
        names.len() == 3 && ModelChannel::ALL.iter().zip(names).all(|(c, n)| c.name() == n)
    }

    /// The stable name used in model files and JSON output (`log_y`, `u_over_y`, `v_over_y`).
    pub fn name(self) -> &'static str {
        match self {
            ModelChannel::LogY => "log_y",
            ModelChannel::UOverY => "u_over_y",
            ModelChannel::VOverY => "v_over_y",
        }
    }

    /// Position in the three-channel layout (0, 1, 2).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The channel with a given stable name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for n in [0, 1, 4, 9, 10, 11, 12] {
            assert_eq!(ColorModel::from_number(n).unwrap().number(), n);
        }
        assert_eq!(ColorModel::from_number(7), Err(Error::UnsupportedModel(7)));
        assert_eq!(ColorModel::from_number(2), Err(Error::UnsupportedModel(2)));
    }

    /// Each decoder against its closed form on one sample, the expected values computed by
    /// hand from the formulas of docs/formats.md §6.2.
    #[test]
    fn decoders_match_spec_formulas() {
        let mut out = [0.0f32; 3];
        ColorModel::Yuv.decode(&[0.5, 0.1, -0.2], &mut out);
        let expect =
            [0.5 + 1.13983 * -0.2, 0.5 - 0.39465 * 0.1 - 0.58060 * -0.2, 0.5 + 2.03211 * 0.1];
        for c in 0..3 {
            assert!((out[c] as f64 - expect[c]).abs() < 1e-6);
        }
        ColorModel::YCoCg.decode(&[0.5, 0.1, -0.2], &mut out);
        for (o, e) in out.iter().zip([0.8f32, 0.3, 0.6]) {
            assert!((o - e).abs() < 1e-6);
        }
        ColorModel::SimpleLog.decode(&[0.0, 1.0, -2.0], &mut out);
        assert!((out[1] as f64 - (1f64.exp() - 1e-5)).abs() < 1e-6);
        let pca = ColorModel::Pca {
            matrix: [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]],
            mean: [0.1, 0.2, 0.3],
        };
        pca.decode(&[1.0, 1.0, 1.0], &mut out);
        assert!(
            (out[0] - 1.1).abs() < 1e-6
                && (out[1] - 2.2).abs() < 1e-6
                && (out[2] - 3.3).abs() < 1e-6
        );
        // Model 10: U = sign(d)·ε·exp(|d|).
        ColorModel::YlogUlogVlog.decode(&[0.0, 0.0, 0.0], &mut out);
        let y = 1.0 - 1e-5;
        assert!((out[0] as f64 - y).abs() < 1e-6);
        // Model 9 with zero chroma is grey.
        ColorModel::YlogUv.decode(&[(0.25f64 + 1e-5).ln() as f32, 0.0, 0.0], &mut out);
        for c in out {
            assert!((c - 0.25).abs() < 1e-6);
        }
    }

    #[test]
    fn channel_counts_checked() {
        assert!(ColorModel::Rgb.check_channels(7).is_ok());
        assert!(matches!(
            ColorModel::YlogUdivYVdivY.check_channels(2),
            Err(Error::ChannelCount { expected: 3, found: 2, .. })
        ));
    }
}
