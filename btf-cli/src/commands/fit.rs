//! `btf fit`: fit a cluster model (ABRDF or ABTF) on the built-in database or on files,
//! in one process, as one job of a sharded run (`--material`), or as the final merge of a
//! sharded run (`--merge`).

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use btf_io::{FileSource, MaterialSource, ReadOptions, Sampling};
use btf_model::{
    ClusterFitParams, FitOutcome, Fitter, ModelKind, fit_cluster, fit_material, merge_checkpoints,
    stale_checkpoints,
};
use btf_synth::{Class, ClassSource};

use crate::progress::Bars;

/// Fit a cluster model and write it as a safetensors model file.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf fit --class gravel -o gravel-abtf.safetensors\n  \
    btf fit --class wood --kind abrdf --components 128,64,64 --keep 1024 -o wood-abrdf.safetensors\n  \
    btf fit --from measured/ --checkpoints ckpt/ -o leather.safetensors     (resumable)\n  \
    btf fit --class gravel --checkpoints ckpt/ --material 3                 (one job of a sharded fit)\n  \
    btf fit --merge ckpt/ -o gravel-abtf.safetensors                          (its final step)\n\n\
    The model file's layout is described in README.md, \"Model files\"; `btf model-info`\n\
    shows what a file holds.")]
pub struct Args {
    #[command(flatten)]
    pub fit: Params,
    /// Folder for per-material checkpoints: an interrupted fit resumes from them.
    #[arg(long, value_name = "DIR")]
    pub checkpoints: Option<PathBuf>,
    /// Fit anew the materials whose checkpoints were made from another input (a replaced
    /// file, another --size or --crop): their checkpoints are removed first. Without it
    /// such checkpoints are refused.
    #[arg(long, requires = "checkpoints")]
    pub refit_stale: bool,
    /// Fit only material I of the selection (0-based, e.g. $SLURM_ARRAY_TASK_ID) into
    /// --checkpoints, and write no model.
    #[arg(long, value_name = "I", requires = "checkpoints")]
    pub material: Option<usize>,
    /// Merge the checkpoints in DIR into the model: the last step of a sharded fit
    /// (the fit parameters are those the checkpoints were made with; --keep overrides).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["class", "from", "material"])]
    pub merge: Option<PathBuf>,
    /// The model file to write.
    #[arg(short, long, value_name = "MODEL", required_unless_present = "material")]
    pub output: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// What a fit is made of and how: the source materials and the model's parameters,
/// shared by `btf fit`, `btf fit-material` and the scripts of `btf slurm-script`.
#[derive(Debug, clap::Args)]
pub struct Params {
    /// Material class of the built-in database: carpet, cloth, gravel, leather, metal,
    /// stone, wall-tile, wallpaper, wood (the default source unless --from is given).
    #[arg(long, conflicts_with = "from")]
    pub class: Option<String>,
    /// Fit these BTF files instead: a folder (every BTF file in it, sorted by name) or files.
    #[arg(long, num_args = 1.., value_name = "DIR|FILES")]
    pub from: Vec<PathBuf>,
    /// With --from: fit this texel rectangle of every file (e.g. the paper's 128×128 crop of
    /// a 400×400 material, `136,136,128,128`); a DFMF file is read without forming the rest.
    #[arg(long, value_name = "X,Y,W,H", requires = "from", value_parser = crate::values::parse_crop)]
    pub crop: Option<btf_io::Crop>,
    /// Model kind: abtf (p×p patches) or abrdf (single texels).
    #[arg(long, default_value = "abtf", value_parser = ["abtf", "abrdf"])]
    pub kind: String,
    /// Patch edge p of an ABTF model.
    #[arg(long, default_value_t = 3)]
    pub patch: usize,
    /// Components fitted per material for log Y, U/Y, V/Y.
    #[arg(long, default_value = "200,100,100", value_parser = parse_components)]
    pub components: Components,
    /// Components kept after merging [default: 2048; with --merge: the value the
    /// checkpoints were made with].
    #[arg(long, value_name = "K")]
    pub keep: Option<usize>,
    /// Built-in database: texels per side of each material.
    #[arg(long, default_value_t = 32)]
    pub size: usize,
    /// Built-in database: direction sampling of lights and views (dome151, ubo81, hemiRxO).
    #[arg(long, default_value = "dome151")]
    pub sampling: String,
    /// Built-in database: the training members, e.g. 1-11 or 1,3,5-7.
    #[arg(long, default_value = "1-11", value_parser = parse_members)]
    pub materials: Members,
    /// Per-material fitting method: randomized, em-pca or exact.
    #[arg(long, default_value = "randomized")]
    pub fitter: String,
    /// Fit centred data and store the means (the paper uses none).
    #[arg(long)]
    pub mean: bool,
    /// Seed of random starts and sketches.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Fit one material of a sharded fit into its checkpoint.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf fit-material --class gravel --checkpoints ckpt/ --material 0\n  \
    btf fit-material --from measured/ --checkpoints ckpt/ --material \"$SLURM_ARRAY_TASK_ID\"\n  \
    btf merge ckpt/ -o gravel-abtf.safetensors     (after every material: the model)\n\n\
    One job of a sharded fit: the same material selection and parameters as the one-process\n\
    `btf fit` (give every job the same ones), material I of the selection (0-based) fitted\n\
    into its checkpoint in --checkpoints; no model is written. `btf slurm-script -- fit …`\n\
    writes the job array and the merge for a SLURM cluster.")]
