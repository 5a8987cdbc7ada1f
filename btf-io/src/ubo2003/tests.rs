use super::*;

use std::fs::File;
use std::io::Write;

use super::decode::{HdrOrientation, normalise_hdr, reorient};
use crate::Direction;

const LIGHTS: [(u16, u16); 3] = [(0, 0), (30, 0), (30, 90)];
const VIEWS: [(u16, u16); 2] = [(0, 0), (45, 180)];
const W: usize = 16;
const H: usize = 8;

fn name(l: (u16, u16), v: (u16, u16), ext: &str) -> String {
    format!("MAT/tl{:03} pl{:03} tv{:03} pv{:03}.{ext}", l.0, l.1, v.0, v.1)
}

/// Smooth 8-bit content, distinct per (light, view), row and column (W ≠ H catches a
/// transposition): a gentle ramp JPEG keeps to within a few levels at quality 100.
fn ldr_truth(li: usize, vi: usize, c: usize, x: usize, y: usize) -> u8 {
    (20 + 30 * c + 6 * x + 4 * y + 5 * (vi * LIGHTS.len() + li)) as u8
}

/// Values exactly representable in RGBE with the shared exponent 2 (max channel in
/// [2, 4), all multiples of 1/64), so the HDR round trip is exact.
fn hdr_truth(li: usize, vi: usize, c: usize, x: usize, y: usize) -> f32 {
    let p = vi * LIGHTS.len() + li;
    match c {
        0 => (128 + (7 * x + 3 * y + 5 * p) % 128) as f32 / 64.0,
        1 => ((11 * (x + y) + 13 * p) % 256) as f32 / 64.0,
        _ => ((x * y + p) % 200) as f32 / 64.0,
    }
}

fn jpeg(li: usize, vi: usize) -> Vec<u8> {
    let mut rgb = Vec::new();
    for y in 0..H {
        for x in 0..W {
            rgb.extend((0..3).map(|c| ldr_truth(li, vi, c, x, y)));
        }
    }
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 100)
        .encode(&rgb, W as u32, H as u32, image::ExtendedColorType::Rgb8)
        .unwrap();
    out
}

fn hdr(li: usize, vi: usize, transposed: bool) -> Vec<u8> {
    let px = |x, y| image::Rgb([0, 1, 2].map(|c| hdr_truth(li, vi, c, x, y)));
    let mut pixels = Vec::new();
    let mut out = Vec::new();
    if transposed {
        // ATRIUM's `+X W -Y H`: scan line i is column x = i, pixel j is row y = j.
        for x in 0..W {
            for y in 0..H {
                pixels.push(px(x, y));
            }
        }
        image::codecs::hdr::HdrEncoder::new(&mut out).encode(&pixels, H, W).unwrap();
        let std_line = format!("-Y {W} +X {H}\n");
        let at = out.windows(std_line.len()).position(|w| w == std_line.as_bytes()).unwrap();
        out.splice(at..at + std_line.len(), format!("+X {W} -Y {H}\n").bytes());
    } else {
        for y in 0..H {
            for x in 0..W {
                pixels.push(px(x, y));
            }
        }
        image::codecs::hdr::HdrEncoder::new(&mut out).encode(&pixels, W, H).unwrap();
    }
    out
}

