//! End-to-end runs of the `btf` binary on files written by btf-io: stdout results, JSON
//! field names, exit statuses, the one-line error, and a closed stdout.

mod common;
use common::{btf, ok};

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use btf_io::{Btf, Crop, Format, Limits, ReadOptions, Sampling, WriteOptions};

/// A small RGB BTF (5×4 texels, 7 lights, 4 views) with smooth positive values.
fn sample(dir: &Path) -> (Btf, PathBuf) {
    let (l, v) = (Sampling::regular_hemisphere(1, 6), Sampling::regular_hemisphere(1, 3));
    let mut b = Btf::zeros(5, 4, Btf::rgb_names(), l, v, &Limits::default()).unwrap();
    let n = b.pairs();
    for (i, x) in b.data_mut().iter_mut().enumerate() {
        let (p, t) = (i % n, (i / n) % 20);
        *x = 0.05 + 0.02 * (p % 7) as f32 + 0.01 * t as f32 + 0.1 * (i / (n * 20)) as f32;
    }
    let path = dir.join("sample.bdi");
    btf_io::write(&path, &b, &WriteOptions::new(Format::Bdi)).unwrap();
    (b, path)
}

#[test]
fn info_json_has_the_stable_fields() {
    let dir = tempfile::tempdir().unwrap();
    let (b, path) = sample(dir.path());
    let json: serde_json::Value =
        serde_json::from_str(&ok(&["info", path.to_str().unwrap(), "--json"])).unwrap();
    assert_eq!(json["format"], "bdi");
    assert_eq!((json["width"].as_u64(), json["height"].as_u64()), (Some(5), Some(4)));
    assert_eq!(json["channels"], serde_json::json!(["R", "G", "B"]));
    assert_eq!((json["lights"].as_u64(), json["views"].as_u64()), (Some(7), Some(4)));
    assert!(json["components"].is_null() && json["color_model"].is_null());
    let first = &json["light_directions"][1];
    let [theta, phi] = b.lights().direction(1).degrees();
    assert!(
        (first[0].as_f64().unwrap() - theta).abs() < 1e-4
            && (first[1].as_f64().unwrap() - phi).abs() < 1e-4
    );
    assert_eq!(json["view_directions"].as_array().unwrap().len(), 4);
    assert_eq!(json["metadata"]["cosine"], false);
    let text = ok(&["info", path.to_str().unwrap()]);
    assert!(text.contains("bdi (!BDIF06R2!)") && text.contains("5 × 4"), "{text}");
}