pub struct MaterialArgs {
    #[command(flatten)]
    pub fit: Params,
    /// Folder of the sharded fit's checkpoints (every job writes its material's here).
    #[arg(long, value_name = "DIR")]
    pub checkpoints: PathBuf,
    /// Fit anew if this material's checkpoint was made from another input (a replaced
    /// file, another --size or --crop); without it such a checkpoint is refused.
    #[arg(long)]
    pub refit_stale: bool,
    /// The material: index I of the selection (0-based, e.g. $SLURM_ARRAY_TASK_ID).
    #[arg(long, value_name = "I")]
    pub material: usize,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Components per channel.
#[derive(Debug, Clone, Copy)]
pub struct Components(pub [usize; 3]);

/// Training member numbers.
#[derive(Debug, Clone)]
pub struct Members(pub Vec<usize>);

fn parse_components(s: &str) -> Result<Components, String> {
    let v: Vec<usize> = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse()
                .map_err(|_| format!("{p:?} is not a count (expected K or K_Y,K_U,K_V)"))
        })
        .collect::<Result<_, _>>()?;
    match v.as_slice() {
        [k] => Ok(Components([*k; 3])),
        [a, b, c] => Ok(Components([*a, *b, *c])),
        _ => Err(format!("expected K or K_Y,K_U,K_V, got {s:?}")),
    }
}

fn parse_members(s: &str) -> Result<Members, String> {
    let mut out = Vec::new();
    for part in s.split(',').map(str::trim) {
        let (a, b) = part.split_once('-').unwrap_or((part, part));
        let num = |x: &str| {
            x.trim().parse::<usize>().map_err(|_| format!("{x:?} is not a member number"))
        };
        let (a, b) = (num(a)?, num(b)?);
        if a == 0 || b < a {
            return Err(format!("{part:?}: members are numbered from 1, ranges run upwards"));
        }
        out.extend(a..=b);
    }
    out.dedup();
    Ok(Members(out))
}

/// BTF files of a folder (sorted), or the given files.
pub(crate) fn input_files(from: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    if let [dir] = from
        && dir.is_dir()
    {
        // Temporaries of interrupted writes carry valid signatures: list_files skips them.
        let mut files = btf_io::list_files(dir)?;
        files.retain(|p| btf_io::detect(p).is_ok());
        if files.is_empty() {
            bail!("{} holds no BTF files", dir.display());
        }
        return Ok(files);
    }
    Ok(from.to_vec())
}

pub(crate) fn source(args: &Params) -> anyhow::Result<Box<dyn MaterialSource>> {
    if !args.from.is_empty() {
        let options = ReadOptions { crop: args.crop, ..ReadOptions::default() };
        return Ok(Box::new(FileSource::new(input_files(&args.from)?, options)));
    }
    let Some(class) = &args.class else {
        bail!("say what to fit: --class NAME (built-in database) or --from DIR|FILES");
    };
    let class = Class::from_id(class)?;
    let sampling = Sampling::by_name(&args.sampling).with_context(|| {
        format!("unknown sampling {:?} (dome151, ubo81, hemiRxO)", args.sampling)
    })?;
    if let Some(&bad) = args.materials.0.iter().find(|&&m| m > 12) {
        bail!("--materials: the built-in classes have members 1–12, got {bad}");
    }
    Ok(Box::new(ClassSource::new(
        class,
        args.materials.0.clone(),
        args.size,
        sampling.clone(),
        sampling,
    )))
}

