//! Times fast and naive steps on a tiny model (development aid).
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
    let s = Sampling::regular_hemisphere(3, 8);
    let kind = ModelKind::Abtf { patch: 2 };
    let k = 24;
    let n = 4 * s.len() * s.len();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut a = Array2::<f64>::zeros((n, k).f());
    a.mapv_inplace(|_| rng.random_range(-1.0..1.0));
    let u = btf_linalg::orthonormalize(a.view()).mapv(|x| x as f32);
    let model =
        ChannelModel::new(kind, ModelChannel::LogY, s.clone(), s, u, Array1::ones(k)).unwrap();
    let rows = Arc::new(PairRows::new(&model));
    for method in [Alg1Method::Naive, Alg1Method::Fast] {
        let mut run = Alg1Run::new(rows.clone(), 9, 7, method).unwrap();
        let t = Instant::now();
        for _ in 0..300 {
            run.step().unwrap();
        }
        println!(
            "{method:?}: {:.3} ms/step, {} evals/step, {} accepted",
            t.elapsed().as_secs_f64() * 1e3 / 300.0,
            run.stats().evaluations as f64 / 300.0,
            run.accepted()
        );
    }
}
