//! `btf merge INPUT… [--keep K] -o MODEL`: merge cluster models (e.g. the nine per-cluster
//! ABRDF models into the paper's global one), or the checkpoints of a sharded fit.

use std::path::PathBuf;

use anyhow::{Context, bail};
use btf_model::{ClusterModel, merge_checkpoints};

/// Merge model files or a sharded fit's checkpoints into one model file.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf merge carpet-abrdf.safetensors cloth-abrdf.safetensors … --keep 2048 -o global-abrdf.safetensors\n  \
    btf merge ckpt/ -o gravel-abtf.safetensors        (the last step of a sharded fit)\n\n\
    Model files are merged as eigenspaces (Hall, Marshall & Martin), without the data, all at\n\
    once; they must share kind, patch size, samplings and mean setting. A folder\n\
    is read as the checkpoints of `btf fit-material` jobs (same as `btf fit --merge DIR`).")]
pub struct Args {
    /// Model files, or one checkpoint folder.
    #[arg(required = true, num_args = 1..)]
    pub inputs: Vec<PathBuf>,
    /// Components kept per channel [default: 2048 for model files; for checkpoints the
    /// value they were fitted with].
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    pub keep: Option<u64>,
    /// The model file to write.
    #[arg(short, long, value_name = "MODEL")]
    pub output: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `btf merge`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::check_extension(&args.output, "a safetensors model", &["safetensors"])?;
    let keep = args.keep.map(|k| usize::try_from(k).unwrap_or(usize::MAX));
    let model = match args.inputs.as_slice() {
        [dir] if dir.is_dir() => merge_checkpoints(dir, keep)
            .with_context(|| format!("merging checkpoints in {}", dir.display()))?,
        inputs => {
            if let Some(dir) = inputs.iter().find(|p| p.is_dir()) {
                bail!(
                    "{} is a folder: give one checkpoint folder alone, or model files",
                    dir.display()
                );
            }
            let models =
                inputs.iter().map(|p| super::load_model(p)).collect::<anyhow::Result<Vec<_>>>()?;
            ClusterModel::merge(&models, keep.unwrap_or(2048)).context("merging the models")?
        }
    };
    super::fit::save(&model, &args.output, args.json)
}
