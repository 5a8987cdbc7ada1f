//! Every measurement strategy on one cluster model of the built-in database, at a sweep of
//! budgets (`cargo xtask strategies` runs this):
//! `cargo run --release -p btf-experiment --example strategies -- [--class gravel]
//! [--size 32] [--sampling dome151] [--kind abtf|abrdf] [--components 100,50,50]
//! [--keep 1024] [--budgets 342,685,1369,2738] [--strategies random,product,greedy,alg1]
//! [--steps 2000] [--patience N] [--seed 0]`.
//!
//! Writes `target/experiments/strategies/<class>-<kind>/result.md` and `result.json`
//! and prints the table; the model, the held-out material and every finished row are
//! kept in that folder, so an interrupted run resumes.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::Path;
use std::process::ExitCode;

use btf_core::NoProgress;
use btf_experiment::{STRATEGY_CHOICES, StrategiesParams, compare_strategies};
use btf_model::ModelKind;
use btf_synth::Class;

fn main() -> ExitCode {
    log::set_logger(&StderrLog).map(|()| log::set_max_level(log::LevelFilter::Info)).ok();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let params = match parse(&args) {
        Ok(params) => params,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&params) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(params: &StrategiesParams) -> Result<(), Box<dyn std::error::Error>> {
    let kind = match params.kind {
        ModelKind::Abrdf => "abrdf",
        ModelKind::Abtf { .. } => "abtf",
    };
    // The workspace root is one level above this crate.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("a workspace member");
    let out =
        root.join("target/experiments/strategies").join(format!("{}-{kind}", params.class.id()));
    let report = compare_strategies(params, Some(&out), &NoProgress)?;
    let md = report.markdown();
    btf_core::write_atomic(&out.join("result.md"), md.as_bytes())?;
    btf_core::write_atomic(&out.join("result.json"), (report.to_json()? + "\n").as_bytes())?;
    print!("{md}");
    eprintln!("wrote {}", out.join("result.md").display());
    Ok(())
}

/// The flags, into the parameters (every default is [`StrategiesParams::default`]'s).
fn parse(args: &[String]) -> Result<StrategiesParams, String> {
    let mut p = StrategiesParams::default();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"));
        let bad = |what: &str| format!("{flag}: {what}");
        match flag.as_str() {
            "--class" => p = p.class(Class::from_id(value?).map_err(|e| bad(&e.to_string()))?),
            "--size" => p = p.size(number(flag, value?)?),
            "--sampling" => p = p.sampling(value?.as_str()),
            "--kind" => {
                p = p.kind(match value?.as_str() {
                    "abtf" => ModelKind::Abtf { patch: 3 },
                    "abrdf" => ModelKind::Abrdf,
                    other => return Err(bad(&format!("`{other}` is neither abtf nor abrdf"))),
                })
            }
            "--components" => {
                p = p.components(match list(flag, value?)?.as_slice() {
                    [k] => [*k; 3],
                    [y, u, v] => [*y, *u, *v],
                    _ => return Err(bad("expected K or K_Y,K_U,K_V")),
                })
            }
            "--keep" => p = p.keep(number(flag, value?)?),
            "--budgets" => p = p.budgets(list(flag, value?)?),
            "--strategies" => {
                let names: Vec<&str> = value?.split(',').map(str::trim).collect();
                if let Some(unknown) = names.iter().find(|n| !STRATEGY_CHOICES.contains(n)) {
                    return Err(bad(&format!(
                        "unknown `{unknown}` (choose from {})",
                        STRATEGY_CHOICES.join(",")
                    )));
                }
                p = p.strategies(names)
            }
            "--steps" => p = p.steps(number(flag, value?)?),
            "--patience" => p = p.patience(Some(number(flag, value?)?)),
            "--seed" => p = p.seed(number(flag, value?)?),
            other => {
                return Err(format!("unknown argument `{other}` for the strategies comparison"));
            }
        }
    }
    // What the library refuses before any work (an unknown sampling, say) is a usage error.
    p.check().map_err(|e| e.to_string())?;
    Ok(p)
}

fn number<T: std::str::FromStr>(flag: &str, value: &str) -> Result<T, String> {
    value.trim().parse().map_err(|_| format!("{flag}: `{value}` is not a whole number"))
}

fn list(flag: &str, value: &str) -> Result<Vec<usize>, String> {
    value.split(',').map(|v| number(flag, v)).collect()
}

/// Log lines on stderr: this crate's from info up (what is being fitted, selected,
/// skipped), the other crates' warnings and errors.
struct StderrLog;

impl log::Log for StderrLog {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        let least = if metadata.target().starts_with("btf_experiment") {
            log::Level::Info
        } else {
            log::Level::Warn
        };
        metadata.level() <= least
    }
    fn log(&self, record: &log::Record) {
        if self.enabled(record.metadata()) {
            eprintln!("[{}] {}", record.level(), record.args());
        }
    }
    fn flush(&self) {}
}
