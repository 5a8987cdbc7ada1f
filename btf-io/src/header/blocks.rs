//! The blocks of the common header (docs/formats.md §2.1–§2.4): the meta-data block, the
//! bidirectional sampling block, the texture size and the rotation block.

use std::io::{Read, Seek};

use super::Input;
use crate::{Direction, Error, Limits, Metadata, Result, Sampling};

/// A byte slice reader for fields inside an already-read block (the meta-data block).
struct Block<'a> {
    bytes: &'a [u8],
    at: usize,
    base: u64,
}

impl<'a> Block<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.at.checked_add(n)?;
        let s = self.bytes.get(self.at..end)?;
        self.at = end;
        Some(s)
    }

    fn offset(&self) -> u64 {
        self.base + self.at as u64
    }
}

/// The string of an 80-byte field: up to the first NUL, invalid UTF-8 replaced.
fn fixed_string(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

/// Reads the meta-data block (docs/formats.md §2.1) and checks that its fields fill exactly its
/// declared size. Returns (version, metadata, channel names).
pub(crate) fn read_meta<R: Read + Seek>(
    input: &mut Input<R>,
    limits: &Limits,
) -> Result<(u32, Metadata, Vec<String>)> {
    let start = input.pos();
    let size = input.u32("the meta-data block size")?;
    let version_at = input.pos();
    let version = input.u32("the meta-data version")?;
    if version == 0 {
        return Err(input.invalid(version_at, "meta-data version 0 (known: 1 to 4)"));
    }
    if version > 4 {
        return Err(Error::Unsupported {
            path: input.path().to_path_buf(),
            what: format!("meta-data version {version} at byte {version_at} (known: 1 to 4)"),
        });
    }
    let minimum: u32 = match version {
        1 => 264,
        2 => 268,
        3 => 272,
        _ => 276,
    };
    if size < minimum {
        return Err(input.invalid(
            start,
            format!(
                "meta-data size {size} is below the {minimum} bytes a version-{version} block needs"
            ),
        ));
    }
    if u64::from(size) - 8 > input.remaining() {
        return Err(input.invalid(
            start,
            format!(
                "truncated: the meta-data block claims {size} bytes, the file has {} left",
                input.remaining() + 8
            ),
        ));
    }
    let body = input.bytes(u64::from(size) - 8, "the meta-data block", limits)?;
    let mut b = Block { bytes: &body, at: 0, base: start + 8 };
    let past_end = |b: &Block<'_>, field: &str| {
        Error::invalid(
            input.path(),
            b.offset(),
            format!("meta-data field {field} runs past the block's declared size of {size} bytes"),
        )
    };
    let u32_at = |b: &mut Block<'_>, field: &str| -> Result<u32> {
        let s = b.take(4).ok_or_else(|| past_end(b, field))?;
        Ok(u32::from_le_bytes(s.try_into().expect("four bytes")))
    };
    let f32_at = |b: &mut Block<'_>| -> f32 {
        let s = b.take(4).expect("fixed fields fit: size ≥ minimum was checked");
        f32::from_le_bytes(s.try_into().expect("four bytes"))
    };
    let mut metadata = Metadata {
        measurement_setup: fixed_string(b.take(80).expect("size ≥ minimum")),
        image_sensor: fixed_string(b.take(80).expect("size ≥ minimum")),
        light_source: fixed_string(b.take(80).expect("size ≥ minimum")),
        ppmm: 0.0,
        rgb_scale: [0.0; 3],
        cosine: false,
        xml: String::new(),
    };
    metadata.ppmm = f32_at(&mut b);
    metadata.rgb_scale = [f32_at(&mut b), f32_at(&mut b), f32_at(&mut b)];
    if version > 1 {
        let at = b.offset();
        let flag = u32_at(&mut b, "cosine flag")?;
        if flag > 1 {
            log::debug!("{}: cosine flag {flag} at byte {at} taken as set", input.path().display());
        }
        metadata.cosine = flag != 0;
    }
    if version > 2 {
        let len = u32_at(&mut b, "XML length")? as usize;
        let xml = b.take(len).ok_or_else(|| past_end(&b, "XML string"))?;
        metadata.xml = String::from_utf8_lossy(xml).into_owned();
    }
    let mut channels = vec!["R".to_string(), "G".to_string(), "B".to_string()];
    if version > 3 {
        let at = b.offset();
        let count = u32_at(&mut b, "channel count")?;
        if count == 0 {
            return Err(input.invalid(at, "channel count 0"));
        }
        let left = (body.len() - b.at) as u64;
        if u64::from(count) * 4 > left {
            return Err(input.invalid(
                at,
                format!("{count} channel names cannot fit in the {left} bytes left of the meta-data block"),
            ));
        }
        channels.clear();
        for i in 0..count {
            let len = u32_at(&mut b, "channel name length")? as usize;
            let name = b.take(len).ok_or_else(|| past_end(&b, &format!("channel name {i}")))?;
            channels.push(String::from_utf8_lossy(name).into_owned());
        }
    }
    if b.at != body.len() {
        return Err(input.invalid(
            start,
            format!(
                "meta-data size {size} does not add up: a version-{version} block with these fields takes {} bytes",
                b.at + 8
            ),
        ));
    }
    Ok((version, metadata, channels))
}

