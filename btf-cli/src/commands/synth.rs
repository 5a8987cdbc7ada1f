//! `btf synth`: materials of the built-in procedural database, written as BTF files.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use btf_io::{Format, Sampling, WriteOptions};
use btf_synth::{Class, MaterialSpec, SensorNoise, SynthOptions};

use super::{emit, emit_json};
use crate::progress::Bars;

/// File formats `synth` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SynthFormat {
    /// Bonn BDI: f16 ABRDFs, uncompressed (large: 32×32 at 151×151 is 140 MB).
    Bdi,
    /// Bonn DFMF: colour model 11, truncated SVD per channel.
    Dfmf,
}

/// Generate materials of the built-in procedural database.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf synth --list\n  \
    btf synth --class gravel --index 12 --size 32 -o gravel12.btf\n  \
    btf synth --class cloth --index 3 --size 64 --sampling ubo81 -o cloth03.bdi\n  \
    btf synth --all --size 32 --sampling hemi4x16 -o database/\n\n\
    Classes: carpet cloth gravel leather metal stone wall-tile wallpaper wood; members\n\
    01-11 train a class model, 12 is held out. Samplings: dome151 (the Bonn dome, default),\n\
    ubo81, hemiRxO (R rings, O directions on the outer ring, e.g. hemi3x8).\n\
    The format follows the extension (.bdi → BDI, .btf → DFMF) unless --format is given;\n\
    --all writes <DIR>/<class><NN>.btf (or .bdi).")]
pub struct Args {
    /// Print the classes with a line on each family.
    #[arg(long, conflicts_with_all = ["class", "all"])]
    pub list: bool,
    /// The class (see --list).
    #[arg(long, value_parser = parse_class, required_unless_present_any = ["list", "all"])]
    pub class: Option<Class>,
    /// Member number, 1-12 (12 is the held-out material).
    #[arg(long, default_value_t = 12, value_parser = clap::value_parser!(u64).range(1..=12))]
    pub index: u64,
    /// Every member of every class, into the folder given with -o.
    #[arg(long, conflicts_with = "class")]
    pub all: bool,
    /// Crop size in texels (square).
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u64).range(1..=4096))]
    pub size: u64,
    /// Angular sampling for lights and views: dome151, ubo81 or hemiRxO.
    #[arg(long, default_value = "dome151", value_parser = parse_sampling)]
    pub sampling: Sampling,
    /// Database seed (0 is the default database).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Footprint sub-samples per texel along each axis.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u64).range(1..=8))]
    pub subsamples: u64,
    /// Add sensor noise: shot-noise variance per unit signal and read-noise σ, e.g. 1e-3,1e-3.
    #[arg(long, value_name = "SHOT,READ", value_parser = parse_noise)]
    pub noise: Option<[f32; 2]>,
    /// Output format (default: from the extension; dfmf for --all).
    #[arg(long, value_enum)]
    pub format: Option<SynthFormat>,
    /// DFMF components per channel (default: all).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    pub components: Option<u64>,
    /// Output file, or folder with --all.
    #[arg(short, long, value_name = "OUT", required_unless_present = "list")]
    pub output: Option<PathBuf>,
    /// With --list: JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

fn parse_class(s: &str) -> Result<Class, String> {
    Class::from_id(s).map_err(|e| e.to_string())
}

fn parse_sampling(s: &str) -> Result<Sampling, String> {
    Sampling::by_name(s)
        .ok_or_else(|| format!("unknown sampling {s:?} (dome151, ubo81 or hemiRxO, e.g. hemi3x8)"))
}

fn parse_noise(s: &str) -> Result<[f32; 2], String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{s:?}: {e}"))?;
    match v[..] {
        [shot, read] if shot >= 0.0 && read >= 0.0 && shot.is_finite() && read.is_finite() => {
            Ok([shot, read])
        }
        _ => Err(format!("expected SHOT,READ (two non-negative numbers), got {s:?}")),
    }
}

