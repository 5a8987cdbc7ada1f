//! How the command line writes and reads values: angles in JSON (rounded to what f32
//! storage holds) and the `X,Y,W,H`, `X,Y` and `θ,φ` arguments. Shared by the commands and
//! the viewer's server.

use btf_io::{Crop, Sampling};

/// `[θ, φ]` in degrees, rounded to 10⁻⁴°: what directions stored as f32 radians hold
/// (their rounding shows as 15.000000417 otherwise).
pub fn degrees_json(d: [f64; 2]) -> serde_json::Value {
    let round = |x: f64| (x * 1e4).round() / 1e4;
    serde_json::json!([round(d[0]), round(d[1])])
}

fn numbers<T: std::str::FromStr>(s: &str, count: usize, what: &str) -> Result<Vec<T>, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != count {
        return Err(format!("expected {what}, got {s:?}"));
    }
    parts
        .iter()
        .map(|p| p.parse().map_err(|_| format!("{p:?} is not a number (expected {what})")))
        .collect()
}

/// Parses `X,Y,W,H` (texel columns, stored rows from the top).
pub fn parse_crop(s: &str) -> Result<Crop, String> {
    let v: Vec<usize> = numbers(s, 4, "X,Y,W,H")?;
    if v[2] == 0 || v[3] == 0 {
        return Err("the crop needs a non-zero width and height".into());
    }
    Ok(Crop { x: v[0], y: v[1], width: v[2], height: v[3] })
}

/// Parses `X,Y` (a texel: column, stored row from the top).
pub fn parse_texel(s: &str) -> Result<(usize, usize), String> {
    let v: Vec<usize> = numbers(s, 2, "X,Y")?;
    Ok((v[0], v[1]))
}

/// Parses `θ,φ` in degrees.
pub fn parse_angles(s: &str) -> Result<[f64; 2], String> {
    let v: Vec<f64> = numbers(s, 2, "θ,φ in degrees")?;
    if !v.iter().all(|x| x.is_finite()) {
        return Err(format!("{s:?}: angles must be finite"));
    }
    Ok([v[0], v[1]])
}

/// `[θ, φ]` in degrees of every direction, as JSON.
pub fn directions_json(s: &Sampling) -> serde_json::Value {
    s.directions().iter().map(|d| degrees_json(d.degrees())).collect()
}
