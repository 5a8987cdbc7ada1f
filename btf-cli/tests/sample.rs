//! `btf sample` and `btf plot-samples` end to end on a small saved model.

mod common;
use common::btf;

use std::path::Path;

use btf_color::ModelChannel;
use btf_io::Sampling;
use btf_model::{ChannelModel, ClusterModel, ModelKind};
use ndarray::{Array1, Array2, ShapeBuilder};

/// Orthonormal columns by modified Gram–Schmidt of a deterministic pseudo-random matrix.
fn basis(rows: usize, k: usize, seed: u64) -> Array2<f32> {
    let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let mut a = Array2::<f64>::from_shape_fn((rows, k).f(), |_| next());
    for j in 0..k {
        for i in 0..j {
            let d = a.column(i).dot(&a.column(j));
            let ci = a.column(i).to_owned();
            a.column_mut(j).scaled_add(-d, &ci);
        }
        let n = a.column(j).dot(&a.column(j)).sqrt();
        a.column_mut(j).mapv_inplace(|x| x / n);
    }
    a.mapv(|x| x as f32)
}

fn save_model(path: &Path) {
    let s = Sampling::regular_hemisphere(2, 6);
    let rows = s.len() * s.len();
    let channels = [(ModelChannel::LogY, 10), (ModelChannel::UOverY, 4), (ModelChannel::VOverY, 4)]
        .map(|(c, k)| {
            ChannelModel::new(
                ModelKind::Abrdf,
                c,
                s.clone(),
                s.clone(),
                basis(rows, k, k as u64),
                Array1::ones(k),
            )
            .unwrap()
        });
    ClusterModel::new(channels, vec!["test".into()], 1, serde_json::Value::Null)
        .unwrap()
        .save(path)
        .unwrap();
}

#[test]
fn sample_then_plot() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.safetensors");
    save_model(&model);
    let m = model.to_str().unwrap();
    for (strategy, extra) in [
        ("pmap7", vec![]),
        ("alg1", vec!["--budget", "14", "--steps", "60"]),
        ("product", vec!["--lights", "4", "--views", "4", "--steps", "20"]),
        ("random", vec!["--budget", "14"]),
        ("greedy", vec!["--budget", "14", "--steps", "20"]),
    ] {
        let out_file = dir.path().join(format!("{strategy}.json"));
        let mut args = vec![
            "sample",
            "--model",
            m,
            "--strategy",
            strategy,
            "--seed",
            "3",
            "-o",
            out_file.to_str().unwrap(),
            "--json",
        ];
        args.extend(extra);
        let out = btf(&args);
        assert!(out.status.success(), "{strategy}: {}", String::from_utf8_lossy(&out.stderr));
        let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let file: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out_file).unwrap()).unwrap();
        assert_eq!(file["strategy"], strategy);
        assert_eq!(file["seed"], 3);
        assert_eq!(summary["kappa"], file["kappa"]);
        assert!(file["kappa"].as_f64().unwrap() >= 1.0);
        assert_eq!(
            file["pairs"].as_array().unwrap().len(),
            file["cost"]["pairs"].as_u64().unwrap() as usize
        );
        assert_eq!(
            file["directions"].as_array().unwrap().len(),
            file["pairs"].as_array().unwrap().len()
        );
        assert_eq!(file["model"]["components"], 10);
        if strategy == "product" {
            assert_eq!(
                (file["cost"]["lights"].as_u64(), file["cost"]["cameras"].as_u64()),
                (Some(4), Some(4))
            );
        }
        let png = dir.path().join(format!("{strategy}.png"));
        let out = btf(&["plot-samples", out_file.to_str().unwrap(), "-o", png.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let img = image::open(&png).unwrap();
        assert_eq!((img.width(), img.height()), (1000, 600));
        // Only the file asked for: no SVG beside the PNG.
        assert!(!png.with_extension("svg").exists());
        let svg_path = dir.path().join(format!("{strategy}.svg"));
        let out =
            btf(&["plot-samples", out_file.to_str().unwrap(), "-o", svg_path.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let svg = std::fs::read_to_string(&svg_path).unwrap();
        assert!(svg.contains("cameras (") && svg.contains("θ = 60°"), "a labelled SVG");
    }
    // k = 10 needs 10 pairs: a budget of 9 is refused with the numbers, exit status 1.
    let out =
        btf(&["sample", "--model", m, "--strategy", "alg1", "--budget", "9", "-o", "/dev/null"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("error:") && err.contains("9 pairs") && err.contains("k = 10"),
        "{err}"
    );
    let out = btf(&["sample", "--model", m, "--strategy", "annealing", "-o", "/dev/null"]);
    assert_eq!(out.status.code(), Some(1));
}

/// Outputs that would destroy an input or hold the wrong kind of file are refused before any
/// work, and the model is left as it was: a sample set written onto the model (by name or
/// by extension) and a merge of the model with itself onto itself.
#[test]
fn outputs_onto_the_model_or_of_the_wrong_kind_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.safetensors");
    save_model(&model);
    let before = std::fs::read(&model).unwrap();
    let m = model.to_str().unwrap();
    let other = dir.path().join("set.safetensors");
    for (args, needle) in [
        (vec!["sample", "--model", m, "--strategy", "pmap7", "-o", m], "not a .safetensors file"),
        (
            vec!["sample", "--model", m, "--strategy", "pmap7", "-o", other.to_str().unwrap()],
            "not a .safetensors file",
        ),
        (vec!["merge", m, m, "-o", m], "is an input of this run"),
        (vec!["fit", "--class", "gravel", "-o", "model.json"], "not a .json file"),
    ] {
        let out = btf(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert_eq!(std::fs::read(&model).unwrap(), before);
    assert!(!other.exists());
}
