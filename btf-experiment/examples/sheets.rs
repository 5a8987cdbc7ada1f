//! Writes a contact sheet per class (or for the materials named on the command line) into
//! a directory: `cargo run --release -p btf-experiment --example sheets -- OUT_DIR [SIZE] [NAMES…]`.

use btf_core::NoProgress;
use btf_experiment::write_contact_sheet;
use btf_synth::sheet::sheet_samplings;
use btf_synth::{Class, MaterialSpec, SynthOptions, generate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().unwrap_or_else(|| "target/sheets".into()));
    let size: usize = args.next().map(|s| s.parse()).transpose()?.unwrap_or(64);
    let names: Vec<String> = args.collect();
    let specs: Vec<MaterialSpec> = if names.is_empty() {
        Class::ALL.iter().map(|&c| MaterialSpec::new(c, 12, size)).collect()
    } else {
        names.iter().map(|n| MaterialSpec::parse_name(n, size)).collect::<Result<_, _>>()?
    };
    std::fs::create_dir_all(&dir)?;
    let (lights, views) = sheet_samplings();
    for spec in specs {
        let btf = generate(&spec, &lights, &views, &SynthOptions::default(), &NoProgress)?;
        let title = format!("{} {size}×{size}", spec.name());
        write_contact_sheet(&dir.join(format!("{}.png", spec.name())), &btf, &title)?;
    }
    Ok(())
}
