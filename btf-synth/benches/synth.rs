//! Generation speed: direction-pair samples per second (all three channels) for a crop at
//! the Bonn dome's 151×151 directions, the database's default sampling.

use btf_core::{NoProgress, Sampling};
use btf_synth::{Class, MaterialSpec, SynthOptions, generate};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

fn synth(c: &mut Criterion) {
    let dome = Sampling::ubo_dome151();
    let mut group = c.benchmark_group("synth_dome151");
    group.sample_size(10);
    for (class, size) in [(Class::Gravel, 32usize), (Class::Wood, 32)] {
        let spec = MaterialSpec::new(class, 12, size);
        let samples = (size * size * dome.len() * dome.len()) as u64;
        group.throughput(Throughput::Elements(samples));
        group.bench_with_input(
            BenchmarkId::new(class.id(), format!("{size}x{size}")),
            &spec,
            |b, spec| {
                b.iter(|| {
                    generate(spec, &dome, &dome, &SynthOptions::default(), &NoProgress).unwrap()
                })
            },
        );
    }
    group.finish();
}

criterion_group!(benches, synth);
criterion_main!(benches);
