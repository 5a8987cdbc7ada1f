//! `btf render FILE --shape S --light θ,φ --view θ,φ -o OUT.png|OUT.exr`: the material
//! on a plane, sphere, cylinder or draped cloth.

use std::path::PathBuf;

use anyhow::{Context, bail};
use btf_render::{Camera, Light, Scene, Shape};

use super::parse_angles;
use crate::progress::Bars;

/// Render the material on a shape under a directional or point light.
#[derive(Debug, clap::Args)]
#[command(
    group(clap::ArgGroup::new("light_choice").required(true).args(["light", "point_light"])),
    after_help = "Examples:\n  \
        btf render material.btf --shape sphere --light 45,-45 --view 35,-90 -o sphere.png\n  \
        btf render material.btf --shape cloth --point-light 1.2,-1.6,1.2 --view 55,-90 --tiling 4 -o cloth.png\n  \
        btf render material.btf --shape plane --light 60,0 --view 0,-90 --pixels 1024 -o top.exr\n\n\
        World frame: +Z up, shapes about 2 units across at the origin; θ is measured from +Z,\n\
        φ from +X towards +Y. The camera looks at the origin from the given direction.\n\
        Values are taken as radiance per unit irradiance onto a surface facing the light\n\
        (cos θ_l included); a pixel is E × BTF × exposure. The PNG is clamped to [0, 1] and\n\
        sRGB-encoded; the EXR holds the linear values (32-bit float)."
)]
pub struct Args {
    /// The BTF file.
    pub file: PathBuf,
    /// The surface: plane, sphere, cylinder or cloth.
    #[arg(long, default_value = "sphere", value_parser = parse_shape)]
    pub shape: Shape,
    /// Directional light arriving from θ,φ in degrees.
    #[arg(long, value_name = "θ,φ", value_parser = parse_angles, allow_hyphen_values = true)]
    pub light: Option<[f64; 2]>,
    /// Point light at x,y,z in the world frame (falls off with the inverse square).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
    pub point_light: Option<[f64; 3]>,
    /// Irradiance of the directional light onto a surface facing it, or the point light's
    /// intensity (irradiance at distance 1).
    #[arg(long, value_name = "E", default_value_t = 1.0)]
    pub intensity: f64,
    /// View direction θ,φ in degrees: where the camera is, seen from the origin it looks at.
    #[arg(long, value_name = "θ,φ", value_parser = parse_angles, allow_hyphen_values = true)]
    pub view: [f64; 2],
    /// Camera distance from the origin.
    #[arg(long, value_name = "D", default_value_t = 4.0)]
    pub distance: f64,
    /// Vertical field of view in degrees.
    #[arg(long, value_name = "DEG", default_value_t = 40.0)]
    pub fov: f64,
    /// Picture size in pixels: N (square) or W,H.
    #[arg(long, value_name = "N|W,H", default_value = "512", value_parser = parse_size)]
    pub pixels: [usize; 2],
    /// Copies of the texture per tile of the shape's texture coordinates.
    #[arg(long, value_name = "N", default_value_t = 1.0)]
    pub tiling: f64,
    /// Samples per pixel axis (anti-aliasing): each pixel averages N×N rays on a fixed
    /// stratified grid; 1 shades the pixel centre only, as `btf view` does.
    #[arg(long, value_name = "N", default_value_t = 3,
          value_parser = clap::value_parser!(u32).range(1..=16))]
    pub samples: u32,
    /// Multiply the linear values by this (default: for a PNG the 99th percentile of the
    /// lit pixels' brightest channel maps to 1; for an EXR 1).
    #[arg(long, value_name = "E")]
    pub exposure: Option<f64>,
    /// Output picture (.png or .exr).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

fn parse_shape(s: &str) -> Result<Shape, String> {
    s.parse().map_err(|e: btf_render::Error| e.to_string())
}

