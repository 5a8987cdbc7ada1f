//! pmapN, product sampling, greedy, the JSON file.

mod common;

use std::collections::BTreeSet;
use std::path::Path;

use btf_core::{Direction, NoProgress, Sampling};
use btf_model::{LinearModel, ModelKind};
use btf_sampling::pmap::ParabolicMap;
use btf_sampling::{
    Budget, Error, MeasurementStrategy, PairRows, SampleSetFile, StrategyParams, strategy_by_name,
};
use common::{hemi, random_model};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};

#[test]
fn pmap7_on_the_dome_is_37_by_37() {
    let pm = ParabolicMap::new(7);
    assert_eq!(pm.centres().len(), 37);
    let dome = Sampling::ubo_dome151();
    let snapped = pm.snap(&dome);
    assert_eq!(snapped.len(), 37);
    assert_eq!(snapped.iter().collect::<BTreeSet<_>>().len(), 37, "distinct");
    // The centre (0, 0) is the normal, direction 0 of the dome.
    assert!(snapped.contains(&0));
    let model = random_model(ModelKind::Abrdf, dome, 24, 9);
    let set = strategy_by_name("pmap7", &StrategyParams::default())
        .unwrap()
        .select(&model, &Budget::pairs(1369), 0, &NoProgress)
        .unwrap();
    let cost = set.cost();
    assert_eq!((cost.pairs, cost.lights, cost.cameras), (1369, 37, 37));
    assert_eq!(set.pairs.iter().collect::<BTreeSet<_>>().len(), 1369);
}

#[test]
fn pmap_grid_counts_match_the_disk() {
    // Count of cell centres strictly inside the unit disk, by brute force on integers:
    // centre (2i+1−N)/N, inside iff (2i+1−N)² + (2j+1−N)² < N².
    for n in 1..=15usize {
        let c = |i: usize| 2 * i as i64 + 1 - n as i64;
        let want = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .filter(|&(i, j)| c(i).pow(2) + c(j).pow(2) < (n * n) as i64)
            .count();
        assert_eq!(ParabolicMap::new(n).centres().len(), want, "N = {n}");
    }
    for n in [1, 7, 15, 123_456, usize::MAX] {
        assert_eq!(ParabolicMap::new(n).name(), format!("pmap{n}"));
    }
    for p in ParabolicMap::new(9).centres() {
        let d = Direction::from_parabolic(p);
        let back = d.to_parabolic();
        assert!((back[0] - p[0]).abs() < 1e-12 && (back[1] - p[1]).abs() < 1e-12);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// On any sampling, snapping is unique and gives min(#centres, #directions) directions.
    #[test]
    fn pmap_snapping_is_unique_on_any_sampling(seed in 0u64..1000, count in 1usize..60, grid in 2usize..9) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        // Random directions clustered near the pole, so that many centres collide.
        let dirs: Vec<Direction> = (0..count)
            .map(|_| Direction::from_degrees(rng.random_range(0.0..40.0), rng.random_range(-180.0..180.0)))
            .collect();
        let s = Sampling::new("random", dirs);
        let pm = ParabolicMap::new(grid);
        let snapped = pm.snap(&s);
        prop_assert_eq!(snapped.len(), pm.centres().len().min(count));
        prop_assert_eq!(snapped.iter().collect::<BTreeSet<_>>().len(), snapped.len());
        prop_assert!(snapped.iter().all(|&i| i < count));
    }
}

#[test]
fn pmap_on_a_small_hemisphere_takes_every_direction_once() {
    let h = hemi();
    assert!(h.len() < 37);
    let snapped = ParabolicMap::new(7).snap(&h);
    assert_eq!(snapped, (0..h.len()).collect::<Vec<_>>());
}

