//! Development probe: value statistics of one material at the sheet directions.
use btf_io::NoProgress;
use btf_synth::sheet::sheet_samplings;
use btf_synth::{MaterialSpec, SynthOptions, generate};
use std::io::Write;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut out = std::io::stdout();
    let name = std::env::args().nth(1).unwrap_or("wood12".into());
    let spec = MaterialSpec::parse_name(&name, 32)?;
    let (lights, views) = sheet_samplings();
    let btf = generate(&spec, &lights, &views, &SynthOptions::default(), &NoProgress)?;
    for v in 0..views.len() {
        for l in 0..lights.len() {
            let t = btf.texture(1, l, v);
            let mut vals: Vec<f32> = t.iter().copied().collect();
            vals.sort_by(f32::total_cmp);
            let n = vals.len();
            let (mx, arg) = t
                .indexed_iter()
                .fold(((0, 0), 0f32), |a, (i, &v)| if v > a.1 { (i, v) } else { a });
            writeln!(
                out,
                "v{v} l{l}: p10 {:.4} p50 {:.4} p90 {:.4} p99 {:.4} max {:.4} at {:?}",
                vals[n / 10],
                vals[n / 2],
                vals[9 * n / 10],
                vals[99 * n / 100],
                arg,
                mx
            )?;
        }
    }
    Ok(())
}
