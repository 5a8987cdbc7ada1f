//! `btf sample`: choose which (light, view) pairs to measure for a model.

use std::path::PathBuf;

use anyhow::Context;
use btf_color::ModelChannel;
use btf_model::{ClusterModel, LinearModel};
use btf_sampling::{Budget, SampleSetFile, StrategyParams, strategy_by_name};
use serde_json::json;

use super::{emit, emit_json};
use crate::progress::Bars;

/// Choose a sample set (direction pairs to measure) for a model.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf sample --model gravel-abtf.safetensors --strategy alg1 --budget 1369 --steps 5000 -o alg1.json\n  \
    btf sample --model gravel-abtf.safetensors --strategy pmap7 -o pmap7.json\n  \
    btf sample --model gravel-abtf.safetensors --strategy product --lights 37 --views 37 -o dome.json\n\n\
    Strategies: alg1 (Algorithm 1, fast eigen-update), alg1-naive (SVD every step; slow,\n\
    for checks), pmapN (N×N parabolic grid, pmap7 = the paper's 37×37), product (light ×\n\
    camera subsets for a camera dome), greedy (leverage growth + refinement), random.\n\
    The file holds pairs ([light_index, view_index]), directions ([θ, φ] degrees), kappa,\n\
    strategy, seed, model, cost (pairs, lights, cameras) and parameters.")]
pub struct Args {
    /// The model file (written by `btf fit`).
    #[arg(long)]
    pub model: PathBuf,
    /// alg1 | alg1-naive | pmap7 (pmapN) | product | greedy | random.
    #[arg(long, default_value = "alg1")]
    pub strategy: String,
    /// Number of direction pairs [default: the paper's share, 1369 of 151×151 = 6.0 %, of
    /// the model's pairs]. pmapN has its own count (a different --budget is refused);
    /// product uses --lights/--views.
    #[arg(long)]
    pub budget: Option<usize>,
    /// Lights of a product sampling (dome shots).
    #[arg(long)]
    pub lights: Option<usize>,
    /// Cameras of a product sampling.
    #[arg(long)]
    pub views: Option<usize>,
    /// Step limit (alg1: 2000, product: 400, greedy refinement: 200).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Stop after this many rejected proposals in a row.
    #[arg(long)]
    pub patience: Option<usize>,
    /// Seed of the strategy's random choices.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The channel whose basis is used (log_y, u_over_y, v_over_y).
    #[arg(long, default_value = "log_y")]
    pub channel: String,
    /// Output sample-set file (JSON).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `btf sample`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::check_extension(&args.output, "a sample-set JSON file", &["json"])?;
    let channel = ModelChannel::from_name(&args.channel).with_context(|| {
        format!("unknown channel {:?} (log_y, u_over_y, v_over_y)", args.channel)
    })?;
    let params = StrategyParams::default().steps(args.steps).patience(args.patience);
    let strategy = strategy_by_name(&args.strategy, &params)?;
    let cluster = ClusterModel::load(&args.model)
        .with_context(|| format!("loading the model {}", args.model.display()))?;
    let model = cluster.channel(channel);
    let pairs = args.budget.unwrap_or_else(|| paper_share(model.pairs()));
    let budget = Budget::pairs(pairs).lights(args.lights).views(args.views);
    let start = std::time::Instant::now();
    let set = strategy.select(model, &budget, args.seed, &Bars::new())?;
    let seconds = start.elapsed().as_secs_f64();
    if let Some(asked) = args.budget
        && args.strategy.starts_with("pmap")
        && set.pairs.len() != asked
    {
        anyhow::bail!(
            "{} measures {} pairs on this sampling, not the --budget of {asked}; leave --budget out, or use another strategy (alg1, greedy, random) for {asked} pairs",
            args.strategy,
            set.pairs.len()
        );
    }
    let parameters = json!({
        "budget": pairs, "lights": args.lights, "views": args.views,
        "steps": args.steps, "patience": args.patience, "channel": args.channel,
        "seconds": seconds,
    });
    let file = SampleSetFile::new(&set, model, &args.model.display().to_string(), parameters)?;
    file.write(&args.output)?;
    let cost = file.cost;
    if args.json {
        return emit_json(&json!({
            "output": args.output.display().to_string(),
            "strategy": file.strategy, "seed": file.seed, "kappa": file.kappa,
            "pairs": cost.pairs, "lights": cost.lights, "cameras": cost.cameras,
            "channel": model.channel().name(), "k": model.components(), "seconds": seconds,
        }));
    }
    emit(&format!(
        "{}: {} pairs ({} lights, {} cameras) of {}×{}, κ = {:.4} for k = {} ({}), {:.1} s\nwrote {}\n",
        file.strategy,
        cost.pairs,
        cost.lights,
        cost.cameras,
        model.lights().len(),
        model.views().len(),
        file.kappa,
        model.components(),
        super::fit::kind_name(model.kind()),
        seconds,
        args.output.display()
    ))
}

/// The paper's share of a sampling's pairs: 1369 of the 151 × 151 dome's 22801 (6.0 %),
/// rounded.
pub fn paper_share(pairs: usize) -> usize {
    ((pairs as u128 * 1369 + 22801 / 2) / 22801).max(1) as usize
}
