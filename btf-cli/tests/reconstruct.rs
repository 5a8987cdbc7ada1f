//! `btf measure`, `btf reconstruct` and `btf eval` end to end on a tiny fitted model.

mod common;
use common::{btf, ok};

use std::path::Path;

fn p(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

/// What the tests start from: cluster models of leather and wood (ABTF, 9×9 texels on
/// `hemi2x6`, fitted on the members `materials`) in `d/models`, the held-out leather12 and
/// a random 12-pair sample set.
struct Setup {
    leather: String,
    models: String,
    test: String,
    samples: String,
}

fn setup(d: &Path, materials: &str) -> Setup {
    let models = d.join("models");
    std::fs::create_dir(&models).unwrap();
    for class in ["leather", "wood"] {
        let out = p(&models, &format!("{class}.safetensors"));
        ok(&[
            "fit",
            "--class",
            class,
            "--size",
            "9",
            "--sampling",
            "hemi2x6",
            "--components",
            "8,4,4",
            "--keep",
            "24",
            "--materials",
            materials,
            "-o",
            &out,
        ]);
    }
    let leather = p(&models, "leather.safetensors");
    let test = p(d, "leather12.bdi");
    ok(&[
        "synth",
        "--class",
        "leather",
        "--index",
        "12",
        "--size",
        "9",
        "--sampling",
        "hemi2x6",
        "-o",
        &test,
    ]);
    let samples = p(d, "s.json");
    ok(&["sample", "--model", &leather, "--strategy", "random", "--budget", "12", "-o", &samples]);
    Setup { leather, models: models.display().to_string(), test, samples }
}

/// Two cluster models, a held-out material, a sample set; then measure → reconstruct
/// (one model, a folder of two with the choice, ridge) → eval (JSON keys), and the
/// errors a lab meets: an image at a direction the model does not know, a missing pair.
#[test]
fn measure_reconstruct_eval() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let Setup { leather, models, test, samples } = setup(d, "1-4");
    let meas = p(d, "meas");
    let text = ok(&[
        "measure",
        &test,
        "--samples",
        &samples,
        "--noise",
        "1e-6,1e-5",
        "--seed",
        "1",
        "-o",
        &meas,
    ]);
    assert!(text.contains("wrote 12 images"), "{text}");
    assert!(Path::new(&meas).join("manifest.json").is_file());

    let rec = p(d, "rec.bdi");
    let text = ok(&[
        "reconstruct",
        "--model",
        &leather,
        "--samples",
        &samples,
        "--measurements",
        &meas,
        "-o",
        &rec,
    ]);
    assert!(text.contains("rank 24/24"), "{text}");
    let back = btf_io::read(Path::new(&rec), &btf_io::ReadOptions::default()).unwrap();
    assert_eq!((back.width(), back.height(), back.pairs()), (9, 9, 121));

    let models_dir = models.clone();
    let json = ok(&[
        "reconstruct",
        "--models",
        &models_dir,
        "--samples",
        &samples,
        "--measurements",
        &meas,
        "--ridge",
        "auto",
        "--json",
        "-o",
        &rec,
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v["model"].as_str().unwrap().ends_with("leather.safetensors"), "{v}");
    assert_eq!(v["model_scores"].as_array().unwrap().len(), 2);
    assert!(v["solves"][0]["solve"]["relative_lambda"].is_number(), "{v}");

    let err_png = p(d, "err.png");
    let json = ok(&[
        "eval",
        "--model",
        &leather,
        "--samples",
        &samples,
        &test,
        "--json",
        "--error-image",
        "0,0",
        "-o",
        &err_png,
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    for key in ["projection_error", "reconstruction_error"] {
        for ch in ["log_y", "u_over_y", "v_over_y"] {
            let e = v[key][ch].as_f64().unwrap_or(f64::NAN);
            assert!(e.is_finite() && e >= 0.0, "{key}.{ch} in {v}");
        }
    }
    for key in ["rgb_error", "psnr_rgb", "psnr_rgb_clamped", "out_of_range", "seconds"] {
        assert!(v[key].is_number(), "{key} in {v}");
    }
    assert_eq!(v["guard"]["mode"], "training", "{v}");
    assert!(v["guard"]["bounds"][0][1].is_number() && v["guard"]["clamped"][0].is_number());
    // The 9×9-texel map, enlarged to at least 256 pixels, with its colour bar beside it.
    let err_img = image::open(&err_png).unwrap();
    let (w, h) = (err_img.width(), err_img.height());
    assert!(h >= 256 && w > h, "{w}×{h}");
    // The raw solution is unguarded, and as the best approximation in span(U), the
    // projection bounds it from below.
    let raw: serde_json::Value = serde_json::from_str(&ok(&[
        "eval",
        "--model",
        &leather,
        "--samples",
        &samples,
        &test,
        "--raw",
        "--json",
    ]))
    .unwrap();
    assert_eq!(raw["guard"]["mode"], "off");
    assert_eq!(raw["guard"]["clamped"], serde_json::json!([0, 0, 0]));
    assert!(
        raw["reconstruction_error"]["log_y"].as_f64() >= raw["projection_error"]["log_y"].as_f64()
    );
    let table = ok(&["eval", "--model", &leather, "--samples", &samples, &test]);
    assert!(table.contains("projection") && table.contains("linear RGB"), "{table}");
    assert!(table.contains("guard (training range)"), "{table}");

    // A lab image 5° off every sampled light: the error names the file.
    let manifest_path = Path::new(&meas).join("manifest.json");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&manifest_path).unwrap()).unwrap();
    let file = manifest["entries"][3]["file"].as_str().unwrap().to_string();
    let theta = manifest["entries"][3]["light"][0].as_f64().unwrap();
    manifest["entries"][3]["light"][0] = (theta + 5.0).into();
    std::fs::write(&manifest_path, serde_json::to_string(&manifest).unwrap()).unwrap();
    let out = btf(&[
        "reconstruct",
        "--model",
        &leather,
        "--samples",
        &samples,
        "--measurements",
        &meas,
        "-o",
        &rec,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains(&file) && stderr.contains("tolerance"),
        "{stderr}"
    );
    // The same image dropped from the manifest: a sample-set pair was not measured.
    manifest["entries"].as_array_mut().unwrap().remove(3);
    std::fs::write(&manifest_path, serde_json::to_string(&manifest).unwrap()).unwrap();
    let out = btf(&[
        "reconstruct",
        "--model",
        &leather,
        "--samples",
        &samples,
        "--measurements",
        &meas,
        "-o",
        &rec,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && stderr.contains("was not measured"), "{stderr}");

    // A sample set whose stored directions contradict the sampling (chosen on another dome
    // with the same number of directions): refused by every command that reads one.
    let mut set: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&samples).unwrap()).unwrap();
    let theta = set["directions"][2]["view"][0].as_f64().unwrap();
    set["directions"][2]["view"][0] = (theta + 5.0).into();
    let bad = p(d, "other-dome.json");
    std::fs::write(&bad, serde_json::to_string(&set).unwrap()).unwrap();
    let meas2 = p(d, "meas2");
    for args in [
        vec!["eval", "--model", &leather, "--samples", &bad, &test],
        vec![
            "reconstruct",
            "--model",
            &leather,
            "--samples",
            &bad,
            "--measurements",
            &meas,
            "-o",
            &rec,
        ],
        vec!["measure", &test, "--samples", &bad, "-o", &meas2],
    ] {
        let out = btf(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.contains("other-dome.json") && stderr.contains("belongs to other directions"),
            "{args:?}: {stderr}"
        );
    }
    assert!(!Path::new(&meas2).exists());
}

/// A reconstruction split into tiles (`--tile I --tiles N`, each on one thread) and joined
/// with `btf assemble` in another order is byte for byte the one-process file (on two
/// threads), as DFMF and as BDI, with the paper's pseudo-inverse and with a folder of
/// models and cross-validated ridge; a missing, repeated or foreign tile is refused,
/// naming it, and nothing is written.
#[test]
fn tiles_join_to_the_one_process_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let Setup { leather, models, test, samples } = setup(d, "1-3");
    let meas = p(d, "meas");
    ok(&["measure", &test, "--samples", &samples, "-o", &meas]);
    let models_dir = models.clone();

    let plain: Vec<&str> = vec!["--model", &leather];
    let chosen: Vec<&str> = vec!["--models", &models_dir, "--ridge", "auto"];
    let mut first_tiles = Vec::new();
    for (label, choice) in [("plain", &plain), ("chosen", &chosen)] {
        let base = |extra: &[&str]| -> Vec<String> {
            let mut v: Vec<String> =
                ["reconstruct", "--samples", &samples, "--measurements", &meas]
                    .iter()
                    .map(|s| s.to_string())
                    .collect();
            v.extend(choice.iter().map(|s| s.to_string()));
            v.extend(extra.iter().map(|s| s.to_string()));
            v
        };
        let run = |args: Vec<String>| ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
        let tiles: Vec<String> = (0..4).map(|i| p(d, &format!("{label}-{i}.tile"))).collect();
        for (i, tile) in tiles.iter().enumerate() {
            let mut args = vec!["--threads".to_string(), "1".to_string()];
            args.extend(base(&["--tile", &i.to_string(), "--tiles", "4", "-o", tile]));
            let text = run(args);
            assert!(text.contains(&format!("wrote tile {i} of 4")), "{text}");
        }
        for ext in ["btf", "bdi"] {
            let whole = p(d, &format!("{label}-whole.{ext}"));
            let mut args = vec!["--threads".to_string(), "2".to_string()];
            args.extend(base(&["-o", &whole]));
            run(args);
            let joined = p(d, &format!("{label}-joined.{ext}"));
            let text = ok(&["assemble", &tiles[3], &tiles[1], &tiles[0], &tiles[2], "-o", &joined]);
            assert!(text.contains("from 4 tiles"), "{text}");
            assert!(
                std::fs::read(&whole).unwrap() == std::fs::read(&joined).unwrap(),
                "{label}: the assembled {ext} differs from the one-process file"
            );
        }
        first_tiles.push(tiles);
    }

    let refused = |args: &[&str], want: &[&str]| {
        let out = btf(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        for w in want {
            assert!(stderr.contains(w), "{args:?}: {stderr} lacks {w:?}");
        }
    };
    let t = &first_tiles[0];
    let out = p(d, "bad.btf");
    refused(
        &["assemble", &t[0], &t[1], &t[3], "-o", &out],
        &["tile 2 of 4 (rows 4..6) is missing"],
    );
    refused(
        &["assemble", &t[0], &t[1], &t[1], &t[2], &t[3], "-o", &out],
        &["plain-1.tile: is tile 1 of 4, as"],
    );
    let other = &first_tiles[1][2];
    refused(
        &["assemble", &t[0], &t[1], other, &t[3], "-o", &out],
        &["chosen-2.tile: belongs to another reconstruction"],
    );
    assert!(!Path::new(&out).exists());
    let tile_args = |i: &str, n: &str, o: &str| -> Vec<String> {
        [
            "reconstruct",
            "--model",
            &leather,
            "--samples",
            &samples,
            "--measurements",
            &meas,
            "--tile",
            i,
            "--tiles",
            n,
            "-o",
            o,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let x = p(d, "x.tile");
    let args = tile_args("4", "4", &x);
    refused(&args.iter().map(String::as_str).collect::<Vec<_>>(), &["tile 4 of 4"]);
    let args = tile_args("0", "10", &x);
    refused(&args.iter().map(String::as_str).collect::<Vec<_>>(), &["texture of 9 rows"]);
    let args = tile_args("0", "2", &out);
    refused(&args.iter().map(String::as_str).collect::<Vec<_>>(), &["bad.btf: refused", ".tile"]);
    let usage = btf(&[
        "reconstruct",
        "--model",
        &leather,
        "--samples",
        &samples,
        "--measurements",
        &meas,
        "--tile",
        "0",
        "-o",
        &x,
    ]);
    assert_eq!(usage.status.code(), Some(2));
    assert!(!Path::new(&x).exists());
}
