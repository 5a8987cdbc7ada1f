//! Strategy comparisons at a scale that runs in seconds in a debug build.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::SystemTime;

use btf_core::{Flow, NoProgress, Progress};
use btf_model::ModelKind;
use btf_synth::Class;

use super::run::{plan, product_side};
use super::*;

/// 8×8 texels of gravel on a 46-direction test hemisphere (2116 pairs; more directions
/// than pmap7's 37 grid centres, so it has its 37 × 37 = 1369 pairs), an ABTF model of 3×3 patches. A fit takes non-overlapping
/// patches, 4 per 8×8 material, so each of the 11 materials gives at most 4 components:
/// k = 44 log-Y vectors of the 64 kept, and `k/p²` = 5 pairs.
fn tiny() -> StrategiesParams {
    StrategiesParams::default()
        .class(Class::Gravel)
        .size(8)
        .sampling("hemi4x16")
        .components([12, 6, 6])
        .keep(64)
        .budgets([4, 40, 5000])
        .steps(50)
}

/// Modification times of every file under `dir`, by path.
fn mtimes(dir: &std::path::Path) -> Vec<(std::path::PathBuf, SystemTime)> {
    let mut out = Vec::new();
    for entry in walk(dir) {
        out.push((entry.clone(), std::fs::metadata(&entry).unwrap().modified().unwrap()));
    }
    out.sort();
    out
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() { files.extend(walk(&path)) } else { files.push(path) }
    }
    files
}

