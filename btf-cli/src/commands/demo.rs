//! `btf demo`: the paper's experiment on the built-in database, with a report.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use btf_experiment::{
    CLASS_RESULT_VERSION, ClassOrigin, ClassResult, ExperimentReport, Preset, run_class,
    write_report,
};
use btf_synth::Class;

use crate::commands::emit;
use crate::progress::Bars;

/// Run the paper's experiment on the built-in database and write a report.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf demo                         # quick preset, report in ./btf-demo/\n  \
    btf demo --preset tiny --out /tmp/demo\n  \
    btf demo --preset medium --classes gravel,carpet\n\n\
    For every class: generates materials 01-11 and the held-out 12, fits ABRDF and ABTF\n\
    cluster models, chooses the parabolic-map and the Algorithm-1 samplings, reconstructs\n\
    the held-out material from them and reports Tables 1 and 2 beside the paper's numbers,\n\
    figures (samplings, renderings, 20x difference images, error bars), and the time and\n\
    peak memory of each stage. Finished classes are kept in OUT/classes/ and skipped when\n\
    the same command is run again (delete the folder to start over).")]
pub struct Args {
    /// Experiment size: tiny (seconds), quick (minutes), medium (hours), paper (the
    /// paper's scale; many hours).
    #[arg(long, default_value = "quick", value_parser = clap::builder::PossibleValuesParser::new(Preset::NAMES))]
    preset: String,
    /// Folder of the report.
    #[arg(long = "output", short, visible_alias = "out", default_value = "btf-demo")]
    out: PathBuf,
    /// Only these classes (comma-separated ids, e.g. gravel,carpet).
    #[arg(long, value_delimiter = ',')]
    classes: Vec<String>,
    /// Seed of the database and of every randomised step.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Skip the renderings of figure 4.
    #[arg(long)]
    no_renderings: bool,
    /// Report the raw reconstructions U(MU)⁺B̃, without the guard that bounds them by the
    /// training range (as `btf reconstruct --raw`).
    #[arg(long)]
    raw: bool,
    /// Also sweep the number of samples (k/p² to twice the parabolic map's) and the basis
    /// size, with tables and plots in the report (`cargo xtask paper` does).
    #[arg(long)]
    sweeps: bool,
    /// Print where the report went and each class's errors as JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<()> {
    let mut preset = Preset::by_name(&args.preset)?;
    preset.seed = args.seed;
    if !args.classes.is_empty() {
        let classes =
            args.classes.iter().map(|c| Class::from_id(c)).collect::<Result<Vec<_>, _>>()?;
        preset = preset.with_classes(classes);
    }
    if args.no_renderings {
        preset.render_size = 0;
    }
    preset.sweeps = args.sweeps;
    preset.guard = !args.raw;
    let figures = args.out.join("figures");
    let done_dir = args.out.join("classes");
    for dir in [&figures, &done_dir] {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let bars = Bars::new();
    let start = Instant::now();
    let mut results = Vec::new();
    let mut origins = Vec::new();
    let total = preset.classes.len();
    let mut run_seconds = Vec::new();
    for (i, &class) in preset.classes.iter().enumerate() {
        let done = done_dir.join(format!("{}.json", class.id()));
        if let Some((previous, origin)) = load_done(&done, &preset)? {
            log::warn!("{}: reusing the finished result in {}", class.id(), done.display());
            results.push(previous);
            origins.push(origin);
            continue;
        }
        // Classes of one preset take about the same time: the mean of those run so far
        // times the classes still to run.
        let eta = match run_seconds.len() {
            0 => String::new(),
            n => {
                let mean = run_seconds.iter().sum::<f64>() / n as f64;
                let left = (total - i) as f64 * mean;
                format!(", about {} left", crate::progress::duration_text(left))
            }
        };
        eprintln!(
            "{}: fitting, sampling and reconstructing … (class {} of {total}{eta})",
            class.id(),
            i + 1
        );
        let class_start = Instant::now();
        let result = run_class(class, &preset, Some(&figures), &bars)
            .with_context(|| format!("class {}", class.id()))?;
        run_seconds.push(class_start.elapsed().as_secs_f64());
        // Each class keeps where it was measured: a run resumed in another session, on
        // another machine or revision, reports each class's own.
        let record = serde_json::json!({
            "version": CLASS_RESULT_VERSION,
            "preset": &preset,
            "git_revision": git_revision(),
            "machine": machine(),
            "result": &result,
        });
        btf_io::write_atomic(&done, serde_json::to_string_pretty(&record)?.as_bytes())?;
        origins.push(ClassOrigin {
            class: class.id().to_string(),
            git_revision: git_revision(),
            machine: machine(),
        });
        results.push(result);
    }
    let report = ExperimentReport {
        preset,
        tool_version: env!("CARGO_PKG_VERSION").to_string(),
        git_revision: git_revision(),
        machine: machine(),
        classes: results,
        origins,
        seconds: start.elapsed().as_secs_f64(),
    };
    write_report(&args.out, &report)?;
    if args.json {
        return super::emit_json(&serde_json::json!({
            "output": args.out.display().to_string(),
            "report": args.out.join("report.md").display().to_string(),
            "results": args.out.join("results.json").display().to_string(),
            "preset": report.preset.name,
            "classes": report.classes.iter().map(|c| c.class.clone()).collect::<Vec<_>>(),
            "seconds": report.seconds,
        }));
    }
    emit(&report.summary())?;
    emit(&format!("report: {}\n", args.out.join("report.md").display()))
}

/// A finished class from an earlier run with the same preset and result version, with the
/// revision and machine that measured it, if there is one. Anything else in its place (other
/// settings, an older version, a damaged file) is recomputed and replaced, with a warning:
/// the folder holds only this command's results.
fn load_done(path: &Path, preset: &Preset) -> Result<Option<(ClassResult, ClassOrigin)>> {
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(None) };
    let Ok(value) = serde_json::from_str::<serde_json::Value>(&text) else {
        log::warn!("{}: not a class result, recomputing", path.display());
        return Ok(None);
    };
    if value["version"] != serde_json::json!(CLASS_RESULT_VERSION) {
        log::warn!("{}: an older result version, recomputing", path.display());
        return Ok(None);
    }
    // Which classes a run covers changes no class's result (seeds are per class, not per
    // position), so a class finished by a `--classes` run is reused by the full run.
    let settings = |mut v: serde_json::Value| {
        if let Some(map) = v.as_object_mut() {
            map.remove("classes");
        }
        v
    };
    if settings(value["preset"].clone()) != settings(serde_json::to_value(preset)?) {
        log::warn!("{}: made with other settings, recomputing", path.display());
        return Ok(None);
    }
    match serde_json::from_value::<ClassResult>(value["result"].clone()) {
        Ok(result) => {
            let origin = ClassOrigin {
                class: result.class.clone(),
                git_revision: value["git_revision"].as_str().map(str::to_string),
                machine: value["machine"].as_str().unwrap_or("unknown").to_string(),
            };
            Ok(Some((result, origin)))
        }
        Err(e) => {
            log::warn!("{}: not a class result ({e}), recomputing", path.display());
            Ok(None)
        }
    }
}

fn git_revision() -> Option<String> {
    if let Ok(rev) = std::env::var("BTF_GIT_REVISION") {
        return Some(rev);
    }
    let out =
        std::process::Command::new("git").args(["rev-parse", "--short", "HEAD"]).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// Cores, memory and CPU model (Linux), for the report.
fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let mem = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .next()
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|k| k.parse::<f64>().ok())
        })
        .map_or("unknown memory".into(), |kib| format!("{:.0} GiB", kib / 1048576.0));
    format!("{cores} threads, {mem}, {cpu}")
}