#[test]
fn product_has_exactly_l_by_v_pairs_and_beats_its_pmap_start() {
    let model = random_model(ModelKind::Abtf { patch: 2 }, hemi(), 30, 12);
    let product = strategy_by_name("product", &StrategyParams::default().steps(Some(60))).unwrap();
    for (l, v) in [(4, 5), (6, 3), (8, 8)] {
        let set = product.select(&model, &Budget::product(l, v), 3, &NoProgress).unwrap();
        let cost = set.cost();
        assert_eq!((cost.pairs, cost.lights, cost.cameras), (l * v, l, v));
        let lights: BTreeSet<usize> = set.pairs.iter().map(|p| p.0).collect();
        let views: BTreeSet<usize> = set.pairs.iter().map(|p| p.1).collect();
        for &a in &lights {
            for &b in &views {
                assert!(set.pairs.contains(&(a, b)));
            }
        }
    }
    // On the dome at 37 × 37 the start is pmap7 and κ never rises: product ≤ pmap7
    // (the final κ is recomputed from scratch, so allow the rounding of k-sized sums).
    let dome = Sampling::ubo_dome151();
    let model = random_model(ModelKind::Abrdf, dome, 60, 13);
    let pmap = strategy_by_name("pmap7", &StrategyParams::default()).unwrap();
    let p = pmap.select(&model, &Budget::pairs(1369), 0, &NoProgress).unwrap();
    let product = strategy_by_name("product", &StrategyParams::default().steps(Some(40))).unwrap();
    let q = product.select(&model, &Budget::product(37, 37), 0, &NoProgress).unwrap();
    assert_eq!(q.cost().pairs, 1369);
    assert!(q.kappa <= p.kappa * (1.0 + 1e-12), "product {} vs pmap7 {}", q.kappa, p.kappa);
}

/// The typed builders are the strategies `strategy_by_name` makes from the same numbers:
/// the same set and κ for the same seed, and the limits take effect (0 refinement swaps
/// keep greedy's grown set, at least as ill-conditioned as the refined one).
#[test]
fn typed_builders_match_the_named_strategies() {
    use btf_sampling::alg1::Alg1;
    use btf_sampling::greedy::Greedy;
    use btf_sampling::product::Product;
    let model = random_model(ModelKind::Abtf { patch: 2 }, hemi(), 30, 21);
    let params =
        |steps, patience| StrategyParams::default().steps(Some(steps)).patience(Some(patience));
    let run = |s: &dyn MeasurementStrategy, budget: &Budget| {
        s.select(&model, budget, 5, &NoProgress).unwrap()
    };
    let pairs = Budget::pairs(14);
    let cases: [(Box<dyn MeasurementStrategy>, &str, StrategyParams, &Budget); 3] = [
        (Box::new(Alg1::fast().steps(50).patience(20)), "alg1", params(50, 20), &pairs),
        (
            Box::new(Greedy::default().refinement_swaps(30).patience(7)),
            "greedy",
            params(30, 7),
            &pairs,
        ),
        (
            Box::new(Product::default().swaps(25).patience(9)),
            "product",
            params(25, 9),
            &Budget::product(4, 4),
        ),
    ];
    for (typed, name, p, budget) in &cases {
        let named = strategy_by_name(name, p).unwrap();
        let (a, b) = (run(typed.as_ref(), budget), run(named.as_ref(), budget));
        assert_eq!((a.pairs, a.kappa.to_bits()), (b.pairs, b.kappa.to_bits()), "{name}");
    }
    let grown = run(&Greedy::default().refinement_swaps(0), &pairs);
    let refined = run(&Greedy::default(), &pairs);
    assert!(refined.kappa <= grown.kappa, "{} vs {}", refined.kappa, grown.kappa);
}

#[test]
fn optimised_sets_beat_random_at_the_same_budget() {
    let model = random_model(ModelKind::Abtf { patch: 2 }, hemi(), 40, 14);
    let budget = Budget::pairs(14);
    let params = StrategyParams::default().steps(Some(400));
    let kappa = |name: &str| {
        // Mean over seeds: a single random draw can be lucky.
        (0..4u64)
            .map(|s| {
                strategy_by_name(name, &params)
                    .unwrap()
                    .select(&model, &budget, s, &NoProgress)
                    .unwrap()
                    .kappa
            })
            .sum::<f64>()
            / 4.0
    };
    let (random, alg1, greedy) = (kappa("random"), kappa("alg1"), kappa("greedy"));
    assert!(alg1 < random, "alg1 {alg1} vs random {random}");
    assert!(greedy < random, "greedy {greedy} vs random {random}");
}