#[test]
fn tiny_comparison_measures_every_row_and_a_rerun_reuses_the_stored_ones() {
    let dir = tempfile::tempdir().unwrap();
    let params = tiny();
    let report = compare_strategies(&params, Some(dir.path()), &NoProgress).unwrap();
    assert_eq!((report.k, report.patch), (44, 3));

    let names: Vec<&str> = report.rows.iter().map(|r| r.strategy.as_str()).collect();
    assert_eq!(names, ["pmap7", "random", "product", "greedy", "alg1"]);
    let pmap = &report.rows[0];
    assert_eq!((pmap.budget, pmap.pairs, pmap.lights, pmap.cameras), (1369, 1369, 37, 37));
    for r in &report.rows[1..] {
        assert_eq!(r.budget, 40, "{r:?}");
        if r.strategy == "product" {
            // A square product: round(√40)² = 36 pairs, 6 lights × 6 cameras.
            assert_eq!((r.pairs, r.lights, r.cameras), (36, 6, 6));
        } else {
            assert_eq!(r.pairs, r.budget, "{r:?}");
            assert!(r.lights <= r.pairs && r.cameras <= r.pairs, "{r:?}");
        }
    }
    let projection = pmap.log_y_projection;
    assert!(projection.is_finite() && projection > 0.0);
    for r in &report.rows {
        // κ is a ratio of extreme singular values: at least 1 (rounding aside).
        assert!(r.kappa.is_finite() && r.kappa >= 1.0 - 1e-9, "{r:?}");
        assert!(r.seconds.is_finite() && r.seconds >= 0.0, "{r:?}");
        assert!(r.log_y_error.is_finite() && r.log_y_error > 0.0, "{r:?}");
        // The projection does not depend on the set: one number for every row.
        assert_eq!(r.log_y_projection, projection);
    }
    let skipped: Vec<(usize, &str)> =
        report.skipped.iter().map(|s| (s.budget, s.reason.as_str())).collect();
    assert_eq!(skipped, [(4, "below k/p² = 5 pairs"), (5000, "above the sampling's 2116 pairs")]);
    assert_eq!(report.skipped[0].strategies, DEFAULT_STRATEGIES);

    let md = report.markdown();
    assert_eq!(md.lines().filter(|l| l.starts_with("| ")).count(), 1 + report.rows.len());
    assert_eq!(md.lines().filter(|l| l.starts_with("Skipped: ")).count(), 2);
    let back: StrategiesReport = serde_json::from_str(&report.to_json().unwrap()).unwrap();
    assert_eq!(back, report);

    // A rerun reads everything back: the same rows (the selection times too, which a
    // second selection would not repeat to the nanosecond), and no stored file rewritten.
    let before = mtimes(dir.path());
    assert_eq!(before.len(), 3 + report.rows.len(), "{before:?}");
    let again = compare_strategies(&params, Some(dir.path()), &NoProgress).unwrap();
    assert_eq!(again, report);
    assert_eq!(mtimes(dir.path()), before);

    // Another seed reuses the model and the held-out material but runs the rows anew:
    // their stored keys name the old seed.
    let other = compare_strategies(
        &params.clone().strategies(["random"]).seed(1),
        Some(dir.path()),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(other.rows.len(), 2);
    let after = mtimes(dir.path());
    let changed: Vec<String> = before
        .iter()
        .zip(&after)
        .filter(|(b, a)| b != a)
        .map(|(b, _)| b.0.strip_prefix(dir.path()).unwrap().display().to_string())
        .collect();
    assert_eq!(changed, ["rows/pmap7-1369.json", "rows/random-40.json"]);
}

#[test]
fn an_abrdf_reconstruction_never_beats_the_projection_onto_its_basis() {
    // ABRDF (one texel per column) without the guard: each texel's reconstruction
    // U (MU)⁺ b̃ is a point of span(U), and the projection U Uᵀ b is the point of span(U)
    // nearest to that texel's truth b (U has orthonormal columns). Summed over texels, no
    // reconstruction error can fall below the projection error; the tolerance covers f32
    // rounding only. (With the guard the result leaves span(U), and for ABTF the
    // overlapping patches are blended, so neither is bound this way.)
    let params = StrategiesParams::default()
        .class(Class::Wood)
        .size(8)
        .sampling("hemi2x8")
        .kind(ModelKind::Abrdf)
        .components([8, 4, 4])
        .keep(24)
        .budgets([40, 80])
        .strategies(["random", "alg1"])
        .steps(50)
        .guard(false);
    let report = compare_strategies(&params, None, &NoProgress).unwrap();
    assert_eq!((report.k, report.patch), (24, 1));
    // hemi2x8 has 14 directions, fewer than pmap7's 37 centres: every one is taken once,
    // so pmap7 measures all 14 × 14 pairs.
    let pmap = &report.rows[0];
    assert_eq!((pmap.strategy.as_str(), pmap.pairs, pmap.lights), ("pmap7", 196, 14));
    // Measuring every pair, M = I: U (MU)⁺ b = U Uᵀ b is the projection itself.
    let gap = (pmap.log_y_error - pmap.log_y_projection).abs();
    assert!(gap <= 1e-4 * pmap.log_y_projection, "{pmap:?}");
    assert_eq!(report.rows.len(), 1 + 2 * 2);
    for r in &report.rows {
        assert!(r.kappa.is_finite() && r.kappa >= 1.0 - 1e-9, "{r:?}");
        assert!(r.log_y_error >= r.log_y_projection * (1.0 - 1e-4), "{r:?}");
    }
}

#[test]
fn unknown_or_repeated_strategies_and_unknown_samplings_are_refused_before_any_work() {
    let refused = |params: StrategiesParams| match compare_strategies(&params, None, &NoProgress) {
        Err(Error::InvalidParameter { reason, .. }) => reason,
        other => panic!("expected a parameter error, got {other:?}"),
    };
    let what = refused(tiny().strategies(["alg1", "alg2"]));
    assert!(what.contains("`alg2`") && what.contains("greedy"), "{what}");
    assert!(refused(tiny().strategies(["pmap5"])).contains("`pmap5`"));
    assert!(refused(tiny().strategies(["alg1", "alg1"])).contains("twice"));
    assert!(refused(tiny().sampling("dome7")).contains("`dome7`"));
    assert!(refused(tiny().size(2)).contains("patch"));
    assert!(refused(tiny().budgets([0])).contains("budget"));
}

/// Asks to stop at the first progress report.
struct StopNow(AtomicU64);

impl Progress for StopNow {
    fn begin(&self, _task: &str, _total: u64) {}
    fn advance(&self, n: u64) -> Flow {
        self.0.fetch_add(n, Ordering::SeqCst);
        Flow::Stop
    }
    fn finish(&self) {}
}

#[test]
fn a_stopped_comparison_says_so_and_stores_nothing_as_finished() {
    let dir = tempfile::tempdir().unwrap();
    let stop = StopNow(AtomicU64::new(0));
    let result = compare_strategies(&tiny(), Some(dir.path()), &stop);
    assert!(matches!(result, Err(Error::Cancelled)), "{result:?}");
    assert!(stop.0.load(Ordering::SeqCst) > 0);
    assert!(!dir.path().join("inputs.json").exists());
    assert_eq!(std::fs::read_dir(dir.path().join("rows")).unwrap().count(), 0);
}

#[test]
fn the_plan_runs_pmap_first_and_reports_every_budget_out_of_range() {
    let params = StrategiesParams::default().budgets([5, 10, 400]).strategies(["alg1", "random"]);
    let (plans, skipped) = plan(&params, 8, 300, 100);
    let plans: Vec<(&str, usize)> = plans.iter().map(|(s, b)| (s.as_str(), *b)).collect();
    assert_eq!(plans, [("pmap7", 100), ("alg1", 10), ("random", 10)]);
    let skipped: Vec<(usize, &[String])> =
        skipped.iter().map(|s| (s.budget, s.strategies.as_slice())).collect();
    let both = ["alg1".to_string(), "random".to_string()];
    assert_eq!(skipped, [(5, &both[..]), (400, &both[..])]);
    // pmap7 below k/p² is skipped too, with its own count.
    let (plans, skipped) = plan(&params, 200, 300, 100);
    assert!(plans.is_empty());
    assert_eq!((skipped[0].budget, skipped[0].strategies[0].as_str()), (100, "pmap7"));
}

#[test]
fn the_product_square_is_the_nearest_one() {
    let sides: Vec<usize> = [1, 2, 342, 685, 1369, 2738].map(product_side).to_vec();
    assert_eq!(sides, [1, 1, 18, 26, 37, 52]);
    assert_eq!(product_side(0), 1);
}

#[test]
fn the_markdown_has_a_line_per_row_and_per_skipped_budget_and_kappa_survives_json() {
    let row = |strategy: &str, kappa: f64| StrategyRow {
        strategy: strategy.into(),
        budget: 40,
        pairs: 40,
        lights: 9,
        cameras: 11,
        kappa,
        seconds: 0.5,
        log_y_error: 0.1234,
        log_y_projection: 0.05,
    };
    let report = StrategiesReport {
        class: "gravel".into(),
        kind: "abtf".into(),
        size: 8,
        sampling: "hemi3x12".into(),
        k: 64,
        patch: 3,
        steps: 50,
        patience: Some(7),
        seed: 3,
        guard: true,
        rows: vec![row("alg1", 12.5), row("random+ridge", f64::INFINITY)],
        skipped: vec![Skipped {
            budget: 4,
            strategies: vec!["alg1".into()],
            reason: "below k/p² = 8 pairs".into(),
        }],
    };
    let md = report.markdown();
    assert!(md.starts_with("# Measurement strategies: gravel abtf model (k = 64, p = 3), 8×8"));
    assert!(md.contains("(projection: 5.00 %).") && md.contains("50\nsteps, patience 7, seed 3;"));
    let table: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
    assert_eq!(table.len(), 2 + 2);
    assert_eq!(table[2], "| alg1 | 40 | 40 | 9 | 11 | 1.250e1 | 12.34 | 0.5 |");
    assert!(table[3].starts_with("| random+ridge | 40 | 40 | 9 | 11 | inf |"), "{}", table[3]);
    assert!(md.ends_with("Skipped: alg1 at 4 pairs (below k/p² = 8 pairs).\n"), "{md}");
    let json = report.to_json().unwrap();
    assert!(json.contains("\"kappa\": null"), "{json}");
    let back: StrategiesReport = serde_json::from_str(&json).unwrap();
    assert_eq!(back, report);
}
