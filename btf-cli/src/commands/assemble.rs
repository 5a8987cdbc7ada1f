//! `btf assemble TILE... -o OUT`: joins the tiles of a split `btf reconstruct` into the
//! file the one-process reconstruction writes.

use std::path::PathBuf;

use anyhow::Context;
use btf_io::{Limits, WriteOptions};

use super::reconstruct::{TILE_EXTENSION, output_format, record_reconstruction};
use super::{emit, emit_json};
use crate::progress::Bars;

/// Join the tiles of a split reconstruction (`btf reconstruct --tile I --tiles N`).
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf assemble rec-0.tile rec-1.tile rec-2.tile rec-3.tile -o rec.btf\n  \
    btf assemble tiles/*.tile --format bdi -o rec.bdi\n\n\
    Every tile of the split must be given once, in any order; tiles of another\n\
    reconstruction (another model, sample set, measurement or solver) are refused. The\n\
    output is what `btf reconstruct` without --tile writes, byte for byte, with the\n\
    guard's counts of all tiles in its metadata.")]
pub struct Args {
    /// The tile files (.tile), all of one reconstruction.
    #[arg(required = true, value_name = "TILE")]
    pub tiles: Vec<PathBuf>,
    /// Output format: bdi or dfmf (default: from OUT's extension).
    #[arg(long, value_name = "bdi|dfmf")]
    pub format: Option<String>,
    /// DFMF output: components per channel (default all).
    #[arg(long, value_name = "K")]
    pub components: Option<usize>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// The reconstructed BTF.
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
}

/// Runs `btf assemble`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.output.extension().is_some_and(|e| e == TILE_EXTENSION) {
        anyhow::bail!("{}: refused: assemble writes a BTF, not a tile", args.output.display());
    }
    let format = output_format(args.format.as_deref(), &args.output)?;
    let bars = Bars::new();
    let assembled = btf_recon::assemble(&args.tiles, &Limits::default(), &bars)?;
    let mut btf = assembled.btf;
    let name = assembled.run["model_name"].as_str().unwrap_or_default().to_string();
    let pairs = assembled.run["pairs"].as_u64().unwrap_or_default() as usize;
    record_reconstruction(&mut btf.metadata, &name, pairs, &assembled.guard);
    btf_io::write_with(
        &args.output,
        &btf,
        &WriteOptions { format, components: args.components },
        &bars,
    )
    .with_context(|| format!("writing {}", args.output.display()))?;
    if args.json {
        return emit_json(&serde_json::json!({
            "output": args.output.display().to_string(),
            "format": format.name(),
            "tiles": args.tiles.len(),
            "width": btf.width(),
            "height": btf.height(),
            "model": name,
            "pairs": pairs,
            "guard": assembled.guard,
        }));
    }
    emit(&format!(
        "wrote {} ({}, {}×{} texels) from {} tiles\n",
        args.output.display(),
        format.name(),
        btf.width(),
        btf.height(),
        args.tiles.len()
    ))
}
