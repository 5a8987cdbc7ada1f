//! `btf convert IN OUT [--format …] [--crop X,Y,W,H] [--components K]`.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use btf_io::{Crop, Format, ReadOptions, WriteOptions};

use super::{emit, parse_crop};
use crate::progress::Bars;

/// Output formats of `convert`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OutFormat {
    /// Bonn BDI: f16 ABRDFs, uncompressed.
    Bdi,
    /// Bonn DFMF (UBO2014): colour model 11, truncated SVD per channel, f16 planes.
    Dfmf,
    /// Bonn FMF: one truncated SVD of all channels.
    Fmf,
    /// A folder of per-(light, view) OpenEXR images plus a JSON manifest.
    ExrDir,
}

/// Convert a BTF file to another format.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf convert measured.bdi material.btf --components 64      # BDI → DFMF, 64 components\n  \
    btf convert material.btf patch.bdi --crop 100,100,32,32     # a 32×32 crop as BDI\n  \
    btf convert big.btf small.btf --components 16               # keep 16 of the stored components\n\n\
    The format follows OUT's extension (.bdi → bdi, .btf → dfmf) unless --format is given.\n\
    --components reads only the first K components of a factorised input and writes K\n\
    (a truncated SVD per channel; default: all, min(lights·views, texels)).")]
pub struct Args {
    /// The input file.
    pub input: PathBuf,
    /// The output file (or folder, for exr-dir).
    pub output: PathBuf,
    /// Output format (default: from OUT's extension).
    #[arg(long, value_enum)]
    pub format: Option<OutFormat>,
    /// Only these texels: columns X..X+W, stored rows Y..Y+H (row 0 on top).
    #[arg(long, value_name = "X,Y,W,H", value_parser = parse_crop)]
    pub crop: Option<Crop>,
    /// Components per channel to read (factorised input) and to write (factorised output).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    pub components: Option<u64>,
}

fn format_from_extension(path: &Path) -> anyhow::Result<OutFormat> {
    match Format::from_extension(path) {
        Some(Format::Bdi) => Ok(OutFormat::Bdi),
        Some(Format::Dfmf) => Ok(OutFormat::Dfmf),
        _ => bail!(
            "cannot tell the output format from {:?}; use --format bdi|dfmf|fmf|exr-dir",
            path.display().to_string()
        ),
    }
}

/// Runs `btf convert`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let format = match args.format {
        Some(f) => f,
        None => format_from_extension(&args.output)?,
    };
    let components = args.components.map(|k| usize::try_from(k).unwrap_or(usize::MAX));
    let bars = Bars::new();
    let options = ReadOptions { crop: args.crop, components, ..ReadOptions::default() };
    let btf = btf_io::read_with(&args.input, &options, &bars)?;
    log::info!(
        "read {}: {}×{} texels, {} channels, {}×{} directions",
        args.input.display(),
        btf.width(),
        btf.height(),
        btf.channel_count(),
        btf.lights().len(),
        btf.views().len()
    );
    let format = match format {
        OutFormat::Bdi => Format::Bdi,
        OutFormat::Dfmf => Format::Dfmf,
        OutFormat::Fmf => Format::Fmf,
        // The slot for the folder of EXR images (btf_io's manifest module).
        OutFormat::ExrDir => bail!("exr-dir output is not implemented yet"),
    };
    btf_io::write_with(&args.output, &btf, &WriteOptions { format, components }, &bars)
        .with_context(|| format!("converting {}", args.input.display()))?;
    emit(&format!(
        "wrote {} ({format}, {}×{} texels, {} channels, {}×{} directions{})\n",
        args.output.display(),
        btf.width(),
        btf.height(),
        btf.channel_count(),
        btf.lights().len(),
        btf.views().len(),
        components
            .filter(|_| matches!(format, Format::Dfmf | Format::Fmf))
            .map(|k| format!(", at most {k} components"))
            .unwrap_or_default()
    ))
}
