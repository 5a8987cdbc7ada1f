//! `btf demo` end to end at the tiny preset: the report has its parts, and its numbers are
//! finite and ordered as the method promises.

use std::process::Command;

fn run_demo(out: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_btf"))
        .args(["demo", "--preset", "tiny", "--out"])
        .arg(out)
        .output()
        .expect("btf runs")
}

#[test]
fn tiny_demo_writes_a_complete_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let result = run_demo(&out);
    assert!(
        result.status.success(),
        "btf demo failed: {}",
        String::from_utf8_lossy(&result.stderr)
    );
    let stdout = String::from_utf8_lossy(&result.stdout);
    assert!(
        stdout.contains("gravel") && stdout.contains("cloth"),
        "summary lists the classes:\n{stdout}"
    );

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for section in ["## Table 1", "## Table 2", "## Figures", "## Time and peak memory per stage"] {
        assert!(report.contains(section), "report.md lacks {section}");
    }
    for file in [
        "table1.csv",
        "table2.csv",
        "figures/table2.png",
        "figures/table2.svg",
        "figures/gravel-figure4.png",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }

    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let classes = results["classes"].as_array().unwrap();
    assert_eq!(classes.len(), 2);
    for class in classes {
        let name = class["class"].as_str().unwrap();
        for (proj_key, list_key) in
            [("abrdf_proj", "abrdf_samplings"), ("abtf_proj", "abtf_samplings")]
        {
            let proj = class[proj_key][0].as_f64().unwrap();
            assert!(proj.is_finite() && proj > 0.0, "{name} {proj_key} = {proj}");
            let samplings = class[list_key].as_array().unwrap();
            assert_eq!(samplings.len(), 2, "pmap and optimised");
            for s in samplings {
                let rec = s["reconstruction_error"][0].as_f64().unwrap();
                assert!(rec.is_finite(), "{name} {list_key} {}: {rec}", s["strategy"]);
                for key in ["rgb_error", "psnr_rgb", "psnr_rgb_clamped"] {
                    assert!(s[key].as_f64().unwrap().is_finite(), "{name} {key}: {s}");
                }
                // Clamping to the reference's range only brings values closer to it.
                assert!(s["psnr_rgb_clamped"].as_f64() >= s["psnr_rgb"].as_f64(), "{s}");
                for key in ["out_of_range", "guard_clamped"] {
                    let v = s[key].as_f64().unwrap();
                    assert!((0.0..=1.0).contains(&v), "{name} {key} = {v}");
                }
                // U(Uᵀb) is the best approximation of b in span(U), so no coefficients
                // computed from a subset of b's rows can do better (ABRDF: a theorem per
                // texel; ABTF: per patch, and the blend of the patches keeps the order in
                // practice). The slack covers f32 rounding of two errors near 0.1. The
                // guard's clamping leaves span(U), so this holds where it changed nothing
                // (the raw case is checked in `tiny_demo_sweeps`).
                if s["guard_clamped"].as_f64() == Some(0.0) {
                    assert!(
                        rec >= proj - 1e-6,
                        "{name} {list_key} {}: reconstruction {rec} below projection {proj}",
                        s["strategy"]
                    );
                }
            }
        }
        assert!(!class["stages"].as_array().unwrap().is_empty());
    }

    // A second run reuses the finished classes and writes the same tables.
    let again = run_demo(&out);
    assert!(again.status.success());
    let report_again = std::fs::read_to_string(out.join("report.md")).unwrap();
    let tables = |r: &str| {
        r.split("## Time and peak memory")
            .next()
            .unwrap()
            .split("## Table 1")
            .nth(1)
            .unwrap()
            .to_string()
    };
    assert_eq!(tables(&report), tables(&report_again));
}

