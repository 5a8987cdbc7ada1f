//! `btf measure FULL --samples SAMPLES.json [--noise SHOT,READ] -o DIR`: simulate a sparse
//! measurement of a fully measured material, as a lab would deliver it.

use std::path::PathBuf;

use btf_io::{ExrDirOptions, ExrPixel};
use btf_recon::{Measurement, Noise};
use btf_sampling::SampleSetFile;

use crate::progress::Bars;

/// Simulate a sparse measurement: the textures of FULL at a sample set's pairs, as EXR
/// images plus a manifest.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf measure material.btf --samples pmap7.json -o measured/\n  \
    btf measure material.btf --samples alg1.json --noise 1e-4,1e-3 --seed 7 -o noisy/\n\n\
    Noise per value: x + sqrt(SHOT·max(x,0))·z₁ + READ·z₂ with z ~ N(0,1): SHOT is the\n\
    variance per unit signal (1/photons at value 1), READ the read-noise σ. The folder\n\
    holds one linear EXR per pair (l<light>_v<view>.exr) and manifest.json with each\n\
    image's directions; `btf reconstruct --measurements DIR` reads it back.")]
pub struct Args {
    /// The fully measured material (BDI, DFMF, …).
    pub full: PathBuf,
    /// The sample set (`btf sample -o SAMPLES.json`).
    #[arg(long, value_name = "SAMPLES.json")]
    pub samples: PathBuf,
    /// Sensor noise `SHOT,READ` (see below); none by default.
    #[arg(long, value_name = "SHOT,READ", value_parser = parse_noise)]
    pub noise: Option<(f64, f64)>,
    /// Seed of the noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write 16-bit half-float images instead of 32-bit float.
    #[arg(long)]
    pub half: bool,
    /// Output folder.
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Parses `SHOT,READ` (both ≥ 0).
pub fn parse_noise(s: &str) -> Result<(f64, f64), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [shot, read] = parts.as_slice() else {
        return Err(format!("expected SHOT,READ, got {s:?}"));
    };
    let parse = |p: &str| {
        p.parse::<f64>().map_err(|_| format!("{p:?} is not a number (expected SHOT,READ)"))
    };
    let (shot, read) = (parse(shot)?, parse(read)?);
    if !(shot.is_finite() && shot >= 0.0 && read.is_finite() && read >= 0.0) {
        return Err(format!("noise levels must be finite and ≥ 0, got {s:?}"));
    }
    Ok((shot, read))
}

/// Runs `btf measure`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let bars = Bars::new();
    let mut btf = super::read_full(&args.full, &bars)?;
    if btf.is_model11() {
        btf.decode_model11()?;
    }
    let file = SampleSetFile::read(&args.samples)?;
    let set = file.sample_set_on(
        &args.samples,
        btf.lights(),
        btf.views(),
        &args.full.display().to_string(),
    )?;
    let noise = args.noise.map(|(shot, read)| Noise { shot, read, seed: args.seed });
    let measurement = Measurement::simulate(&btf, &set.pairs, noise.as_ref())?;
    let mut parameters = serde_json::Map::new();
    parameters.insert("source".into(), args.full.display().to_string().into());
    parameters.insert("samples".into(), args.samples.display().to_string().into());
    parameters.insert("strategy".into(), set.strategy.clone().into());
    if let Some(n) = &noise {
        parameters.insert(
            "noise".into(),
            serde_json::json!({"shot": n.shot, "read": n.read, "seed": n.seed}),
        );
    }
    let options = ExrDirOptions {
        pixel: if args.half { ExrPixel::F16 } else { ExrPixel::F32 },
        tool: "btf measure".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        parameters,
    };
    let manifest = measurement.write_exr_dir(&args.output, &options)?;
    let value = serde_json::json!({
        "file": args.full.display().to_string(),
        "samples": args.samples.display().to_string(),
        "output": args.output.display().to_string(),
        "images": manifest.entries.len(),
        "width": manifest.width,
        "height": manifest.height,
        "channels": manifest.channels,
        "noise": noise.map(|n| serde_json::json!({"shot": n.shot, "read": n.read, "seed": n.seed})),
    });
    super::report(
        args.json,
        &format!(
            "wrote {} images ({}×{} texels, channels {}) and the manifest to {}{}\n",
            manifest.entries.len(),
            manifest.width,
            manifest.height,
            manifest.channels.join(","),
            args.output.display(),
            noise
                .map(|n| format!(" (noise shot {}, read {}, seed {})", n.shot, n.read, n.seed))
                .unwrap_or_default()
        ),
        value,
    )
}
