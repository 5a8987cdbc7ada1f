use super::*;
use ndarray::Axis;

use crate::{Btf, Error, ExrOptions, Limits, Sampling};

fn sample_btf() -> Btf {
    let lights = Sampling::regular_hemisphere(1, 4);
    let views = Sampling::regular_hemisphere(1, 3);
    let mut btf = Btf::zeros(4, 3, Btf::rgb_names(), lights, views, &Limits::default()).unwrap();
    for (i, v) in btf.data_mut().iter_mut().enumerate() {
        *v = 0.25 + (i as f32 * 0.7311).sin() * 0.2 + (i % 5) as f32;
    }
    btf
}

#[test]
fn full_round_trip_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let btf = sample_btf();
    let m = write_exr_dir(dir.path(), &btf, None).unwrap();
    assert_eq!(m.entries.len(), btf.pairs());
    let text = std::fs::read_to_string(dir.path().join(MANIFEST_FILE)).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["format_version"], 1);
    assert_eq!(json["writer"]["tool"], "btf-io");
    assert_eq!(json["writer"]["parameters"]["pixel"], "f32");
    assert_eq!(json["entries"][1]["light_index"], 1);
    let back = read_exr_dir_btf(dir.path(), &Limits::default()).unwrap();
    assert_eq!(back.data(), btf.data());
    assert!(back.lights().same_directions(btf.lights(), 1e-12));
    assert!(back.views().same_directions(btf.views(), 1e-12));
    assert_eq!(back.lights().name(), btf.lights().name());
}

/// The folder a writer would replace: refused unless empty or its own exr-dir, and
/// never touched before the new output is complete.
#[test]
fn folder_outputs_never_destroy_what_they_did_not_write() {
    let root = tempfile::tempdir().unwrap();
    let btf = sample_btf();
    let out = root.path().join("out");
    let refused = |err: Error, needle: &str| match &err {
        Error::Refused { path, what } => {
            assert_eq!(path, &out, "{err}");
            assert!(what.contains(needle), "{err}");
            assert!(err.to_string().contains("out: refused"), "{err}");
        }
        other => panic!("expected Refused, got {other:?}"),
    };
    // An unrelated folder, with or without a manifest of its own.
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("notes.txt"), b"mine").unwrap();
    refused(write_exr_dir(&out, &btf, None).unwrap_err(), "no manifest.json");
    std::fs::write(out.join(MANIFEST_FILE), b"{}").unwrap();
    refused(write_exr_dir(&out, &btf, None).unwrap_err(), "did not write");
    assert_eq!(std::fs::read(out.join(MANIFEST_FILE)).unwrap(), b"{}", "manifest kept");
    std::fs::remove_dir_all(&out).unwrap();
    // A lab's measurement.
    write_exr_dir(&out, &btf, Some(&[(0, 0)])).unwrap();
    let mut lab = read_manifest(&out, &Limits::default()).unwrap();
    lab.writer.as_mut().unwrap().tool = "dome-capture".into();
    std::fs::write(out.join(MANIFEST_FILE), serde_json::to_vec(&lab).unwrap()).unwrap();
    refused(write_exr_dir(&out, &btf, None).unwrap_err(), "\"dome-capture\"");
    lab.writer.as_mut().unwrap().tool = "btf-io".into();
    std::fs::write(out.join(MANIFEST_FILE), serde_json::to_vec(&lab).unwrap()).unwrap();
    // Our own exr-dir with a stranger inside.
    std::fs::write(out.join("extra.exr"), b"x").unwrap();
    refused(write_exr_dir(&out, &btf, None).unwrap_err(), "\"extra.exr\" is not listed");
    std::fs::remove_file(out.join("extra.exr")).unwrap();
    // Our own exr-dir is replaced; a failed rewrite leaves it whole and no temporary.
    let before = read_exr_dir(&out, &Limits::default()).unwrap();
    let err = build_exr_dir(&out, |tmp| {
        std::fs::write(tmp.join("l000_v000.exr"), b"half").unwrap();
        Err::<Manifest, Error>(Error::invalid_parameter("test", "interrupted"))
    })
    .unwrap_err();
    assert!(matches!(err, Error::InvalidParameter { .. }));
    assert_eq!(read_exr_dir(&out, &Limits::default()).unwrap().entries.len(), 1);
    assert_eq!(before.entries.len(), 1);
    assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 1, "temporary left");
    write_exr_dir(&out, &btf, None).unwrap();
    assert_eq!(read_exr_dir_btf(&out, &Limits::default()).unwrap().data(), btf.data());
    assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 1, "old folder left");
    // A file where the folder should go.
    let file = root.path().join("file");
    std::fs::write(&file, b"x").unwrap();
    let err = write_exr_dir(&file, &btf, None).unwrap_err();
    assert!(matches!(&err, Error::Refused { path, .. } if path == &file), "{err}");
}

#[test]
fn subset_reads_as_measured_set_but_not_as_btf() {
    let dir = tempfile::tempdir().unwrap();
    let btf = sample_btf();
    let pairs = [(0, 0), (3, 1), (2, 3)];
    write_exr_dir(dir.path(), &btf, Some(&pairs)).unwrap();
    let set = read_exr_dir(dir.path(), &Limits::default()).unwrap();
    assert_eq!(set.entries.len(), 3);
    for (e, &(l, v)) in set.entries.iter().zip(&pairs) {
        assert!(e.light.angle_to(&btf.lights().direction(l)) < 1e-12);
        assert!(e.view.angle_to(&btf.views().direction(v)) < 1e-12);
        for c in 0..3 {
            assert_eq!(e.image.index_axis(Axis(0), c), btf.texture(c, l, v));
        }
    }
    let err = set.into_btf(&Limits::default()).unwrap_err();
    assert!(err.to_string().contains("not a full light × view product"), "{err}");
}

