//! Development probe: class statistics.
use btf_synth::*;
use std::io::Write;
fn main() {
    let mut out = std::io::stdout();
    for c in Class::ALL {
        for i in [1, 3, 4, 6, 8, 12] {
            let maps = material_maps(&MaterialSpec::new(c, i, 32), 1).unwrap();
            let h = maps.height.stats();
            let a = maps.albedo_stats();
            writeln!(out, "{:10} {:2} hstd {:.3} range {:.2} slope {:.3} grey {:.3} contrast {:.3} spec {:.3}", c.id(), i, h.std, h.max - h.min, h.mean_slope, a.grey, a.std / a.grey, a.specular).unwrap();
        }
    }
}
