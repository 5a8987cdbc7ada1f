//! The two experiments "beyond the paper" on the built-in procedural database
//! (btf-synth): ridge regularisation below the paper's sample budget, and choosing the
//! material cluster from the sparse measurement alone.
//!
//! For each of the nine classes: fit an ABTF cluster model (p = 3) on members 1–11, hold
//! out member 12, and report log-Y reconstruction errors of the pseudo-inverse and of
//! cross-validated ridge from random pair sets of 6× (the paper's ratio), 3×, 1.5×, 1×,
//! ½× and ¼× the pseudo-inverse's minimum `⌈k/p²⌉` ("rank": the pseudo-inverse refuses).
//!
//! Then each held-out material, measured at the parabolic-map sampling (`pmapG`: the same
//! pairs for every model, it depends on directions only), is assigned to one of the nine
//! cluster models by [`btf_recon::choose_model`] (cross-validated residual on log Y).
//!
//! ```sh
//! cargo run --release -p btf-recon --example beyond_the_paper -- [SIZE] [SAMPLING] [K] [GRID]
//! # defaults: 24 hemi3x12 128 5
//! ```

#![allow(clippy::print_stdout)]

use std::time::Instant;

use btf_core::{Btf, MaterialSet, MaterialSource, NoProgress, Sampling};
use btf_model::{ChannelModel, ClusterFitParams, ClusterModel, LinearModel, ModelKind};
use btf_recon::{
    ChannelModels, CrossValidation, Error, Measurement, ReconParams, Solver, choose_model,
    reconstruct_model11, relative_error,
};
use btf_sampling::{Budget, StrategyParams, strategy_by_name};
use btf_synth::{Class, ClassSource, MaterialSpec, SynthOptions};
use rand::SeedableRng;
use rand::seq::SliceRandom;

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
    let params = ReconParams::default().solver(solver);
    match reconstruct_model11(&refs(models), &meas, &params, &NoProgress) {
        Ok((rec, _)) => {
            let plane = test11.texels() * test11.pairs();
            format!("{:.2}%", 100.0 * relative_error(&test11.data()[..plane], &rec.data()[..plane]))
        }
        Err(Error::RankDeficient { .. }) => "rank".into(),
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
        let mut materials = MaterialSet::new();
        for i in 0..train.len() {
            materials.push(train.name(i), train.load(i)?);
        }
        let model = ClusterFitParams::new(ModelKind::Abtf { patch: p })
            .components([32, 16, 16])
            .keep(k)
            .seed(seed)
            .fit(&materials)?;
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
    // Random pairs of the whole sampling (seeded), nested: each budget's set contains the
    // smaller ones. Budgets are multiples of the minimum ⌈k/p²⌉ of the pseudo-inverse; 6×
    // is the paper's ratio (1369 pairs for 2048 eigen-ABTFs / 9).
    let nl = sampling.len();
    let mut shuffled: Vec<(usize, usize)> = (0..nl * nl).map(|r| (r % nl, r / nl)).collect();
    shuffled.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(1));
    let k_eff = models[0][0].components();
    let min_pairs = k_eff.div_ceil(p * p);
    let multiples = [6.0, 3.0, 1.5, 1.0, 0.5, 0.25];
    let budgets: Vec<usize> = multiples
        .iter()
        .map(|m| ((m * min_pairs as f64).round() as usize).clamp(2, nl * nl))
        .collect();
    println!(
        "\nlog-Y reconstruction error from random pairs, pseudo-inverse / cross-validated ridge\n\
         (k = {k_eff}, minimum ⌈k/p²⌉ = {min_pairs} pairs; budgets {budgets:?} = {multiples:?} × minimum)"
    );
    let mut header = format!("{:<10} {:>7}", "class", "proj");
    for b in &budgets {
        header.push_str(&format!(" {:>19}", format!("{b} pairs")));
    }
    println!("{header}");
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
        let mut line = format!("{:<10} {:>6.2}%", class.id(), proj);
        for &b in &budgets {
            let pairs = &shuffled[..b];
            line.push_str(&format!(
                " {:>9}/{:<9}",
                log_y_error(m, test, test11, pairs, Solver::default()),
                log_y_error(m, test, test11, pairs, cv.clone())
            ));
        }
        println!("{line}");
    }

    let cands: Vec<&dyn LinearModel> = models.iter().map(|m| &m[0] as &dyn LinearModel).collect();
    let sets: [(&str, &[(usize, usize)]); 3] = [
        ("pmap", &full),
        ("random 6×", &shuffled[..budgets[0]]),
        ("random 1.5×", &shuffled[..budgets[2]]),
    ];
    let mut correct = 0;
    for (label, pairs) in sets {
        println!(
            "\nCluster choice from the sparse measurement ({label}: {} pairs, log Y, 5-fold CV)",
            pairs.len()
        );
        let mut right = 0;
        for (c, class) in Class::ALL.iter().enumerate() {
            let mut meas = Measurement::simulate(&tests[c].0, pairs, None)?;
            meas.encode_model11()?;
            let choice = choose_model(
                &cands,
                pairs,
                meas.channel_slice(0),
                size,
                size,
                &CrossValidation::default(),
            )?;
            let ok = choice.best == c;
            right += usize::from(ok);
            let mut ranked: Vec<usize> = (0..cands.len()).collect();
            ranked.sort_by(|&x, &y| choice.scores[x].total_cmp(&choice.scores[y]));
            let runner_up =
                ranked.iter().find(|&&i| i != choice.best).copied().unwrap_or(choice.best);
            println!(
                "{:<10} → {:<10} {:<5} own {:.4}, next best {} {:.4}",
                class.id(),
                Class::ALL[choice.best].id(),
                if ok { "ok" } else { "WRONG" },
                choice.scores[c],
                Class::ALL[runner_up].id(),
                choice.scores[runner_up]
            );
        }
        println!("{right} of 9 assigned to their own class");
        correct += right;
    }
    println!("{correct} of 27 assignments correct; {:.0} s in all", start.elapsed().as_secs_f64());
    Ok(())
}