/// `--sweeps --raw`: the sample and basis sweeps are in the report, the CSV and the plots,
/// every point of the paper's unguarded method is bounded below by its projection error,
/// and more samples help.
#[test]
fn tiny_demo_sweeps() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let result = Command::new(env!("CARGO_BIN_EXE_btf"))
        .args([
            "demo",
            "--preset",
            "tiny",
            "--classes",
            "gravel",
            "--no-renderings",
            "--sweeps",
            "--raw",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("btf runs");
    assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Sweeps") && report.contains("Samples, ABTF:"), "{report}");
    for file in ["sweeps.csv", "figures/sweep-samples-abtf.png", "figures/sweep-basis-abrdf.svg"] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let class = &results["classes"][0];
    for (model, proj_key) in [("abrdf", "abrdf_proj"), ("abtf", "abtf_proj")] {
        let proj = class[proj_key][0].as_f64().unwrap();
        let points: Vec<(u64, f64)> = class["sweep_samples"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| p["model"] == model)
            .map(|p| (p["pairs"].as_u64().unwrap(), p["log_y"].as_f64().expect("full rank")))
            .collect();
        assert!(points.len() >= 4, "{model}: {points:?}");
        // As in the test above: no subset of rows beats the projection (f32 slack).
        assert!(points.iter().all(|&(_, e)| e >= proj - 1e-6), "{model}: {points:?} vs {proj}");
        // At k/p² pairs MU is square and badly conditioned; at the most pairs it is tall and
        // well conditioned: the error must drop.
        let (first, last) = (points.first().unwrap(), points.last().unwrap());
        assert!(first.0 < last.0 && last.1 < first.1, "{model}: {points:?}");
    }
    let basis = class["sweep_basis"].as_array().unwrap();
    assert!(
        basis.iter().any(|p| p["model"] == "abtf") && basis.iter().any(|p| p["model"] == "abrdf")
    );
}

/// A fresh clone holds only the committed class results (`classes/<class>.json`, no
/// figures, no report): a run into that folder reuses them instead of recomputing, and
/// recomputes one whose result version is not the current one.
#[test]
fn a_run_resumes_from_committed_class_results() {
    let dir = tempfile::tempdir().unwrap();
    let first = dir.path().join("first");
    let args = ["demo", "--preset", "tiny", "--no-renderings"];
    let run = |out: &std::path::Path| {
        Command::new(env!("CARGO_BIN_EXE_btf")).args(args).arg("--out").arg(out).output().unwrap()
    };
    assert!(run(&first).status.success());
    let clone = dir.path().join("clone");
    std::fs::create_dir_all(clone.join("classes")).unwrap();
    for class in ["gravel", "cloth"] {
        let name = format!("classes/{class}.json");
        std::fs::copy(first.join(&name), clone.join(&name)).unwrap();
    }
    // Gravel's record says another revision measured it: the report must say so.
    let gravel_path = clone.join("classes/gravel.json");
    let mut gravel: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&gravel_path).unwrap()).unwrap();
    gravel["git_revision"] = serde_json::json!("0123abc");
    std::fs::write(&gravel_path, serde_json::to_vec(&gravel).unwrap()).unwrap();
    let gravel = std::fs::read(&gravel_path).unwrap();
    // Cloth's record claims another result version: it must be measured again.
    let cloth_path = clone.join("classes/cloth.json");
    let mut cloth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&cloth_path).unwrap()).unwrap();
    cloth["version"] = serde_json::json!(0);
    std::fs::write(&cloth_path, serde_json::to_vec(&cloth).unwrap()).unwrap();

    let again = run(&clone);
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(stderr.contains("gravel: reusing the finished result"), "{stderr}");
    assert!(stderr.contains("an older result version, recomputing"), "{stderr}");
    assert!(stderr.contains("cloth: fitting"), "{stderr}");
    assert!(!stderr.contains("gravel: fitting"), "{stderr}");
    assert_eq!(std::fs::read(clone.join("classes/gravel.json")).unwrap(), gravel);
    let recomputed: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&cloth_path).unwrap()).unwrap();
    assert_eq!(recomputed["version"], serde_json::json!(btf_experiment::CLASS_RESULT_VERSION));
    let report = std::fs::read_to_string(clone.join("report.md")).unwrap();
    assert!(report.contains("- gravel: git 0123abc; machine: "), "{report}");
    assert!(!report.contains("- cloth: git"), "cloth was measured by this run: {report}");
    // The reused class's stages count in the total, this run's time does not include them.
    let stages = |v: &serde_json::Value| -> f64 {
        v["result"]["stages"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["seconds"].as_f64().unwrap())
            .sum()
    };
    let all = stages(&serde_json::from_slice(&gravel).unwrap()) + stages(&recomputed);
    assert!(report.contains(&format!("the classes' stages {all:.0} s in all")), "{all}: {report}");
}

/// A class finished by a `--classes` run is reused by a run of every class (which classes a
/// run covers is no setting of a class's result); one made with another seed is not.
#[test]
fn a_class_from_a_classes_run_is_reused_by_the_full_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_btf"))
            .args(["demo", "--preset", "tiny", "--no-renderings", "--out"])
            .arg(&out)
            .args(extra)
            .output()
            .unwrap()
    };
    for class in ["gravel", "cloth"] {
        let one = run(&["--classes", class]);
        assert!(one.status.success(), "{}", String::from_utf8_lossy(&one.stderr));
    }
    let gravel = std::fs::read(out.join("classes/gravel.json")).unwrap();
    // Cloth's record claims another seed: a setting of its result, so it is measured again.
    let cloth_path = out.join("classes/cloth.json");
    let mut cloth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&cloth_path).unwrap()).unwrap();
    cloth["preset"]["seed"] = serde_json::json!(cloth["preset"]["seed"].as_u64().unwrap() + 1);
    std::fs::write(&cloth_path, serde_json::to_vec(&cloth).unwrap()).unwrap();

    let all = run(&[]);
    assert!(all.status.success(), "{}", String::from_utf8_lossy(&all.stderr));
    let stderr = String::from_utf8_lossy(&all.stderr);
    assert!(stderr.contains("gravel: reusing the finished result"), "{stderr}");
    assert!(!stderr.contains("gravel: fitting"), "{stderr}");
    assert!(stderr.contains("cloth.json: made with other settings, recomputing"), "{stderr}");
    assert_eq!(std::fs::read(out.join("classes/gravel.json")).unwrap(), gravel);
}
