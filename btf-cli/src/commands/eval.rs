//! `btf eval --model MODEL --samples SAMPLES.json FULL [--ridge …] [--json]
//! [--error-image L,V -o err.png]`: simulate a sparse measurement of a fully measured
//! material, reconstruct it, and report the errors.

use std::path::PathBuf;

use anyhow::bail;
use btf_recon::{Noise, ReconParams, difference_map, evaluate};

use super::guard_for;
use btf_sampling::SampleSetFile;

use super::measure::parse_noise;
use super::reconstruct::{Ridge, channel_refs, parse_ridge, solver};
use super::{emit, emit_json, load_model, read_full};
use crate::progress::Bars;

/// A share as a percentage with the digits it needs.
fn share(v: f64) -> String {
    if v == 0.0 {
        "0 %".into()
    } else if v >= 1e-5 {
        format!("{:.3} %", 100.0 * v)
    } else {
        format!("{:.1e} %", 100.0 * v)
    }
}

/// Parses `L,V` (light and view indices).
fn parse_pair(s: &str) -> Result<(usize, usize), String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [l, v] => Ok((
            l.parse().map_err(|_| format!("{l:?} is not a light index"))?,
            v.parse().map_err(|_| format!("{v:?} is not a view index"))?,
        )),
        _ => Err(format!("expected L,V (light and view index), got {s:?}")),
    }
}

