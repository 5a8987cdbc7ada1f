//! Times Algorithm 1 steps (fast and naive) on a random ABTF model of the dome's shape.
//! `cargo run --release -p btf-sampling --example alg1_scale -- K NS FAST_STEPS NAIVE_STEPS`
#![allow(clippy::print_stdout)]

use std::sync::Arc;
use std::time::Instant;

use btf_color::ModelChannel;
use btf_core::Sampling;
use btf_model::{ChannelModel, ModelKind};
use btf_sampling::PairRows;
use btf_sampling::alg1::{Alg1Method, Alg1Run};
use ndarray::{Array1, Array2, ShapeBuilder};
use rand::{Rng, SeedableRng};

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let (k, ns, fast_steps, naive_steps) = (args[0], args[1], args[2], args[3]);
    let dome = Sampling::ubo_dome151();
    let kind = ModelKind::Abtf { patch: 3 };
    let n = 9 * dome.len() * dome.len();
    let t = Instant::now();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let scale = (3.0 / n as f64).sqrt() as f32;
    let mut u = Array2::<f32>::zeros((n, k).f());
    u.mapv_inplace(|_| rng.random_range(-scale..scale));
    let model = ChannelModel::new(kind, ModelChannel::LogY, dome.clone(), dome, u, Array1::ones(k))
        .unwrap();
    let rows = Arc::new(PairRows::new(&model));
    drop(model);
    println!("model + rows: {:.1} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let mut fast = Alg1Run::new(rows.clone(), ns, 3, Alg1Method::Fast).unwrap();
    if let Some(&limit) = args.get(4) {
        fast.set_pending_limit(limit).unwrap();
    }
    println!("fast setup: {:.2} s, κ = {}", t.elapsed().as_secs_f64(), fast.kappa());
    let t = Instant::now();
    let mut acc_time = 0.0;
    let mut rej_time = 0.0;
    for _ in 0..fast_steps {
        let s0 = Instant::now();
        let s = fast.step().unwrap();
        let dt = s0.elapsed().as_secs_f64();
        if s.accepted { acc_time += dt } else { rej_time += dt }
    }
    let el = t.elapsed().as_secs_f64();
    println!("evals per step: {}", fast.stats().evaluations as f64 / fast_steps as f64);
    let acc = fast.accepted();
    println!(
        "fast: {fast_steps} steps in {el:.2} s = {:.1} steps/s; {acc} accepted ({:.1} ms each), rejected {:.1} ms each; κ = {}",
        fast_steps as f64 / el,
        1e3 * acc_time / acc.max(1) as f64,
        1e3 * rej_time / (fast_steps - acc).max(1) as f64,
        fast.kappa()
    );
    if naive_steps > 0 {
        let mut naive = Alg1Run::new(rows, ns, 3, Alg1Method::Naive).unwrap();
        let t = Instant::now();
        for _ in 0..naive_steps {
            naive.step().unwrap();
        }
        let el = t.elapsed().as_secs_f64();
        println!(
            "naive: {naive_steps} steps in {el:.2} s = {:.3} steps/s",
            naive_steps as f64 / el
        );
    }
}