#[test]
fn convert_then_inspect_and_slice() {
    let dir = tempfile::tempdir().unwrap();
    let (_, bdi) = sample(dir.path());
    let dfmf = dir.path().join("m.btf");
    let out = ok(&["convert", bdi.to_str().unwrap(), dfmf.to_str().unwrap(), "--components", "3"]);
    assert!(out.starts_with("wrote ") && out.contains("dfmf"), "{out}");
    let json: serde_json::Value =
        serde_json::from_str(&ok(&["info", dfmf.to_str().unwrap(), "--json"])).unwrap();
    assert_eq!((json["format"].as_str(), json["color_model"].as_i64()), (Some("dfmf"), Some(11)));
    assert_eq!(json["components"], serde_json::json!([3, 3, 3]));

    // Crop to BDI by explicit format, then compare the ABRDF printed with the library's read.
    let crop = dir.path().join("crop.out");
    ok(&[
        "convert",
        dfmf.to_str().unwrap(),
        crop.to_str().unwrap(),
        "--format",
        "bdi",
        "--crop",
        "1,2,3,2",
    ]);
    assert_eq!(btf_io::detect(&crop).unwrap(), Format::Bdi);
    let json: serde_json::Value =
        serde_json::from_str(&ok(&["abrdf", dfmf.to_str().unwrap(), "--texel", "2,3", "--json"]))
            .unwrap();
    let lib = btf_io::read(
        &dfmf,
        &ReadOptions { crop: Some(Crop { x: 2, y: 3, width: 1, height: 1 }), ..Default::default() },
    )
    .unwrap();
    let values = json["values"].as_array().unwrap();
    assert_eq!(values.len(), 4, "indexed [view]");
    assert_eq!(values[0].as_array().unwrap().len(), 7, "then [light]");
    for (v, row) in values.iter().enumerate() {
        for (l, rgb) in row.as_array().unwrap().iter().enumerate() {
            for c in 0..3 {
                // JSON carries the f32 in its shortest round-trip form.
                assert_eq!(rgb[c].as_f64().unwrap() as f32, lib.value(c, 0, 0, l, v));
            }
        }
    }
    let table = ok(&["abrdf", crop.to_str().unwrap(), "--texel", "0,0"]);
    assert_eq!(table.lines().count(), 1 + 28);

    // An unknown output extension needs --format.
    let out = btf(&["convert", bdi.to_str().unwrap(), dir.path().join("x.dat").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn texture_writes_a_png_of_the_texture_size() {
    let dir = tempfile::tempdir().unwrap();
    let (_, bdi) = sample(dir.path());
    let png = dir.path().join("t.png");
    let out = ok(&[
        "texture",
        bdi.to_str().unwrap(),
        "--light",
        "75,-60",
        "--view-index",
        "0",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(
        out.contains("light 6"),
        "lights: pole, then φ = 0, 60, 120, −180, −120, −60 at 75°: {out}"
    );
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (5, 4));
    let out = btf(&[
        "texture",
        bdi.to_str().unwrap(),
        "--light-index",
        "9",
        "--view-index",
        "0",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("light index 9 is out of range"));
}

#[test]
fn errors_are_one_line_with_status_1() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.btf");
    std::fs::write(&bad, b"!DFMF08FCR\x10\x00\x00\x00").unwrap();
    let out = btf(&["info", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.starts_with("error: ") && err.ends_with('\n') && err.lines().count() == 1, "{err}");
    assert!(err.contains("bad.btf") && err.contains("byte 14"), "{err}");
    assert!(out.stdout.is_empty());
    // An I/O error says its cause once.
    let missing = btf(&["info", dir.path().join("none.btf").to_str().unwrap()]);
    assert_eq!(missing.status.code(), Some(1));
    let err = String::from_utf8(missing.stderr).unwrap();
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
    assert!(err.contains("none.btf"), "{err}");
    // A usage error is clap's, status 2.
    let usage = btf(&["info", "--no-such-flag"]);
    assert_eq!(usage.status.code(), Some(2));
}

/// Resources that would hang or exhaust the machine are refused at once.
#[test]
fn absurd_thread_counts_and_special_files_are_refused() {
    let out = btf(&["--threads", "100000", "info", "x.btf"]);
    assert_eq!(out.status.code(), Some(2), "a usage error");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("100000 threads is more than this machine can use"), "{err}");
    assert_eq!(btf(&["--threads", "0", "info", "x.btf"]).status.code(), Some(2));
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.btf");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    for (path, kind) in [(fifo.as_path(), "a FIFO"), (Path::new("/dev/zero"), "a device")] {
        let out = btf(&["info", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(1), "{}", path.display());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&format!("is {kind}, not a regular file")), "{err}");
    }
    // A folder is read as an exr-dir, so one without a manifest says what it lacks.
    let out = btf(&["info", dir.path().to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("manifest.json") && err.contains("needs a manifest.json"), "{err}");
}

/// An output that is one of the inputs is refused, whatever the path says.
#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (_, bdi) = sample(dir.path());
    let before = std::fs::read(&bdi).unwrap();
    let same = dir.path().join(".").join(bdi.file_name().unwrap());
    let out = btf(&["convert", bdi.to_str().unwrap(), same.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("is an input of this run"), "{err}");
    assert_eq!(std::fs::read(&bdi).unwrap(), before);
}

#[test]
fn closed_stdout_ends_quietly() {
    // 151×151 directions: a table of 22801 lines, far more than a pipe buffer holds, so the
    // writes after the reader has gone fail with EPIPE.
    let dir = tempfile::tempdir().unwrap();
    let dome = Sampling::ubo_dome151();
    let mut b = Btf::zeros(1, 1, Btf::rgb_names(), dome.clone(), dome, &Limits::default()).unwrap();
    b.data_mut().fill(0.5);
    let bdi = dir.path().join("dome.bdi");
    btf_io::write(&bdi, &b, &WriteOptions::new(Format::Bdi)).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_btf"))
        .args(["abrdf", bdi.to_str().unwrap(), "--texel", "0,0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn help_texts_have_examples() {
    for verb in ["info", "convert", "texture", "abrdf"] {
        let text = ok(&[verb, "--help"]);
        assert!(
            text.contains("Examples:") && text.contains(&format!("btf {verb}")),
            "{verb}: {text}"
        );
    }
}

/// A model file where a BTF is expected, or a BTF where a model file is, gets a hint
/// naming the command that reads it.
#[test]
fn the_wrong_kind_of_file_gets_a_hint() {
    let dir = tempfile::tempdir().unwrap();
    let (_, bdi) = sample(dir.path());
    // A safetensors file: its header length, then its JSON header.
    let header = br#"{"__metadata__":{"format":"x"}}"#;
    let mut bytes = (header.len() as u64).to_le_bytes().to_vec();
    bytes.extend_from_slice(header);
    let model = dir.path().join("model.safetensors");
    std::fs::write(&model, bytes).unwrap();
    for (args, hint) in [
        (vec!["info", model.to_str().unwrap()], "is a model file, not a BTF; `btf model-info`"),
        (vec!["model-info", bdi.to_str().unwrap()], "is a BTF, not a model file; `btf info`"),
    ] {
        let out = btf(&args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("hint: ") && err.contains(hint), "{err}");
    }
    // A broken BTF is not called a model file.
    let broken = dir.path().join("broken.btf");
    std::fs::write(&broken, b"not a BTF at all").unwrap();
    let out = btf(&["info", broken.to_str().unwrap()]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("hint:"));
}
