//! `btf project`, `btf merge` and `btf fit-material` end to end at a toy size, the
//! projection error checked against a direct computation of `‖B − U Uᵀ B‖_F / ‖B‖_F`.

mod common;
use common::{btf, ok};

use std::path::Path;

use btf_color::ModelChannel;
use btf_model::{ClusterModel, LinearModel};
use ndarray::{ArrayView2, ShapeBuilder};

/// `btf fit` of an ABRDF model of gravel at 9×9 texels on 13 directions.
fn fit(members: &str, k: &str, output: &str) {
    ok(&[
        "fit",
        "--class",
        "gravel",
        "--size",
        "9",
        "--sampling",
        "hemi2x6",
        "--kind",
        "abrdf",
        "--components",
        k,
        "--keep",
        k,
        "--materials",
        members,
        "-o",
        output,
    ]);
}

fn projection(model: &str, material: &str) -> serde_json::Value {
    serde_json::from_str(&ok(&["project", "--model", model, material, "--json"])).unwrap()
}

/// The log-Y projection error computed here from the files, without btf-recon.
fn direct_log_y_error(model: &Path, material: &Path) -> f64 {
    let model = ClusterModel::load(model).unwrap();
    let mut full = btf_io::read(material, &btf_io::ReadOptions::default()).unwrap();
    full.encode_model11().unwrap();
    let (m, n) = (full.texels(), full.pairs());
    // Channel 0 is ln(Y + ε); one texel's ABRDF is contiguous: an n×m column-major matrix.
    let b = ArrayView2::from_shape((n, m).f(), &full.data()[..n * m]).unwrap();
    let u = model.channel(ModelChannel::LogY).basis().mapv(f64::from);
    let b = b.mapv(f64::from);
    let residual = &b - &u.dot(&u.t().dot(&b));
    (residual.iter().map(|x| x * x).sum::<f64>() / b.iter().map(|x| x * x).sum::<f64>()).sqrt()
}

#[test]
fn project_merge_and_fit_material() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let material = d("gravel03.bdi");
    ok(&[
        "synth",
        "--class",
        "gravel",
        "--index",
        "3",
        "--size",
        "9",
        "--sampling",
        "hemi2x6",
        "-o",
        &material,
    ]);

    let (a, b, merged) = (d("a.safetensors"), d("b.safetensors"), d("merged.safetensors"));
    fit("1", "4", &a);
    fit("2", "4", &b);

    // btf project against the direct computation. Both sum ~13·81 squares of O(1) values
    // in different orders, f32 products in the CLI: agreement to 1e-4 relative is ample.
    let pa = projection(&a, &material);
    let direct = direct_log_y_error(Path::new(&a), Path::new(&material));
    let cli = pa["projection_error"]["log_y"].as_f64().unwrap();
    assert!(direct > 0.01, "a 4-component model does not represent another material exactly");
    assert!((cli - direct).abs() <= 1e-4 * direct, "btf project {cli} vs direct {direct}");
    for c in ["u_over_y", "v_over_y"] {
        let e = pa["projection_error"][c].as_f64().unwrap();
        assert!(e.is_finite() && (0.0..=1.0).contains(&e), "{c}: {e}");
    }

    // Merging with keep = 4 + 4 keeps both spans, so the merged model represents the
    // material at least as well as either input (up to f32 rounding of the bases).
    let text = ok(&["merge", &a, &b, "--keep", "8", "-o", &merged]);
    assert!(text.contains("ABRDF model of 2 materials, 8, 8, 8 components"), "{text}");
    let info: serde_json::Value =
        serde_json::from_str(&ok(&["model-info", &merged, "--json"])).unwrap();
    assert_eq!(info["materials"], serde_json::json!(["gravel01", "gravel02"]));
    let pm = projection(&merged, &material)["projection_error"]["log_y"].as_f64().unwrap();
    let pb = projection(&b, &material)["projection_error"]["log_y"].as_f64().unwrap();
    assert!(pm <= cli.min(pb) + 1e-5, "merged {pm}, inputs {cli} and {pb}");
    let direct_merged = direct_log_y_error(Path::new(&merged), Path::new(&material));
    assert!((pm - direct_merged).abs() <= 1e-4 * direct_merged);

    // fit-material jobs and `btf merge DIR` give the one-process fit, byte for byte.
    let (single, sharded, ck) = (d("single.safetensors"), d("sharded.safetensors"), d("ck"));
    fit("1-2", "4", &single);
    let job = |i: &str| {
        ok(&[
            "fit-material",
            "--class",
            "gravel",
            "--size",
            "9",
            "--sampling",
            "hemi2x6",
            "--kind",
            "abrdf",
            "--components",
            "4",
            "--keep",
            "4",
            "--materials",
            "1-2",
            "--checkpoints",
            &ck,
            "--material",
            i,
        ])
    };
    job("1");
    job("0");
    ok(&["merge", &ck, "-o", &sharded]);
    let bytes = |p: &str| {
        let v = std::fs::read(p).unwrap();
        let n = u64::from_le_bytes(v[..8].try_into().unwrap()) as usize;
        v[8 + n..].to_vec()
    };
    assert_eq!(bytes(&single), bytes(&sharded));

    // fit-material without its job's material and folder is a usage error (status 2).
    let out = btf(&["fit-material", "--class", "gravel"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--checkpoints <DIR>") && err.contains("--material <I>"), "{err}");

    // Errors: one line, status 1.
    for bad in [
        vec!["merge", a.as_str(), ck.as_str(), "-o", merged.as_str()],
        vec!["project", "--model", a.as_str(), d("missing.bdi").leak()],
    ] {
        let out = btf(&bad);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{bad:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.trim_end().lines().count() == 1,
            "{bad:?}: {err}"
        );
    }
}
