//! Times the blended projection and reconstruction of an ABTF model at the paper's shape
//! (p = 3, 151 × 151 directions, 1369 measured pairs) for several batch sizes, in turn in
//! each round, so all see the same machine.
//! `cargo run --release -p btf-recon --example blend_scale -- W H K ROUNDS MIB...`
//! (for example `128 8 2048 3 64 200 512`: 6 rows of 126 patch positions).
#![allow(clippy::print_stdout)]

use std::time::Instant;

use btf_color::ModelChannel;
use btf_core::{NoProgress, Sampling};
use btf_model::{ChannelModel, ModelKind};
use btf_recon::{PatchGrid, Reconstructor, project_into};
use ndarray::{Array1, Array2, ShapeBuilder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const PATCH: usize = 3;
const MEASURED_PAIRS: usize = 1369;

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("arguments: W H K ROUNDS MIB..."))
        .collect();
    let [w, h, k, rounds, ref sizes @ ..] = args[..] else {
        panic!("arguments: W H K ROUNDS MIB...");
    };
    let dome = Sampling::ubo_dome151();
    let n = dome.len() * dome.len();
    let rows = PATCH * PATCH * n;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    // Timing only: a scaled uniform basis stands in for an orthonormal one (the products
    // do not depend on the values).
    let scale = (3.0 / rows as f64).sqrt() as f32;
    let basis = Array2::from_shape_fn((rows, k).f(), |_| rng.random_range(-scale..scale));
    let model = ChannelModel::new(
        ModelKind::Abtf { patch: PATCH },
        ModelChannel::LogY,
        dome.clone(),
        dome.clone(),
        basis,
        Array1::ones(k),
    )
    .expect("model");
    let grid = PatchGrid::new(w, h, PATCH).expect("grid");
    let full: Vec<f32> = (0..w * h * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let nl = dome.len();
    let pairs: Vec<(usize, usize)> =
        (0..MEASURED_PAIRS).map(|i| (i * 7919) % n).map(|r| (r % nl, r / nl)).collect();
    let t = Instant::now();
    let rec = Reconstructor::pseudo_inverse(&model, &pairs, None).expect("operator");
    println!("operator: {:.1} s", t.elapsed().as_secs_f64());
    let measured: Vec<f32> =
        (0..w * h * MEASURED_PAIRS).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut out = vec![0.0f32; w * h * n];

    let positions = grid.positions() as f64;
    // 2mnk per product: the projection has two of k × 9n per position, the
    // reconstruction one (its k × 9·ns coefficient product is 6 % of it at dome size).
    let projection_flop = 2.0 * 2.0 * rows as f64 * k as f64 * positions;
    let reconstruction_flop =
        2.0 * k as f64 * (rows + PATCH * PATCH * MEASURED_PAIRS) as f64 * positions;
    println!(
        "{w}×{h} texels, {} patch positions, k = {k}, {rows} rows; batches of {sizes:?} MiB",
        grid.positions()
    );
    for round in 0..rounds {
        for &mib in sizes {
            let bytes = mib << 20;
            let t = Instant::now();
            project_into(&model, &full, grid, &mut out, bytes, &NoProgress).expect("project");
            let p = t.elapsed().as_secs_f64();
            let t = Instant::now();
            rec.reconstruct_into(&measured, grid, &mut out, bytes, &NoProgress)
                .expect("reconstruct");
            let r = t.elapsed().as_secs_f64();
            println!(
                "round {round} batch {mib:>4} MiB: projection {p:.2} s ({:.1} GFLOP/s), \
                 reconstruction {r:.2} s ({:.1} GFLOP/s)",
                projection_flop / p / 1e9,
                reconstruction_flop / r / 1e9
            );
        }
    }
}
