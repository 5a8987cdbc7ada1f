//! The whole workflow as a library user writes it: fit a cluster model on eleven fully
//! measured materials, choose the direction pairs to photograph with Algorithm 1, and
//! reconstruct a twelfth material of the class from its photographs at those pairs only.
//!
//! The materials come from the built-in procedural database; a lab's files would come
//! through `btf_io::FileSource` (or any `MaterialSource`), and its photographs through
//! `btf_recon::Measurement::read_exr_dir`.
//!
//! ```sh
//! cargo run --release -p btf-recon --example pipeline
//! ```

#![allow(clippy::print_stdout)]

use btf_color::ModelChannel;
use btf_core::{NoProgress, Sampling};
use btf_model::{ClusterFitParams, ModelKind};
use btf_recon::{Measurement, ReconParams, compare_rgb, reconstruct_material};
use btf_sampling::alg1::Alg1;
use btf_sampling::{Budget, MeasurementStrategy};
use btf_synth::{Class, ClassSource, MaterialSpec, SynthOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (size, sampling) = (16, Sampling::by_name("ubo81").ok_or("no sampling ubo81")?);
    // Eleven leathers, measured fully: the cluster's ABTF model (3×3 texel patches).
    let training = ClassSource::training(Class::Leather, size, sampling.clone(), sampling.clone());
    let params = ClusterFitParams::new(ModelKind::Abtf { patch: 3 }).components([32, 16, 16]);
    let model = params.keep(128).fit(&training)?;
    // The 441 pairs (of 6561, the paper's 6 %) to photograph, chosen on the log-Y basis.
    let set = Alg1::fast().select(
        model.channel(ModelChannel::LogY),
        &Budget::pairs(441),
        0,
        &NoProgress,
    )?;
    // A twelfth leather photographed at those pairs (here: its synthetic truth, sampled).
    let spec = MaterialSpec { class: Class::Leather, index: 12, size, seed: 0 };
    let truth =
        btf_synth::generate(&spec, &sampling, &sampling, &SynthOptions::default(), &NoProgress)?;
    let photographs = Measurement::simulate(&truth, &set.pairs, None)?;
    // The full BTF in linear RGB, bounded by the range the training materials span.
    let params = ReconParams::for_model(&model);
    let (btf, _) =
        reconstruct_material(&model.linear_models(), &photographs, &params, &NoProgress)?;
    let error = compare_rgb(&truth, &btf)?;
    println!(
        "{} pairs, κ = {:.1}: linear-RGB error {:.1} %, PSNR {:.1} dB, {:.2} % out of range",
        set.pairs.len(),
        set.kappa,
        100.0 * error.relative_error,
        error.psnr,
        100.0 * error.out_of_range
    );
    Ok(())
}
