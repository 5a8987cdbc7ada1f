//! `cargo xtask`: a thin orchestrator over cargo and the release `btf` binary.
//! It compiles fast (only anyhow) and works from any directory of the workspace.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

const TASKS: &[(&str, &str)] = &[
    ("bench [--save NAME | --baseline NAME] [FILTER]", "run the criterion benches; --save keeps a named baseline, --baseline compares against one"),
    ("ci", "run exactly what .ci/run runs (tests, fmt, clippy)"),
];

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = workspace_root();
    match args.first().map(String::as_str) {
        None | Some("help" | "--help" | "-h") => {
            println!("cargo xtask <task>\n\ntasks:");
            for (name, what) in TASKS {
                println!("  {name:<48} {what}");
            }
            Ok(())
        }
        Some("bench") => bench(&root, &args[1..]),
        Some("ci") => {
            let status = Command::new("bash").arg(root.join(".ci/run")).current_dir(&root).status()?;
            if status.success() { Ok(()) } else { bail!(".ci/run failed ({status})") }
        }
        Some(other) => bail!("unknown task `{other}`; `cargo xtask` lists the tasks"),
    }
}

fn bench(root: &Path, args: &[String]) -> Result<()> {
    let mut cargo_args = vec!["bench".to_string(), "--workspace".into(), "--".into()];
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--save" => cargo_args.extend(["--save-baseline".into(), it.next().context("--save needs a name")?.clone()]),
            "--baseline" => cargo_args.extend(["--baseline".into(), it.next().context("--baseline needs a name")?.clone()]),
            filter => cargo_args.push(filter.to_string()),
        }
    }
    let refs: Vec<&str> = cargo_args.iter().map(String::as_str).collect();
    cargo(root, &refs)
}

fn cargo(root: &Path, args: &[&str]) -> Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo).args(args).current_dir(root).status().context("running cargo")?;
    if status.success() { Ok(()) } else { bail!("cargo {} failed ({status})", args.join(" ")) }
}

fn workspace_root() -> PathBuf {
    // xtask lives one level below the root; CARGO_MANIFEST_DIR is fixed at compile time.
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask sits in the workspace root").to_path_buf()
}
