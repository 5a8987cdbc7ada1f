//! `btf reconstruct --factored`: the result kept as DFMF factors, for textures too large to
//! hold dense.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, bail};
use btf_io::Format;
use btf_recon::{Measurement, ReconParams, reconstruct_factored};

use super::{Args, model_name, record_reconstruction};
use crate::commands::{emit, emit_json};
use crate::progress::Bars;

/// Reconstructs `measured` with the chosen model's channels as factors and writes them as
/// DFMF to `args.output`.
pub(super) fn run(
    args: &Args,
    (model, file): (&btf_model::ClusterModel, &Path),
    measured: &Measurement,
    params: &ReconParams,
    format: Format,
    start: Instant,
) -> anyhow::Result<()> {
    if format != Format::Dfmf {
        bail!("--factored writes DFMF: give OUT a .btf extension or --format dfmf");
    }
    let bars = Bars::new();
    let (mut factors, report) =
        reconstruct_factored(&super::channel_refs(model), measured, params, &bars)?;
    let pairs = measured.pairs().len();
    record_reconstruction(&mut factors.metadata, &model_name(file), pairs, &report.guard);
    btf_io::write_dfmf_factors(&args.output, &factors)
        .with_context(|| format!("writing {}", args.output.display()))?;
    let seconds = start.elapsed().as_secs_f64();
    let components: Vec<usize> = factors.planes.iter().map(|p| p.s.len()).collect();
    if args.json {
        return emit_json(&serde_json::json!({
            "output": args.output.display().to_string(),
            "model": file.display().to_string(),
            "pairs": pairs,
            "width": factors.width,
            "height": factors.height,
            "factored": true,
            "components": components,
            "seconds": seconds,
            "solves": report.channels,
            "guard": report.guard,
        }));
    }
    let mut text = format!(
        "wrote {} (dfmf, {}×{} texels, factors of {components:?} components) from {pairs} pairs with {} in {seconds:.2} s\n",
        args.output.display(),
        factors.width,
        factors.height,
        file.display(),
    );
    let g = &report.guard;
    if let Some(shrunk) = g.shrunk_texels {
        text.push_str(&format!(
            "  guard ({} range, per texel): {:?} values outside the bounds in {shrunk:?} texels pulled towards the mean texel (log_y, u_over_y, v_over_y)\n",
            g.mode, g.clamped
        ));
    }
    for r in &report.channels {
        text.push_str(&format!(
            "  {:<9} rank {}/{} κ {:.3e}\n",
            r.channel, r.solve.rank, r.solve.components, r.solve.condition
        ));
    }
    emit(&text)
}
