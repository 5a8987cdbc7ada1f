//! `btf sheet FILE|MATERIAL -o sheet.png`: a labelled contact sheet of textures.

use std::path::{Path, PathBuf};

use anyhow::Context;
use btf_io::{Direction, ReadOptions, Sampling};
use btf_synth::sheet::{
    SHEET_LIGHT_PHI, SHEET_LIGHT_THETAS, SHEET_VIEW_PHI, SHEET_VIEW_THETAS, sheet_samplings,
};
use btf_synth::{MaterialSpec, SynthOptions};

use crate::progress::Bars;

/// Write a contact sheet: the texture at a grid of (light, view) pairs, labelled.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf sheet material.btf -o sheet.png\n  \
    btf sheet gravel12 --size 64 -o gravel.png      # a built-in material, rendered directly\n\n\
    Columns: the light going down from the pole to 75° (from the image's right side);\n\
    rows: the camera tilting from the pole to 75° (toward the image's bottom). A file is\n\
    read at the nearest sampled directions only; the labels give the angles used.\n\
    One exposure for the whole sheet (the 99th percentile of its brightest channel\n    maps to 1, then sRGB), as every picture of the tool.")]
pub struct Args {
    /// A BTF (Bonn file, exr-dir folder or UBO2003 zip), or the name of a built-in
    /// material (e.g. gravel12, wall-tile03).
    pub input: String,
    /// Output image (.png).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Crop size for a built-in material.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub size: u64,
    /// Database seed for a built-in material.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Title line (default: the file or material name and size).
    #[arg(long)]
    pub title: Option<String>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Indices of the directions nearest to the sheet's, in the sheet's order.
fn nearest(s: &Sampling, thetas: &[f64], phi: f64) -> anyhow::Result<Vec<usize>> {
    thetas
        .iter()
        .map(|&t| {
            s.nearest(&Direction::from_degrees(t, phi))
                .map(|(i, _)| i)
                .context("the file has no directions")
        })
        .collect()
}

/// Runs `btf sheet`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::check_extension(&args.output, "a PNG image", &["png"])?;
    let bars = Bars::new();
    let path = Path::new(&args.input);
    let (btf, default_title) = if path.exists() {
        let info = btf_io::inspect_any(path)?;
        let options = ReadOptions {
            lights: Some(nearest(&info.lights, &SHEET_LIGHT_THETAS, SHEET_LIGHT_PHI)?),
            views: Some(nearest(&info.views, &SHEET_VIEW_THETAS, SHEET_VIEW_PHI)?),
            ..ReadOptions::default()
        };
        let btf = btf_io::read_any(path, &options, &bars)
            .with_context(|| format!("reading {}", path.display()))?;
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let title = format!("{name} {}×{}", btf.width(), btf.height());
        (btf, title)
    } else {
        let spec = MaterialSpec::parse_name(&args.input, args.size as usize)
            .map(|s| s.with_seed(args.seed))
            .with_context(|| format!("{} is neither a file nor a built-in material", args.input))?;
        let (lights, views) = sheet_samplings();
        let btf = btf_synth::generate(&spec, &lights, &views, &SynthOptions::default(), &bars)?;
        (btf, format!("{} {}×{}", spec.name(), spec.size, spec.size))
    };
    let (width, height) = btf_experiment::write_contact_sheet(
        &args.output,
        &btf,
        args.title.as_deref().unwrap_or(&default_title),
    )?;
    let source = if path.exists() { "file" } else { "material" };
    let mut value = serde_json::json!({
        "output": args.output.display().to_string(),
        "image": [width, height],
        "width": btf.width(),
        "height": btf.height(),
        "lights": SHEET_LIGHT_THETAS.len(),
        "views": SHEET_VIEW_THETAS.len(),
    });
    value[source] = args.input.clone().into();
    super::report(
        args.json,
        &format!(
            "wrote {} ({}×{} pixels: {} lights × {} views)\n",
            args.output.display(),
            width,
            height,
            SHEET_LIGHT_THETAS.len(),
            SHEET_VIEW_THETAS.len()
        ),
        value,
    )
}
