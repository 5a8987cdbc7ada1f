//! `btf plot-samples SAMPLES.json -o fig.png`: the sample set on the parabolic disk.

use std::path::PathBuf;

use btf_io::{Direction, Sampling};
use btf_sampling::SampleSetFile;

/// Draw a sample set's light and view directions on the parabolic disk (paper fig. 3b).
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf plot-samples alg1.json -o alg1.png\n  \
    btf plot-samples pmap7.json -o pmap7.svg\n\n\
    Left: lights (red), right: cameras (blue); the normal at the centre, the horizon on\n\
    the outer circle, thin circles at θ = 30° and 60°; marker area is proportional to the\n\
    number of pairs that use the direction (the key below the disks gives the scale), the\n\
    sampling's unused directions are grey dots. The output's extension picks SVG or PNG.")]
pub struct Args {
    /// A sample-set file written by `btf sample`.
    pub samples: PathBuf,
    /// Output image: .png (1000×600) or .svg.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The file's samplings by name, or (for a sampling this build does not know) the distinct
/// directions its pairs use, with the pairs renumbered into them.
fn samplings(file: &SampleSetFile) -> (Sampling, Sampling, Vec<(usize, usize)>) {
    let known = |name: &str, count: usize| Sampling::by_name(name).filter(|s| s.len() == count);
    if let (Some(l), Some(v)) = (
        known(&file.model.lights, file.model.light_count),
        known(&file.model.views, file.model.view_count),
    ) {
        return (l, v, file.pairs.iter().map(|p| (p[0], p[1])).collect());
    }
    let mut lights: Vec<[f64; 2]> = Vec::new();
    let mut views: Vec<[f64; 2]> = Vec::new();
    let index = |list: &mut Vec<[f64; 2]>, d: [f64; 2]| {
        list.iter().position(|&e| e == d).unwrap_or_else(|| {
            list.push(d);
            list.len() - 1
        })
    };
    let pairs = file
        .directions
        .iter()
        .map(|d| (index(&mut lights, d.light), index(&mut views, d.view)))
        .collect();
    let to = |name: &str, list: Vec<[f64; 2]>| {
        Sampling::new(name, list.into_iter().map(|[t, p]| Direction::from_degrees(t, p)).collect())
    };
    (to(&file.model.lights, lights), to(&file.model.views, views), pairs)
}

/// Runs `btf plot-samples`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::check_extension(&args.output, "a PNG or SVG image", &["png", "svg"])?;
    let file = SampleSetFile::read(&args.samples)?;
    let (lights, views, pairs) = samplings(&file);
    let svg = args.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    let path = Some(args.output.as_path());
    let (svg, png) = if svg { (path, None) } else { (None, path) };
    let title = format!(
        "{}: {} pairs, {} lights, {} cameras (κ = {:.4})",
        file.strategy, file.cost.pairs, file.cost.lights, file.cost.cameras, file.kappa
    );
    let (w, h) = btf_experiment::plot_samples(svg, png, &title, &pairs, &lights, &views)?;
    let value = serde_json::json!({
        "samples": args.samples.display().to_string(),
        "output": args.output.display().to_string(),
        "image": [w, h],
        "strategy": file.strategy,
        "pairs": file.cost.pairs,
        "lights": file.cost.lights,
        "cameras": file.cost.cameras,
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
