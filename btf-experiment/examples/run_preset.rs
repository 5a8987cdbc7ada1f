//! Runs an experiment preset on some classes and writes the report:
//! `cargo run --release -p btf-experiment --example run_preset -- tiny OUT_DIR [class …]`.
#![allow(clippy::print_stdout)]

use std::time::Instant;

use btf_core::NoProgress;
use btf_experiment::{ExperimentReport, Preset, run_experiment, write_report};
use btf_synth::Class;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let preset_name = args.first().map_or("tiny", String::as_str);
    let out =
        std::path::PathBuf::from(args.get(1).map_or("target/experiments/example", String::as_str));
    let mut preset = Preset::by_name(preset_name)?;
    if args.len() > 2 {
        let classes: Vec<Class> =
            args[2..].iter().map(|c| Class::from_id(c)).collect::<Result<_, _>>()?;
        preset = preset.with_classes(classes);
    }
    std::fs::create_dir_all(out.join("figures"))?;
    let start = Instant::now();
    let classes = run_experiment(&preset, Some(&out.join("figures")), &NoProgress)?;
    let report = ExperimentReport {
        preset,
        tool_version: env!("CARGO_PKG_VERSION").into(),
        git_revision: None,
        machine: format!("{} threads", rayon_threads()),
        classes,
        // Every class was measured by this run.
        origins: Vec::new(),
        seconds: start.elapsed().as_secs_f64(),
    };
    write_report(&out, &report)?;
    println!("{}", report.summary());
    println!("report: {}", out.join("report.md").display());
    Ok(())
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
