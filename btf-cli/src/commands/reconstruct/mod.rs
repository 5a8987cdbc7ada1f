//! `btf reconstruct --model MODEL|--models DIR --samples SAMPLES.json --measurements DIR
//! [--ridge auto|λ] [--tile I --tiles N] -o OUT`: a full BTF from a lab's sparse
//! measurement, or one band of its texel rows as a tile for `btf assemble`, or with
//! `--factored` the DFMF factors of a texture too large to hold dense.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use btf_io::{Format, Limits, WriteOptions};
use btf_model::{ClusterModel, LinearModel, ModelInfo};
use btf_recon::{
    ChannelModels, CrossValidation, DEFAULT_DIRECTION_TOLERANCE_DEG, Measurement, ModelChoice,
    ReconParams, ReconReport, ReconTile, Solver, choose_model, reconstruct_material_rows,
    tile_rows,
};
use btf_sampling::SampleSetFile;

use super::{emit, emit_json};
use crate::progress::Bars;

mod factored;

/// How coefficients are solved: the paper's pseudo-inverse, or ridge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ridge {
    /// λ by cross-validation on held-out measured pairs.
    Auto,
    /// A fixed λ relative to ‖MUΣ‖₂².
    Fixed(f64),
}

/// Parses `auto` or a positive number.
pub fn parse_ridge(s: &str) -> Result<Ridge, String> {
    if s == "auto" {
        return Ok(Ridge::Auto);
    }
    match s.parse::<f64>() {
        Ok(l) if l.is_finite() && l > 0.0 => Ok(Ridge::Fixed(l)),
        _ => Err(format!("expected `auto` or a positive relative λ, got {s:?}")),
    }
}

/// The solver for `--ridge` (none: pseudo-inverse), with the fold seed for `auto`.
pub fn solver(ridge: Option<Ridge>, seed: u64) -> Solver {
    match ridge {
        None => Solver::PseudoInverse { rcond: None },
        Some(Ridge::Fixed(relative_lambda)) => Solver::Ridge { relative_lambda },
        Some(Ridge::Auto) => {
            Solver::RidgeCv(CrossValidation { seed, ..CrossValidation::default() })
        }
    }
}

/// The three channel models of a cluster model, as btf-recon takes them.
pub fn channel_refs(model: &ClusterModel) -> ChannelModels<'_> {
    let [a, b, c] = model.channels();
    [a, b, c]
}

