//! `btf convert … --format exr-dir`, exr-dir and UBO2003 zips as `convert` input, and
//! `btf texture … -o OUT.exr`, end to end through the binary.

mod common;
use common::{btf, ok};

use std::io::Write;
use std::path::Path;

use btf_io::{Btf, Format, Limits, ReadOptions, Sampling, WriteOptions};

/// 6×4 texels (non-square), 7 lights, 4 views, smooth positive values; written as BDI
/// (f16 values, so the file's values are what every later step must reproduce).
fn sample(dir: &Path) -> (Btf, std::path::PathBuf) {
    let (l, v) = (Sampling::regular_hemisphere(1, 6), Sampling::regular_hemisphere(1, 3));
    let mut b = Btf::zeros(6, 4, Btf::rgb_names(), l, v, &Limits::default()).unwrap();
    for (i, x) in b.data_mut().iter_mut().enumerate() {
        *x = 0.05 + 0.4 * ((i as f32) * 0.37).sin().abs();
    }
    let path = dir.join("sample.bdi");
    btf_io::write(&path, &b, &WriteOptions::new(Format::Bdi)).unwrap();
    let b = btf_io::read(&path, &ReadOptions::default()).unwrap();
    (b, path)
}

#[test]
fn convert_to_exr_dir_and_back() {
    let dir = tempfile::tempdir().unwrap();
    let (b, bdi) = sample(dir.path());
    let out = dir.path().join("textures");
    let text = ok(&[
        "convert",
        bdi.to_str().unwrap(),
        out.to_str().unwrap(),
        "--format",
        "exr-dir",
        "--crop",
        "1,1,4,3",
    ]);
    assert!(text.contains("28 linear f32 EXR images of 4×3 texels"), "{text}");
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["writer"]["tool"], "btf convert");
    assert_eq!(manifest["writer"]["parameters"]["crop"], serde_json::json!([1, 1, 4, 3]));
    // f32 EXRs hold the BDI's f16 values exactly.
    let back = btf_io::read_exr_dir_btf(&out, &Limits::default()).unwrap();
    assert_eq!(back.data(), b.crop(1, 1, 4, 3).unwrap().data());

    // The folder is also an input: exr-dir → BDI, exact again (f16 values stay f16).
    let again = dir.path().join("again.bdi");
    ok(&["convert", out.to_str().unwrap(), again.to_str().unwrap()]);
    let c = btf_io::read(&again, &ReadOptions::default()).unwrap();
    assert_eq!(c.data(), back.data());
    assert!(c.lights().same_directions(b.lights(), 1e-6));
}

#[test]
fn abrdf_reads_an_exr_dir_as_it_reads_the_bonn_file() {
    let dir = tempfile::tempdir().unwrap();
    let (_, bdi) = sample(dir.path());
    let out = dir.path().join("textures");
    ok(&["convert", bdi.to_str().unwrap(), out.to_str().unwrap(), "--format", "exr-dir"]);
    let abrdf = |file: &std::path::Path| -> serde_json::Value {
        let text = ok(&["abrdf", file.to_str().unwrap(), "--texel", "2,1", "--json"]);
        serde_json::from_str(&text).unwrap()
    };
    let (from_bdi, from_dir) = (abrdf(&bdi), abrdf(&out));
    // f32 EXRs hold the BDI's f16 values exactly: the same values at the same directions.
    assert_eq!(from_dir["values"], from_bdi["values"]);
    for key in ["lights", "views", "light_directions", "view_directions"] {
        assert_eq!(from_dir[key], from_bdi[key], "{key}");
    }
}

#[test]
fn texture_as_exr_is_the_linear_texture() {
    let dir = tempfile::tempdir().unwrap();
    let (b, bdi) = sample(dir.path());
    let exr = dir.path().join("t.exr");
    let text = ok(&[
        "texture",
        bdi.to_str().unwrap(),
        "--light-index",
        "3",
        "--view-index",
        "2",
        "-o",
        exr.to_str().unwrap(),
    ]);
    assert!(text.contains("linear f32"), "{text}");
    let img = btf_io::read_exr_image(&exr, &Limits::default()).unwrap();
    assert_eq!(img.channels, vec!["R", "G", "B"]);
    for c in 0..3 {
        assert_eq!(img.data.index_axis(ndarray::Axis(0), c), b.texture(c, 3, 2));
    }
    let bad = btf(&[
        "texture",
        bdi.to_str().unwrap(),
        "--light-index",
        "0",
        "--view-index",
        "0",
        "-o",
        "x.tif",
    ]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains(".png or .exr"));
}

