//! Development probe: shadow of a bump.
use btf_io::{Direction, NoProgress, Sampling};
use btf_synth::*;
use std::io::Write;
fn main() {
    let mut out = std::io::stdout();
    let (p, res) = (32usize, 2usize);
    let hf = HeightField::from_fn(p, p, res, |x, y| {
        let d2 = (x - 16.0).powi(2) + (y - 16.0).powi(2);
        4.0 * (-d2 / 2.0).exp()
    })
    .unwrap();
    for gx in 16..24 {
        let e = horizon_elevation(&hf, gx as f32, 32.0, 1.0, 0.0, 4.001, 0.48);
        writeln!(out, "gx {gx} e {}", e.to_degrees()).unwrap();
    }
    let maps = MaterialMaps::uniform(
        hf,
        Surface { albedo: [0.5; 3], specular: [0.0; 3], ..Surface::default() },
    );
    let lights = Sampling::new("l", vec![Direction::from_degrees(60.0, 0.0)]);
    let views = Sampling::new("v", vec![Direction::from_degrees(0.0, 0.0)]);
    let opts = SynthOptions { interreflection: false, ..SynthOptions::default() };
    let btf = render(&maps, p, p, &lights, &views, &opts, &NoProgress).unwrap();
    for x in 0..p {
        write!(out, "{:.3} ", btf.value(0, x, 16, 0, 0)).unwrap();
    }
    writeln!(out).unwrap();
}
