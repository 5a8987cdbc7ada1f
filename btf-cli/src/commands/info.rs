//! `btf info FILE [--json]`: what a file's header says, without decoding its data.

use std::fmt::Write as _;
use std::path::PathBuf;

use btf_io::FileInfo;
use serde_json::json;

use super::{directions_json, emit, emit_json};

/// Show a BTF file's header.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf info material.btf\n  \
    btf info measured.bdi --json | jq .components\n\n\
    JSON fields: format, signature, width, height, channels, lights, views,\n\
    light_directions and view_directions ([θ, φ] in degrees), light_sampling,\n\
    view_sampling, components (per channel; null unless factorised), scalar_bytes,\n\
    color_model (number or null), color_model_name, log_range, compression,\n\
    stored_texels, rotations, meta_version, metadata, file_bytes.")]
pub struct Args {
    /// The file (BDI, DFMF or FMF).
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The JSON form of a header (stable field names).
pub fn info_json(info: &FileInfo) -> serde_json::Value {
    json!({
        "file": info.path.display().to_string(),
        "format": info.format.name(),
        "signature": info.signature,
        "width": info.width,
        "height": info.height,
        "channels": info.channels,
        "lights": info.lights.len(),
        "views": info.views.len(),
        "light_sampling": info.lights.name(),
        "view_sampling": info.views.name(),
        "light_directions": directions_json(&info.lights),
        "view_directions": directions_json(&info.views),
        "components": info.components,
        "scalar_bytes": info.scalar_bytes,
        "color_model": info.color_model,
        "color_model_name": info.color_model.map(btf_io::color_model_name),
        "log_range": info.log_range,
        "compression": info.compression,
        "stored_texels": info.stored_texels,
        "rotations": info.rotations,
        "meta_version": info.meta_version,
        "metadata": info.metadata,
        "file_bytes": info.file_bytes,
    })
}

fn info_text(info: &FileInfo) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "file        {}", info.path.display());
    let _ = writeln!(
        s,
        "format      {}{}",
        info.format,
        info.signature.as_ref().map(|g| format!(" ({g})")).unwrap_or_default()
    );
    let _ = writeln!(s, "texels      {} × {}", info.width, info.height);
    let _ = writeln!(s, "channels    {}", info.channels.join(", "));
    let _ = writeln!(
        s,
        "directions  {} lights ({}) × {} views ({}) = {} pairs",
        info.lights.len(),
        info.lights.name(),
        info.views.len(),
        info.views.name(),
        info.lights.len() * info.views.len()
    );
    if let Some(k) = &info.components {
        let k: Vec<String> = k.iter().map(|k| k.to_string()).collect();
        let _ = writeln!(s, "components  {}", k.join(", "));
    }
    if let Some(b) = &info.scalar_bytes {
        let names: Vec<&str> = b
            .iter()
            .map(|b| match b {
                2 => "f16",
                4 => "f32",
                8 => "f64",
                _ => "?",
            })
            .collect();
        let _ = writeln!(s, "scalars     {}", names.join(", "));
    }
    if let Some(m) = info.color_model {
        let _ = writeln!(s, "colour      model {m} ({})", btf_io::color_model_name(m));
    }
    if info.log_range {
        let _ = writeln!(s, "range       log (values are exp(v) − 1e-5)");
    }
    if let Some(c) = info.compression {
        let kind = if c == 2 { "sparse" } else { "full" };
        let _ = writeln!(s, "compression {c} ({kind}, {} texels stored)", info.stored_texels);
    }
    let m = &info.metadata;
    let _ = writeln!(s, "meta        version {}, cosine flag {}", info.meta_version, m.cosine);
    for (k, v) in
        [("setup", &m.measurement_setup), ("sensor", &m.image_sensor), ("light", &m.light_source)]
    {
        if !v.is_empty() {
            let _ = writeln!(s, "  {k:<9} {v}");
        }
    }
    let _ = writeln!(s, "  ppmm      {}", m.ppmm);
    if !m.xml.is_empty() {
        let _ = writeln!(s, "  xml       {} bytes", m.xml.len());
    }
    let _ = writeln!(s, "size        {} bytes", info.file_bytes);
    s
}

/// Runs `btf info`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // btf-io's errors already name the file and the byte offset.
    let info = btf_io::inspect(&args.file)?;
    if args.json { emit_json(&info_json(&info)) } else { emit(&info_text(&info)) }
}
