//! Pictures: figure 3b (samplings on the parabolic disk), figure 4 (renderings of the
//! held-out material and its reconstructions, difference images with a colour bar), and
//! the error charts. Everything is drawn through plotters in the embedded font
//! ([`crate::plot`]); charts are written as SVG and PNG, raster figures as PNG.

mod charts;
mod figure4;
mod samples;

pub use charts::{plot_errors, plot_lines};
pub(crate) use figure4::caption;
pub use figure4::{DIFFERENCE_SCALE, FIGURE4_ORDER, Figure4, plot_difference};
pub use samples::plot_samples;

#[cfg(test)]
mod tests;
