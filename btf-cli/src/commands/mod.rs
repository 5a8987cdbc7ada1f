//! One module per verb: each has `#[derive(clap::Args)] pub struct Args` and
//! `pub fn run(args: Args) -> anyhow::Result<()>`. Shared argument parsers and output
//! helpers live here.

pub mod abrdf;
pub mod assemble;
pub mod compare;
pub mod convert;
pub mod demo;
pub mod docs;
pub mod eval;
pub mod fit;
pub mod info;
pub mod measure;
pub mod merge;
pub mod model_info;
pub mod plot_samples;
pub mod project;
pub mod reconstruct;
pub mod render;
pub mod sample;
pub mod sheet;
pub mod slurm_script;
pub mod synth;
pub mod texture;
pub mod view;

use std::io::Write;

use anyhow::Context;

pub use crate::values::{degrees_json, directions_json, parse_angles, parse_crop, parse_texel};

/// Refuses an output whose extension names another kind of file than the command writes
/// (`btf sample -o model.safetensors` would put JSON where a model is expected); checked
/// before any work. A path without an extension (`/dev/null`, `out`) is taken as given.
pub fn check_extension(
    path: &std::path::Path,
    writes: &str,
    allowed: &[&str],
) -> anyhow::Result<()> {
    if let Some(ext) = path.extension().and_then(|e| e.to_str())
        && !allowed.iter().any(|a| a.eq_ignore_ascii_case(ext))
    {
        let list: Vec<String> = allowed.iter().map(|a| format!(".{a}")).collect();
        anyhow::bail!(
            "{}: refused: this command writes {writes}, which is not a .{ext} file (use {})",
            path.display(),
            list.join(" or ")
        );
    }
    Ok(())
}

/// Writes `text` to stdout (an error, not a panic, if the reader has gone away).
pub fn emit(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes()).context("writing to stdout")?;
    out.flush().context("writing to stdout")
}

/// Loads a cluster model file, the error naming the file.
pub fn load_model(path: &std::path::Path) -> anyhow::Result<btf_model::ClusterModel> {
    btf_model::ClusterModel::load(path).with_context(|| format!("loading {}", path.display()))
}

/// The guard of reconstructions with `model`: [`btf_recon::Guard::for_model`] (with a
/// warning when the file records no training range), or none with `--raw`.
pub fn guard_for(
    model: &btf_model::ClusterModel,
    path: &std::path::Path,
    raw: bool,
) -> btf_recon::Guard {
    if raw {
        return btf_recon::Guard::Off;
    }
    let guard = btf_recon::Guard::for_model(model);
    if guard == btf_recon::Guard::Measured {
        log::warn!(
            "{} records no training range (an older fit); the reconstruction is bounded by the measured range instead",
            path.display()
        );
    }
    guard
}

/// Reads a whole BTF in any form the tool reads, with progress, the error naming the file.
pub fn read_full(
    path: &std::path::Path,
    progress: &dyn btf_io::Progress,
) -> anyhow::Result<btf_io::Btf> {
    btf_io::read_any(path, &btf_io::ReadOptions::default(), progress)
        .with_context(|| format!("reading {}", path.display()))
}

/// A command's result on stdout: `value` as JSON with `--json`, else `text`.
pub fn report(json: bool, text: &str, value: serde_json::Value) -> anyhow::Result<()> {
    if json { emit_json(&value) } else { emit(text) }
}

/// Pretty JSON on stdout, with a final newline.
pub fn emit_json(value: &serde_json::Value) -> anyhow::Result<()> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    emit(&text)
}
