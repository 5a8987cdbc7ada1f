//! The one font of every figure: DejaVu Sans, embedded, registered with plotters' text
//! renderer on first use (SVG text names the family; PNG text is laid out by `png_text`
//! from the same bytes).

use std::sync::OnceLock;

use plotters::prelude::*;

/// The font family every figure is labelled in (DejaVu Sans, embedded).
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// DejaVu Sans (Bitstream Vera licence, beside the file in `assets/fonts/`).
pub(crate) const FONT_BYTES: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// The embedded font at `size` pixels, registered with plotters on first use.
pub(crate) fn font(size: f64) -> FontDesc<'static> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    debug_assert!(ok, "the embedded font parses");
    (FONT_FAMILY, size).into_font()
}