/// Writes a zip of `members` in the given order (plus a folder and a read-me to ignore).
fn archive(dir: &Path, file: &str, members: &[(String, Vec<u8>)]) -> std::path::PathBuf {
    let path = dir.join(file);
    let mut zip = zip::ZipWriter::new(File::create(&path).unwrap());
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.add_directory("MAT/", opts).unwrap();
    zip.start_file("MAT/readme.txt", opts).unwrap();
    zip.write_all(b"not an image").unwrap();
    for (name, bytes) in members {
        zip.start_file(name.as_str(), opts).unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
    path
}

/// A tiny archive whose directory declares members of about 4 GiB each (the largest a
/// zip without zip64 can say): refused against the limit before anything is reserved,
/// naming the file and the member.
#[test]
fn declared_member_sizes_are_checked_before_allocation() {
    let dir = tempfile::tempdir().unwrap();
    let path = archive(
        dir.path(),
        "bomb.zip",
        &members(|l, v| (name(LIGHTS[l], VIEWS[v], "jpg"), jpeg(l, v))),
    );
    let mut bytes = std::fs::read(&path).unwrap();
    let declared = 0xFFFF_0000u32;
    // Uncompressed size: +22 in a local header (PK 3 4), +24 in a central one (PK 1 2).
    for (sig, at) in [(b"PK\x03\x04", 22), (b"PK\x01\x02", 24)] {
        let starts: Vec<usize> =
            bytes.windows(4).enumerate().filter(|(_, w)| w == sig).map(|(i, _)| i).collect();
        for i in starts {
            bytes[i + at..i + at + 4].copy_from_slice(&declared.to_le_bytes());
        }
    }
    std::fs::write(&path, &bytes).unwrap();
    assert!(bytes.len() < 64 << 10);
    let options = Ubo2003Options { limits: Limits { max_bytes: 1 << 30 }, ..Default::default() };
    for err in [
        read_ubo2003(&path, &options).unwrap_err(),
        inspect_ubo2003(&path, &options.limits).unwrap_err(),
    ] {
        match &err {
            Error::TooLarge { context, needed, limit } => {
                assert_eq!((*needed, *limit), (u64::from(declared), 1 << 30));
                assert!(context.contains("bomb.zip member") && context.contains(".jpg"), "{err}");
            }
            other => panic!("expected TooLarge, got {other:?}"),
        }
        assert!(err.to_string().contains("--crop"), "{err}");
    }
}

/// All pairs, views outer, in a scrambled order (the reader must not rely on order).
fn members(make: impl Fn(usize, usize) -> (String, Vec<u8>)) -> Vec<(String, Vec<u8>)> {
    let mut all: Vec<_> = (0..VIEWS.len())
        .flat_map(|v| (0..LIGHTS.len()).map(move |l| (l, v)))
        .map(|(l, v)| make(l, v))
        .collect();
    all.reverse();
    all.swap(1, 4);
    all
}

fn assert_directions(btf: &Btf) {
    assert_eq!(btf.lights().len(), 3);
    assert_eq!(btf.views().len(), 2);
    for (i, &(t, p)) in LIGHTS.iter().enumerate() {
        assert!(
            btf.lights().direction(i).angle_to(&Direction::from_degrees(t as f64, p as f64))
                < 1e-12
        );
    }
    for (i, &(t, p)) in VIEWS.iter().enumerate() {
        assert!(
            btf.views().direction(i).angle_to(&Direction::from_degrees(t as f64, p as f64)) < 1e-12
        );
    }
}

#[test]
fn jpeg_archive_reads_with_directions_from_names() {
    let dir = tempfile::tempdir().unwrap();
    let path = archive(
        dir.path(),
        "ubo.zip",
        &members(|l, v| (name(LIGHTS[l], VIEWS[v], "jpg"), jpeg(l, v))),
    );
    let btf = read_ubo2003(&path, &Ubo2003Options::default()).unwrap();
    assert_eq!((btf.width(), btf.height()), (W, H));
    assert_directions(&btf);
    let info = inspect_ubo2003(&path, &Limits::default()).unwrap();
    assert_eq!((info.kind, info.width, info.height), (Ubo2003Kind::Jpeg, W, H));
    assert!(info.lights.same_directions(btf.lights(), 0.0));
    // JPEG at quality 100 (all-ones quantisation tables) on a linear ramp: only the
    // rounding of the DCT, of YCbCr and of the 4:2:0 chroma upsampling remain, a level
    // or so (measured max 1 level); neighbouring pairs differ by 5 levels, so an image
    // filed under the wrong pair cannot pass 2 levels.
    let tol = 2.0 / 255.0;
    let mut worst = 0.0f32;
    for (li, vi, c, x, y) in itertools_product() {
        let want = ldr_truth(li, vi, c, x, y) as f32 / 255.0;
        let got = btf.value(c, x, y, li, vi);
        worst = worst.max((got - want).abs());
        assert!((got - want).abs() <= tol, "l{li} v{vi} c{c} ({x},{y}): {got} vs {want}");
    }
    log::debug!("worst JPEG error {}", worst * 255.0);

    // sRGB decoding maps each 8-bit level through the curve (same JPEG decode).
    let srgb = read_ubo2003(&path, &Ubo2003Options { srgb: true, ..Default::default() }).unwrap();
    let lut: [f32; 256] = std::array::from_fn(|v| btf_color::srgb_decode(v as f32 / 255.0));
    for (a, b) in btf.data().iter().zip(srgb.data()) {
        assert_eq!(lut[(a * 255.0).round() as usize], *b);
    }

    // A crop on read equals the crop of the full read.
    let crop = Crop { x: 3, y: 2, width: 5, height: 4 };
    let part =
        read_ubo2003(&path, &Ubo2003Options { crop: Some(crop), ..Default::default() }).unwrap();
    assert_eq!(part.data(), btf.crop(3, 2, 5, 4).unwrap().data());
    let outside = Crop { x: 14, y: 0, width: 5, height: 1 };
    assert!(
        read_ubo2003(&path, &Ubo2003Options { crop: Some(outside), ..Default::default() }).is_err()
    );
}

fn itertools_product() -> impl Iterator<Item = (usize, usize, usize, usize, usize)> {
    (0..LIGHTS.len()).flat_map(|l| {
        (0..VIEWS.len()).flat_map(move |v| {
            (0..3).flat_map(move |c| (0..H).flat_map(move |y| (0..W).map(move |x| (l, v, c, x, y))))
        })
    })
}

#[test]
fn hdr_archive_is_exact_in_both_orientations() {
    let dir = tempfile::tempdir().unwrap();
    for transposed in [false, true] {
        let path = archive(
            dir.path(),
            "atrium.zip",
            &members(|l, v| (name(LIGHTS[l], VIEWS[v], "hdr"), hdr(l, v, transposed))),
        );
        let btf = read_ubo2003(&path, &Ubo2003Options::default()).unwrap();
        assert_eq!((btf.width(), btf.height()), (W, H), "transposed {transposed}");
        assert_directions(&btf);
        for (li, vi, c, x, y) in itertools_product() {
            assert_eq!(
                btf.value(c, x, y, li, vi),
                hdr_truth(li, vi, c, x, y),
                "transposed {transposed}"
            );
        }
    }
}

fn assert_invalid(err: Error, what: &str) {
    assert!(
        matches!(&err, Error::Invalid { what: w, .. } if w.contains(what)),
        "{err} should say {what:?}"
    );
}

#[test]
fn bad_archives_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let all = members(|l, v| (name(LIGHTS[l], VIEWS[v], "jpg"), jpeg(l, v)));
    let opts = Ubo2003Options::default();

    // One pair missing: not a product; the message names it.
    let missing: Vec<_> =
        all.iter().filter(|(n, _)| !n.contains("tl030 pl090 tv045")).cloned().collect();
    let path = archive(dir.path(), "a.zip", &missing);
    assert_invalid(read_ubo2003(&path, &opts).unwrap_err(), "tl030 pl090 tv045 pv180 is missing");

    // The same directions twice (in two folders).
    let mut twice = all.clone();
    twice.push((format!("OTHER/{}", &all[0].0[4..]), all[0].1.clone()));
    let path = archive(dir.path(), "b.zip", &twice);
    assert_invalid(read_ubo2003(&path, &opts).unwrap_err(), "have the same directions");

    // Mixed JPEG and HDR.
    let mut mixed = all.clone();
    mixed[2] = (mixed[2].0.replace(".jpg", ".hdr"), hdr(0, 0, false));
    let path = archive(dir.path(), "c.zip", &mixed);
    assert_invalid(read_ubo2003(&path, &opts).unwrap_err(), "mixes");

    // One image of another size; one corrupt image: errors name the member.
    let mut sizes = all.clone();
    let mut small = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut small, 90)
        .encode(&[128u8; 4 * 4 * 3], 4, 4, image::ExtendedColorType::Rgb8)
        .unwrap();
    sizes[3].1 = small;
    let path = archive(dir.path(), "d.zip", &sizes);
    let member = format!("{:?}", sizes[3].0);
    let err = read_ubo2003(&path, &opts).unwrap_err();
    assert!(err.to_string().contains(&member), "{err}");
    let mut corrupt = all.clone();
    corrupt[4].1.truncate(40);
    let path = archive(dir.path(), "e.zip", &corrupt);
    let err = read_ubo2003(&path, &opts).unwrap_err();
    assert!(err.to_string().contains(&format!("{:?}", corrupt[4].0)), "{err}");

    // No images at all, and not a zip.
    let path = archive(dir.path(), "f.zip", &[]);
    assert_invalid(read_ubo2003(&path, &opts).unwrap_err(), "no image members");
    let path = dir.path().join("g.zip");
    std::fs::write(&path, b"PK\x03\x04 but nothing else").unwrap();
    assert_invalid(read_ubo2003(&path, &opts).unwrap_err(), "not a readable zip archive");

    // Limits: 16×8 texels × 3 channels × 6 pairs × 4 bytes = 9216 bytes, refused before
    // the BTF is allocated.
    let path = archive(dir.path(), "h.zip", &all);
    let err = read_ubo2003(&path, &Ubo2003Options { limits: Limits { max_bytes: 9215 }, ..opts })
        .unwrap_err();
    assert!(matches!(err, Error::TooLarge { needed: 9216, .. }), "{err}");
}

