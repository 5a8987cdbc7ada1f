//! `btf model-info MODEL [--json]`: what a model file holds, from its metadata only.

use std::fmt::Write as _;
use std::path::PathBuf;

use btf_color::ModelChannel;
use btf_model::{ModelInfo, ModelKind};
use serde_json::json;

use super::{directions_json, emit, emit_json};

/// Show a model file's metadata.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf model-info gravel-abtf.safetensors\n  \
    btf model-info gravel-abtf.safetensors --json | jq .components\n\n\
    JSON fields: model, kind (abrdf|abtf), patch, rows, pairs, channels (log_y,\n\
    u_over_y, v_over_y), components (per channel), lights, views, light_sampling,\n\
    view_sampling, light_directions and view_directions ([θ, φ] in degrees), materials,\n\
    columns (data columns fitted), color_model, mean, tool_version, fit, value_range\n\
    ([min, max] per channel, or null), file_bytes.")]
pub struct Args {
    /// The model file (safetensors, written by `btf fit`).
    pub model: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `btf model-info`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let info = ModelInfo::read(&args.model)?;
    let file_bytes = std::fs::metadata(&args.model).map(|m| m.len()).ok();
    let kind = match info.kind {
        ModelKind::Abrdf => "abrdf",
        ModelKind::Abtf { .. } => "abtf",
    };
    if args.json {
        return emit_json(&json!({
            "model": args.model.display().to_string(),
            "kind": kind,
            "patch": info.kind.patch(),
            "rows": info.rows(),
            "pairs": info.lights.len() * info.views.len(),
            "channels": ModelChannel::ALL.iter().map(|c| c.name()).collect::<Vec<_>>(),
            "components": info.components,
            "lights": info.lights.len(),
            "views": info.views.len(),
            "light_sampling": info.lights.name(),
            "view_sampling": info.views.name(),
            "light_directions": directions_json(&info.lights),
            "view_directions": directions_json(&info.views),
            "materials": info.materials,
            "columns": info.samples,
            "color_model": info.color_model,
            "mean": info.mean,
            "tool_version": info.tool_version,
            "fit": info.fit,
            "value_range": info.value_range,
            "file_bytes": file_bytes,
        }));
    }
    let mut s = String::new();
    let _ = writeln!(s, "file        {}", args.model.display());
    let _ = writeln!(
        s,
        "kind        {}",
        match info.kind {
            ModelKind::Abrdf => "ABRDF (single texels)".to_string(),
            ModelKind::Abtf { patch } => format!("ABTF ({patch}×{patch} patches)"),
        }
    );
    let _ = writeln!(
        s,
        "directions  {} lights ({}) × {} views ({}) = {} pairs, {} rows",
        info.lights.len(),
        info.lights.name(),
        info.views.len(),
        info.views.name(),
        info.lights.len() * info.views.len(),
        info.rows()
    );
    let k: Vec<String> = ModelChannel::ALL
        .iter()
        .zip(info.components)
        .map(|(c, k)| format!("{} {k}", c.name()))
        .collect();
    let _ = writeln!(s, "components  {}", k.join(", "));
    let _ = writeln!(
        s,
        "materials   {} ({} columns): {}",
        info.materials.len(),
        info.samples,
        info.materials.join(", ")
    );
    let _ = writeln!(
        s,
        "colour      model {}{}",
        info.color_model,
        if info.mean { ", centred (means stored)" } else { "" }
    );
    if let Some(fitter) = info.fit.get("fitter").and_then(|f| f.get("method")) {
        let _ = writeln!(s, "fitter      {}", fitter.as_str().unwrap_or_default());
    }
    match info.value_range {
        Some(r) => {
            let _ = writeln!(
                s,
                "range       log_y [{:.3}, {:.3}], u_over_y [{:.3}, {:.3}], v_over_y [{:.3}, {:.3}] (training data; bounds reconstructions)",
                r[0][0], r[0][1], r[1][0], r[1][1], r[2][0], r[2][1]
            );
        }
        None => {
            let _ =
                writeln!(s, "range       not recorded (reconstructions use the measured range)");
        }
    }
    let _ = writeln!(s, "written by  {}", info.tool_version);
    if let Some(b) = file_bytes {
        let _ = writeln!(s, "size        {:.1} MB", b as f64 / 1e6);
    }
    emit(&s)
}