/// Runs `btf synth`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.list {
        return list(args.json);
    }
    let output = args.output.clone().context("an output (-o) is required")?;
    let options = SynthOptions {
        subsamples: args.subsamples as usize,
        noise: args.noise.map(|[shot, read]| SensorNoise { shot, read, seed: args.seed }),
        ..SynthOptions::default()
    };
    let size = args.size as usize;
    if args.all {
        std::fs::create_dir_all(&output)
            .with_context(|| format!("creating {}", output.display()))?;
        let format = args.format.unwrap_or(SynthFormat::Dfmf);
        let ext = if format == SynthFormat::Bdi { "bdi" } else { "btf" };
        for class in Class::ALL {
            for index in 1..=12 {
                let spec = MaterialSpec { class, index, size, seed: args.seed };
                let path = output.join(format!("{}.{ext}", spec.name()));
                one(&spec, &args, &options, format, &path)?;
            }
        }
        return Ok(());
    }
    let class = args.class.context("--class is required (or --all, --list)")?;
    let format = match args.format {
        Some(f) => f,
        None => match Format::from_extension(&output) {
            Some(Format::Bdi) => SynthFormat::Bdi,
            Some(Format::Dfmf) => SynthFormat::Dfmf,
            _ => bail!(
                "cannot tell the format from {}; name it .bdi or .btf, or give --format",
                output.display()
            ),
        },
    };
    let spec = MaterialSpec { class, index: args.index as usize, size, seed: args.seed };
    one(&spec, &args, &options, format, &output)
}

/// Generates and writes one material, reporting the generation speed.
fn one(
    spec: &MaterialSpec,
    args: &Args,
    options: &SynthOptions,
    format: SynthFormat,
    path: &Path,
) -> anyhow::Result<()> {
    let bars = Bars::new();
    let start = Instant::now();
    let btf = btf_synth::generate(spec, &args.sampling, &args.sampling, options, &bars)
        .with_context(|| format!("generating {}", spec.name()))?;
    let seconds = start.elapsed().as_secs_f64();
    let samples = (btf.texels() * btf.pairs()) as f64;
    let write = WriteOptions {
        format: if format == SynthFormat::Bdi { Format::Bdi } else { Format::Dfmf },
        components: args.components.map(|k| usize::try_from(k).unwrap_or(usize::MAX)),
    };
    btf_io::write_with(path, &btf, &write, &bars)
        .with_context(|| format!("writing {}", path.display()))?;
    // With --all, one JSON object per line (one per file).
    if args.json {
        let value = serde_json::json!({
            "output": path.display().to_string(),
            "material": spec.name(),
            "format": write.format.name(),
            "width": btf.width(),
            "height": btf.height(),
            "lights": btf.lights().len(),
            "views": btf.views().len(),
            "light_sampling": args.sampling.name(),
            "view_sampling": args.sampling.name(),
            "seconds": seconds,
        });
        return emit(&format!("{value}\n"));
    }
    emit(&format!(
        "wrote {} ({}, {}×{} texels, {}×{} {} directions; generated in {seconds:.2} s, {:.1} M samples/s)\n",
        path.display(),
        spec.name(),
        btf.width(),
        btf.height(),
        btf.lights().len(),
        btf.views().len(),
        args.sampling.name(),
        samples / seconds.max(1e-9) / 1e6
    ))
}

fn list(json: bool) -> anyhow::Result<()> {
    if json {
        let classes: Vec<serde_json::Value> = Class::ALL
            .iter()
            .map(|c| {
                serde_json::json!({
                    "id": c.id(),
                    "description": c.description(),
                    "training": (1..=11).map(|i| MaterialSpec::new(*c, i, 1).name()).collect::<Vec<_>>(),
                    "held_out": MaterialSpec::new(*c, 12, 1).name(),
                })
            })
            .collect();
        return emit_json(&serde_json::json!({ "classes": classes }));
    }
    let mut text = String::new();
    for c in Class::ALL {
        text.push_str(&format!("{:<10} {}\n", c.id(), c.description()));
    }
    text.push_str("members <class>01 … <class>11 train a class model, <class>12 is held out\n");
    emit(&text)
}
