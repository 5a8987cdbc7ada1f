//! `btf project MODEL FILE [--json]`: how well a cluster model can represent a fully
//! measured material at all, the lower bound of any reconstruction from it.

use std::path::PathBuf;

use anyhow::Context;
use btf_recon::{DEFAULT_BATCH_BYTES, channel_errors, project_model11};

use super::reconstruct::channel_refs;
use super::{emit, emit_json, load_model, read_full};
use crate::progress::Bars;

/// Relative projection error of a material in a model, per channel.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf project --model gravel-abtf.safetensors gravel12.btf\n  \
    btf project --model wood-abrdf.safetensors wood12.bdi --json\n\n\
    The error per colour-model-11 channel is ‖U(UᵀB) − B‖_F / ‖B‖_F; for an ABTF model\n\
    every overlapping p×p patch is projected and the patches are blended (each texel the\n\
    mean of the patches containing it), exactly as a reconstruction is. The material must\n\
    be sampled on the model's light and view directions.")]
pub struct Args {
    /// The cluster model file.
    #[arg(long, value_name = "MODEL")]
    pub model: PathBuf,
    /// The fully measured material (BDI, FMF, DFMF, exr-dir, …).
    pub full: PathBuf,
    /// Print JSON (keys: projection_error with log_y, u_over_y, v_over_y).
    #[arg(long)]
    pub json: bool,
}

/// Runs `btf project`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let model = load_model(&args.model)?;
    let bars = Bars::new();
    let mut full = read_full(&args.full, &bars)?;
    if !full.is_model11() {
        full.encode_model11()?;
    }
    let projection = project_model11(&channel_refs(&model), &full, DEFAULT_BATCH_BYTES, &bars)
        .with_context(|| {
            format!("projecting {} onto {}", args.full.display(), args.model.display())
        })?;
    let errors = channel_errors(&full, &projection)?;
    if args.json {
        return emit_json(&serde_json::json!({
            "model": args.model.display().to_string(),
            "file": args.full.display().to_string(),
            "components": model.info().components,
            "projection_error": errors,
        }));
    }
    emit(&format!(
        "{} in {} ({} components): projection error log_y {:.3} %, u_over_y {:.3} %, v_over_y {:.3} %\n",
        args.full.display(),
        args.model.display(),
        model.info().components.map(|k| k.to_string()).join("/"),
        100.0 * errors.log_y,
        100.0 * errors.u_over_y,
        100.0 * errors.v_over_y
    ))
}
