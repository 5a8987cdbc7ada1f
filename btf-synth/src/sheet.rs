//! The directions of a contact sheet: a BTF's texture at a grid of (light, view) pairs —
//! the light going down toward grazing along the columns, the view tilting along the rows —
//! so that a person can see shadows lengthen and the surface shift. Drawing the sheet is
//! btf-experiment's (`write_contact_sheet`); this module says only which directions it
//! shows, so a built-in material can be rendered at exactly those.

use btf_core::{Direction, Sampling};

/// Light inclinations of the sheet's columns (degrees), at azimuth [`SHEET_LIGHT_PHI`].
pub const SHEET_LIGHT_THETAS: [f64; 5] = [0.0, 30.0, 45.0, 60.0, 75.0];
/// View inclinations of the sheet's rows (degrees), at azimuth [`SHEET_VIEW_PHI`].
pub const SHEET_VIEW_THETAS: [f64; 4] = [0.0, 30.0, 60.0, 75.0];
/// Light azimuth (degrees): light from the +x side (the right of the image).
pub const SHEET_LIGHT_PHI: f64 = 0.0;
/// View azimuth (degrees): the camera tilts toward +y (down the image), across the light's
/// plane of incidence, so that shadows (along x) and parallax (along y) are easy to tell
/// apart and only the top-left cell sits at the mirror direction of the light.
pub const SHEET_VIEW_PHI: f64 = 90.0;

/// Exactly the light and view directions a sheet shows, for rendering only those.
pub fn sheet_samplings() -> (Sampling, Sampling) {
    let l =
        SHEET_LIGHT_THETAS.iter().map(|&t| Direction::from_degrees(t, SHEET_LIGHT_PHI)).collect();
    let v = SHEET_VIEW_THETAS.iter().map(|&t| Direction::from_degrees(t, SHEET_VIEW_PHI)).collect();
    (Sampling::new("sheet-lights", l), Sampling::new("sheet-views", v))
}