#[test]
fn member_names_parse_like_the_archives() {
    let ([tl, pl, tv, pv], k) = parse_member_name("CORDUROY/tl015 pl060 tv075 pv345.jpg").unwrap();
    assert_eq!(([tl, pl, tv, pv], k), ([15, 60, 75, 345], Ubo2003Kind::Jpeg));
    assert_eq!(
        parse_member_name("tl000_pl000_tv030_pv120.HDR").unwrap(),
        ([0, 0, 30, 120], Ubo2003Kind::Hdr)
    );
    assert!(parse_member_name("readme.txt").is_none());
    assert!(parse_member_name("__MACOSX/x/._tl000 pl000 tv000 pv000.jpg").is_none());
    assert!(parse_member_name("tl0x0 pl000 tv000 pv000.jpg").is_none());
    assert!(parse_member_name("pl000 tv000 pv000.jpg").is_none());
}

#[test]
fn radiance_orientations_map_to_top_left_origin() {
    // A 3×2 image stored in each of the eight orientations must come back the same.
    let (w, h) = (3usize, 2usize);
    let truth: Vec<f32> = (0..w * h * 3).map(|i| i as f32).collect();
    for major_x in [false, true] {
        for major_plus in [false, true] {
            for minor_plus in [false, true] {
                let o = HdrOrientation { major_x, major_plus, minor_plus };
                let (n_major, n_minor) = if major_x { (w, h) } else { (h, w) };
                // Build the stored scan lines from the truth (the inverse of `reorient`).
                let mut stored = vec![0.0f32; w * h * 3];
                for i in 0..n_major {
                    for j in 0..n_minor {
                        let (x, y) = if major_x {
                            (
                                if major_plus { i } else { w - 1 - i },
                                if minor_plus { h - 1 - j } else { j },
                            )
                        } else {
                            (
                                if minor_plus { j } else { w - 1 - j },
                                if major_plus { h - 1 - i } else { i },
                            )
                        };
                        let (s, d) = ((y * w + x) * 3, (i * n_minor + j) * 3);
                        stored[d..d + 3].copy_from_slice(&truth[s..s + 3]);
                    }
                }
                let back = reorient(&stored, n_major, n_minor, o);
                assert_eq!((back.width, back.height), (w, h));
                assert_eq!(back.rgb, truth, "{o:?}");
            }
        }
    }
    // The standard line leaves scan lines as rows, top first.
    let o = normalise_hdr(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 3\nDATA").unwrap().1;
    assert_eq!(o, HdrOrientation { major_x: false, major_plus: false, minor_plus: true });
    let (fixed, o) = normalise_hdr(b"#?RADIANCE\n\n+X 256 -Y 128\nDATA").unwrap();
    assert_eq!(o, HdrOrientation { major_x: true, major_plus: true, minor_plus: false });
    assert!(fixed.ends_with(b"\n\n-Y 256 +X 128\nDATA"));
    assert!(normalise_hdr(b"#?RADIANCE\n\n+X 2 +X 3\n").is_err());
    assert!(normalise_hdr(b"#?RADIANCE\nno blank line").is_err());
}

/// A selection of pairs reads the full read's values at those pairs, in the selection's
/// order (repeats allowed), and decodes only their members: an unselected corrupt member
/// does not stop it.
#[test]
fn a_selection_reads_only_its_members() {
    let dir = tempfile::tempdir().unwrap();
    let good = members(|l, v| (name(LIGHTS[l], VIEWS[v], "jpg"), jpeg(l, v)));
    let path = archive(dir.path(), "ubo.zip", &good);
    let full = read_ubo2003(&path, &Ubo2003Options::default()).unwrap();
    let mut broken = good.clone();
    // Light 1 under view 0 is not selected below.
    let at = broken.iter().position(|(n, _)| *n == name(LIGHTS[1], VIEWS[0], "jpg")).unwrap();
    broken[at].1 = b"not a JPEG".to_vec();
    let path = archive(dir.path(), "broken.zip", &broken);
    let (lights, views) = ([2, 0, 2], [1]);
    let crop = Crop { x: 2, y: 1, width: 6, height: 5 };
    let options = Ubo2003Options { crop: Some(crop), ..Default::default() };
    let part =
        read_ubo2003_selected(&path, &options, Some(&lights), Some(&views), &NoProgress).unwrap();
    assert_eq!((part.lights().len(), part.views().len()), (3, 1));
    let cropped = full.crop(2, 1, 6, 5).unwrap();
    for (i, &l) in lights.iter().enumerate() {
        assert_eq!(part.lights().direction(i), full.lights().direction(l));
        for c in 0..3 {
            assert_eq!(part.texture(c, i, 0), cropped.texture(c, l, views[0]));
        }
    }
    // The corrupt member is reported when it is selected.
    let err = read_ubo2003_selected(&path, &options, Some(&[1]), Some(&[0]), &NoProgress)
        .unwrap_err()
        .to_string();
    assert!(err.contains("tl030 pl000 tv000 pv000"), "{err}");
    let err = read_ubo2003_selected(&path, &options, Some(&[3]), None, &NoProgress)
        .unwrap_err()
        .to_string();
    assert!(err.contains("broken.zip") && err.contains("light index 3"), "{err}");
}
