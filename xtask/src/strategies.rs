//! `cargo xtask strategies`: every measurement strategy of `btf sample` on a cluster model of
//! the built-in database, at a sweep of budgets: κ, device cost, the held-out material's
//! reconstruction error and the selection time, as one table.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde_json::Value;

/// Options of the comparison.
struct Options {
    class: String,
    size: String,
    sampling: String,
    kind: String,
    components: String,
    keep: String,
    budgets: Vec<usize>,
    strategies: Vec<String>,
    steps: String,
    seed: String,
}

/// The strategies compared at every budget (pmap7 runs once, at its own 1369 pairs).
const STRATEGIES: [&str; 4] = ["random", "product", "greedy", "alg1"];

fn parse(args: &[String]) -> Result<Options> {
    let mut o = Options {
        class: "gravel".into(),
        size: "32".into(),
        sampling: "dome151".into(),
        kind: "abtf".into(),
        components: "100,50,50".into(),
        keep: "1024".into(),
        budgets: vec![342, 685, 1369, 2738],
        strategies: STRATEGIES.iter().map(|s| s.to_string()).collect(),
        steps: "2000".into(),
        seed: "0".into(),
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().with_context(|| format!("{a} needs a value")).cloned();
        match a.as_str() {
            "--class" => o.class = value()?,
            "--size" => o.size = value()?,
            "--sampling" => o.sampling = value()?,
            "--kind" => o.kind = value()?,
            "--components" => o.components = value()?,
            "--keep" => o.keep = value()?,
            "--steps" => o.steps = value()?,
            "--seed" => o.seed = value()?,
            "--strategies" => {
                o.strategies = value()?.split(',').map(|s| s.trim().to_string()).collect();
                if let Some(bad) = o.strategies.iter().find(|s| !STRATEGIES.contains(&s.as_str())) {
                    bail!("--strategies: unknown `{bad}` (choose from {})", STRATEGIES.join(","));
                }
            }
            "--budgets" => {
                o.budgets = value()?
                    .split(',')
                    .map(|b| b.trim().parse().with_context(|| format!("--budgets: {b:?}")))
                    .collect::<Result<_>>()?
            }
            other => bail!("unknown argument `{other}` for `cargo xtask strategies`"),
        }
    }
    Ok(o)
}

