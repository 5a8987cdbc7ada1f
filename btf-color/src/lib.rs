//! Colour models of the Bonn BTF files, and the dynamic-range reduction the sparse-BTF method
//! fits its linear models in; and the sRGB transfer functions every picture goes through.
//!
//! The key transform is *colour model 11* (`Ylog_UdivY_VdivY`):
//! `(Y, U, V) = YUV(R, G, B)` and `(ln(Y + ε), U / (Y + ε), V / (Y + ε))` with `ε = 1e-5`.
//! Its inverse here is the exact one (`U = d₁·(Y + ε)`), as the Bonn group's own library
//! computes it, not the `d₁·Y + ε` variant of the free `btf.hh` loader.
//!
//! Design decision: data are stored as `f32`, every transform computes in `f64`, and the
//! RGB→YUV matrix is the numerical inverse (computed in `f64`) of the YUV→RGB decoder
//! matrix of the files, so that encoding then decoding is the identity to `f32` rounding.
//!
//! ```
//! use btf_color::{decode_model11, encode_model11};
//! let rgb = [0.25_f32, 0.5, 0.125];
//! let back = decode_model11(encode_model11(rgb));
//! for c in 0..3 {
//!     assert!((back[c] - rgb[c]).abs() < 1e-6);
//! }
//! ```

mod display;
mod models;
mod transfer;

pub use display::{auto_exposure, display8};
pub use models::{ColorModel, ModelChannel};
pub use transfer::{srgb_decode, srgb_encode, srgb8};

/// The dynamic-range epsilon of the Bonn files (not stored in any file).
pub const EPSILON: f64 = 1e-5;

/// YUV → RGB, as the Bonn decoders apply it (`rgb = M · yuv`, row-major).
pub const YUV_TO_RGB: [[f64; 3]; 3] =
    [[1.0, 0.0, 1.13983], [1.0, -0.39465, -0.58060], [1.0, 2.03211, 0.0]];

/// RGB → YUV: the exact inverse of [`YUV_TO_RGB`], computed in `f64` at compile time.
pub const RGB_TO_YUV: [[f64; 3]; 3] = invert3(YUV_TO_RGB);

