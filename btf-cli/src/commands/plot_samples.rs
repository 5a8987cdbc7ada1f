//! `btf plot-samples SAMPLES.json -o fig.png`: the sample set on the parabolic disk.

use std::path::PathBuf;

use anyhow::Context;
use btf_sampling::SampleSetFile;
use btf_sampling::plot::plot_sample_set;

/// Draw a sample set's light and view directions on the parabolic disk (paper fig. 3b).
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf plot-samples alg1.json -o alg1.png\n  \
    btf plot-samples pmap7.json -o pmap7.png --pixels 600\n\n\
    Left: lights (red), right: cameras (blue); the normal at the centre, the horizon on\n\
    the outer circle, thin circles at θ = 30° and 60°; marker area grows with the number\n\
    of pairs that use the direction.")]
pub struct Args {
    /// A sample-set file written by `btf sample`.
    pub samples: PathBuf,
    /// Output image (PNG).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Pixels per panel side, 64 to 4096 (the image is two panels wide).
    #[arg(long, value_name = "N", default_value_t = 480,
          value_parser = clap::value_parser!(u32).range(64..=4096))]
    pub pixels: u32,
}

/// Runs `btf plot-samples`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::check_extension(&args.output, "a PNG image", &["png"])?;
    let file = SampleSetFile::read(&args.samples)?;
    let fig = plot_sample_set(&file, args.pixels as usize);
    let (w, h) = (u32::try_from(fig.width)?, u32::try_from(fig.height)?);
    let img = image::RgbImage::from_raw(w, h, fig.rgb).context("image buffer size")?;
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png).context("encoding the PNG")?;
    btf_io::write_atomic(&args.output, png.get_ref())?;
    let value = serde_json::json!({
        "samples": args.samples.display().to_string(),
        "output": args.output.display().to_string(),
        "strategy": file.strategy,
        "pairs": file.cost.pairs,
        "lights": file.cost.lights,
        "cameras": file.cost.cameras,
        "image": [w, h],
    });
    super::report(
        args.json,
        &format!(
            "{}: {} pairs, {} lights, {} cameras → {}\n",
            file.strategy,
            file.cost.pairs,
            file.cost.lights,
            file.cost.cameras,
            args.output.display()
        ),
        value,
    )
}
