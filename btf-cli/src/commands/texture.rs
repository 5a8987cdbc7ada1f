//! `btf texture FILE --light-index I --view-index J -o OUT.png|OUT.exr`: one (light, view) texture.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use btf_io::{Direction, ReadOptions, Sampling};

use super::parse_angles;

/// Write the texture at one (light, view) pair as an image.
#[derive(Debug, clap::Args)]
#[command(
    group(clap::ArgGroup::new("light_choice").required(true).args(["light", "light_index"])),
    group(clap::ArgGroup::new("view_choice").required(true).args(["view", "view_index"])),
    after_help = "Examples:\n  \
        btf texture material.btf --light-index 0 --view-index 0 -o top.png\n  \
        btf texture material.btf --light 60,270 --view 0,0 -o grazing.png\n  \
        btf texture material.btf --light-index 5 --view-index 0 --exposure 4 -o bright.png\n  \
        btf texture material.btf --light-index 5 --view-index 0 -o texture.exr\n\n\
        PNG output is linear RGB scaled by the exposure and encoded as 8-bit sRGB;\n\
        EXR output is the linear values themselves (f32, every channel, no exposure);\n\
        stored row 0 is the top row of the image."
)]
pub struct Args {
    /// The BTF: a Bonn file (BDI, DFMF, FMF), an exr-dir folder or a UBO2003 zip.
    pub file: PathBuf,
    /// Light direction θ,φ in degrees; the nearest sampled light is used.
    #[arg(long, value_name = "θ,φ", value_parser = parse_angles, allow_hyphen_values = true)]
    pub light: Option<[f64; 2]>,
    /// View direction θ,φ in degrees; the nearest sampled view is used.
    #[arg(long, value_name = "θ,φ", value_parser = parse_angles, allow_hyphen_values = true)]
    pub view: Option<[f64; 2]>,
    /// Light index into the file's light sampling.
    #[arg(long, value_name = "I")]
    pub light_index: Option<usize>,
    /// View index into the file's view sampling.
    #[arg(long, value_name = "J")]
    pub view_index: Option<usize>,
    /// Output image (.png or .exr).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Multiply linear values by this before encoding (default: the 99th percentile of the
    /// brightest channel maps to 1).
    #[arg(long, value_name = "E")]
    pub exposure: Option<f64>,
}

/// The index of `index` or of the direction nearest to `angles`, logged.
fn pick(
    s: &Sampling,
    index: Option<usize>,
    angles: Option<[f64; 2]>,
    what: &str,
) -> anyhow::Result<usize> {
    if let Some(i) = index {
        if i >= s.len() {
            bail!(
                "{what} index {i} is out of range: the file has {} {what}s (0..{})",
                s.len(),
                s.len()
            );
        }
        return Ok(i);
    }
    let [theta, phi] = angles.context("a direction or an index is required")?;
    let (i, angle) =
        s.nearest(&Direction::from_degrees(theta, phi)).context("the file has no directions")?;
    let [t, p] = s.direction(i).degrees();
    log::info!(
        "{what} ({theta}°, {phi}°): nearest is {what} {i} at ({t:.1}°, {p:.1}°), {:.2}° away",
        angle.to_degrees()
    );
    Ok(i)
}

/// Writes an `H×W` image of 1 or 3 linear channels as an 8-bit sRGB PNG.
fn write_texture_png(
    path: &Path,
    planes: &[ndarray::Array2<f32>],
    exposure: Option<f64>,
) -> anyhow::Result<f64> {
    let (h, w) = planes[0].dim();
    let exposure = match exposure {
        Some(e) if e.is_finite() && e > 0.0 => e,
        Some(e) => bail!("the exposure must be positive, got {e}"),
        // One channel counts as grey: its value in all three.
        None => btf_color::auto_exposure(
            (0..h * w)
                .map(|i| std::array::from_fn(|c| planes[c.min(planes.len() - 1)][[i / w, i % w]])),
        ),
    };
    let pixels: Vec<u8> = (0..h * w)
        .flat_map(|i| planes.iter().map(move |p| btf_color::display8(p[[i / w, i % w]], exposure)))
        .collect();
    let (w32, h32) = (u32::try_from(w)?, u32::try_from(h)?);
    let color = if planes.len() == 3 { btf_io::PngColor::Rgb } else { btf_io::PngColor::Gray };
    btf_io::write_png(path, w32, h32, color, &pixels)?;
    Ok(exposure)
}

/// Runs `btf texture`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let info = btf_io::inspect_any(&args.file)?;
    let light = pick(&info.lights, args.light_index, args.light, "light")?;
    let view = pick(&info.views, args.view_index, args.view, "view")?;
    let ext = args.output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let exr = match ext.as_deref() {
        Some("png") => false,
        Some("exr") => true,
        _ => bail!("cannot tell the image format of {}; use .png or .exr", args.output.display()),
    };
    let options = ReadOptions {
        lights: Some(vec![light]),
        views: Some(vec![view]),
        ..ReadOptions::default()
    };
    let btf = btf_io::read_any(&args.file, &options, &btf_io::NoProgress)?;
    let (l, v) = (info.lights.direction(light).degrees(), info.views.direction(view).degrees());
    let value = |exposure: Option<f64>| {
        serde_json::json!({
            "file": args.file.display().to_string(),
            "output": args.output.display().to_string(),
            "light": light,
            "view": view,
            "light_direction": super::degrees_json(l),
            "view_direction": super::degrees_json(v),
            "image": [btf.width(), btf.height()],
            "channels": btf.channel_names(),
            "exposure": exposure,
        })
    };
    if exr {
        let comment = format!(
            "{}: light {light} (theta {:.4}, phi {:.4} deg), view {view} (theta {:.4}, phi {:.4} deg)",
            args.file.display(),
            l[0],
            l[1],
            v[0],
            v[1]
        );
        let options = btf_io::ExrOptions { comment: Some(comment), ..Default::default() };
        btf_io::write_texture_exr(&args.output, &btf, 0, 0, &options)?;
        return super::report(
            args.json,
            &format!(
                "wrote {} ({}×{}, {} channels, linear f32, light {light} at ({:.1}°, {:.1}°), view {view} at ({:.1}°, {:.1}°))\n",
                args.output.display(),
                btf.width(),
                btf.height(),
                btf.channel_count(),
                l[0],
                l[1],
                v[0],
                v[1]
            ),
            value(None),
        );
    }
    let planes: Vec<_> = match btf.channel_count() {
        1 => vec![btf.texture(0, 0, 0)],
        3 => (0..3).map(|c| btf.texture(c, 0, 0)).collect(),
        n => bail!("a PNG holds 1 or 3 channels, {} has {n}", args.file.display()),
    };
    let exposure = write_texture_png(&args.output, &planes, args.exposure)?;
    super::report(
        args.json,
        &format!(
            "wrote {} ({}×{}, light {light} at ({:.1}°, {:.1}°), view {view} at ({:.1}°, {:.1}°), exposure {exposure:.4})\n",
            args.output.display(),
            btf.width(),
            btf.height(),
            l[0],
            l[1],
            v[0],
            v[1]
        ),
        value(Some(exposure)),
    )
}
