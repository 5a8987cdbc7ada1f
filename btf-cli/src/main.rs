//! `btf`: the sparse-btf command line.
//!
//! One verb per subcommand (`src/commands/<verb>.rs`, each an `Args` struct and a `run`
//! function). Results go to stdout (`--json` where offered, with stable field names),
//! progress bars and logs to stderr; an error is one `error: …` line (each cause once),
//! with exit status 2 for a usage error (clap) and 1 for a failure at run time; a closed
//! stdout (`btf info x | head`) ends quietly with status 0. SIGINT and SIGTERM remove the
//! temporary files of writes under way (`btf_io::remove_temporaries`) and exit with 130.

#![allow(clippy::print_stdout, clippy::print_stderr)]
// Nested `if let`s read better here than let-chains; revisit when the CLI settles.
#![allow(clippy::collapsible_if)]

mod commands;
mod hints;
mod progress;
mod values;
mod view;

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

/// Measure a material's BTF sparsely and reconstruct the rest; inspect and convert BTF files.
#[derive(Debug, Parser)]
#[command(
    name = "btf",
    version,
    propagate_version = true,
    after_help = "Examples:\n  \
        btf info material.btf\n  \
        btf convert measured.bdi material.btf --components 64\n  \
        btf texture material.btf --light-dir 0,0 --view-dir 45,90 -o front.png\n  \
        btf abrdf material.btf --texel 10,20 --json\n\n\
        Logging: -v (info), -vv (debug); RUST_LOG overrides."
)]
struct Cli {
    /// Worker threads for the parallel parts (default: all cores, or RAYON_NUM_THREADS;
    /// at most 4× the available cores, and 1024).
    #[arg(long, global = true, value_name = "N", value_parser = parse_threads)]
    threads: Option<usize>,

    /// More log output on stderr: -v info, -vv debug, -vvv trace.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    verbose: u8,

    #[command(subcommand)]
    command: Command,
}

/// The verbs.
#[derive(Debug, Subcommand)]
enum Command {
    /// Run the paper's experiment on the built-in database and write a report.
    Demo(commands::demo::Args),
    /// Generate materials of the built-in procedural database as BTF files.
    Synth(commands::synth::Args),
    /// Write a contact sheet: the texture at a grid of (light, view) pairs, labelled.
    Sheet(commands::sheet::Args),
    /// Show what a BTF file's header says: format, size, channels, samplings, components.
    Info(commands::info::Args),
    /// Convert between BTF formats, optionally cropping and truncating components.
    Convert(commands::convert::Args),
    /// Write the texture at one (light, view) pair as an image.
    Texture(commands::texture::Args),
    /// Print one texel's ABRDF (every light × view value).
    Abrdf(commands::abrdf::Args),
    /// Render the material on a plane, sphere, cylinder or draped cloth.
    Render(commands::render::Args),
    /// Serve an interactive viewer (WebGL2) of one file or two side by side.
    View(commands::view::Args),
    /// Fit a cluster model (ABRDF or ABTF) on the built-in database or on files.
    Fit(commands::fit::Args),
    /// Fit one material of a sharded fit into --checkpoints (`btf fit --material I`).
    FitMaterial(commands::fit::MaterialArgs),
    /// Merge model files (e.g. cluster ABRDF models into a global one) or checkpoints.
    Merge(commands::merge::Args),
    /// Show what a model file holds: kind, sizes, samplings, training materials.
    ModelInfo(commands::model_info::Args),
    /// Relative projection error of a material in a model: the bound on reconstruction.
    Project(commands::project::Args),
    /// Choose which (light, view) pairs to measure for a model: Algorithm 1, pmap7, …
    Sample(commands::sample::Args),
    /// Draw a sample set's light and view directions on the parabolic disk.
    PlotSamples(commands::plot_samples::Args),
    /// Simulate a sparse measurement of a full BTF: EXR images at a sample set's pairs.
    Measure(commands::measure::Args),
    /// Reconstruct a full BTF from sparse measurements with a cluster model.
    Reconstruct(commands::reconstruct::Args),
    /// Join the tiles of a split reconstruction into one BTF file.
    Assemble(commands::assemble::Args),
    /// Write SLURM job scripts that run a fit or a reconstruction split across tasks.
    SlurmScript(commands::slurm_script::Args),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions(commands::docs::CompletionArgs),
    /// Write man pages for btf and every command.
    Man(commands::docs::ManArgs),
    /// Simulate, reconstruct and report projection and reconstruction errors.
    Eval(commands::eval::Args),
    /// How far one BTF file is from another, in colour model 11 and in linear RGB.
    Compare(commands::compare::Args),
}