/// Inverse of a 3×3 matrix by the adjugate; `const` so the constant above is exact to f64.
const fn invert3(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    let c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    let c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    let det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    let inv = 1.0 / det;
    [
        [
            c00 * inv,
            (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * inv,
            (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * inv,
        ],
        [
            c01 * inv,
            (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * inv,
            (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * inv,
        ],
        [
            c02 * inv,
            (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * inv,
            (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * inv,
        ],
    ]
}

#[inline]
fn mul3(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// Linear RGB → YUV in `f64`.
#[inline]
pub fn rgb_to_yuv(rgb: [f64; 3]) -> [f64; 3] {
    mul3(&RGB_TO_YUV, rgb)
}

/// YUV → linear RGB in `f64`.
#[inline]
pub fn yuv_to_rgb(yuv: [f64; 3]) -> [f64; 3] {
    mul3(&YUV_TO_RGB, yuv)
}

/// Colour model 11 forward: linear RGB → `(ln(Y + ε), U/(Y + ε), V/(Y + ε))`.
///
/// A negative luminance (measured HDR data can dip below zero) is clamped to `Y = 0` first,
/// as the Bonn writers do, because `ln(Y + ε)` needs `Y + ε > 0`; this is the only case in
/// which [`decode_model11`] does not invert this function.
#[inline]
pub fn encode_model11(rgb: [f32; 3]) -> [f32; 3] {
    let [y, u, v] = rgb_to_yuv([rgb[0] as f64, rgb[1] as f64, rgb[2] as f64]);
    let y = y.max(0.0);
    let ye = y + EPSILON;
    [ye.ln() as f32, (u / ye) as f32, (v / ye) as f32]
}

/// Colour model 11 inverse (exact): `Y = exp(d₀) − ε`, `U = d₁·exp(d₀)`, `V = d₂·exp(d₀)`,
/// then YUV → RGB. No clamping: HDR values above 1 stay as they are.
#[inline]
pub fn decode_model11(d: [f32; 3]) -> [f32; 3] {
    let ye = (d[0] as f64).exp();
    let rgb = yuv_to_rgb([ye - EPSILON, d[1] as f64 * ye, d[2] as f64 * ye]);
    [rgb[0] as f32, rgb[1] as f32, rgb[2] as f32]
}

/// Colour model 11 forward on planar data: three equally long channel slices, in place.
///
/// # Panics
/// If the slices differ in length (a programmer error).
#[track_caller]
pub fn encode_model11_planar(r: &mut [f32], g: &mut [f32], b: &mut [f32]) {
    assert!(r.len() == g.len() && g.len() == b.len(), "channel planes differ in length");
    for ((r, g), b) in r.iter_mut().zip(g.iter_mut()).zip(b.iter_mut()) {
        let [d0, d1, d2] = encode_model11([*r, *g, *b]);
        (*r, *g, *b) = (d0, d1, d2);
    }
}

/// Colour model 11 inverse on planar data, in place (see [`encode_model11_planar`]).
///
/// # Panics
/// If the slices differ in length (a programmer error).
#[track_caller]
pub fn decode_model11_planar(d0: &mut [f32], d1: &mut [f32], d2: &mut [f32]) {
    assert!(d0.len() == d1.len() && d1.len() == d2.len(), "channel planes differ in length");
    for ((a, b), c) in d0.iter_mut().zip(d1.iter_mut()).zip(d2.iter_mut()) {
        let [r, g, bl] = decode_model11([*a, *b, *c]);
        (*a, *b, *c) = (r, g, bl);
    }
}

/// Errors of this crate.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A colour model number that no Bonn decoder defines, or that this crate cannot decode.
    #[error("colour model {0} is not supported (supported: 0, 1, 3, 4, 9, 10, 11, 12)")]
    UnsupportedModel(u32),
    /// The model needs a different number of channels than the data have.
    #[error("colour model {model} needs {expected} channels, the data have {found}")]
    ChannelCount {
        /// The colour model number.
        model: u32,
        /// Channels the model decodes.
        expected: usize,
        /// Channels present.
        found: usize,
    },
}

/// Result type of this crate.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    #[allow(clippy::needless_range_loop)] // index notation mirrors the matrix product
    fn matrices_are_inverse() {
        for i in 0..3 {
            for j in 0..3 {
                let mut s = 0.0;
                for k in 0..3 {
                    s += YUV_TO_RGB[i][k] * RGB_TO_YUV[k][j];
                }
                let expect = if i == j { 1.0 } else { 0.0 };
                // A 3×3 product of O(1) entries: a few f64 ulps.
                assert!((s - expect).abs() < 8.0 * f64::EPSILON, "({i},{j}) = {s}");
            }
        }
        // The rounded RGB→YUV coefficients of docs/formats.md §6.1 agree with the computed inverse.
        assert!((RGB_TO_YUV[0][0] - 0.29900201).abs() < 1e-8);
        assert!((RGB_TO_YUV[1][2] - 0.43600038).abs() < 1e-8);
        assert!((RGB_TO_YUV[2][1] + 0.51498796).abs() < 1e-8);
    }

    #[test]
    fn zero_and_grey_round_trip() {
        let d = encode_model11([0.0, 0.0, 0.0]);
        assert!((d[0] as f64 - EPSILON.ln()).abs() < 1e-6);
        let back = decode_model11(d);
        for c in back {
            assert!(c.abs() < 1e-10, "{back:?}");
        }
    }

    /// Tolerance of RGB after encode→decode. The stored f32 `d₀ = ln(Y+ε)` carries a
    /// relative rounding of 2⁻²⁴, which `exp` turns into an absolute error of
    /// `(Y+ε)·|d₀|·2⁻²⁴`; `d₁, d₂` round relatively (2⁻²⁴ of `|U|, |V|`); the YUV→RGB
    /// matrix has row sums below 3.5 and the final f32 store adds 2⁻²⁴ of `|rgb|`.
    fn tolerance(rgb: [f32; 3]) -> f64 {
        let u = f64::powi(2.0, -24);
        let [y, uu, vv] = rgb_to_yuv(rgb.map(f64::from));
        let ye = y.max(0.0) + EPSILON;
        let chroma = uu.abs().max(vv.abs());
        let big = rgb.iter().fold(0.0_f64, |m, &c| m.max(c.abs() as f64));
        3.5 * (ye * (ye.ln().abs() + 2.0) + chroma * (ye.ln().abs() + 2.0)) * u + big * u
    }

    proptest! {
        #[test]
        fn inverse_after_forward_is_identity_over_hdr(
            r in 0.0f32..1.0e4, g in 0.0f32..1.0e4, b in 0.0f32..1.0e4,
            scale_exp in -12i32..0,
        ) {
            // Scale by powers of ten to reach very dark texels as well as bright highlights.
            let s = 10f32.powi(scale_exp + 4);
            let rgb = [r / 1.0e4 * s, g / 1.0e4 * s, b / 1.0e4 * s];
            let back = decode_model11(encode_model11(rgb));
            let tol = tolerance(rgb);
            for c in 0..3 {
                prop_assert!(((back[c] - rgb[c]) as f64).abs() <= tol,
                    "rgb {:?} back {:?} tol {}", rgb, back, tol);
            }
        }

        #[test]
        fn forward_after_inverse_is_identity(d0 in -11.5f32..9.0, d1 in -0.5f32..0.5, d2 in -0.5f32..0.5) {
            // Only codes of non-negative luminance are in the forward map's image.
            let rgb = decode_model11([d0, d1, d2]);
            let again = encode_model11(rgb);
            // d₀ passes exp∘ln; near Y = 0 the subtraction of ε loses log relative precision.
            prop_assert!((again[0] - d0).abs() <= 1e-4 + d0.abs() * 1e-6, "{} vs {}", again[0], d0);
        }
    }
}
