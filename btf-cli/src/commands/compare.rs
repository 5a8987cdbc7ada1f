//! `btf compare REFERENCE ESTIMATE [--crop X,Y,W,H] [--json]`: how far one BTF is from
//! another, as `btf eval` reports it, for a reconstruction that was written to a file.

use std::path::PathBuf;

use anyhow::{Context, bail};
use btf_io::{Crop, ReadOptions};
use btf_recon::{ChannelErrors, RgbComparison, channel_errors, compare_rgb};

use super::{emit, emit_json};
use crate::progress::Bars;

/// Compare two BTF files: errors in colour model 11 and in linear RGB.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf compare truth.btf reconstructed.btf\n  \
    btf compare truth.btf reconstructed.btf --crop 0,0,128,128 --json\n\n\
    Both files are read in any form (BDI, DFMF, FMF, an exr-dir, a UBO2003 zip) and must have\n\
    the same size and samplings. Reported: the relative Frobenius error of each colour-model-11\n\
    channel (log_y, u_over_y, v_over_y), and in linear RGB, as a renderer sees it, rgb_error,\n\
    psnr_rgb (peak: the reference's maximum), psnr_rgb_clamped (the estimate clamped to the\n\
    reference's range first) and out_of_range (the share of values below 0 or above twice\n\
    the reference's maximum). --crop compares a texel rectangle of both, read without the\n\
    rest (a factored file is never formed whole).")]
pub struct Args {
    /// The reference (the truth).
    pub reference: PathBuf,
    /// The estimate (a reconstruction).
    pub estimate: PathBuf,
    /// Compare only this texel rectangle of both.
    #[arg(long, value_name = "X,Y,W,H", value_parser = super::parse_crop)]
    pub crop: Option<Crop>,
    /// Print JSON (keys: log_y_error, channel_errors, rgb_error, psnr_rgb,
    /// psnr_rgb_clamped, out_of_range, width, height, pairs).
    #[arg(long)]
    pub json: bool,
}

/// Runs `btf compare`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let options = ReadOptions { crop: args.crop, ..ReadOptions::default() };
    let bars = Bars::new();
    let read = |path: &PathBuf| {
        btf_io::read_any(path, &options, &bars)
            .with_context(|| format!("reading {}", path.display()))
    };
    let mut reference = read(&args.reference)?;
    let mut estimate = read(&args.estimate)?;
    let shape = |b: &btf_io::Btf| (b.width(), b.height(), b.lights().len(), b.views().len());
    if shape(&reference) != shape(&estimate)
        || !reference.lights().same_directions(estimate.lights(), 1e-6)
        || !reference.views().same_directions(estimate.views(), 1e-6)
    {
        let (w, h, l, v) = shape(&reference);
        let (w2, h2, l2, v2) = shape(&estimate);
        bail!(
            "{} is {w}×{h} texels at {l}×{v} directions, {} is {w2}×{h2} at {l2}×{v2} (or on other directions): they cannot be compared",
            args.reference.display(),
            args.estimate.display()
        );
    }
    let rgb = compare_rgb(&reference, &estimate)?;
    // In place: both are held once, whatever their size.
    reference.encode_model11()?;
    estimate.encode_model11()?;
    let channels = channel_errors(&reference, &estimate)?;
    report(&args, &reference, channels, rgb)
}

fn report(
    args: &Args,
    b: &btf_io::Btf,
    channels: ChannelErrors,
    rgb: RgbComparison,
) -> anyhow::Result<()> {
    if args.json {
        return emit_json(&serde_json::json!({
            "width": b.width(),
            "height": b.height(),
            "pairs": b.pairs(),
            "log_y_error": channels.log_y,
            "channel_errors": channels,
            "rgb_error": rgb.relative_error,
            "psnr_rgb": rgb.psnr,
            "psnr_rgb_clamped": rgb.psnr_clamped,
            "out_of_range": rgb.out_of_range,
        }));
    }
    emit(&format!(
        "{} against {} ({}×{} texels, {} pairs)\n\
         colour model 11: log_y {:.3} %, u_over_y {:.3} %, v_over_y {:.3} %\n\
         linear RGB: error {:.3} %, psnr {:.2} dB (clamped to the reference's range: {:.2} dB), {:.4} % of values out of range\n",
        args.estimate.display(),
        args.reference.display(),
        b.width(),
        b.height(),
        b.pairs(),
        100.0 * channels.log_y,
        100.0 * channels.u_over_y,
        100.0 * channels.v_over_y,
        100.0 * rgb.relative_error,
        rgb.psnr,
        rgb.psnr_clamped,
        100.0 * rgb.out_of_range
    ))
}