/// Most threads `--threads` accepts: more than a few per core only costs memory and time
/// (each rayon worker has its own stack), and a huge count made the pool hang.
fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    (4 * cores).min(1024)
}

fn parse_threads(s: &str) -> Result<usize, String> {
    let n: usize = s.parse().map_err(|e| format!("{s:?} is not a thread count: {e}"))?;
    let max = max_threads();
    match n {
        0 => Err("at least 1 thread is needed".into()),
        n if n > max => Err(format!(
            "{n} threads is more than this machine can use (at most {max}: 4 per available core, 1024 in all)"
        )),
        n => Ok(n),
    }
}

/// Exit status of a failure at run time (usage errors exit with clap's 2).
const RUNTIME_FAILURE: u8 = 1;
/// Exit status after SIGINT or SIGTERM (128 + SIGINT, as shells report an interrupt).
const INTERRUPTED: i32 = 130;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let level = match cli.verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(level))
        .target(env_logger::Target::Stderr)
        .format_timestamp(None)
        .init();
    // One run: no output may replace one of its inputs.
    btf_io::protect_inputs();
    // Runs on its own thread (ctrlc), so taking the registry's lock is safe there.
    if let Err(e) = ctrlc::set_handler(|| {
        btf_io::remove_temporaries();
        std::process::exit(INTERRUPTED);
    }) {
        log::warn!("no signal handler, an interrupt may leave temporary files: {e}");
    }
    if let Some(n) = cli.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n).build_global() {
            eprintln!("error: cannot set up {n} threads: {e}");
            return ExitCode::from(RUNTIME_FAILURE);
        }
    }
    let result = match cli.command {
        Command::Info(args) => commands::info::run(args),
        Command::Convert(args) => commands::convert::run(args),
        Command::Texture(args) => commands::texture::run(args),
        Command::Abrdf(args) => commands::abrdf::run(args),
        Command::Render(args) => commands::render::run(args),
        Command::View(args) => commands::view::run(args),
        Command::Demo(args) => commands::demo::run(args),
        Command::Fit(args) => commands::fit::run(args),
        Command::FitMaterial(args) => commands::fit::run_material(args),
        Command::Merge(args) => commands::merge::run(args),
        Command::Project(args) => commands::project::run(args),
        Command::ModelInfo(args) => commands::model_info::run(args),
        Command::Measure(args) => commands::measure::run(args),
        Command::Reconstruct(args) => commands::reconstruct::run(args),
        Command::Assemble(args) => commands::assemble::run(args),
        Command::SlurmScript(args) => commands::slurm_script::run(args),
        Command::Completions(args) => commands::docs::completions(args, Cli::command()),
        Command::Man(args) => commands::docs::man(args, Cli::command()),
        Command::Eval(args) => commands::eval::run(args),
        Command::Compare(args) => commands::compare::run(args),
        Command::Synth(args) => commands::synth::run(args),
        Command::Sheet(args) => commands::sheet::run(args),
        Command::Sample(args) => commands::sample::run(args),
        Command::PlotSamples(args) => commands::plot_samples::run(args),
    };
    if let Some(mib) = peak_memory_mib() {
        // What a job's memory request must cover (`btf slurm-script` estimates it).
        log::info!("peak memory {mib} MiB");
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_chain(&e));
            if let Some(hint) = hints::for_error(&e) {
                eprintln!("hint: {hint}");
            }
            ExitCode::from(RUNTIME_FAILURE)
        }
    }
}

/// The process's peak resident memory (`VmHWM`), where the system reports it.
fn peak_memory_mib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024)
}

/// The error and its causes joined by `: `, each said once: library errors often include
/// their cause's text in their own message (`path: No such file…`) and also return it as
/// `source()`, which anyhow's `{:#}` would print a second time.
fn error_chain(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !out.contains(&text) {
            if !out.is_empty() {
                out.push_str(": ");
            }
            out.push_str(&text);
        }
    }
    out
}

/// Whether the error is stdout having been closed by the reader (`| head`).
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
