//! `cargo xtask`: a thin orchestrator over cargo, the release `btf` binary and
//! btf-experiment's examples.
//! It compiles fast (anyhow and serde_json only) and works from any directory of the workspace.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

mod slurm;
mod strategies;

const TASKS: &[(&str, &str)] = &[
    (
        "bench [--save NAME | --baseline NAME] [FILTER]",
        "run the criterion benches; --save keeps a named baseline, --baseline compares against one",
    ),
    ("ci", "run exactly what .ci/run runs (tests, fmt, clippy)"),
    (
        "paper [--preset quick|medium|paper] [--classes a,b] [--seed S] [--no-sweeps] [--out DIR]",
        "the paper's experiment as a reproducible run into docs/results/<preset>/ (resumes from the classes there)",
    ),
    (
        "slurm [--release | --btf PATH]",
        "the sharded fit and the tiled reconstruction on a one-node SLURM cluster (scripts/slurm.sh), checked against one process",
    ),
    (
        "strategies [--class gravel] [--kind abtf] [--size 32] [--sampling dome151] [--budgets 342,685,1369,2738] [--strategies random,product,greedy,alg1] [--steps N]",
        "κ, cost and reconstruction error of every sampling strategy (btf-experiment's example), under target/experiments/strategies/ (resumable)",
    ),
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
        Some("paper") => paper(&root, &args[1..]),
        Some("slurm") => slurm::run(&root, &args[1..]),
        Some("strategies") => strategies::run(&root, &args[1..]),
        Some("ci") => {
            let status =
                Command::new("bash").arg(root.join(".ci/run")).current_dir(&root).status()?;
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
            "--save" => cargo_args.extend([
                "--save-baseline".into(),
                it.next().context("--save needs a name")?.clone(),
            ]),
            "--baseline" => cargo_args.extend([
                "--baseline".into(),
                it.next().context("--baseline needs a name")?.clone(),
            ]),
            filter => cargo_args.push(filter.to_string()),
        }
    }
    let refs: Vec<&str> = cargo_args.iter().map(String::as_str).collect();
    cargo(root, &refs)
}

/// Builds the release `btf`, records the run's spec (preset, git revision, machine, command)
/// and runs `btf demo` into `docs/results/<preset>/` (or `--out`). Finished classes are kept
/// there by `btf demo` (`classes/<class>.json`, committed with the results), so an
/// interrupted run, or a rerun in a fresh clone, resumes from the finished classes.
fn paper(root: &Path, args: &[String]) -> Result<()> {
    let mut preset = "quick".to_string();
    let mut out: Option<PathBuf> = None;
    let mut demo_args: Vec<String> = Vec::new();
    let mut sweeps = true;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--preset" => preset = it.next().context("--preset needs a name")?.clone(),
            "--no-sweeps" => sweeps = false,
            "--out" => out = Some(PathBuf::from(it.next().context("--out needs a folder")?)),
            "--classes" | "--seed" => {
                demo_args.push(a.clone());
                demo_args.push(it.next().with_context(|| format!("{a} needs a value"))?.clone());
            }
            other => bail!("unknown argument `{other}` for `cargo xtask paper`"),
        }
    }
    if sweeps {
        demo_args.push("--sweeps".into());
    }
    // A run's record names the checkout's revision, so the binary must be built from the
    // checkout's sources. Cargo can keep a workspace crate's release build fresh when another
    // copy of the tree built into the same target folder (it hashes workspace crates by their
    // relative path): forgetting their fingerprints makes it compile them again, about two
    // minutes of a run that takes an hour; the third-party crates stay.
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| root.join("target"), |t| root.join(PathBuf::from(t)));
    forget_workspace_fingerprints(&target.join("release/.fingerprint"))?;
    cargo(root, &["build", "--release", "--quiet", "-p", "btf-cli"])?;
    let out = out.unwrap_or_else(|| root.join("docs/results").join(&preset));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let revision =
        command_output(root, "git", &["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = command_output(root, "git", &["status", "--porcelain"])
        .is_some_and(|s| !s.trim().is_empty());
    let machine = format!(
        "{} cores; {}",
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        command_output(root, "uname", &["-srm"]).unwrap_or_default().trim()
    );
    let revision = format!("{}{}", revision.trim(), if dirty { "-dirty" } else { "" });
    let spec = serde_json::json!({
        "preset": preset,
        "git_revision": revision,
        "machine": machine,
        "command": format!("cargo xtask paper {}", args.join(" ")).trim_end().to_string(),
        "runs": format!("btf demo --preset {preset} {}", demo_args.join(" ")).trim_end().to_string(),
        "classes": "each class's own revision, machine, wall time and peak memory per stage: classes/<class>.json",
    });
    let spec = serde_json::to_string_pretty(&spec)? + "\n";
    // Temp file + rename, as every output of the project: never a half-written spec.
    let tmp = out.join(".spec.json.tmp");
    std::fs::write(&tmp, spec).context("writing spec.json")?;
    std::fs::rename(&tmp, out.join("spec.json")).context("writing spec.json")?;
    let btf = target.join("release/btf");
    let status = Command::new(&btf)
        // -v: a line per finished stage, for the log of a run that takes hours.
        .args(["-v", "demo", "--preset", &preset, "--out"])
        .arg(&out)
        .args(&demo_args)
        .env("BTF_GIT_REVISION", &revision)
        .current_dir(root)
        .status()
        .with_context(|| format!("running {}", btf.display()))?;
    if !status.success() {
        bail!("btf demo failed ({status}); rerun the same command to resume");
    }
    println!("results: {}", out.display());
    Ok(())
}

/// Removes the release fingerprints of the workspace's crates (all named `btf-*`), so that
/// the next release build compiles them from this checkout's sources.
fn forget_workspace_fingerprints(fingerprints: &Path) -> Result<()> {
    let entries = match std::fs::read_dir(fingerprints) {
        Ok(entries) => entries,
        // No release build yet: nothing can be stale.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e).with_context(|| format!("reading {}", fingerprints.display())),
    };
    for entry in entries {
        let entry = entry.with_context(|| format!("reading {}", fingerprints.display()))?;
        if entry.file_name().to_string_lossy().starts_with("btf-") {
            std::fs::remove_dir_all(entry.path())
                .with_context(|| format!("removing {}", entry.path().display()))?;
        }
    }
    Ok(())
}

fn command_output(root: &Path, program: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(program).args(args).current_dir(root).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

pub(crate) fn cargo(root: &Path, args: &[&str]) -> Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status =
        Command::new(cargo).args(args).current_dir(root).status().context("running cargo")?;
    if status.success() { Ok(()) } else { bail!("cargo {} failed ({status})", args.join(" ")) }
}

fn workspace_root() -> PathBuf {
    // xtask lives one level below the root; CARGO_MANIFEST_DIR is fixed at compile time.
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask sits in the workspace root")
        .to_path_buf()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forgets_only_the_workspace_crates_fingerprints() {
        let dir = std::env::temp_dir().join(format!("xtask-fingerprints-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        for name in ["btf-core-0123abcd", "btf-cli-4567ef01", "anyhow-89ab", "xtask-cdef"] {
            std::fs::create_dir_all(dir.join(name)).unwrap();
            std::fs::write(dir.join(name).join("lib-x"), "hash").unwrap();
        }
        forget_workspace_fingerprints(&dir).unwrap();
        let mut left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, ["anyhow-89ab", "xtask-cdef"]);
        // A target folder without release builds is not an error.
        forget_workspace_fingerprints(&dir.join("missing")).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