#[test]
fn lab_manifest_without_indices_is_ordered_by_first_appearance() {
    let dir = tempfile::tempdir().unwrap();
    let btf = sample_btf();
    write_exr_dir(dir.path(), &btf, None).unwrap();
    // Rewrite the manifest as a lab might: no indices, views outer in reverse order.
    let mut m = read_manifest(dir.path(), &Limits::default()).unwrap();
    m.writer = None;
    m.light_sampling = None;
    for e in &mut m.entries {
        e.light_index = None;
        e.view_index = None;
    }
    m.entries.reverse();
    std::fs::write(dir.path().join(MANIFEST_FILE), serde_json::to_vec(&m).unwrap()).unwrap();
    let back = read_exr_dir_btf(dir.path(), &Limits::default()).unwrap();
    let (nl, nv) = (btf.lights().len(), btf.views().len());
    // Reversed: first-appearance index i is original index n−1−i.
    for l in 0..nl {
        assert!(back.lights().direction(l).angle_to(&btf.lights().direction(nl - 1 - l)) < 1e-12);
    }
    for v in 0..nv {
        for l in 0..nl {
            assert_eq!(back.value(1, 2, 1, l, v), btf.value(1, 2, 1, nl - 1 - l, nv - 1 - v));
        }
    }
}

fn assert_invalid_naming(err: Error, file: &str, what: &str) {
    match &err {
        Error::Invalid { path, what: w, .. } => {
            assert!(path.ends_with(file), "{err} should name {file}");
            assert!(w.contains(what), "{err} should say {what:?}");
        }
        _ => panic!("expected Invalid, got {err}"),
    }
}

#[test]
fn bad_folders_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let btf = sample_btf();
    let limits = Limits::default();
    assert_invalid_naming(read_exr_dir(dir.path(), &limits).unwrap_err(), MANIFEST_FILE, "missing");
    write_exr_dir(dir.path(), &btf, None).unwrap();
    let manifest_path = dir.path().join(MANIFEST_FILE);
    let good = std::fs::read_to_string(&manifest_path).unwrap();

    std::fs::remove_file(dir.path().join("l001_v002.exr")).unwrap();
    assert_invalid_naming(
        read_exr_dir(dir.path(), &limits).unwrap_err(),
        "l001_v002.exr",
        "missing",
    );

    // An image of another size.
    let small = btf.crop(0, 0, 2, 3).unwrap();
    crate::write_texture_exr(
        &dir.path().join("l001_v002.exr"),
        &small,
        1,
        2,
        &ExrOptions::default(),
    )
    .unwrap();
    assert_invalid_naming(read_exr_dir(dir.path(), &limits).unwrap_err(), "l001_v002.exr", "2×3");

    // Bad JSON: the offset points at the error.
    std::fs::write(&manifest_path, "{\n  \"format\": \"sparse-btf exr-dir\",\n  oops\n}").unwrap();
    match read_exr_dir(dir.path(), &limits).unwrap_err() {
        Error::Invalid { path, offset, .. } => {
            assert!(path.ends_with(MANIFEST_FILE));
            assert_eq!(offset, 38, "offset of `oops`");
        }
        e => panic!("{e}"),
    }
    let bad_version = good.replace("\"format_version\": 1", "\"format_version\": 7");
    std::fs::write(&manifest_path, bad_version).unwrap();
    assert_invalid_naming(
        read_exr_dir(dir.path(), &limits).unwrap_err(),
        MANIFEST_FILE,
        "format_version 7",
    );
    let escape = good.replace("\"l000_v000.exr\"", "\"../l000_v000.exr\"");
    std::fs::write(&manifest_path, escape).unwrap();
    assert_invalid_naming(
        read_exr_dir(dir.path(), &limits).unwrap_err(),
        MANIFEST_FILE,
        "relative path",
    );
    let wrong_channel = good.replace("\"G\"", "\"Z\"");
    std::fs::write(&manifest_path, wrong_channel).unwrap();
    assert_invalid_naming(
        read_exr_dir(dir.path(), &limits).unwrap_err(),
        "l000_v000.exr",
        "no channel \"Z\"",
    );

    // Limits refuse before reading images (the images need not exist):
    // 5 lights × 4 views = 20 images × 3 channels × 32×32 × 4 bytes = 245760; the
    // manifest itself is ~5 kB.
    let big =
        good.replace("\"width\": 4", "\"width\": 32").replace("\"height\": 3", "\"height\": 32");
    std::fs::write(&manifest_path, big).unwrap();
    std::fs::remove_file(dir.path().join("l001_v002.exr")).unwrap();
    assert!(matches!(
        read_exr_dir(dir.path(), &Limits { max_bytes: 245759 }),
        Err(Error::TooLarge { needed: 245760, .. })
    ));
}

#[test]
fn inconsistent_indices_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let btf = sample_btf();
    write_exr_dir(dir.path(), &btf, None).unwrap();
    let mut m = read_manifest(dir.path(), &Limits::default()).unwrap();
    m.entries[1].light = [40.0, 10.0];
    std::fs::write(dir.path().join(MANIFEST_FILE), serde_json::to_vec(&m).unwrap()).unwrap();
    let set = read_exr_dir(dir.path(), &Limits::default()).unwrap();
    let err = set.product().unwrap_err();
    assert!(err.to_string().contains("light index 1 has different directions"), "{err}");
    m.entries[1].light_index = None;
    std::fs::write(dir.path().join(MANIFEST_FILE), serde_json::to_vec(&m).unwrap()).unwrap();
    let err = read_exr_dir_btf(dir.path(), &Limits::default()).unwrap_err();
    assert!(err.to_string().contains("on every entry or on none"), "{err}");
}