/// Simulate, reconstruct and report projection and reconstruction errors.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf eval --model leather.safetensors --samples pmap7.json leather04.btf\n  \
    btf eval --model leather.safetensors --samples half.json leather04.btf --ridge auto --json\n  \
    btf eval --model wood.safetensors --samples alg1.json wood02.btf --error-image 0,0 -o err.png\n\n\
    Errors are relative Frobenius norms per colour-model-11 channel (log_y, u_over_y,\n\
    v_over_y); the projection U(UᵀB) on the same patch layout is the lower bound.\n\
    In linear RGB, as a renderer sees the result: rgb_error (relative Frobenius norm over\n\
    all values), psnr_rgb (peak: the reference's maximum), psnr_rgb_clamped (the estimate\n\
    clamped to the reference's range first, an extra figure) and out_of_range (the share of\n\
    values below 0 or above twice the reference's maximum). The reconstruction is bounded\n\
    by the model's training range (guard; --raw for the unbounded solution); seconds is\n\
    the reconstruction's wall time. The error image is |rec − full|·20 at pair L,V.")]
pub struct Args {
    /// The fully measured material.
    pub full: PathBuf,
    /// The cluster model file.
    #[arg(long, value_name = "MODEL")]
    pub model: PathBuf,
    /// The sample set to simulate.
    #[arg(long, value_name = "SAMPLES.json")]
    pub samples: PathBuf,
    /// Ridge regularisation: `auto` (cross-validated) or a λ relative to ‖MUΣ‖₂².
    #[arg(long, value_name = "auto|λ", value_parser = parse_ridge)]
    pub ridge: Option<Ridge>,
    /// Sensor noise `SHOT,READ` on the simulated measurement (see `btf measure`).
    #[arg(long, value_name = "SHOT,READ", value_parser = parse_noise)]
    pub noise: Option<(f64, f64)>,
    /// Seed of the noise and of the cross-validation folds.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the absolute-difference image at this (light, view) pair: |Δ| per texel (mean
    /// of R, G, B) in colour, with a colour bar, enlarged to at least 256 pixels.
    #[arg(long, value_name = "L,V", value_parser = parse_pair, requires = "output")]
    pub error_image: Option<(usize, usize)>,
    /// The difference image (.png).
    #[arg(short, long, value_name = "err.png", requires = "error_image")]
    pub output: Option<PathBuf>,
    /// Scale of the difference image: the colour bar ends at |Δ| = 1/SCALE (the paper's
    /// 20× images end at 0.05); larger differences share its top colour.
    #[arg(long, default_value_t = 20.0)]
    pub scale: f32,
    /// The raw solution U(MU)⁺B̃, without the guard that bounds each channel by the
    /// model's training range.
    #[arg(long)]
    pub raw: bool,
    /// Print JSON (stable keys: projection_error, reconstruction_error, rgb_error,
    /// psnr_rgb, psnr_rgb_clamped, out_of_range, guard, seconds, channels).
    #[arg(long)]
    pub json: bool,
}

/// Runs `btf eval`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(output) = &args.output {
        super::check_extension(output, "a PNG image", &["png"])?;
    }
    let model = load_model(&args.model)?;
    let bars = Bars::new();
    let mut full = read_full(&args.full, &bars)?;
    if full.is_model11() {
        full.decode_model11()?;
    }
    let set = SampleSetFile::read(&args.samples)?.sample_set_on(
        &args.samples,
        &model.info().lights,
        &model.info().views,
        &format!("the model {}", args.model.display()),
    )?;
    let pairs = btf_recon::sample_pairs(&set, model.channel(btf_color::ModelChannel::LogY))?;
    let noise = args.noise.map(|(shot, read)| Noise { shot, read, seed: args.seed });
    let params = ReconParams::default().solver(solver(args.ridge, args.seed)).guard(guard_for(
        &model,
        &args.model,
        args.raw,
    ));
    let (eval, rec) =
        evaluate(&channel_refs(&model), &full, pairs, noise.as_ref(), &params, &bars)?;
    if let (Some((l, v)), Some(path)) = (args.error_image, &args.output) {
        if l >= full.lights().len() || v >= full.views().len() {
            bail!(
                "--error-image {l},{v} is outside the {}×{} directions",
                full.lights().len(),
                full.views().len()
            );
        }
        if !(args.scale.is_finite() && args.scale > 0.0) {
            bail!("--scale must be positive, got {}", args.scale);
        }
        let map = difference_map(&full, &rec, l, v)?;
        let [tl, _] = full.lights().direction(l).degrees();
        let [tv, _] = full.views().direction(v).degrees();
        let title = format!("|Δ| at light {l} (θ = {tl:.0}°), view {v} (θ = {tv:.0}°)");
        btf_experiment::plot_difference(path, &map, 1.0 / args.scale, &title)?;
        log::info!("wrote {}", path.display());
    }
    if args.json {
        let mut value = serde_json::to_value(&eval)?;
        value["model"] = args.model.display().to_string().into();
        value["samples"] = args.samples.display().to_string().into();
        value["pairs"] = pairs.len().into();
        return emit_json(&value);
    }
    let row = |name: &str, e: btf_recon::ChannelErrors| {
        format!(
            "{name:<16} {:>8.3} % {:>8.3} % {:>8.3} %\n",
            100.0 * e.log_y,
            100.0 * e.u_over_y,
            100.0 * e.v_over_y
        )
    };
    let mut text = format!(
        "{} with {} ({} pairs)\n{:<16} {:>10} {:>10} {:>10}\n",
        args.full.display(),
        args.model.display(),
        pairs.len(),
        "",
        "log_y",
        "u_over_y",
        "v_over_y"
    );
    text.push_str(&row("projection", eval.projection_error));
    text.push_str(&row("reconstruction", eval.reconstruction_error));
    text.push_str(&format!(
        "linear RGB: error {:.3} %, psnr {:.2} dB (clamped to the reference's range: {:.2} dB), {} of values out of range\n",
        100.0 * eval.rgb_error,
        eval.psnr_rgb,
        eval.psnr_rgb_clamped,
        share(eval.out_of_range)
    ));
    let g = &eval.guard;
    text.push_str(&match g.mode.as_str() {
        "off" => "guard off (raw solution)\n".to_string(),
        mode => format!(
            "guard ({mode} range): clamped {} of log_y, {} of u_over_y, {} of v_over_y values, {} negative RGB values\n",
            g.clamped[0], g.clamped[1], g.clamped[2], g.negative_rgb
        ),
    });
    text.push_str(&format!("{:.2} s\n", eval.seconds));
    emit(&text)
}