/// A UBO2003-style zip of 2×2 Radiance images of 4×3 texels at (0°, 0°) and (45°, 90°).
/// The values RGBE stores exactly: red `(128 + 5·i + 7·l + 11·v)/64` at texel `i`
/// (multiples of 1/64 in [2, 4) for the largest channel), green 1, blue 0.5.
fn ubo_zip(dir: &Path) -> std::path::PathBuf {
    let zip_path = dir.join("UBO_TEST.zip");
    let dirs = [(0u16, 0u16), (45, 90)];
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&zip_path).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    for (vi, v) in dirs.iter().enumerate() {
        for (li, l) in dirs.iter().enumerate() {
            let px: Vec<image::Rgb<f32>> = (0..12)
                .map(|i| image::Rgb([(128 + i * 5 + li * 7 + vi * 11) as f32 / 64.0, 1.0, 0.5]))
                .collect();
            let mut bytes = Vec::new();
            image::codecs::hdr::HdrEncoder::new(&mut bytes).encode(&px, 4, 3).unwrap();
            let name = format!("X/tl{:03} pl{:03} tv{:03} pv{:03}.hdr", l.0, l.1, v.0, v.1);
            zip.start_file(name, opts).unwrap();
            zip.write_all(&bytes).unwrap();
        }
    }
    zip.finish().unwrap();
    zip_path
}

#[test]
fn convert_reads_a_ubo2003_archive() {
    let dir = tempfile::tempdir().unwrap();
    let zip_path = ubo_zip(dir.path());
    let out = dir.path().join("from_zip.bdi");
    let text = ok(&["convert", zip_path.to_str().unwrap(), out.to_str().unwrap()]);
    assert!(text.contains("4×3 texels") && text.contains("2×2 directions"), "{text}");
    let b = btf_io::read(&out, &ReadOptions::default()).unwrap();
    // BDI stores f16: values in [2, 4) are multiples of 2⁻⁹ there, so 1/64 steps are exact
    // (the DFMF written from them is the only loss).
    assert_eq!(b.value(0, 1, 2, 1, 0), (128 + 9 * 5 + 7) as f32 / 64.0);
    assert_eq!(b.value(2, 3, 0, 0, 1), 0.5);
    assert!(b.views().direction(1).angle_to(&btf_io::Direction::from_degrees(45.0, 90.0)) < 1e-6);
}

/// `info`, `texture`, `sheet` and `render` take an exr-dir and a UBO2003 zip as they take a
/// Bonn file: the same header facts, the same texture values, and pictures written.
#[test]
fn every_btf_command_reads_every_form() {
    let dir = tempfile::tempdir().unwrap();
    let (b, bdi) = sample(dir.path());
    let folder = dir.path().join("textures");
    ok(&["convert", bdi.to_str().unwrap(), folder.to_str().unwrap(), "--format", "exr-dir"]);
    let zip = ubo_zip(dir.path());
    let info = |file: &Path| -> serde_json::Value {
        serde_json::from_str(&ok(&["info", file.to_str().unwrap(), "--json"])).unwrap()
    };
    let (of_bdi, of_dir, of_zip) = (info(&bdi), info(&folder), info(&zip));
    assert_eq!(
        (of_dir["format"].as_str(), of_zip["format"].as_str()),
        (Some("exr-dir"), Some("ubo2003-hdr"))
    );
    for key in
        ["width", "height", "channels", "lights", "views", "light_directions", "view_directions"]
    {
        assert_eq!(of_dir[key], of_bdi[key], "{key}");
    }
    let keys = |v: &serde_json::Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(&of_dir), keys(&of_bdi));
    assert_eq!(keys(&of_zip), keys(&of_bdi));
    assert_eq!(
        (&of_zip["width"], &of_zip["height"], &of_zip["lights"]),
        (&4.into(), &3.into(), &2.into())
    );
    assert!(ok(&["info", folder.to_str().unwrap()]).contains("format      exr-dir"));

    // The texture at light 3, view 2 (chosen by index and by direction): f32 EXRs hold the
    // BDI's f16 values exactly.
    let [t, p] = b.lights().direction(3).degrees();
    let light = format!("{t},{p}");
    for args in [
        vec!["--light-index", "3", "--view-index", "2"],
        vec!["--light", &light, "--view-index", "2"],
    ] {
        let out = dir.path().join("from_dir.exr");
        let mut cmd = vec!["texture", folder.to_str().unwrap(), "-o", out.to_str().unwrap()];
        cmd.extend(&args);
        ok(&cmd);
        let img = btf_io::read_exr_image(&out, &Limits::default()).unwrap();
        for c in 0..3 {
            assert_eq!(img.data.index_axis(ndarray::Axis(0), c), b.texture(c, 3, 2));
        }
    }
    let out = dir.path().join("from_zip.exr");
    ok(&[
        "texture",
        zip.to_str().unwrap(),
        "--light-index",
        "1",
        "--view-index",
        "1",
        "-o",
        out.to_str().unwrap(),
    ]);
    let img = btf_io::read_exr_image(&out, &Limits::default()).unwrap();
    // Red at texel i = (row 2, column 1) = 9 under light 1, view 1.
    assert_eq!(img.data[[0, 2, 1]], (128 + 9 * 5 + 7 + 11) as f32 / 64.0);
    assert_eq!((img.data[[1, 2, 1]], img.data[[2, 2, 1]]), (1.0, 0.5));

    for input in [&folder, &zip] {
        let sheet = dir.path().join("sheet.png");
        ok(&["sheet", input.to_str().unwrap(), "-o", sheet.to_str().unwrap()]);
        assert!(image::open(&sheet).unwrap().width() > 100);
        let render = dir.path().join("render.png");
        ok(&[
            "render",
            input.to_str().unwrap(),
            "--light",
            "30,0",
            "--view",
            "20,0",
            "--pixels",
            "32",
            "-o",
            render.to_str().unwrap(),
        ]);
        assert_eq!(image::open(&render).unwrap().width(), 32);
    }
}