/// Names a sampling read from a file after the standard set it equals, if any.
fn sampling_named(dirs: Vec<Direction>, fallback: &str) -> Sampling {
    // f32 angles in the file: directions agree to ~1e-7 rad.
    let tol = 1e-5;
    for known in [Sampling::ubo_dome151(), Sampling::ubo2003_81()] {
        if known.len() == dirs.len()
            && known.directions().iter().zip(&dirs).all(|(a, b)| a.angle_to(b) <= tol)
        {
            return Sampling::new(known.name(), dirs);
        }
    }
    Sampling::new(fallback, dirs)
}

fn read_angle_pair<R: Read + Seek>(input: &mut Input<R>, what: &str) -> Result<Direction> {
    let at = input.pos();
    let theta = input.f32(what)?;
    let phi = input.f32(what)?;
    if !theta.is_finite() || !phi.is_finite() {
        return Err(input.invalid(at, format!("{what} ({theta}, {phi}) is not finite")));
    }
    Ok(Direction::from_spherical(f64::from(theta), f64::from(phi)))
}

/// Reads the bidirectional sampling block (docs/formats.md §2.2). Every view must record the same
/// number of lights; only the first view's list is used (a differing later list is logged).
pub(crate) fn read_sampling<R: Read + Seek>(
    input: &mut Input<R>,
    limits: &Limits,
) -> Result<(Sampling, Sampling)> {
    let at = input.pos();
    let nv = input.u32("the view count")?;
    // Each view takes at least 12 bytes (θ, φ, light count).
    if nv == 0 || u64::from(nv) * 12 > input.remaining() {
        return Err(input.invalid(
            at,
            format!(
                "view count {nv} is impossible with {} bytes left in the file",
                input.remaining()
            ),
        ));
    }
    let cap = limits.check("the view list", u128::from(nv), 24)?;
    let mut views = Vec::with_capacity(cap);
    let mut lights: Vec<Direction> = Vec::new();
    let mut first_raw: Vec<u8> = Vec::new();
    let mut warned = false;
    for v in 0..nv {
        views.push(read_angle_pair(input, &format!("view direction {v}"))?);
        let count_at = input.pos();
        let nl = input.u32("a light count")?;
        if v == 0 {
            if nl == 0 || u64::from(nl) * 8 > input.remaining() {
                return Err(input.invalid(
                    count_at,
                    format!(
                        "light count {nl} is impossible with {} bytes left in the file",
                        input.remaining()
                    ),
                ));
            }
            let raw = input.bytes(u64::from(nl) * 8, "the light directions", limits)?;
            let cap = limits.check("the light list", u128::from(nl), 24)?;
            lights.reserve_exact(cap);
            for (i, pair) in raw.chunks_exact(8).enumerate() {
                let theta = f32::from_le_bytes(pair[..4].try_into().expect("4 bytes"));
                let phi = f32::from_le_bytes(pair[4..].try_into().expect("4 bytes"));
                if !theta.is_finite() || !phi.is_finite() {
                    return Err(input.invalid(
                        count_at + 4 + 8 * i as u64,
                        format!("light direction {i} ({theta}, {phi}) is not finite"),
                    ));
                }
                lights.push(Direction::from_spherical(f64::from(theta), f64::from(phi)));
            }
            first_raw = raw;
        } else {
            if nl as usize != lights.len() {
                return Err(input.invalid(
                    count_at,
                    format!(
                        "view {v} records {nl} lights, view 0 records {}; the Bonn readers need the same light list for every view",
                        lights.len()
                    ),
                ));
            }
            let raw = input.bytes(u64::from(nl) * 8, "the light directions", limits)?;
            if raw != first_raw && !warned {
                log::warn!(
                    "{}: view {v}'s light list differs from view 0's; only view 0's is used (docs/formats.md §2.2)",
                    input.path().display()
                );
                warned = true;
            }
        }
    }
    Ok((sampling_named(lights, "file lights"), sampling_named(views, "file views")))
}

/// Reads `u32 W, u32 H` (docs/formats.md §2.3); zero sizes are invalid.
pub(crate) fn read_size<R: Read + Seek>(input: &mut Input<R>) -> Result<(usize, usize)> {
    let at = input.pos();
    let w = input.u32("the texture width")?;
    let h = input.u32("the texture height")?;
    if w == 0 || h == 0 {
        return Err(input.invalid(at, format!("texture size {w}×{h} has no texels")));
    }
    Ok((w as usize, h as usize))
}

/// Reads the rotation block (docs/formats.md §2.4) and skips its matrices; returns `nRot`.
pub(crate) fn read_rotations<R: Read + Seek>(input: &mut Input<R>) -> Result<u32> {
    let at = input.pos();
    let n = input.u32("the rotation count")?;
    if u64::from(n) * 36 > input.remaining() {
        return Err(input.invalid(
            at,
            format!(
                "{n} rotation matrices (36 bytes each) do not fit in the {} bytes left",
                input.remaining()
            ),
        ));
    }
    if n > 0 {
        log::debug!(
            "{}: skipping {n} rotation matrices (unused by any decoder)",
            input.path().display()
        );
    }
    input.skip(u64::from(n) * 36, "the rotation matrices")?;
    Ok(n)
}
