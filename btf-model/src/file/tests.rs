//! Tests of the model file: round trips, and the errors of files that break its rules.

use btf_core::Sampling;
use ndarray::{Array1, Array2, ShapeBuilder};

use super::*;
use crate::ModelKind;

fn tiny() -> ClusterModel {
    let s = Sampling::regular_hemisphere(1, 3);
    let rows = s.len() * s.len();
    let channels = ModelChannel::ALL.map(|c| {
        let k = 2 + c.index();
        let basis = Array2::from_shape_fn((rows, k).f(), |(i, j)| if i == j { 1.0 } else { 0.0 });
        let sv = Array1::from_iter((0..k).map(|i| (k - i) as f32));
        ChannelModel::new(ModelKind::Abrdf, c, s.clone(), s.clone(), basis, sv).unwrap()
    });
    ClusterModel::new(channels, vec!["a".into()], 16, serde_json::Value::Null).unwrap()
}

/// Rewrites a saved model with one metadata value replaced (tensors unchanged).
fn tampered(path: &Path, changes: &[(&str, &str)]) {
    let model = tiny();
    let mut meta = model.info.to_metadata();
    for (key, value) in changes {
        meta.insert(key.to_string(), value.to_string());
    }
    let mut tensors = Vec::new();
    for m in &model.channels {
        tensors.push((format!("{}.basis", m.channel().name()), Tensor::Matrix(m.basis())));
        tensors.push((
            format!("{}.singular_values", m.channel().name()),
            Tensor::Vector(m.singular_values()),
        ));
    }
    crate::tensors::write(path, tensors, meta).unwrap();
}

#[test]
fn round_trip_and_python_readable_names() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.safetensors");
    let model = tiny();
    model.save(&path).unwrap();
    assert_eq!(ClusterModel::load(&path).unwrap(), model);
    let bytes = std::fs::read(&path).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let mut names = st.names();
    names.sort();
    assert_eq!(
        names,
        [
            "log_y.basis",
            "log_y.singular_values",
            "u_over_y.basis",
            "u_over_y.singular_values",
            "v_over_y.basis",
            "v_over_y.singular_values"
        ]
    );
    assert_eq!(st.tensor("u_over_y.basis").unwrap().shape(), &[16, 3]);
}

/// Damaged numbers are refused on load with an error naming the file and channel.
#[test]
fn models_with_bad_numbers_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.safetensors");
    type Edit = dyn Fn(&mut Array2<f32>, &mut Array1<f32>);
    let edits: [(&str, &Edit); 7] = [
        ("basis value inf at row 1, column 0", &|u, _| u[[1, 0]] = f32::INFINITY),
        ("basis value NaN", &|u, _| u[[3, 1]] = f32::NAN),
        ("singular value 1 is -1", &|_, s| s[1] = -1.0),
        ("singular value 0 is inf", &|_, s| s[0] = f32::INFINITY),
        ("not descending", &|_, s| s[1] = 5.0),
        ("not orthonormal", &|u, _| u.column_mut(1).mapv_inplace(|x| 2.0 * x)),
        ("not orthonormal", &|u, _| u[[5, 0]] = 0.25),
    ];
    for (needle, edit) in edits {
        let model = tiny();
        let mut tensors = Vec::new();
        let mut owned = Vec::new();
        for m in &model.channels {
            let (mut u, mut s) = (m.basis().to_owned(), m.singular_values().to_owned());
            if m.channel() == ModelChannel::UOverY {
                edit(&mut u, &mut s);
            }
            owned.push((m.channel().name(), u, s));
        }
        for (name, u, s) in &owned {
            tensors.push((format!("{name}.basis"), Tensor::Matrix(u.view())));
            tensors.push((format!("{name}.singular_values"), Tensor::Vector(s.view())));
        }
        crate::tensors::write(&path, tensors, model.info.to_metadata()).unwrap();
        match ClusterModel::load(&path).unwrap_err() {
            Error::File { path: p, what } => {
                assert_eq!(p, path);
                assert!(what.starts_with("channel u_over_y: ") && what.contains(needle), "{what}");
            }
            other => panic!("{needle}: expected Error::File, got {other:?}"),
        }
    }
    // An f64-orthonormal basis rounded to f32 passes the stated tolerance.
    let s = Sampling::regular_hemisphere(1, 3);
    let a = Array2::from_shape_fn((16, 12).f(), |(i, j)| ((i * 7 + j * j * 3) % 11) as f64 - 5.0);
    let q = btf_linalg::orthonormalize(a.view()).mapv(|x| x as f32);
    let sv = Array1::from_iter((0..12).map(|i| (12 - i) as f32));
    let m = ChannelModel::new(ModelKind::Abrdf, ModelChannel::LogY, s.clone(), s, q, sv).unwrap();
    validate(&path, &m).unwrap();
    tampered(&path, &[(keys::COLOR_MODEL, "12")]);
    let err = ClusterModel::load(&path).unwrap_err().to_string();
    assert!(err.contains("bad.safetensors") && err.contains("colour model 12"), "{err}");
}

#[test]
fn metadata_that_disagrees_with_the_tensors_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.safetensors");
    for (changes, needle) in [
        (
            &[(keys::COMPONENTS, r#"{"log_y":3,"u_over_y":3,"v_over_y":4}"#)][..],
            "log_y.basis` has shape [16, 2]",
        ),
        (&[(keys::COMPONENTS, r#"{"log_y":2}"#)], "lacks `u_over_y`"),
        (
            &[(keys::KIND, "abtf"), (keys::PATCH, "2")],
            "log_y.basis` has shape [16, 2], but the metadata (Abtf",
        ),
        (&[(keys::PATCH, "2")], "kind `abrdf` with patch 2"),
        (&[(keys::PAIRS, "15")], "15 direction pairs"),
        (&[(keys::FORMAT, "something-else")], "not a sparse-btf model"),
        (&[(keys::FORMAT_VERSION, "2")], "format version 2"),
        (&[(keys::MEAN, "true")], "log_y.mean` is missing"),
        (&[(keys::LIGHTS, "[1,2")], "metadata `lights`"),
        (&[(keys::SAMPLES, "-1")], "metadata `samples`"),
    ] {
        tampered(&path, changes);
        let err = ClusterModel::load(&path).unwrap_err().to_string();
        assert!(err.contains(needle) && err.contains("bad.safetensors"), "{changes:?}: {err}");
        assert!(ModelInfo::read(&path).is_err());
    }
    // A truncated file.
    tiny().save(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 4]).unwrap();
    assert!(ClusterModel::load(&path).is_err());
}