/// A folder output never costs the user a file: a target holding files this tool did not
/// write (here an unrelated manifest.json and notes) is refused with everything left in
/// place; a folder this tool wrote is replaced whole.
#[test]
fn folder_outputs_refuse_foreign_folders_and_replace_their_own() {
    let dir = tempfile::tempdir().unwrap();
    let (_, bdi) = sample(dir.path());
    let target = dir.path().join("shared");
    std::fs::create_dir(&target).unwrap();
    let foreign = [("manifest.json", "{\"project\": \"someone else's\"}"), ("notes.txt", "keep")];
    for (name, text) in foreign {
        std::fs::write(target.join(name), text).unwrap();
    }
    let convert = |out: &Path| {
        btf(&["convert", bdi.to_str().unwrap(), out.to_str().unwrap(), "--format", "exr-dir"])
    };
    let out = convert(&target);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("shared") && err.contains("refused"), "{err}");
    for (name, text) in foreign {
        assert_eq!(std::fs::read_to_string(target.join(name)).unwrap(), text);
    }
    assert_eq!(std::fs::read_dir(&target).unwrap().count(), 2, "nothing added");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2, "no temporary left beside it");

    let own = dir.path().join("own");
    assert!(convert(&own).status.success());
    std::fs::write(own.join("l000_v000.exr"), b"damaged").unwrap();
    assert!(convert(&own).status.success(), "its own exr-dir is replaced");
    assert_ne!(std::fs::read(own.join("l000_v000.exr")).unwrap(), b"damaged");
}

/// SIGTERM in the middle of a write removes the temporaries and leaves the previous output
/// as it was (exit status 130).
#[cfg(unix)]
#[test]
fn a_terminated_write_leaves_no_temporaries_and_the_old_output() {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.bdi");
    ok(&[
        "synth",
        "--class",
        "wood",
        "--size",
        "48",
        "--sampling",
        "hemi3x12",
        "-o",
        big.to_str().unwrap(),
    ]);
    let target = dir.path().join("out.btf");
    std::fs::write(&target, b"the previous output").unwrap();
    let temporaries = || -> Vec<String> {
        std::fs::read_dir(dir.path())
            .unwrap()
            .filter_map(|e| e.unwrap().file_name().into_string().ok())
            .filter(|n| n.contains(".btf-tmp-"))
            .collect()
    };
    // Catching the process mid-write depends on timing: try a few times.
    let mut caught = false;
    for _ in 0..5 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_btf"))
            .args(["convert", big.to_str().unwrap(), target.to_str().unwrap(), "--format", "bdi"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        while temporaries().is_empty() && start.elapsed() < Duration::from_secs(60) {
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        if !temporaries().is_empty() {
            let pid = child.id().to_string();
            assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success());
            let status = child.wait().unwrap();
            if status.code() == Some(130) {
                caught = true;
                assert!(temporaries().is_empty(), "{:?}", temporaries());
                assert_eq!(std::fs::read(&target).unwrap(), b"the previous output");
                break;
            }
        } else {
            child.wait().unwrap();
        }
        std::fs::write(&target, b"the previous output").unwrap();
    }
    assert!(caught, "the write was never caught in the middle");
}
