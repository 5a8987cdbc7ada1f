//! Every command speaks JSON with one vocabulary: each command of `btf --help` is run with
//! `--json` on tiny inputs, its output must parse, and a key means the same thing (the
//! same JSON type) in every command; angles carry no float noise. Also: `btf synth`,
//! `btf fit` and `btf project` work together on their defaults.

mod common;
use common::ok;

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;

fn p(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

/// The JSON type each shared key must have wherever it appears ("string", "integer",
/// "integer list", "number", "pair": `[a, b]` of integers), and whether null is allowed.
fn vocabulary() -> BTreeMap<&'static str, (&'static str, bool)> {
    BTreeMap::from([
        // files: what a command read and what it wrote
        ("file", ("string", false)),
        ("model", ("string", false)),
        ("samples", ("string", false)),
        ("output", ("string", false)),
        ("checkpoints", ("string", false)),
        // sizes and counts
        ("width", ("integer", false)),
        ("height", ("integer", false)),
        ("lights", ("integer", false)),
        ("views", ("integer", false)),
        ("pairs", ("integer", false)),
        ("images", ("integer", false)),
        ("cameras", ("integer", false)),
        ("rows", ("integer", false)),
        ("patch", ("integer", false)),
        ("k", ("integer", false)),
        ("image", ("pair", false)),
        ("components", ("integer list", true)),
        ("channels", ("string list", false)),
        ("materials", ("string list", false)),
        // names
        ("format", ("string", false)),
        ("kind", ("string", false)),
        ("strategy", ("string", false)),
        ("material", ("string", false)),
        ("light_sampling", ("string", false)),
        ("view_sampling", ("string", false)),
        ("seconds", ("number", false)),
    ])
}

fn type_ok(v: &Value, want: &str) -> bool {
    let ints = |v: &Value| v.as_array().is_some_and(|a| a.iter().all(Value::is_u64));
    match want {
        "string" => v.is_string(),
        "integer" => v.is_u64(),
        "number" => v.is_number(),
        "pair" => ints(v) && v.as_array().is_some_and(|a| a.len() == 2),
        "integer list" => ints(v),
        "string list" => v.as_array().is_some_and(|a| a.iter().all(Value::is_string)),
        _ => unreachable!("unknown type {want}"),
    }
}

/// Every number under a `*direction*` key has at most 4 decimals.
fn angles_are_clean(key: &str, v: &Value) -> bool {
    match v {
        Value::Number(n) if key.contains("direction") => {
            let x = n.as_f64().unwrap_or(0.0);
            ((x * 1e4).round() / 1e4 - x).abs() < 1e-9
        }
        Value::Array(a) => a.iter().all(|e| angles_are_clean(key, e)),
        Value::Object(o) => o.iter().all(|(k, e)| angles_are_clean(k, e)),
        _ => true,
    }
}

