//! `btf fit` and `btf model-info` end to end on the built-in database at a toy size:
//! a sharded fit (one `--material` job per member, then `--merge`) writes the same model
//! file as the one-process fit, byte for byte.

mod common;
use common::{btf, ok};

const TOY: [&str; 12] = [
    "--class",
    "gravel",
    "--size",
    "9",
    "--sampling",
    "hemi2x6",
    "--components",
    "6,4,4",
    "--keep",
    "12",
    "--materials",
    "1-3",
];

fn args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["fit"];
    v.extend_from_slice(&TOY);
    v.extend_from_slice(extra);
    v
}

#[test]
fn sharded_fit_writes_the_same_model_and_model_info_reads_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let (single, sharded, ck) = (d("single.safetensors"), d("sharded.safetensors"), d("ck"));

    let summary = ok(&args(&["-o", &single]));
    assert!(summary.contains("ABTF 3×3 model of 3 materials, 12, 12, 12 components"), "{summary}");
    for i in ["2", "0", "1"] {
        let line = ok(&args(&["--checkpoints", &ck, "--material", i]));
        assert!(line.contains(&format!("material {i} of 3, checkpoints in {ck}")), "{line}");
    }
    assert_eq!(std::fs::read_dir(&ck).unwrap().count(), 9);
    ok(&["fit", "--merge", &ck, "-o", &sharded]);
    // Byte for byte, header and metadata included; and a second one-process fit too.
    assert_eq!(std::fs::read(&single).unwrap(), std::fs::read(&sharded).unwrap());
    let again = d("again.safetensors");
    ok(&args(&["-o", &again]));
    assert_eq!(std::fs::read(&single).unwrap(), std::fs::read(&again).unwrap());

    let json: serde_json::Value =
        serde_json::from_str(&ok(&["model-info", &sharded, "--json"])).unwrap();
    assert_eq!(json["kind"], "abtf");
    assert_eq!(json["patch"], 3);
    assert_eq!(json["channels"], serde_json::json!(["log_y", "u_over_y", "v_over_y"]));
    assert_eq!(json["components"], serde_json::json!([12, 12, 12]));
    assert_eq!(json["materials"], serde_json::json!(["gravel01", "gravel02", "gravel03"]));
    assert_eq!(json["columns"], 27, "3 materials × 3×3 non-overlapping patches");
    let (l, pairs) = (json["lights"].as_u64().unwrap(), json["pairs"].as_u64().unwrap());
    assert_eq!(pairs, l * json["views"].as_u64().unwrap());
    assert_eq!(json["rows"].as_u64().unwrap(), 9 * pairs);
    assert_eq!(json["color_model"], 11);
    assert_eq!(json["fit"]["fitter"]["method"], "randomized_svd");
    assert_eq!(json["light_directions"].as_array().unwrap().len() as u64, l);
    let text = ok(&["model-info", &single]);
    assert!(
        text.contains("ABTF (3×3 patches)") && text.contains("gravel01, gravel02, gravel03"),
        "{text}"
    );

    // A smaller keep at merge time; an ABRDF fit; errors are one line with status 1.
    ok(&["fit", "--merge", &ck, "--keep", "5", "-o", &sharded]);
    let json: serde_json::Value =
        serde_json::from_str(&ok(&["model-info", &sharded, "--json"])).unwrap();
    assert_eq!(json["components"][0], 5);
    ok(&args(&["--kind", "abrdf", "-o", &single]));
    let json: serde_json::Value =
        serde_json::from_str(&ok(&["model-info", &single, "--json"])).unwrap();
    assert_eq!((json["kind"].as_str(), json["columns"].as_u64()), (Some("abrdf"), Some(3 * 81)));
    for bad in [
        vec!["fit", "--merge", dir.path().to_str().unwrap(), "-o", &single],
        args(&["--material", "3", "--checkpoints", &ck]),
        vec!["fit", "--class", "granite", "-o", &single],
        vec!["model-info", &ck],
    ] {
        let out = btf(&bad);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{bad:?}");
        assert!(
            err.starts_with("error: ") && err.trim_end().lines().count() == 1,
            "{bad:?}: {err}"
        );
    }
}

/// Checkpoints of one input are not reused for another: a rerun with another --size is
/// refused naming the checkpoint, and --refit-stale fits the changed materials anew, giving
/// the model a fresh fit gives.
#[test]
fn checkpoints_of_another_input_are_refused_or_refitted() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let ck = d("ck");
    ok(&args(&["--checkpoints", &ck, "--material", "1"]));
    let mut other: Vec<&str> = args(&[]);
    let size = other.iter().position(|&a| a == "--size").unwrap() + 1;
    other[size] = "8";
    let (resumed, fresh) = (d("resumed.safetensors"), d("fresh.safetensors"));
    let mut rerun = other.clone();
    rerun.extend(["--checkpoints", &ck, "-o", &resumed]);
    let out = btf(&rerun);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("0001-gravel02.log_y.safetensors"), "{err}");
    assert!(err.contains("checkpoint of another input") && err.contains("\"size\":9"), "{err}");
    assert!(!std::path::Path::new(&resumed).exists());
    rerun.push("--refit-stale");
    ok(&rerun);
    let mut plain = other.clone();
    plain.extend(["-o", &fresh]);
    ok(&plain);
    assert_eq!(std::fs::read(&resumed).unwrap(), std::fs::read(&fresh).unwrap());
}

/// `--crop` fits a rectangle of every file: the model's columns are the crop's texels, a
/// crop outside a file is one error naming it, and checkpoints of another crop are stale.
#[test]
fn fit_from_files_with_a_crop() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    for i in ["1", "2"] {
        let file = d(&format!("m{i}.btf"));
        ok(&[
            "synth",
            "--class",
            "wood",
            "--index",
            i,
            "--size",
            "10",
            "--sampling",
            "hemi2x6",
            "-o",
            &file,
        ]);
    }
    let (m1, m2, model, ck) = (d("m1.btf"), d("m2.btf"), d("crop.safetensors"), d("ck"));
    let fit = |crop: &str, extra: &[&str]| {
        let mut v = vec!["fit", "--from", &m1, &m2, "--kind", "abrdf", "--components", "5,3,3"];
        v.extend(["--keep", "8", "--crop", crop]);
        v.extend_from_slice(extra);
        btf(&v)
    };
    let out = fit("2,3,6,5", &["--checkpoints", &ck, "-o", &model]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&ok(&["model-info", &model, "--json"])).unwrap();
    assert_eq!(json["columns"], 2 * 6 * 5, "two materials × the crop's 30 texels");

    let out = fit("6,0,6,5", &["-o", &model]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("m1.btf") && err.contains("crop"), "{err}");

    let out = fit("0,0,6,5", &["--checkpoints", &ck, "-o", &model]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("checkpoint of another input"), "{err}");
}