/// Reconstruct a full BTF from sparse measurements (EXR images + manifest).
#[derive(Debug, clap::Args)]
#[command(
    group(clap::ArgGroup::new("model_choice").required(true).args(["model", "models"])),
    after_help = "Examples:\n  \
    btf reconstruct --model leather.safetensors --samples pmap7.json --measurements measured/ -o rec.btf\n  \
    btf reconstruct --models models/ --samples pmap7.json --measurements measured/ --ridge auto -o rec.btf\n\n\
    Each image is matched to the model's sampling by its directions (nearest within\n\
    --tolerance degrees); the sample set's pairs must all be present. --ridge auto picks\n\
    λ by 5-fold cross-validation on held-out measured pairs; with --models the cluster\n\
    whose cross-validated log-Y residual is smallest is used. Each colour-model-11 channel\n\
    is bounded by the range of the model's training materials (luminance up to ×2,\n\
    chromaticity ±10 % of its span) and negative RGB is set to 0; the bounds and counts\n\
    go into the output's metadata, --raw keeps the unbounded solution. The output format\n\
    follows OUT's extension (.bdi → BDI, .btf → DFMF) unless --format is given.\n\n\
    Split across jobs: --tile I --tiles N reconstructs only the I-th of N bands of texel\n\
    rows (0-based) into OUT.tile; `btf assemble` joins the N tiles into the file the\n\
    one-process run writes, byte for byte (on machines of one kind, with one build).\n\
    Every tile job reads the whole measurement (cross-validation and --models use all of it):\n  \
    btf reconstruct --model m.safetensors --samples s.json --measurements measured/ \\\n      \
    --tile 0 --tiles 4 -o rec-0.tile\n  \
    btf assemble rec-0.tile rec-1.tile rec-2.tile rec-3.tile -o rec.btf"
)]
pub struct Args {
    /// The cluster model file.
    #[arg(long, value_name = "MODEL")]
    pub model: Option<PathBuf>,
    /// A folder of cluster model files (*.safetensors): choose one by cross-validation.
    #[arg(long, value_name = "DIR")]
    pub models: Option<PathBuf>,
    /// The sample set that was measured.
    #[arg(long, value_name = "SAMPLES.json")]
    pub samples: PathBuf,
    /// The measurement folder (EXR images + manifest.json).
    #[arg(long, value_name = "DIR")]
    pub measurements: PathBuf,
    /// Ridge regularisation: `auto` (cross-validated) or a λ relative to ‖MUΣ‖₂².
    #[arg(long, value_name = "auto|λ", value_parser = parse_ridge)]
    pub ridge: Option<Ridge>,
    /// Direction matching tolerance in degrees.
    #[arg(long, value_name = "DEG", default_value_t = DEFAULT_DIRECTION_TOLERANCE_DEG)]
    pub tolerance: f64,
    /// Seed of the cross-validation folds.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output format: bdi or dfmf (default: from OUT's extension).
    #[arg(long, value_name = "bdi|dfmf")]
    pub format: Option<String>,
    /// DFMF output: components per channel (default all).
    #[arg(long, value_name = "K")]
    pub components: Option<usize>,
    /// The raw solution U(MU)⁺B̃, without the guard that bounds each channel by the
    /// model's training range (and sets negative RGB to 0).
    #[arg(long)]
    pub raw: bool,
    /// Keep the result as DFMF factors (ABRDF models only): the model's basis and one row of
    /// coefficients per texel, never the dense BTF, for textures too large for memory (400×400
    /// texels at 151×151 directions would need 44 GB dense). The guard then pulls each texel
    /// that leaves its bounds towards the mean of the texels inside them, instead of clamping
    /// single values.
    #[arg(long, conflicts_with_all = ["tile", "tiles", "components"])]
    pub factored: bool,
    /// Reconstruct only band I (0-based) of the --tiles bands of texel rows, into a tile.
    #[arg(long, value_name = "I", requires = "tiles")]
    pub tile: Option<usize>,
    /// Bands of texel rows the texture is split into for --tile (1 to its height).
    #[arg(long, value_name = "N", requires = "tile")]
    pub tiles: Option<usize>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// The reconstructed BTF (with --tile: the tile, OUT.tile).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
}

/// The extension of tile files.
pub const TILE_EXTENSION: &str = "tile";

/// The output format from `--format` or the extension.
pub fn output_format(format: Option<&str>, path: &Path) -> anyhow::Result<Format> {
    match format {
        Some(name) => match Format::from_name(name) {
            Some(f @ (Format::Bdi | Format::Dfmf | Format::Fmf)) => Ok(f),
            _ => bail!("--format must be bdi, dfmf or fmf, got {name:?}"),
        },
        None => match Format::from_extension(path) {
            Some(f @ (Format::Bdi | Format::Dfmf)) => Ok(f),
            _ => bail!(
                "cannot tell the output format from {}; use --format bdi|dfmf",
                path.display()
            ),
        },
    }
}

