//! One cluster fit at the paper's scale: 11 materials of 128×128 texels at 151×151
//! directions, ABTF with 3×3 patches (205209 × 1764 per material and channel), 200/100/100
//! components per material, 2048 kept — the step the paper reports as 2 hours on 12 cores.
//!
//! The materials are synthetic and cheap to make (a sum of 12 separable texture × lobe
//! terms plus 1 % noise, positive linear RGB), so the run measures the fit, not a
//! renderer. Run it in the background and measure its peak memory:
//!
//! ```sh
//! cargo build --release -p btf-model --example paper_scale
//! /usr/bin/time -v target/release/examples/paper_scale [MATERIALS] [SIZE] [CHECKPOINT_DIR]
//! ```
//!
//! Progress and timings go to stderr (an example is a program, so it prints).
#![allow(clippy::print_stderr)]

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use btf_core::{Btf, Flow, Limits, MaterialSource, Progress, Sampling};
use btf_model::{ClusterFitParams, FitOutcome, fit_cluster};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

struct Synthetic {
    count: usize,
    size: usize,
    dome: Sampling,
}

impl MaterialSource for Synthetic {
    fn len(&self) -> usize {
        self.count
    }
    fn name(&self, index: usize) -> String {
        format!("synthetic{:02}", index + 1)
    }
    fn load(&self, index: usize) -> btf_core::Result<Btf> {
        let t = Instant::now();
        let d = &self.dome;
        let mut btf = Btf::zeros(
            self.size,
            self.size,
            Btf::rgb_names(),
            d.clone(),
            d.clone(),
            &Limits::default(),
        )?;
        let mut rng = ChaCha8Rng::seed_from_u64(index as u64 + 1);
        let (n, m) = (btf.pairs(), btf.texels());
        let terms = 12;
        let tex: Vec<Vec<f32>> =
            (0..terms).map(|_| (0..m).map(|_| rng.random_range(0.0..1.0)).collect()).collect();
        let lobes: Vec<Vec<f32>> = (0..terms)
            .map(|j| {
                (0..n)
                    .map(|r| 1.0 + ((r * (j + 3)) % 97) as f32 / 97.0 * rng.random_range(0.5..1.5))
                    .collect()
            })
            .collect();
        for c in 0..3 {
            let mut chan = btf.channel_matrix_mut(c);
            for (t, mut col) in chan.columns_mut().into_iter().enumerate() {
                for (r, x) in col.iter_mut().enumerate() {
                    let mut v = 0.01f32;
                    for j in 0..terms {
                        v += tex[j][t] * lobes[j][r] * (1.0 + 0.1 * c as f32) / (1 + j) as f32;
                    }
                    *x = v * (1.0 + 0.01 * rng.random_range(-1.0f32..1.0));
                }
            }
        }
        eprintln!("{}: generated in {:.1} s", self.name(index), t.elapsed().as_secs_f64());
        Ok(btf)
    }
}

struct Log {
    start: Instant,
    done: AtomicU64,
}

impl Progress for Log {
    fn begin(&self, task: &str, total: u64) {
        eprintln!("{task}: {total} units");
    }
    fn advance(&self, units: u64) -> Flow {
        let done = self.done.fetch_add(units, Ordering::SeqCst) + units;
        eprintln!("  checkpoint {done} at {:.0} s", self.start.elapsed().as_secs_f64());
        Flow::Continue
    }
    fn finish(&self) {}
}

fn main() {
    let mut args = std::env::args().skip(1);
    let count = args.next().and_then(|a| a.parse().ok()).unwrap_or(11);
    let size = args.next().and_then(|a| a.parse().ok()).unwrap_or(128);
    let checkpoint_dir = args.next().map(std::path::PathBuf::from);
    let source = Synthetic { count, size, dome: Sampling::ubo_dome151() };
    let params = {
        let mut p = ClusterFitParams::default();
        p.checkpoint_dir = checkpoint_dir;
        p
    };
    eprintln!("fit: {count} materials of {size}² texels at 151×151 directions, {params:?}");
    let start = Instant::now();
    let log = Log { start, done: AtomicU64::new(0) };
    let model = match fit_cluster(&source, &params, &log).expect("fit") {
        FitOutcome::Done(model) => model,
        other => panic!("{other:?}"),
    };
    let fitted = start.elapsed().as_secs_f64();
    let path = std::env::temp_dir().join("paper_scale.safetensors");
    model.save(&path).expect("save");
    eprintln!(
        "done: fit + merge {fitted:.0} s, save {:.0} s; components {:?}, {} rows",
        start.elapsed().as_secs_f64() - fitted,
        model.info().components,
        model.info().rows(),
    );
    std::fs::remove_file(&path).ok();
}
