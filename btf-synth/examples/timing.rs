//! Development probe: timing of one material at dome151 (stage times with RUST_LOG-free
//! stderr logger).
use btf_io::{NoProgress, Sampling};
use btf_synth::*;
use std::io::Write;
struct L;
impl log::Log for L {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, r: &log::Record) {
        let _ = writeln!(std::io::stderr(), "{}", r.args());
    }
    fn flush(&self) {}
}
fn main() {
    log::set_logger(&L).unwrap();
    log::set_max_level(log::LevelFilter::Debug);
    let name = std::env::args().nth(1).unwrap_or("gravel12".into());
    let size: usize = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(32);
    let dome = Sampling::ubo_dome151();
    let spec = MaterialSpec::parse_name(&name, size).unwrap();
    let t = std::time::Instant::now();
    let maps = material_maps(&spec, 2).unwrap();
    let t1 = t.elapsed().as_secs_f64();
    let btf =
        render(&maps, size, size, &dome, &dome, &SynthOptions::default(), &NoProgress).unwrap();
    let t2 = t.elapsed().as_secs_f64();
    writeln!(
        std::io::stdout(),
        "{name} {size}: maps {t1:.3}s total {t2:.3}s, {:.1} M samples/s",
        (btf.texels() * btf.pairs()) as f64 / t2 / 1e6
    )
    .unwrap();
}