/// The model's file name as the output's metadata records it.
fn model_name(model: &Path) -> String {
    model.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

/// Records how the BTF was made in its metadata (the file's XML block): the model's file
/// name, the pair count and the guard with its bounds and counts.
pub fn record_reconstruction(
    metadata: &mut btf_io::Metadata,
    name: &str,
    pairs: usize,
    guard: &btf_recon::GuardReport,
) {
    let bounds = guard.bounds.map_or_else(String::new, |b| {
        format!(
            " log_y=\"{} {}\" u_over_y=\"{} {}\" v_over_y=\"{} {}\"",
            b[0][0], b[0][1], b[1][0], b[1][1], b[2][0], b[2][1]
        )
    });
    let escaped: String = name
        .chars()
        .map(|c| match c {
            '"' => "&quot;".to_string(),
            '<' => "&lt;".to_string(),
            '&' => "&amp;".to_string(),
            c => c.to_string(),
        })
        .collect();
    let shrunk = guard.shrunk_texels.map_or_else(String::new, |[a, b, c]| {
        format!(" per_texel=\"true\" shrunk_texels=\"{a} {b} {c}\"")
    });
    metadata.measurement_setup = format!("btf reconstruct {} pairs", pairs);
    metadata.xml = format!(
        "<reconstruction tool=\"btf {}\" model=\"{escaped}\" pairs=\"{pairs}\"><guard mode=\"{}\"{bounds} clamped=\"{} {} {}\" negative_rgb=\"{}\"{shrunk}/></reconstruction>",
        env!("CARGO_PKG_VERSION"),
        guard.mode,
        guard.clamped[0],
        guard.clamped[1],
        guard.clamped[2],
        guard.negative_rgb
    );
}

/// Model files of a folder, sorted: every `*.safetensors` whose metadata is a cluster model.
pub(crate) fn model_files(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let path = entry?.path();
        if path.extension().is_some_and(|e| e == "safetensors") {
            match ModelInfo::read(&path) {
                Ok(_) => files.push(path),
                Err(e) => log::debug!("skipping {}: {e}", path.display()),
            }
        }
    }
    files.sort();
    if files.is_empty() {
        bail!("{} holds no cluster model files (*.safetensors)", dir.display());
    }
    Ok(files)
}

/// Runs `btf reconstruct`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let tiled = args.tile.zip(args.tiles);
    let format = checked_format(&args, tiled.is_some())?;
    let (files, models) = load_models(&args)?;
    let first = &models[0];
    let (lights, views) = (first.info().lights.clone(), first.info().views.clone());
    let set = SampleSetFile::read(&args.samples)?.sample_set_on(
        &args.samples,
        &lights,
        &views,
        &format!("the model {}", files[0].display()),
    )?;
    let pairs = btf_recon::sample_pairs(&set, first.channel(btf_color::ModelChannel::LogY))?;
    // In a block, so that the images as read are freed once reordered.
    let measured = {
        let read = Measurement::read_exr_dir(
            &args.measurements,
            lights,
            views,
            args.tolerance,
            &Limits::default(),
        )
        .with_context(|| format!("reading the measurements in {}", args.measurements.display()))?;
        read.reordered(pairs)?
    };
    log::info!(
        "{} measured pairs of {}×{} texels",
        pairs.len(),
        measured.width(),
        measured.height()
    );

    let start = Instant::now();
    let solver = solver(args.ridge, args.seed);
    let (chosen, scores) = if models.len() > 1 {
        let choice = choose(&models, pairs, &measured, &solver, args.seed)?;
        log::info!(
            "chose {} (held-out log-Y error {:.4})",
            files[choice.best].display(),
            choice.scores[choice.best]
        );
        (choice.best, Some(choice.scores))
    } else {
        (0, None)
    };
    let params = ReconParams::default().solver(solver).guard(super::guard_for(
        &models[chosen],
        &files[chosen],
        args.raw,
    ));
    if args.factored {
        let format = format.expect("--factored excludes --tile");
        let model = (&models[chosen], files[chosen].as_path());
        // Encoded in place: a large measurement is held once.
        let mut measured = measured;
        measured.encode_model11()?;
        return factored::run(&args, model, &measured, &params, format, start);
    }
    let rows = match tiled {
        Some((index, count)) => tile_rows(measured.height(), index, count)
            .with_context(|| format!("--tile {index} --tiles {count}"))?,
        None => 0..measured.height(),
    };
    let bars = Bars::new();
    let (btf, report) = reconstruct_material_rows(
        &channel_refs(&models[chosen]),
        &measured,
        rows.clone(),
        &params,
        &bars,
    )?;
    let done = Done {
        btf,
        report,
        model: &files[chosen],
        pairs: pairs.len(),
        seconds: start.elapsed().as_secs_f64(),
    };
    match tiled {
        Some(tile) => write_tile(&args, done, tile, rows, measured.height(), &params.solver),
        None => {
            let format = format.expect("a format unless tiled");
            write_material(&args, done, format, &files, scores, &bars)
        }
    }
}

