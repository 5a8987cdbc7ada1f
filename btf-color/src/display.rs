//! The one way every picture of the workspace turns linear values into 8-bit pixels:
//! multiply by an exposure, clip to `[0, 1]`, sRGB-encode ([`crate::srgb8`]). The default
//! exposure ([`auto_exposure`]) puts the 99th percentile of the brightest channel at 1,
//! so at most 1 % of the lit pixels clip; a comparison (truth beside reconstructions)
//! takes one exposure, from its reference, for every panel.

/// The exposure that maps the 99th percentile of the positive per-pixel brightest channel
/// of `pixels` to 1; 1 when no pixel is positive (a black picture stays black).
pub fn auto_exposure(pixels: impl IntoIterator<Item = [f32; 3]>) -> f64 {
    let mut peak: Vec<f32> = pixels
        .into_iter()
        .map(|[r, g, b]| r.max(g).max(b))
        .filter(|v| *v > 0.0 && v.is_finite())
        .collect();
    if peak.is_empty() {
        return 1.0;
    }
    let at = (peak.len() - 1) * 99 / 100;
    let (_, p99, _) = peak.select_nth_unstable_by(at, f32::total_cmp);
    1.0 / f64::from(*p99)
}

/// A linear value shown at `exposure`: `srgb8(value · exposure)`.
pub fn display8(value: f32, exposure: f64) -> u8 {
    crate::srgb8((f64::from(value) * exposure) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_99th_percentile_of_the_brightest_channel_maps_to_one() {
        // 200 pixels with brightest channels 0.01, 0.02, …, 2.00 (in the green, blue or
        // red channel in turn) and 50 black ones: the positive values' 99th percentile by
        // the nearest-rank rule at index ⌊199·0.99⌋ = 197 is 1.98.
        let mut pixels: Vec<[f32; 3]> = (1..=200)
            .map(|i| {
                let v = i as f32 / 100.0;
                match i % 3 {
                    0 => [0.0, v, v / 2.0],
                    1 => [v / 3.0, 0.0, v],
                    _ => [v, v / 4.0, 0.0],
                }
            })
            .collect();
        pixels.extend(std::iter::repeat_n([0.0; 3], 50));
        let e = auto_exposure(pixels);
        assert!((e - 1.0 / 1.98).abs() < 1e-6, "{e}");
        assert_eq!(auto_exposure([[0.0; 3]; 4]), 1.0);
        assert_eq!(auto_exposure([]), 1.0);
        // Shown at that exposure, the percentile itself is white and half of it mid-grey.
        assert_eq!(display8(1.98, e), 255);
        assert_eq!(display8(0.99, e), crate::srgb8(0.5));
    }
}