pub(crate) fn params(
    args: &Params,
    checkpoints: Option<&Path>,
) -> anyhow::Result<ClusterFitParams> {
    let kind = match args.kind.as_str() {
        "abrdf" => ModelKind::Abrdf,
        _ => ModelKind::Abtf { patch: args.patch },
    };
    let fitter = Fitter::by_name(&args.fitter).with_context(|| {
        format!("unknown fitter {:?} (one of {})", args.fitter, Fitter::NAMES.join(", "))
    })?;
    let mut params = ClusterFitParams::new(kind)
        .components(args.components.0)
        .keep(args.keep.unwrap_or(2048))
        .fitter(fitter)
        .seed(args.seed)
        .mean(args.mean);
    params.checkpoint_dir = checkpoints.map(Path::to_path_buf);
    params.check()?;
    Ok(params)
}

/// Runs `btf fit-material`: `btf fit --material I` (one job of a sharded fit).
pub fn run_material(args: MaterialArgs) -> anyhow::Result<()> {
    run(Args {
        fit: args.fit,
        checkpoints: Some(args.checkpoints),
        refit_stale: args.refit_stale,
        material: Some(args.material),
        merge: None,
        output: None,
        json: args.json,
    })
}

/// Runs `btf fit`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(output) = &args.output {
        super::check_extension(output, "a safetensors model", &["safetensors"])?;
    }
    if let Some(dir) = &args.merge {
        let output = args.output.as_deref().expect("clap requires -o");
        let model = merge_checkpoints(dir, args.fit.keep)
            .with_context(|| format!("merging checkpoints in {}", dir.display()))?;
        return save(&model, output, args.json);
    }
    let source = source(&args.fit)?;
    let params = params(&args.fit, args.checkpoints.as_deref())?;
    if let (true, Some(dir)) = (args.refit_stale, &args.checkpoints)
        && dir.is_dir()
    {
        for path in stale_checkpoints(dir, source.as_ref())? {
            log::warn!("{}: made from another input, fitting it anew", path.display());
            std::fs::remove_file(&path).with_context(|| format!("removing {}", path.display()))?;
        }
    }
    if let Some(index) = args.material {
        if index >= source.len() {
            bail!(
                "--material {index}: the selection has {} materials (0–{})",
                source.len(),
                source.len().saturating_sub(1)
            );
        }
        let fit = fit_material(source.as_ref(), index, &params)?;
        let dir = params.checkpoint_dir.as_deref().map(Path::display).map(|d| d.to_string());
        let dir = dir.unwrap_or_default();
        return super::report(
            args.json,
            &format!("{}: material {index} of {}, checkpoints in {dir}\n", fit.name, source.len()),
            serde_json::json!({
                "material": fit.name,
                "index": index,
                "checkpoints": dir,
            }),
        );
    }
    let output = args.output.as_deref().expect("clap requires -o");
    match fit_cluster(source.as_ref(), &params, &Bars::new())? {
        FitOutcome::Done(model) => save(&model, output, args.json),
        FitOutcome::Stopped { completed, total } => {
            bail!(
                "stopped after {completed} of {total} materials; run the same command again to resume"
            )
        }
    }
}

/// Writes a model file and prints a one-line description of it (or, with `json`, the
/// description as JSON).
pub fn save(model: &btf_model::ClusterModel, output: &Path, json: bool) -> anyhow::Result<()> {
    model.save(output).with_context(|| format!("writing {}", output.display()))?;
    let info = model.info();
    let count = info.materials.len();
    super::report(
        json,
        &format!(
            "{}: {} model of {count} material{}, {} components (log_y, u_over_y, v_over_y), {} rows\n",
            output.display(),
            kind_name(info.kind),
            if count == 1 { "" } else { "s" },
            info.components.map(|k| k.to_string()).join(", "),
            info.rows()
        ),
        serde_json::json!({
            "output": output.display().to_string(),
            "kind": match info.kind { ModelKind::Abrdf => "abrdf", ModelKind::Abtf { .. } => "abtf" },
            "patch": info.kind.patch(),
            "materials": info.materials,
            "components": info.components,
            "rows": info.rows(),
        }),
    )
}

/// A model kind as people write it: `ABRDF`, `ABTF 3×3`.
pub fn kind_name(kind: ModelKind) -> String {
    match kind {
        ModelKind::Abrdf => "ABRDF".to_string(),
        ModelKind::Abtf { patch } => format!("ABTF {patch}×{patch}"),
    }
}
