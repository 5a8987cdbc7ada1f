//! The two experiments "beyond the paper" on the built-in procedural database
//! (btf-synth): ridge regularisation below the paper's sample budget, and choosing the
//! material cluster from the sparse measurement alone.
//!
//! For each of the nine classes: fit an ABTF cluster model (p = 3) on members 1–11, hold
//! out member 12, measure it at the parabolic-map sampling (`pmapG`, the same pairs for
//! every model: it depends on directions only), and report log-Y reconstruction errors of
//! - the pseudo-inverse at the full pmap budget,
//! - the pseudo-inverse and cross-validated ridge at half of those pairs (seeded subset),
//! - ridge at half the minimum `⌈k/p²⌉` (where the pseudo-inverse cannot run at all).
//!
//! Then each held-out material is assigned to one of the nine cluster models by
//! [`btf_recon::choose_model`] (cross-validated held-out residual on log Y).
//!
//! ```sh
//! cargo run --release -p btf-recon --example beyond_the_paper -- [SIZE] [SAMPLING] [K] [GRID]
//! # defaults: 24 hemi3x12 128 5
//! ```

#![allow(clippy::print_stdout)]

use std::time::Instant;

use btf_io::{Btf, MaterialSource, NoProgress, Sampling};
use btf_model::{
    ChannelModel, ClusterFitParams, ClusterModel, FitOutcome, Fitter, LinearModel, ModelKind,
    fit_cluster,
};
use btf_recon::{
    ChannelModels, CrossValidation, Error, Measurement, ReconParams, Solver, choose_model,
    reconstruct_model11, relative_error,
};
use btf_sampling::{Budget, StrategyParams, strategy_by_name};
use btf_synth::{Class, ClassSource, MaterialSpec, SynthOptions};
use rand::SeedableRng;
use rand::seq::SliceRandom;

struct Memory(Vec<String>, Vec<Btf>);

impl MaterialSource for Memory {
    fn len(&self) -> usize {
        self.1.len()
    }
    fn name(&self, i: usize) -> String {
        self.0[i].clone()
    }
    fn load(&self, i: usize) -> btf_io::Result<Btf> {
        Ok(self.1[i].clone())
    }
}

fn refs(m: &[ChannelModel; 3]) -> ChannelModels<'_> {
    [&m[0], &m[1], &m[2]]
}

