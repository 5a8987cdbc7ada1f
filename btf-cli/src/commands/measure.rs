//! `btf measure FULL --samples SAMPLES.json [--noise SHOT,READ] -o DIR`: simulate a sparse
//! measurement of a fully measured material, as a lab would deliver it.

use std::path::PathBuf;

use anyhow::Context;
use btf_io::{BtfSummary, ExrDirOptions, ExrPixel, Limits, ReadOptions};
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
    let summary = btf_io::inspect_any(&args.full)
        .with_context(|| format!("reading {}", args.full.display()))?;
    let file = SampleSetFile::read(&args.samples)?;
    let set = file.sample_set_on(
        &args.samples,
        &summary.lights,
        &summary.views,
        &args.full.display().to_string(),
    )?;
    let noise = args.noise.map(|(shot, read)| Noise { shot, read, seed: args.seed });
    let whole = 4
        * summary.channels.len() as u64
        * (summary.width * summary.height) as u64
        * (summary.lights.len() * summary.views.len()) as u64;
    let measurement = if whole <= Limits::default().max_bytes {
        let mut btf = super::read_full(&args.full, &bars)?;
        if btf.is_model11() {
            btf.decode_model11()?;
        }
        Measurement::simulate(&btf, &set.pairs, noise.as_ref())?
    } else {
        let mut m = measure_by_view(&args.full, &summary, &set.pairs, &bars)?;
        if let Some(n) = &noise {
            m.add_noise(n)?;
        }
        m
    };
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

/// The measurement of a material too large to read whole: one read per measured view,
/// of only the lights measured with it (a DFMF file forms just those rows of its product).
fn measure_by_view(
    path: &std::path::Path,
    summary: &BtfSummary,
    pairs: &[(usize, usize)],
    progress: &Bars,
) -> anyhow::Result<Measurement> {
    let mut by_view: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (s, &(_, v)) in pairs.iter().enumerate() {
        by_view.entry(v).or_default().push(s);
    }
    let (m, ns, nc) = (summary.width * summary.height, pairs.len(), summary.channels.len());
    let mut data =
        Limits::default().try_filled("the measured values", (nc * m * ns) as u128, 0.0)?;
    let mut channels = summary.channels.clone();
    log::info!("{}: reading the {} measured views one at a time", path.display(), by_view.len());
    for (&v, samples) in &by_view {
        let lights: Vec<usize> = samples.iter().map(|&s| pairs[s].0).collect();
        let options =
            ReadOptions { lights: Some(lights), views: Some(vec![v]), ..ReadOptions::default() };
        let mut part = btf_io::read_any(path, &options, progress)
            .with_context(|| format!("reading {} at view {v}", path.display()))?;
        if part.is_model11() {
            part.decode_model11()?;
        }
        // The part's pair i is the i-th light of this view: sample samples[i].
        let n = part.pairs();
        channels = part.channel_names().to_vec();
        for c in 0..nc {
            let src = &part.data()[c * m * n..(c + 1) * m * n];
            let dst = &mut data[c * m * ns..(c + 1) * m * ns];
            for t in 0..m {
                for (i, &s) in samples.iter().enumerate() {
                    dst[t * ns + s] = src[t * n + i];
                }
            }
        }
    }
    Ok(Measurement::from_data(
        summary.width,
        summary.height,
        summary.lights.clone(),
        summary.views.clone(),
        pairs.to_vec(),
        channels,
        data,
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gathering view by view gives the values a whole read and `simulate` give, bit for
    /// bit (a BDI stores the values themselves, so both paths copy the same f16 values).
    #[test]
    fn measuring_view_by_view_equals_measuring_the_whole() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.bdi");
        let s = btf_io::Sampling::regular_hemisphere(1, 4);
        let n = s.len();
        let data: Vec<f32> = (0..3 * 12 * n * n).map(|i| (i % 97) as f32 / 97.0).collect();
        let names = ["R", "G", "B"].map(String::from).to_vec();
        let btf = btf_io::Btf::from_data(4, 3, names, s.clone(), s, data).unwrap();
        btf_io::write(
            &path,
            &btf,
            &btf_io::WriteOptions { format: btf_io::Format::Bdi, components: None },
        )
        .unwrap();
        let pairs = vec![(0, 2), (3, 1), (1, 2), (4, 0), (2, 2)];
        let whole = btf_io::read(&path, &ReadOptions::default()).unwrap();
        let want = Measurement::simulate(&whole, &pairs, None).unwrap();
        let summary = btf_io::inspect_any(&path).unwrap();
        let got = measure_by_view(&path, &summary, &pairs, &Bars::new()).unwrap();
        assert_eq!(got.data(), want.data());
        assert_eq!(got.pairs(), want.pairs());
        assert_eq!(got.channel_names(), want.channel_names());
    }
}
