//! The sRGB transfer functions (IEC 61966-2-1), the one place the workspace encodes linear
//! values for 8-bit pictures and decodes 8-bit photographs to linear values.

/// The sRGB encoding: linear `[0, 1]` → encoded `[0, 1]`. Inputs outside `[0, 1]` are
/// clamped first and NaN encodes as 0, so a tone-mapped picture never holds an undefined
/// pixel. Computed in `f64`, rounded once.
pub fn srgb_encode(linear: f32) -> f32 {
    let x = if linear.is_nan() { 0.0 } else { f64::from(linear).clamp(0.0, 1.0) };
    let e = if x <= 0.003_130_8 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 };
    (e as f32).clamp(0.0, 1.0)
}

/// The sRGB decoding, the inverse of [`srgb_encode`]: encoded `[0, 1]` → linear `[0, 1]`
/// (clamped the same way).
pub fn srgb_decode(encoded: f32) -> f32 {
    let v = if encoded.is_nan() { 0.0 } else { f64::from(encoded).clamp(0.0, 1.0) };
    (if v <= 0.040_45 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }) as f32
}

/// A linear value as an 8-bit sRGB code: [`srgb_encode`] then `round(255·e)`.
pub fn srgb8(linear: f32) -> u8 {
    (srgb_encode(linear) * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_points() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert_eq!(srgb_encode(1.0), 1.0);
        assert_eq!(srgb_encode(7.0), 1.0);
        assert_eq!(srgb_encode(-1.0), 0.0);
        assert_eq!(srgb_encode(f32::NAN), 0.0);
        // The linear piece: 12.92·x below the break point.
        assert!((srgb_encode(0.002) - 0.025_84).abs() < 1e-7);
        // Mid grey 0.18 encodes to 0.461356 (1.055·0.18^(1/2.4) − 0.055).
        assert!((srgb_encode(0.18) - 0.461_356).abs() < 1e-6);
        // 0.5 encoded is 0.214041 linear (((0.5 + 0.055)/1.055)^2.4).
        assert!((srgb_decode(0.5) - 0.214_041_14).abs() < 1e-7);
        assert!((srgb_decode(0.04) - 0.04 / 12.92).abs() < 1e-9);
        assert_eq!(srgb_decode(0.0), 0.0);
        assert_eq!(srgb_decode(1.0), 1.0);
        assert_eq!(srgb8(1.0), 255);
        assert_eq!(srgb8(0.18), 118); // 0.461356·255 = 117.65
    }

    #[test]
    fn the_two_pieces_meet() {
        // Both pieces agree at the break points to far below one 8-bit step.
        let lo = 12.92 * 0.003_130_8f64;
        let hi = 1.055 * 0.003_130_8f64.powf(1.0 / 2.4) - 0.055;
        assert!((lo - hi).abs() < 1e-7);
        let lo = 0.040_45 / 12.92;
        let hi = ((0.040_45f64 + 0.055) / 1.055).powf(2.4);
        assert!((lo - hi).abs() < 1e-7);
    }

    #[test]
    fn decode_inverts_encode() {
        for i in 0..=1000 {
            let x = i as f32 / 1000.0;
            let back = srgb_decode(srgb_encode(x));
            // f32 rounding of the encoded value, amplified by the decode's slope ≤ 2.4/1.055·…
            assert!((back - x).abs() <= 4.0 * f32::EPSILON * x.max(1e-3), "{x} → {back}");
        }
        // Every 8-bit code survives decode → encode → quantise.
        for code in 0..=255u8 {
            assert_eq!(srgb8(srgb_decode(f32::from(code) / 255.0)), code);
        }
    }
}
