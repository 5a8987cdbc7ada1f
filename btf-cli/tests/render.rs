//! `btf render` end to end: a database material written as BDI, rendered to PNG and EXR.

mod common;
use common::btf;

use std::path::{Path, PathBuf};

use btf_io::{Format, NoProgress, Sampling, WriteOptions};
use btf_synth::{Class, MaterialSpec, SynthOptions};

/// A 16×16 leather of the built-in database at the 81-direction UBO2003 sampling (20 MB).
fn leather(dir: &Path) -> PathBuf {
    let s = Sampling::ubo2003_81();
    let spec = MaterialSpec::new(Class::Leather, 1, 16);
    let options = SynthOptions { subsamples: 1, ..SynthOptions::default() };
    let material = btf_synth::generate(&spec, &s, &s, &options, &NoProgress).unwrap();
    let path = dir.join("leather.bdi");
    btf_io::write(&path, &material, &WriteOptions::new(Format::Bdi)).unwrap();
    path
}

#[test]
fn render_writes_png_and_exr_and_refuses_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let file = leather(dir.path());
    let file = file.to_str().unwrap();
    let png = dir.path().join("sphere.png");
    let out = btf(&[
        "render",
        file,
        "--shape",
        "sphere",
        "--light",
        "45,-45",
        "--view",
        "35,-90",
        "--pixels",
        "64",
        "--tiling",
        "2",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("wrote "));
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 64));
    // The corners are background, the centre of the sphere faces camera and light.
    assert_eq!(img.get_pixel(0, 0).0, [0, 0, 0]);
    assert!(img.get_pixel(32, 30).0.iter().any(|&c| c > 20), "{:?}", img.get_pixel(32, 30));
    // Auto exposure: the 99th percentile of the lit pixels maps to 1, so some saturate.
    assert!(img.pixels().any(|p| p.0.contains(&255)));

    let exr = dir.path().join("cloth.exr");
    let out = btf(&[
        "render",
        file,
        "--shape",
        "cloth",
        "--point-light",
        "1,-1.5,1.5",
        "--view",
        "55,-90",
        "--pixels",
        "48,32",
        "-o",
        exr.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::read(&exr).unwrap();
    assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01], "OpenEXR magic number");

    for (args, says) in [
        (vec!["render", file, "--light", "45,0", "--view", "30,0", "-o", "x.jpg"], ".png or .exr"),
        (vec!["render", file, "--view", "30,0", "-o", "x.png"], "--light"),
        (
            vec![
                "render", file, "--shape", "cube", "--light", "1,2", "--view", "3,4", "-o", "x.png",
            ],
            "cube",
        ),
        (
            vec!["render", file, "--light", "1,2", "--view", "3,4", "--pixels", "0", "-o", "x.png"],
            "1…",
        ),
    ] {
        let out = btf(&args);
        // A format only the run can judge is a runtime error; bad flags are clap's.
        let want = if says == ".png or .exr" { 1 } else { 2 };
        assert_eq!(out.status.code(), Some(want), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
    }
}