#[test]
fn sample_file_round_trips_and_rejects_damage() {
    let model = random_model(ModelKind::Abrdf, hemi(), 10, 15);
    let s = strategy_by_name("random", &StrategyParams::default()).unwrap();
    let set = s.select(&model, &Budget::pairs(15), 8, &NoProgress).unwrap();
    let file =
        SampleSetFile::new(&set, &model, "test.model", serde_json::json!({"budget": 15})).unwrap();
    let text = file.to_json();
    let back = SampleSetFile::from_json(&text, Path::new("x.json")).unwrap();
    assert_eq!(back, file);
    assert_eq!(back.sample_set().unwrap(), set);
    assert_eq!(back.model.components, 10);
    for (p, d) in set.pairs.iter().zip(&back.directions) {
        assert_eq!(d.light, model.lights().direction(p.0).degrees());
        assert_eq!(d.view, model.views().direction(p.1).degrees());
    }
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["pairs"][0][0].as_u64().unwrap() as usize, set.pairs[0].0);
    assert_eq!(v["cost"]["pairs"], 15);
    // A rank-deficient set (κ = ∞) is written as null and read back as ∞.
    let mut singular = file.clone();
    singular.kappa = f64::INFINITY;
    let text = singular.to_json();
    assert!(text.contains("\"kappa\": null"), "{text}");
    let back = SampleSetFile::from_json(&text, Path::new("x.json")).unwrap();
    assert_eq!(back.kappa, f64::INFINITY);
    // Damaged files: a repeated pair, an index outside the sampling, a wrong cost.
    let mut bad = file.clone();
    bad.pairs[1] = bad.pairs[0];
    let err = SampleSetFile::from_json(&bad.to_json(), Path::new("bad.json")).unwrap_err();
    assert!(matches!(err, Error::File { .. }) && err.to_string().contains("twice"), "{err}");
    let mut bad = file.clone();
    bad.pairs[0][0] = 999;
    assert!(
        SampleSetFile::from_json(&bad.to_json(), Path::new("bad.json"))
            .unwrap_err()
            .to_string()
            .contains("outside")
    );
    let mut bad = file.clone();
    bad.cost.cameras += 1;
    assert!(SampleSetFile::from_json(&bad.to_json(), Path::new("bad.json")).is_err());
    assert!(SampleSetFile::from_json("{}", Path::new("e.json")).is_err());
}

/// A set is checked against the samplings it meets by direction, not only by count: the
/// same dome passes, the same number of directions rotated by 3° does not.
#[test]
fn sample_sets_are_checked_by_direction() {
    let model = random_model(ModelKind::Abrdf, hemi(), 10, 15);
    let s = strategy_by_name("random", &StrategyParams::default()).unwrap();
    let set = s.select(&model, &Budget::pairs(15), 2, &NoProgress).unwrap();
    let file = SampleSetFile::new(&set, &model, "m", serde_json::Value::Null).unwrap();
    let path = Path::new("set.json");
    let (lights, views) = (model.lights(), model.views());
    assert_eq!(file.sample_set_on(path, lights, views, "the model").unwrap(), set);
    let rotated = Sampling::new(
        "rotated",
        lights
            .directions()
            .iter()
            .map(|d| {
                let [t, p] = d.degrees();
                Direction::from_degrees(t, p + 3.0)
            })
            .collect(),
    );
    let err = file.sample_set_on(path, &rotated, views, "the other dome").unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, Error::File { .. }), "{msg}");
    assert!(msg.starts_with("set.json: ") && msg.contains("the other dome"), "{msg}");
    assert!(msg.contains("belongs to other directions"), "{msg}");
    let fewer = Sampling::new("fewer", lights.directions()[1..].to_vec());
    let msg = file.sample_set_on(path, &fewer, views, "x").unwrap_err().to_string();
    assert!(msg.contains("light×view directions"), "{msg}");
}

#[test]
fn rows_and_measurement_rows() {
    let model = random_model(ModelKind::Abtf { patch: 2 }, hemi(), 12, 16);
    let set = strategy_by_name("random", &StrategyParams::default())
        .unwrap()
        .select(&model, &Budget::pairs(5), 1, &NoProgress)
        .unwrap();
    let nl = model.lights().len();
    let n = nl * model.views().len();
    let rows = set.rows();
    for (r, &(l, v)) in rows.iter().zip(&set.pairs) {
        assert_eq!(*r, v * nl + l);
    }
    let m = set.measurement_rows(model.kind());
    assert_eq!(m.len(), 4 * 5);
    for t in 0..4 {
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(m[t * 5 + i], t * n + r);
        }
    }
    // The gathered PairRows rows are exactly the basis rows measurement_rows names.
    let pr = PairRows::new(&model);
    let x = pr.gather(&rows);
    let u = model.basis();
    for (i, _) in rows.iter().enumerate() {
        for t in 0..4 {
            for j in 0..12 {
                assert_eq!(x[[i * 4 + t, j]], f64::from(u[[m[t * 5 + i], j]]));
            }
        }
    }
    let _ = <dyn MeasurementStrategy>::name;
}
