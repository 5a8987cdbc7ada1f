//! `btf info FILE [--json]`: what a file's header says, without decoding its data.

use std::fmt::Write as _;
use std::path::PathBuf;

use btf_io::{BtfSummary, FileInfo};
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
    stored_texels, rotations, meta_version, metadata, file_bytes.\n\n\
    An exr-dir folder or a UBO2003 zip gives the same fields; those only a Bonn header\n\
    holds (signature, components, …, metadata) are null there, and format is exr-dir,\n\
    ubo2003-jpeg or ubo2003-hdr.")]
pub struct Args {
    /// The BTF: a Bonn file (BDI, DFMF, FMF), an exr-dir folder or a UBO2003 zip.
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The JSON form of what a BTF holds (stable field names): the same keys for every form,
/// those only a Bonn header holds null for the others.
fn summary_json(summary: &BtfSummary) -> serde_json::Value {
    let h: Option<&FileInfo> = summary.header.as_ref();
    let file_bytes = match h {
        Some(h) => Some(h.file_bytes),
        None => std::fs::metadata(&summary.path).ok().filter(|m| m.is_file()).map(|m| m.len()),
    };
    json!({
        "file": summary.path.display().to_string(),
        "format": summary.form.name(),
        "signature": h.and_then(|h| h.signature.clone()),
        "width": summary.width,
        "height": summary.height,
        "channels": summary.channels,
        "lights": summary.lights.len(),
        "views": summary.views.len(),
        "light_sampling": summary.lights.name(),
        "view_sampling": summary.views.name(),
        "light_directions": directions_json(&summary.lights),
        "view_directions": directions_json(&summary.views),
        "components": h.and_then(|h| h.components.clone()),
        "scalar_bytes": h.and_then(|h| h.scalar_bytes.clone()),
        "color_model": h.and_then(|h| h.color_model),
        "color_model_name": h.and_then(|h| h.color_model).map(btf_io::color_model_name),
        "log_range": h.is_some_and(|h| h.log_range),
        "compression": h.and_then(|h| h.compression),
        "stored_texels": h.map(|h| h.stored_texels),
        "rotations": h.map(|h| h.rotations),
        "meta_version": h.map(|h| h.meta_version),
        "metadata": h.map(|h| &h.metadata),
        "file_bytes": file_bytes,
    })
}

/// The lines every form shares: file, format, texels, channels, directions.
fn common_text(s: &mut String, summary: &BtfSummary, signature: Option<&str>) {
    let _ = writeln!(s, "file        {}", summary.path.display());
    let sig = signature.map(|g| format!(" ({g})")).unwrap_or_default();
    let _ = writeln!(s, "format      {}{sig}", summary.form);
    let _ = writeln!(s, "texels      {} × {}", summary.width, summary.height);
    let _ = writeln!(s, "channels    {}", summary.channels.join(", "));
    let _ = writeln!(
        s,
        "directions  {} lights ({}) × {} views ({}) = {} pairs",
        summary.lights.len(),
        summary.lights.name(),
        summary.views.len(),
        summary.views.name(),
        summary.lights.len() * summary.views.len()
    );
}

fn summary_text(summary: &BtfSummary) -> String {
    let mut s = String::new();
    match &summary.header {
        Some(info) => {
            common_text(&mut s, summary, info.signature.as_deref());
            header_text(&mut s, info);
        }
        None => common_text(&mut s, summary, None),
    }
    s
}

/// What only a Bonn header holds.
fn header_text(s: &mut String, info: &FileInfo) {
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
}

/// Runs `btf info`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // btf-io's errors already name the file and the byte offset.
    let summary = btf_io::inspect_any(&args.file)?;
    if args.json { emit_json(&summary_json(&summary)) } else { emit(&summary_text(&summary)) }
}