fn btf(root: &Path, args: &[&str]) -> Result<String> {
    let exe = root.join("target/release/btf");
    let out = Command::new(&exe)
        .args(args)
        .current_dir(root)
        .output()
        .with_context(|| format!("running {}", exe.display()))?;
    if !out.status.success() {
        bail!("btf {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Runs the comparison; writes `target/experiments/strategies/<class>-<kind>/result.md`
/// and `result.json`. The model and the held-out material are kept and reused.
pub fn run(root: &Path, args: &[String]) -> Result<()> {
    let o = parse(args)?;
    super::cargo(root, &["build", "--release", "--quiet", "-p", "btf-cli"])?;
    let out = root.join("target/experiments/strategies").join(format!("{}-{}", o.class, o.kind));
    std::fs::create_dir_all(out.join("sets"))
        .with_context(|| format!("creating {}", out.display()))?;
    let path = |name: &str| out.join(name).display().to_string();
    let (model, full) = (path("model.safetensors"), path("held-out.btf"));
    make_inputs(root, &o, &model, &full)?;
    let info: Value = serde_json::from_str(&btf(root, &["model-info", &model, "--json"])?)?;
    let k = info["components"][0].as_u64().unwrap_or(0) as usize;
    let patch = info["patch"].as_u64().unwrap_or(1) as usize;
    let least = k.div_ceil(patch * patch);

    let mut rows = Vec::new();
    for (strategy, budget) in plans(&o, least) {
        let set = path(&format!("sets/{strategy}-{budget}.json"));
        // Each step's output is kept next to its set, so an interrupted run resumes.
        let done = path(&format!("sets/{strategy}-{budget}.run.json"));
        let previous = std::fs::read_to_string(&done)
            .ok()
            .and_then(|t| serde_json::from_str::<Value>(&t).ok());
        let (sample, seconds, eval) = match previous {
            Some(v) => {
                (v["sample"].clone(), v["seconds"].as_f64().unwrap_or(f64::NAN), v["eval"].clone())
            }
            None => sample_and_eval(root, &o, (&strategy, budget), [&model, &full, &set], &done)?,
        };
        rows.push(serde_json::json!({
            "strategy": strategy,
            "budget": budget,
            "pairs": sample["pairs"],
            "lights": sample["lights"],
            "cameras": sample["cameras"],
            "kappa": sample["kappa"],
            "seconds": seconds,
            "log_y_error": eval["reconstruction_error"]["log_y"],
            "log_y_projection": eval["projection_error"]["log_y"],
        }));
    }
    let md = markdown(&o, k, patch, &rows);
    let json =
        serde_json::to_string_pretty(&serde_json::json!({ "k": k, "patch": patch, "rows": rows }))?;
    for (name, text) in [("result.md", md.as_str()), ("result.json", json.as_str())] {
        let tmp = out.join(format!(".{name}.tmp"));
        std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, out.join(name)).with_context(|| format!("writing {name}"))?;
    }
    print!("{md}");
    Ok(())
}

/// Fits the model and synthesises the held-out material, unless they exist.
fn make_inputs(root: &Path, o: &Options, model: &str, full: &str) -> Result<()> {
    if !Path::new(model).is_file() {
        eprintln!("fitting the {} {} model …", o.class, o.kind);
        btf(
            root,
            &[
                "fit",
                "--class",
                &o.class,
                "--kind",
                &o.kind,
                "--size",
                &o.size,
                "--sampling",
                &o.sampling,
                "--components",
                &o.components,
                "--keep",
                &o.keep,
                "-o",
                model,
            ],
        )?;
    }
    if !Path::new(full).is_file() {
        btf(
            root,
            &[
                "synth",
                "--class",
                &o.class,
                "--index",
                "12",
                "--size",
                &o.size,
                "--sampling",
                &o.sampling,
                "-o",
                full,
            ],
        )?;
    }
    Ok(())
}

/// The (strategy, budget) runs: pmap7, then every strategy at every budget of at least
/// `least` pairs.
fn plans(o: &Options, least: usize) -> Vec<(String, usize)> {
    let mut plans: Vec<(String, usize)> = vec![("pmap7".into(), 1369)];
    for &b in &o.budgets {
        if b < least {
            eprintln!("budget {b} is below k/p² = {least}: skipped");
            continue;
        }
        for s in &o.strategies {
            plans.push((s.clone(), b));
        }
    }
    plans
}

/// Selects the set of `strategy` at `budget` with `model` into `set` and evaluates it on
/// `full`; records the outputs and the selection time in `done`.
fn sample_and_eval(
    root: &Path,
    o: &Options,
    (strategy, budget): (&str, usize),
    [model, full, set]: [&str; 3],
    done: &str,
) -> Result<(Value, f64, Value)> {
    let side = ((budget as f64).sqrt().round() as usize).max(1).to_string();
    let budget_arg = budget.to_string();
    let mut args = vec![
        "sample",
        "--model",
        model,
        "--strategy",
        strategy,
        "--budget",
        &budget_arg,
        "--seed",
        &o.seed,
        "--steps",
        &o.steps,
        "--json",
        "-o",
        set,
    ];
    if strategy == "product" {
        args.extend(["--lights", &side, "--views", &side]);
    }
    eprintln!("{strategy} at {budget} pairs …");
    let start = Instant::now();
    let sample: Value = serde_json::from_str(&btf(root, &args)?)?;
    let seconds = start.elapsed().as_secs_f64();
    let eval: Value = serde_json::from_str(&btf(
        root,
        &["eval", "--model", model, "--samples", set, full, "--json"],
    )?)?;
    let record = serde_json::json!({ "sample": sample, "seconds": seconds, "eval": eval });
    let tmp = format!("{done}.tmp");
    std::fs::write(&tmp, record.to_string()).with_context(|| format!("writing {tmp}"))?;
    std::fs::rename(&tmp, done).with_context(|| format!("writing {done}"))?;
    Ok((sample, seconds, eval))
}

/// The result table.
fn markdown(o: &Options, k: usize, patch: usize, rows: &[Value]) -> String {
    let mut md = format!(
        "# Measurement strategies: {} {} model (k = {k}, p = {patch}), {}×{} texels, `{}`\n\n\
         κ of `(I⊗M)U` for the log Y basis, device cost, and the log Y reconstruction error of\n\
         the held-out `{}12` (projection: {:.2} %). Algorithm 1 and greedy with {} steps, seed {}.\n\n\
         | strategy | budget | pairs | lights | cameras | κ | log Y error % | selection s |\n|---|---|---|---|---|---|---|---|\n",
        o.class,
        o.kind,
        o.size,
        o.size,
        o.sampling,
        o.class,
        100.0 * rows.first().and_then(|r| r["log_y_projection"].as_f64()).unwrap_or(f64::NAN),
        o.steps,
        o.seed
    );
    for r in rows {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.3e} | {:.2} | {:.1} |\n",
            r["strategy"].as_str().unwrap_or(""),
            r["budget"],
            r["pairs"],
            r["lights"],
            r["cameras"],
            r["kappa"].as_f64().unwrap_or(f64::NAN),
            100.0 * r["log_y_error"].as_f64().unwrap_or(f64::NAN),
            r["seconds"].as_f64().unwrap_or(f64::NAN)
        ));
    }
    md
}