/// Checks the output path against the mode: the output format of a whole material, `None`
/// for a tile.
fn checked_format(args: &Args, tiled: bool) -> anyhow::Result<Option<Format>> {
    if tiled {
        super::check_extension(&args.output, "a tile", &[TILE_EXTENSION])?;
        if args.format.is_some() || args.components.is_some() {
            bail!("--format and --components belong to `btf assemble` when reconstructing tiles");
        }
        return Ok(None);
    }
    if args.output.extension().is_some_and(|e| e == TILE_EXTENSION) {
        bail!(
            "{}: refused: a .tile file is written with --tile I --tiles N",
            args.output.display()
        );
    }
    Ok(Some(output_format(args.format.as_deref(), &args.output)?))
}

/// The model files of `--model` or `--models` and their models, all on the directions of
/// the first.
fn load_models(args: &Args) -> anyhow::Result<(Vec<PathBuf>, Vec<ClusterModel>)> {
    let files = match (&args.model, &args.models) {
        (Some(m), _) => vec![m.clone()],
        (None, Some(dir)) => model_files(dir)?,
        (None, None) => bail!("--model or --models is required"),
    };
    let models: Vec<ClusterModel> =
        files.iter().map(|f| super::load_model(f)).collect::<anyhow::Result<_>>()?;
    let (lights, views) = (&models[0].info().lights, &models[0].info().views);
    for (m, f) in models.iter().zip(&files) {
        if !m.info().lights.same_directions(lights, 1e-6)
            || !m.info().views.same_directions(views, 1e-6)
        {
            bail!("{} is defined on other directions than {}", f.display(), files[0].display());
        }
    }
    Ok((files, models))
}

/// Chooses among several models by their held-out log-Y error on the measured pairs.
fn choose(
    models: &[ClusterModel],
    pairs: &[(usize, usize)],
    measured: &Measurement,
    solver: &Solver,
    seed: u64,
) -> anyhow::Result<ModelChoice> {
    let mut log_y = measured.clone();
    log_y.encode_model11()?;
    let cands: Vec<&dyn LinearModel> = models
        .iter()
        .map(|m| m.channel(btf_color::ModelChannel::LogY) as &dyn LinearModel)
        .collect();
    let cv = match solver {
        Solver::RidgeCv(cv) => cv.clone(),
        _ => CrossValidation { seed, ..CrossValidation::default() },
    };
    Ok(choose_model(
        &cands,
        pairs,
        log_y.channel_slice(0),
        measured.width(),
        measured.height(),
        &cv,
    )?)
}

/// A finished reconstruction, as writing and summarising it need it.
struct Done<'a> {
    btf: btf_io::Btf,
    report: ReconReport,
    /// The chosen model's file.
    model: &'a Path,
    pairs: usize,
    seconds: f64,
}

/// Writes the reconstructed rows (of a material `height` texels high) as tile `index` of
/// `count` and summarises it.
fn write_tile(
    args: &Args,
    done: Done,
    (index, count): (usize, usize),
    rows: Range<usize>,
    height: usize,
    solver: &Solver,
) -> anyhow::Result<()> {
    let Done { btf, report, model, pairs, seconds } = done;
    let run = run_description(args, model, pairs, solver)?;
    let summary = serde_json::json!({
        "output": args.output.display().to_string(),
        "tile": index,
        "tiles": count,
        "texel_rows": [rows.start, rows.end],
        "width": btf.width(),
        "height": height,
        "model": model.display().to_string(),
        "pairs": pairs,
        "seconds": seconds,
        "guard": report.guard,
    });
    ReconTile::new(index, count, height, btf, report.guard, run)?
        .write(&args.output)
        .with_context(|| format!("writing {}", args.output.display()))?;
    if args.json {
        return emit_json(&summary);
    }
    emit(&format!(
        "wrote tile {index} of {count} (texel rows {}..{} of {height}) to {} in {seconds:.2} s\n",
        rows.start,
        rows.end,
        args.output.display()
    ))
}

