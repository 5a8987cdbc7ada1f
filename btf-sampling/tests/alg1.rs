//! Algorithm 1: monotone κ, fast = naive step by step, determinism, infeasible budgets.

mod common;

use std::sync::Arc;

use btf_core::NoProgress;
use btf_model::{LinearModel, ModelKind};
use btf_sampling::alg1::{Alg1Method, Alg1Run};
use btf_sampling::{Budget, Error, PairRows, StrategyParams, strategy_by_name};
use common::{hemi, random_model};

#[test]
fn fast_and_naive_agree_step_by_step() {
    // k = 12 and 24 take the small-k path (the principal submatrix is all of T); k = 64
    // the tracked search start, with up to 40 pending columns (5 accepts between
    // rebases), so the bordered updates of the start are checked too.
    for (kind, k, ns, seed, pending) in [
        (ModelKind::Abrdf, 12, 20, 1u64, None),
        (ModelKind::Abtf { patch: 2 }, 24, 9, 2, None),
        (ModelKind::Abtf { patch: 2 }, 64, 24, 3, Some(40)),
    ] {
        let model = random_model(kind, hemi(), k, seed);
        let rows = Arc::new(PairRows::new(&model));
        let mut naive = Alg1Run::new(rows.clone(), ns, 7, Alg1Method::Naive).unwrap();
        let mut fast = Alg1Run::new(rows, ns, 7, Alg1Method::Fast).unwrap();
        if let Some(limit) = pending {
            fast.set_pending_limit(limit).unwrap();
        }
        // κ of these sets is O(10); the f64 SVD gives σ to a few ε·σmax·√k, the Gram
        // eigenvalues λ to ~k·ε·λmax, so κ agrees to ~k·ε·κ² ≈ 1e-11 relative here.
        let tol = 1e-9;
        assert!((naive.kappa() - fast.kappa()).abs() <= tol * naive.kappa());
        let mut accepted = 0;
        for step in 0..300 {
            let a = naive.step().unwrap();
            let b = fast.step().unwrap();
            assert_eq!((a.slot, a.removed, a.added), (b.slot, b.removed, b.added), "step {step}");
            let rel = (a.kappa_proposed - b.kappa_proposed).abs() / a.kappa_proposed;
            assert!(
                rel <= tol,
                "step {step}: proposed κ {} vs {}",
                a.kappa_proposed,
                b.kappa_proposed
            );
            assert_eq!(a.accepted, b.accepted, "step {step}");
            assert!((naive.kappa() - fast.kappa()).abs() <= tol * naive.kappa(), "step {step}");
            accepted += usize::from(a.accepted);
        }
        assert_eq!(naive.selected(), fast.selected());
        for run in [&naive, &fast] {
            assert_eq!((run.stats().steps, run.stats().accepted), (300, accepted));
        }
        // The reference makes no inertia evaluations; the tracked path at least one per
        // extreme and proposal (the small-k path may answer from the submatrix alone).
        assert_eq!(naive.stats().evaluations, 0);
        if pending.is_some() {
            assert!(fast.stats().evaluations >= 2 * 300, "{:?}", fast.stats());
        }
        // Both outcomes occur, so the agreement is not vacuous.
        assert!((3..=297).contains(&accepted), "{accepted} accepted");
    }
}

#[test]
fn kappa_never_increases() {
    let model = random_model(ModelKind::Abtf { patch: 2 }, hemi(), 30, 3);
    let rows = Arc::new(PairRows::new(&model));
    let mut run = Alg1Run::new(rows.clone(), 12, 11, Alg1Method::Fast).unwrap();
    let start = run.kappa();
    let mut prev = start;
    for _ in 0..400 {
        let s = run.step().unwrap();
        assert!(run.kappa() <= prev, "κ rose from {prev} to {}", run.kappa());
        if !s.accepted {
            assert!(s.kappa_proposed > prev);
        }
        prev = run.kappa();
    }
    // The tracked κ is the true one of the final selection (f64 SVD, see the tolerance above).
    let truth = rows.kappa_svd(run.selected()).unwrap();
    assert!((truth - run.kappa()).abs() <= 1e-9 * truth);
    assert!(run.kappa() < 0.7 * start, "κ {start} → {}", run.kappa());
}

#[test]
fn same_seed_same_set_and_strategy_output() {
    let model = random_model(ModelKind::Abrdf, hemi(), 10, 4);
    let params = StrategyParams::default().steps(Some(150));
    for name in ["alg1", "alg1-naive", "random", "pmap7", "pmap5", "product", "greedy"] {
        let s = strategy_by_name(name, &params).unwrap();
        let budget = if name == "product" { Budget::product(4, 5) } else { Budget::pairs(16) };
        let a = s.select(&model, &budget, 5, &NoProgress).unwrap();
        let b = s.select(&model, &budget, 5, &NoProgress).unwrap();
        assert_eq!(a, b, "{name}");
        a.validate().unwrap();
        assert_eq!(a.strategy, name);
        let truth = PairRows::new(&model).kappa_svd(&a.rows()).unwrap();
        assert!((truth - a.kappa).abs() <= 1e-9 * truth, "{name}: κ {} vs {truth}", a.kappa);
    }
    let alg1 = strategy_by_name("alg1", &params).unwrap();
    let a = alg1.select(&model, &Budget::pairs(16), 5, &NoProgress).unwrap();
    let c = alg1.select(&model, &Budget::pairs(16), 6, &NoProgress).unwrap();
    assert_ne!(a.pairs, c.pairs);
}

#[test]
fn infeasible_budget_is_a_clear_error() {
    let model = random_model(ModelKind::Abtf { patch: 2 }, hemi(), 40, 5);
    let n = model.lights().len() * model.views().len();
    for name in ["alg1", "alg1-naive", "random", "greedy"] {
        let s = strategy_by_name(name, &StrategyParams::default()).unwrap();
        // k = 40 with 4 texels per pair needs 10 pairs.
        let err = s.select(&model, &Budget::pairs(9), 1, &NoProgress).unwrap_err();
        assert!(matches!(err, Error::Infeasible(_)), "{name}: {err}");
        let msg = err.to_string();
        assert!(
            msg.contains("9 pairs") && msg.contains("k = 40") && msg.contains("10 pairs"),
            "{msg}"
        );
        let err = s.select(&model, &Budget::pairs(n + 1), 1, &NoProgress).unwrap_err();
        assert!(err.to_string().contains(&format!("only {n}")), "{err}");
    }
    let err = strategy_by_name("product", &StrategyParams::default())
        .unwrap()
        .select(&model, &Budget::product(3, 3), 1, &NoProgress)
        .unwrap_err();
    assert!(matches!(err, Error::Infeasible(_)) && err.to_string().contains("9 pairs"), "{err}");
    assert!(strategy_by_name("simulated-annealing", &StrategyParams::default()).is_err());
}
