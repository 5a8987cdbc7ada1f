//! A model file read from Python with numpy and safetensors, exactly as the README's
//! snippet does. The Python side is installed on first use by `scripts/setup-pyenv.sh`
//! (needs python3 with venv and PyPI access; about 20 s, binary wheels only).

use std::path::PathBuf;
use std::process::Command;

use btf_color::ModelChannel;
use btf_core::Sampling;
use btf_model::{ChannelModel, ClusterModel, LinearModel, ModelKind};
use ndarray::Array1;

use crate::common::*;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn python() -> PathBuf {
    let script = root().join("scripts/setup-pyenv.sh");
    let status = Command::new("bash").arg(&script).status().expect("bash runs");
    assert!(
        status.success(),
        "{} failed ({status}): the Python interop test needs python3 and PyPI",
        script.display()
    );
    std::env::var_os("BTF_PY_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv-py"))
        .join("bin/python")
}

/// The README snippet, plus checks printed as JSON.
const SNIPPET: &str = r#"
import json, sys
import numpy as np
from safetensors import safe_open

path = sys.argv[1]
with safe_open(path, framework="numpy") as f:
    meta = f.metadata()
    basis = {c: f.get_tensor(c + ".basis") for c in ("log_y", "u_over_y", "v_over_y")}
    sv = {c: f.get_tensor(c + ".singular_values") for c in ("log_y", "u_over_y", "v_over_y")}
n_lights = len(json.loads(meta["lights"])["directions"])
n_views = len(json.loads(meta["views"])["directions"])
p = int(meta["patch"])
n = n_lights * n_views
U = basis["log_y"]                        # [p*p*n, k], row = t*n + r
t, l, v = 1, 2, 3                         # texel (dx, dy) = (1, 0), light 2, view 3
row = t * n + v * n_lights + l
print(json.dumps({
    "dtype": str(U.dtype),
    "shapes": {c: list(b.shape) for c, b in basis.items()},
    "k": json.loads(meta["components"]),
    "orthonormality": float(np.abs(U.T.astype(np.float64) @ U - np.eye(U.shape[1])).max()),
    "value": float(U[row, 4]),
    "sv": [float(x) for x in sv["u_over_y"]],
    "materials": json.loads(meta["materials"]),
    "kind": meta["kind"], "patch": p, "pairs": n,
}))
"#;

#[test]
fn model_files_read_in_python_with_numpy() {
    let s = Sampling::regular_hemisphere(1, 4);
    let n = s.len() * s.len();
    let p = 2;
    let rows = p * p * n;
    let channels = ModelChannel::ALL.map(|c| {
        let k = 6 - c.index();
        let d =
            spectrum_matrix(rows, 20, &[5.0, 4.0, 3.0, 2.0, 1.0, 0.5], 0.0, 3 + c.index() as u64);
        let (u, sv) = exact(d.view());
        let basis = cols(u.mapv(|x| x as f32).view(), 0, k);
        let sv: Array1<f32> = sv.iter().take(k).map(|&x| x as f32).collect();
        ChannelModel::new(ModelKind::Abtf { patch: p }, c, s.clone(), s.clone(), basis, sv).unwrap()
    });
    let model = ClusterModel::new(
        channels,
        vec!["gravel01".into(), "gravel02".into()],
        40,
        serde_json::Value::Null,
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.safetensors");
    model.save(&path).unwrap();

    let out = Command::new(python()).arg("-c").arg(SNIPPET).arg(&path).output().unwrap();
    assert!(out.status.success(), "python: {}", String::from_utf8_lossy(&out.stderr));
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(got["dtype"], "float32");
    assert_eq!(
        got["shapes"],
        serde_json::json!({"log_y": [rows, 6], "u_over_y": [rows, 5], "v_over_y": [rows, 4]})
    );
    assert_eq!(got["k"], serde_json::json!({"log_y": 6, "u_over_y": 5, "v_over_y": 4}));
    assert_eq!(got["kind"], "abtf");
    assert_eq!(got["patch"], 2);
    assert_eq!(got["pairs"], n);
    assert_eq!(got["materials"], serde_json::json!(["gravel01", "gravel02"]));
    // f32 columns orthonormal to f32 rounding of a length-`rows` dot product.
    assert!(got["orthonormality"].as_f64().unwrap() < f32_tol(rows));
    // The row index convention, value for value (f32 → f64 is exact).
    let nl = s.len();
    let row = n + 3 * nl + 2;
    let log_y = model.channel(ModelChannel::LogY);
    assert_eq!(got["value"].as_f64().unwrap(), f64::from(log_y.basis()[[row, 4]]));
    let sv: Vec<f64> = model
        .channel(ModelChannel::UOverY)
        .singular_values()
        .iter()
        .map(|&x| f64::from(x))
        .collect();
    assert_eq!(got["sv"], serde_json::json!(sv));
}