fn parse_point(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse().map_err(|_| format!("{p:?} is not a number (expected X,Y,Z)")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([x, y, z]),
        _ => Err(format!("expected three finite numbers X,Y,Z, got {s:?}")),
    }
}

fn parse_size(s: &str) -> Result<[usize; 2], String> {
    let v: Vec<usize> = s
        .split(',')
        .map(|p| p.trim().parse().map_err(|_| format!("{p:?} is not a pixel count")))
        .collect::<Result<_, _>>()?;
    let size = match v[..] {
        [n] => [n, n],
        [w, h] => [w, h],
        _ => return Err(format!("expected N or W,H, got {s:?}")),
    };
    if size.iter().any(|&n| n == 0 || n > btf_render::MAX_SIZE) {
        return Err(format!("picture sides must lie in 1…{}", btf_render::MAX_SIZE));
    }
    Ok(size)
}

/// Runs `btf render`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let ext = args.output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let png = match ext.as_deref() {
        Some("png") => true,
        Some("exr") => false,
        _ => bail!("cannot tell the image format of {}; use .png or .exr", args.output.display()),
    };
    if let Some(e) = args.exposure
        && !(e.is_finite() && e > 0.0)
    {
        bail!("the exposure must be positive, got {e}");
    }
    let info = btf_io::inspect_any(&args.file)?;
    let mut btf = super::read_full(&args.file, &Bars::new())?;
    if info.cosine() {
        // The reader divided cos θ_l out (docs/formats.md §6.4); the renderer wants it in.
        log::info!("{}: cosine flag set, multiplying cos θ_l back in", args.file.display());
        btf_render::multiply_cosine(&mut btf);
    }
    let light = match (args.light, args.point_light) {
        (_, Some(position)) => Light::Point { position, intensity: args.intensity },
        (Some([theta_deg, phi_deg]), None) => {
            Light::Directional { theta_deg, phi_deg, irradiance: args.intensity }
        }
        (None, None) => bail!("a --light or --point-light is required"),
    };
    let scene = Scene {
        shape: args.shape,
        camera: Camera {
            theta_deg: args.view[0],
            phi_deg: args.view[1],
            distance: args.distance,
            fov_deg: args.fov,
        },
        light,
        size: args.pixels,
        tiling: args.tiling,
        exposure: 0.0,
        samples: args.samples as usize,
    };
    let mut image = btf_render::render(&btf, &scene, &Bars::new())
        .with_context(|| format!("rendering {}", args.file.display()))?;
    let exposure = match args.exposure {
        Some(e) => e,
        None if png => btf_color::auto_exposure(image.rgb.iter().copied()),
        None => 1.0,
    };
    if exposure != 1.0 {
        for p in &mut image.rgb {
            *p = p.map(|c| (f64::from(c) * exposure) as f32);
        }
    }
    write_picture(&args.output, png, &image)?;
    let value = serde_json::json!({
        "file": args.file.display().to_string(),
        "output": args.output.display().to_string(),
        "shape": args.shape.to_string(),
        "image": [image.width, image.height],
        "width": btf.width(),
        "height": btf.height(),
        "exposure": exposure,
    });
    super::report(
        args.json,
        &format!(
            "wrote {} ({}×{}, {} of {}×{} texels, exposure {exposure:.4})\n",
            args.output.display(),
            image.width,
            image.height,
            args.shape,
            btf.width(),
            btf.height()
        ),
        value,
    )
}

/// Writes the rendering as an 8-bit sRGB PNG or a linear 32-bit EXR.
fn write_picture(
    path: &std::path::Path,
    png: bool,
    image: &btf_render::Image,
) -> anyhow::Result<()> {
    if png {
        let (w, h) = (u32::try_from(image.width)?, u32::try_from(image.height)?);
        btf_io::write_png(path, w, h, btf_io::PngColor::Rgb, &image.to_srgb8())?;
    } else {
        btf_io::write_rgb_exr(path, image.width, image.height, &image.rgb)?;
    }
    Ok(())
}
