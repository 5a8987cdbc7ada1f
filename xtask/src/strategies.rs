//! `cargo xtask strategies`: every measurement strategy on a cluster model of the built-in
//! database at a sweep of budgets, as one table. The experiment is btf-experiment's
//! `compare_strategies`; this task only runs its example, which parses the flags and writes
//! `target/experiments/strategies/<class>-<kind>/result.md` and `result.json`.

use std::path::Path;

use anyhow::Result;

/// Runs `cargo run --release -p btf-experiment --example strategies -- <args>`.
pub fn run(root: &Path, args: &[String]) -> Result<()> {
    let mut cargo_args =
        vec!["run", "--release", "-p", "btf-experiment", "--example", "strategies", "--"];
    cargo_args.extend(args.iter().map(String::as_str));
    super::cargo(root, &cargo_args)
}
