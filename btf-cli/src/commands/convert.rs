//! `btf convert IN OUT [--format …] [--crop X,Y,W,H] [--components K]`.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use btf_io::{Crop, Format, ReadOptions, WriteOptions};

use super::parse_crop;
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
    btf convert big.btf small.btf --components 16               # keep 16 of the stored components\n  \
    btf convert material.btf textures/ --format exr-dir         # one EXR per (light, view) + manifest.json\n  \
    btf convert UBO_CORDUROY256.zip corduroy.btf                # a UBO2003/ATRIUM archive → DFMF\n\n\
    The format follows OUT's extension (.bdi → bdi, .btf → dfmf; an existing folder → exr-dir)\n\
    unless --format is given. IN may also be an exr-dir folder holding a full light × view\n\
    product, or a UBO2003/ATRIUM zip (JPEG values decoded as v/255, no gamma assumed).\n\
    --components reads only the first K components of a factorised input and writes K\n\
    (a truncated SVD per channel; default: all, min(lights·views, texels)).")]
pub struct Args {
    /// The input file.
    pub input: PathBuf,
    /// The output file (or folder, for exr-dir); or give it with -o.
    #[arg(
        value_name = "OUT",
        required_unless_present = "output_flag",
        conflicts_with = "output_flag"
    )]
    pub output_arg: Option<PathBuf>,
    /// The output file (or folder, for exr-dir), as every command takes it.
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output_flag: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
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

impl Args {
    /// The output, given as OUT or with -o.
    fn output(&self) -> &Path {
        self.output_flag.as_deref().or(self.output_arg.as_deref()).expect("clap requires one")
    }
}

fn format_from_extension(path: &Path) -> anyhow::Result<OutFormat> {
    if path.is_dir() {
        return Ok(OutFormat::ExrDir);
    }
    match Format::from_extension(path) {
        Some(Format::Bdi) => Ok(OutFormat::Bdi),
        Some(Format::Dfmf) => Ok(OutFormat::Dfmf),
        Some(Format::Fmf) => Ok(OutFormat::Fmf),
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
        None => format_from_extension(args.output())?,
    };
    let components = args.components.map(|k| usize::try_from(k).unwrap_or(usize::MAX));
    let bars = Bars::new();
    let options = ReadOptions { crop: args.crop, components, ..ReadOptions::default() };
    let btf = btf_io::read_any(&args.input, &options, &bars)
        .with_context(|| format!("reading {}", args.input.display()))?;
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
        OutFormat::ExrDir => return write_exr_dir(&args, &btf),
    };
    btf_io::write_with(args.output(), &btf, &WriteOptions { format, components }, &bars)
        .with_context(|| format!("converting {}", args.input.display()))?;
    let value = converted_json(&args, format.name(), &btf, components);
    super::report(
        args.json,
        &format!(
            "wrote {} ({format}, {}×{} texels, {} channels, {}×{} directions{})\n",
            args.output().display(),
            btf.width(),
            btf.height(),
            btf.channel_count(),
            btf.lights().len(),
            btf.views().len(),
            components
                .filter(|_| matches!(format, Format::Dfmf | Format::Fmf))
                .map(|k| format!(", at most {k} components"))
                .unwrap_or_default()
        ),
        value,
    )
}

/// What `--json` prints for a conversion.
fn converted_json(
    args: &Args,
    format: &str,
    btf: &btf_io::Btf,
    components: Option<usize>,
) -> serde_json::Value {
    serde_json::json!({
        "file": args.input.display().to_string(),
        "output": args.output().display().to_string(),
        "format": format,
        "width": btf.width(),
        "height": btf.height(),
        "channels": btf.channel_names(),
        "lights": btf.lights().len(),
        "views": btf.views().len(),
        "max_components": components,
    })
}

/// Reads IN: an exr-dir folder, a UBO2003/ATRIUM zip (by its signature), or a Bonn file.
fn write_exr_dir(args: &Args, btf: &btf_io::Btf) -> anyhow::Result<()> {
    let mut parameters = serde_json::Map::new();
    parameters.insert("input".into(), args.input.display().to_string().into());
    if let Some(c) = args.crop {
        parameters.insert("crop".into(), vec![c.x, c.y, c.width, c.height].into());
    }
    if let Some(k) = args.components {
        parameters.insert("components".into(), k.into());
    }
    let options = btf_io::ExrDirOptions {
        tool: "btf convert".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        parameters,
        ..Default::default()
    };
    let manifest = btf_io::write_exr_dir_with(args.output(), btf, None, &options)
        .with_context(|| format!("converting {}", args.input.display()))?;
    let mut value = converted_json(args, "exr-dir", btf, args.components.map(|k| k as usize));
    value["images"] = manifest.entries.len().into();
    super::report(
        args.json,
        &format!(
            "wrote {} (exr-dir: {} linear f32 EXR images of {}×{} texels, channels {}, {}×{} directions, {})\n",
            args.output().display(),
            manifest.entries.len(),
            btf.width(),
            btf.height(),
            manifest.channels.join(","),
            btf.lights().len(),
            btf.views().len(),
            btf_io::MANIFEST_FILE
        ),
        value,
    )
}