/// The subcommands `btf --help` lists.
fn commands() -> Vec<String> {
    let help = ok(&["--help"]);
    let list = help.split("Commands:").nth(1).expect("a Commands: section");
    // The rest of the "Commands:" line is empty: the list starts on the next line.
    list.lines()
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

#[test]
fn every_command_speaks_json_with_one_vocabulary() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = |name: &str| p(d, name);
    let small = ["--size", "9", "--sampling", "hemi2x6"];
    let fit_small =
        [&small[..], &["--components", "8,4,4", "--keep", "24", "--materials", "1-2"]].concat();
    let (model, bdi, samples, meas) = (s("m.safetensors"), s("t.bdi"), s("s.json"), s("meas"));
    let (ckpt, tile0) = (s("ckpt"), s("r-0.tile"));
    let mut runs: Vec<(&str, Vec<String>)> = Vec::new();
    let mut add = |name: &'static str, args: Vec<&str>| {
        runs.push((name, args.iter().map(|a| a.to_string()).collect()));
    };
    add(
        "synth",
        [&["synth", "--class", "leather", "--index", "12"][..], &small, &["-o", &bdi]].concat(),
    );
    add("fit", [&["fit", "--class", "leather"][..], &fit_small, &["-o", &model]].concat());
    add(
        "fit-material",
        [
            &["fit-material", "--class", "leather"][..],
            &fit_small,
            &["--checkpoints", &ckpt, "--material", "0"],
        ]
        .concat(),
    );
    add(
        "fit-material",
        [
            &["fit-material", "--class", "leather"][..],
            &fit_small,
            &["--checkpoints", &ckpt, "--material", "1"],
        ]
        .concat(),
    );
    add("merge", vec!["merge", &ckpt, "-o", &s("merged.safetensors")]);
    add("model-info", vec!["model-info", &model]);
    add("info", vec!["info", &bdi]);
    add("convert", vec!["convert", &bdi, &s("t.btf"), "--components", "8"]);
    add(
        "texture",
        vec!["texture", &bdi, "--light-index", "0", "--view-index", "0", "-o", &s("t.png")],
    );
    add("abrdf", vec!["abrdf", &bdi, "--texel", "1,2"]);
    add(
        "render",
        vec![
            "render",
            &bdi,
            "--light",
            "30,0",
            "--view",
            "0,0",
            "--pixels",
            "32",
            "-o",
            &s("r.png"),
        ],
    );
    add("sheet", vec!["sheet", &bdi, "-o", &s("sheet.png")]);
    add(
        "sample",
        vec!["sample", "--model", &model, "--strategy", "random", "--budget", "12", "-o", &samples],
    );
    add("plot-samples", vec!["plot-samples", &samples, "-o", &s("plot.png")]);
    add("project", vec!["project", "--model", &model, &bdi]);
    add("measure", vec!["measure", &bdi, "--samples", &samples, "-o", &meas]);
    add(
        "reconstruct",
        vec![
            "reconstruct",
            "--model",
            &model,
            "--samples",
            &samples,
            "--measurements",
            &meas,
            "-o",
            &s("rec.btf"),
        ],
    );
    add(
        "reconstruct",
        vec![
            "reconstruct",
            "--model",
            &model,
            "--samples",
            &samples,
            "--measurements",
            &meas,
            "--tile",
            "0",
            "--tiles",
            "1",
            "-o",
            &tile0,
        ],
    );
    add("assemble", vec!["assemble", &tile0, "-o", &s("joined.btf")]);
    add("eval", vec!["eval", "--model", &model, "--samples", &samples, &bdi]);
    add("compare", vec!["compare", &bdi, &s("joined.btf")]);
    add(
        "slurm-script",
        vec![
            "slurm-script",
            "--dir",
            &s("jobs"),
            "--tiles",
            "3",
            "--",
            "reconstruct",
            "--model",
            &model,
            "--samples",
            &samples,
            "--measurements",
            &meas,
            "-o",
            &s("rec2.btf"),
        ],
    );
    add(
        "demo",
        vec![
            "demo",
            "--preset",
            "tiny",
            "--classes",
            "leather",
            "--no-renderings",
            "-o",
            &s("demo"),
        ],
    );

    // What prints documentation rather than a result, and the viewer's server, which runs
    // until stopped: no JSON there.
    let exempt = ["completions", "man", "view"];
    let covered: Vec<&str> = runs.iter().map(|r| r.0).collect();
    for command in commands() {
        assert!(
            covered.contains(&command.as_str()) || exempt.contains(&command.as_str()),
            "btf {command} is not run with --json here"
        );
    }

    let vocabulary = vocabulary();
    for (name, mut args) in runs {
        // Right after the command's name: `slurm-script` passes everything after `--` on.
        args.insert(1, "--json".into());
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let text = ok(&refs);
        let value: Value = serde_json::from_str(&text)
            .unwrap_or_else(|e| panic!("btf {name} --json printed no JSON ({e}): {text}"));
        let object = value.as_object().unwrap_or_else(|| panic!("btf {name}: not an object"));
        for (key, v) in object {
            if let Some(&(want, nullable)) = vocabulary.get(key.as_str()) {
                assert!(
                    type_ok(v, want) || (nullable && v.is_null()),
                    "btf {name}: \"{key}\" is {v}, a {want} in the vocabulary"
                );
            }
        }
        assert!(angles_are_clean("", &value), "btf {name}: angles with float noise: {text}");
        // A command that writes a file says where.
        if refs.contains(&"-o") {
            assert!(
                object.get("output").is_some_and(Value::is_string),
                "btf {name}: no output key"
            );
        }
    }
}

/// The defaults agree: a material synthesized and a model fitted without naming a sampling
/// are on the same one (the paper's dome), so the projection works on them as they are.
#[test]
fn synth_fit_and_project_agree_on_their_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (material, model) = (p(d, "m.bdi"), p(d, "m.safetensors"));
    ok(&["synth", "--class", "wood", "--size", "6", "-o", &material]);
    ok(&[
        "fit",
        "--class",
        "wood",
        "--size",
        "6",
        "--materials",
        "1",
        "--components",
        "4",
        "--keep",
        "4",
        "-o",
        &model,
    ]);
    let v: Value =
        serde_json::from_str(&ok(&["project", "--model", &model, &material, "--json"])).unwrap();
    let e = v["projection_error"]["log_y"].as_f64().unwrap();
    assert!(e.is_finite() && (0.0..1.0).contains(&e), "{v}");
    let info: Value = serde_json::from_str(&ok(&["model-info", &model, "--json"])).unwrap();
    assert_eq!(info["light_sampling"], "dome151", "{info}");
}