/// Writes the reconstructed material as `format` and summarises it, with the models' scores
/// when it chose among several (`files`).
fn write_material(
    args: &Args,
    mut done: Done,
    format: Format,
    files: &[PathBuf],
    scores: Option<Vec<f64>>,
    bars: &Bars,
) -> anyhow::Result<()> {
    record_reconstruction(
        &mut done.btf.metadata,
        &model_name(done.model),
        done.pairs,
        &done.report.guard,
    );
    btf_io::write_with(
        &args.output,
        &done.btf,
        &WriteOptions { format, components: args.components },
        bars,
    )
    .with_context(|| format!("writing {}", args.output.display()))?;
    let scored = scores.map(|s| files.iter().zip(s).collect::<Vec<_>>());
    if args.json {
        let mut value = serde_json::json!({
            "output": args.output.display().to_string(),
            "model": done.model.display().to_string(),
            "pairs": done.pairs,
            "width": done.btf.width(),
            "height": done.btf.height(),
            "seconds": done.seconds,
            "solves": done.report.channels,
            "guard": done.report.guard,
        });
        if let Some(scored) = scored {
            value["model_scores"] = scored
                .into_iter()
                .map(|(f, s)| serde_json::json!({"model": f.display().to_string(), "cv_error": s}))
                .collect();
        }
        return emit_json(&value);
    }
    emit(&material_text(args, &done, format, scored.as_deref()))
}

/// The text summary of a written material.
fn material_text(
    args: &Args,
    done: &Done,
    format: Format,
    scored: Option<&[(&PathBuf, f64)]>,
) -> String {
    let mut text = format!(
        "wrote {} ({}, {}×{} texels) from {} pairs with {} in {:.2} s\n",
        args.output.display(),
        format.name(),
        done.btf.width(),
        done.btf.height(),
        done.pairs,
        done.model.display(),
        done.seconds
    );
    for (f, s) in scored.unwrap_or_default() {
        text.push_str(&format!("  cv log_y error {s:.4}  {}\n", f.display()));
    }
    let g = &done.report.guard;
    if g.mode != "off" {
        text.push_str(&format!(
            "  guard ({} range): clamped {} of {} values per channel (log_y, u_over_y, v_over_y: {:?}), {} negative RGB values\n",
            g.mode,
            g.clamped.iter().sum::<u64>(),
            g.values_per_channel,
            g.clamped,
            g.negative_rgb
        ));
    }
    for r in &done.report.channels {
        text.push_str(&format!(
            "  {:<9} rank {}/{} κ {:.3e}{}\n",
            r.channel,
            r.solve.rank,
            r.solve.components,
            r.solve.condition,
            r.solve.relative_lambda.map(|l| format!(" λ {l:.2e}·σmax²")).unwrap_or_default()
        ));
    }
    text
}

/// What a tile's values depend on, so that `btf assemble` joins only tiles of one
/// reconstruction: the chosen model, sample set and measurement (each by
/// [`btf_io::file_fingerprint`]; the measurement by its manifest), the solver and the
/// guard. `model_name` and `pairs` are also what the assembled file's metadata records.
fn run_description(
    args: &Args,
    model: &Path,
    pairs: usize,
    solver: &Solver,
) -> anyhow::Result<serde_json::Value> {
    let manifest = args.measurements.join(btf_io::MANIFEST_FILE);
    Ok(serde_json::json!({
        "model_name": model_name(model),
        "pairs": pairs,
        "model": btf_io::file_fingerprint(model)?,
        "samples": btf_io::file_fingerprint(&args.samples)?,
        "measurements": btf_io::file_fingerprint(&manifest)?,
        "tolerance_deg": args.tolerance,
        "solver": format!("{solver:?}"),
        "raw": args.raw,
        "tool": concat!("btf ", env!("CARGO_PKG_VERSION")),
    }))
}