/// log-Y relative error of reconstructing `test` from `pairs` with `solver`, or the error.
fn log_y_error(
    models: &[ChannelModel; 3],
    test: &Btf,
    test11: &Btf,
    pairs: &[(usize, usize)],
    solver: Solver,
) -> String {
    let meas = match Measurement::simulate(test, pairs, None) {
        Ok(m) => m,
        Err(e) => return format!("({e})"),
    };
    let params = ReconParams { solver, ..ReconParams::default() };
    match reconstruct_model11(&refs(models), &meas, &params, &NoProgress) {
        Ok((rec, _)) => {
            let plane = test11.texels() * test11.pairs();
            format!(
                "{:6.2} %",
                100.0 * relative_error(&test11.data()[..plane], &rec.data()[..plane])
            )
        }
        Err(Error::RankDeficient { pairs_needed, .. }) => format!("needs {pairs_needed}"),
        Err(e) => format!("({e})"),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let size: usize = args.first().map_or(Ok(24), |s| s.parse())?;
    let sampling_name = args.get(1).cloned().unwrap_or_else(|| "hemi3x12".into());
    let k: usize = args.get(2).map_or(Ok(128), |s| s.parse())?;
    let grid: usize = args.get(3).map_or(Ok(5), |s| s.parse())?;
    let sampling = Sampling::by_name(&sampling_name).ok_or("unknown sampling")?;
    let p = 3;
    let seed = 0;
    let start = Instant::now();
    println!(
        "ABTF p={p}, k={k}, {size}×{size} texels, {sampling_name} ({} directions, n = {}), pmap{grid}",
        sampling.len(),
        sampling.len() * sampling.len()
    );

    let mut models: Vec<[ChannelModel; 3]> = Vec::new();
    let mut tests: Vec<(Btf, Btf)> = Vec::new();
    for class in Class::ALL {
        let train =
            ClassSource::training(class, size, sampling.clone(), sampling.clone()).with_seed(seed);
        let mut names = Vec::new();
        let mut mats = Vec::new();
        for i in 0..train.len() {
            names.push(train.name(i));
            mats.push(train.load(i)?);
        }
        let params = ClusterFitParams {
            kind: ModelKind::Abtf { patch: p },
            components: [32, 16, 16],
            keep: k,
            fitter: Fitter::default(),
            seed,
            mean: false,
            checkpoint_dir: None,
        };
        let FitOutcome::Done(model) = fit_cluster(&Memory(names, mats), &params, &NoProgress)?
        else {
            return Err("fit stopped".into());
        };
        let model: ClusterModel = model;
        models.push(model.channels().clone());
        let spec = MaterialSpec { class, index: 12, size, seed };
        let test = btf_synth::generate(
            &spec,
            &sampling,
            &sampling,
            &SynthOptions::default(),
            &NoProgress,
        )?;
        let mut test11 = test.clone();
        test11.encode_model11()?;
        tests.push((test, test11));
        println!("  fitted {} ({:.0} s)", class.id(), start.elapsed().as_secs_f64());
    }

    let log_y: &dyn LinearModel = &models[0][0];
    let pmap = strategy_by_name(&format!("pmap{grid}"), &StrategyParams::default())?.select(
        log_y,
        &Budget::default(),
        seed,
        &NoProgress,
    )?;
    let full = pmap.pairs.clone();
    let mut shuffled = full.clone();
    shuffled.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(1));
    let half: Vec<(usize, usize)> = shuffled[..full.len() / 2].to_vec();
    let k_eff = models[0][0].components();
    let min_pairs = k_eff.div_ceil(p * p);
    let below: Vec<(usize, usize)> = shuffled[..(min_pairs / 2).max(2)].to_vec();
    println!(
        "\nRidge (log-Y reconstruction error; k = {k_eff}, minimum ⌈k/p²⌉ = {min_pairs} pairs)\n{:<10} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "class",
        format!("pinv {}", full.len()),
        format!("pinv {}", half.len()),
        format!("ridge {}", half.len()),
        format!("ridge {}", below.len()),
        "proj"
    );
    let cv = Solver::RidgeCv(CrossValidation::default());
    for (c, class) in Class::ALL.iter().enumerate() {
        let (test, test11) = &tests[c];
        let m = &models[c];
        let proj = {
            let proj = btf_recon::project_model11(
                &refs(m),
                test11,
                btf_recon::DEFAULT_BATCH_BYTES,
                &NoProgress,
            )?;
            let plane = test11.texels() * test11.pairs();
            100.0 * relative_error(&test11.data()[..plane], &proj.data()[..plane])
        };
        println!(
            "{:<10} {:>12} {:>12} {:>12} {:>12} {:>10.2} %",
            class.id(),
            log_y_error(m, test, test11, &full, Solver::default()),
            log_y_error(m, test, test11, &half, Solver::default()),
            log_y_error(m, test, test11, &half, cv.clone()),
            log_y_error(m, test, test11, &below, cv.clone()),
            proj
        );
    }

    println!(
        "\nCluster choice from the sparse measurement ({} pmap pairs, log Y, 5-fold CV)",
        full.len()
    );
    let cands: Vec<&dyn LinearModel> = models.iter().map(|m| &m[0] as &dyn LinearModel).collect();
    let mut correct = 0;
    for (c, class) in Class::ALL.iter().enumerate() {
        let mut meas = Measurement::simulate(&tests[c].0, &full, None)?;
        meas.encode_model11()?;
        let choice = choose_model(
            &cands,
            &full,
            meas.channel_slice(0),
            size,
            size,
            &CrossValidation::default(),
        )?;
        let ok = choice.best == c;
        correct += usize::from(ok);
        let own = choice.scores[c];
        println!(
            "{:<10} → {:<10} {}  (own cluster's CV error {:.4}, chosen {:.4})",
            class.id(),
            Class::ALL[choice.best].id(),
            if ok { "ok" } else { "WRONG" },
            own,
            choice.scores[choice.best]
        );
    }
    println!(
        "{correct} of 9 held-out materials assigned to their own class; {:.0} s in all",
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
