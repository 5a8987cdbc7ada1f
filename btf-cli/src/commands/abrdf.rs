//! `btf abrdf FILE --texel X,Y [--json]`: one texel's ABRDF.

use std::fmt::Write as _;
use std::path::PathBuf;

use btf_io::{Crop, ReadOptions};
use serde_json::json;

use super::{directions_json, emit, emit_json, parse_texel};

/// Print one texel's ABRDF: the value of every (light, view) pair, linear RGB.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    btf abrdf material.btf --texel 10,20\n  \
    btf abrdf material.btf --texel 0,0 --json | jq '.values[0][0]'\n\n\
    X is the column, Y the stored row (row 0 on top), as in the Bonn library.\n\
    JSON: values[view][light][channel] (linear RGB, decoded with the exact inverse of\n\
    the colour model), plus channels, light_directions and view_directions ([θ, φ] degrees).")]
pub struct Args {
    /// The file.
    pub file: PathBuf,
    /// The texel: column X, stored row Y.
    #[arg(long, value_name = "X,Y", value_parser = parse_texel)]
    pub texel: (usize, usize),
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `btf abrdf`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (x, y) = args.texel;
    let options =
        ReadOptions { crop: Some(Crop { x, y, width: 1, height: 1 }), ..ReadOptions::default() };
    // Every form the tool reads: a crop of one texel is all any of them decodes.
    let btf = btf_io::read_any(&args.file, &options, &btf_io::NoProgress)?;
    let (nl, nv, nc) = (btf.lights().len(), btf.views().len(), btf.channel_count());
    let abrdfs: Vec<&[f32]> = (0..nc).map(|c| btf.abrdf(c, 0, 0)).collect();
    if args.json {
        let values: Vec<Vec<Vec<f32>>> = (0..nv)
            .map(|v| {
                (0..nl).map(|l| abrdfs.iter().map(|a| a[btf.pair_index(l, v)]).collect()).collect()
            })
            .collect();
        return emit_json(&json!({
            "file": args.file.display().to_string(),
            "texel": [x, y],
            "channels": btf.channel_names(),
            "lights": nl,
            "views": nv,
            "light_directions": directions_json(btf.lights()),
            "view_directions": directions_json(btf.views()),
            "values": values,
        }));
    }
    let mut s = String::new();
    let _ =
        write!(s, "{:>5} {:>5} {:>7} {:>7} {:>7} {:>7}", "view", "light", "θv", "φv", "θl", "φl");
    for name in btf.channel_names() {
        let _ = write!(s, " {name:>12}");
    }
    s.push('\n');
    for v in 0..nv {
        let [tv, pv] = btf.views().direction(v).degrees();
        for l in 0..nl {
            let [tl, pl] = btf.lights().direction(l).degrees();
            let _ = write!(s, "{v:>5} {l:>5} {tv:>7.2} {pv:>7.2} {tl:>7.2} {pl:>7.2}");
            for a in &abrdfs {
                let _ = write!(s, " {:>12.6e}", a[btf.pair_index(l, v)]);
            }
            s.push('\n');
        }
    }
    emit(&s)
}
