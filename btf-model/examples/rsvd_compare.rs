//! The project's randomized SVD next to scikit-learn's `randomized_svd` on the very same
//! f32 matrix (`scripts/compare-sklearn.sh` runs both and prints the ratio).
//!
//! Makes a seeded `rows×cols` matrix with a BTF-like spectrum (the `fit` bench's
//! generator: one dominant component `σ₀ = 30`, then `σ_i = (i + 1)^(−0.8)`, full rank),
//! writes it once as a safetensors file (tensor `A`, shape `[rows, cols]`, row-major, the
//! generator's parameters in the metadata; an existing file with the same parameters is
//! read instead of regenerated), then times [`Fitter::RandomizedSvd`] (best of `runs`) and
//! prints one JSON object on stdout: the times, the relative projection error
//! `‖A − U UᵀA‖_F / ‖A‖_F` (in f64, block by block) and the optimum `‖A − A_k‖_F / ‖A‖_F`
//! known from the construction.
//!
//! ```sh
//! cargo build --release -p btf-model --example rsvd_compare
//! RAYON_NUM_THREADS=2 target/release/examples/rsvd_compare --rows 59049 --cols 1764 \
//!     --k 200 --oversample 20 --iterations 3 --matrix target/experiments/sklearn/a.safetensors
//! ```
//!
//! Defaults: 59049 × 1764 (an ABTF matrix: 3×3 patches × 81 view × 81 light directions
//! = 9·81² rows, 42² patches of a 128×128 texture as columns), k = 200, and the project's
//! default fitter settings (oversampling 20, 3 power iterations). The timing and the JSON
//! go to stderr and stdout: an example is a program, so it prints.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use btf_model::{Fitter, RandomizedSvdParams};
use ndarray::{Array2, ArrayView2, ShapeBuilder, s};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use safetensors::tensor::TensorView;
use safetensors::{Dtype, SafeTensors};

/// Command-line settings.
struct Args {
    rows: usize,
    cols: usize,
    k: usize,
    oversample: usize,
    iterations: usize,
    runs: usize,
    seed: u64,
    matrix: PathBuf,
}

const USAGE: &str = "usage: rsvd_compare [--rows N] [--cols N] [--k N] [--oversample N] \
     [--iterations N] [--runs N] [--seed N] [--matrix PATH]";

fn parse_args() -> Result<Args, String> {
    let defaults = RandomizedSvdParams::default();
    let mut a = Args {
        rows: 59049,
        cols: 1764,
        k: 200,
        oversample: defaults.oversample,
        iterations: defaults.power_iterations,
        runs: 3,
        seed: 42,
        matrix: PathBuf::from("target/experiments/sklearn/matrix.safetensors"),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        if flag == "-h" || flag == "--help" {
            return Err(USAGE.into());
        }
        let value = it.next().ok_or_else(|| format!("{flag} needs a value\n{USAGE}"))?;
        let num = || value.parse::<u64>().map_err(|e| format!("{flag} {value}: {e}"));
        match flag.as_str() {
            "--rows" => a.rows = num()? as usize,
            "--cols" => a.cols = num()? as usize,
            "--k" => a.k = num()? as usize,
            "--oversample" => a.oversample = num()? as usize,
            "--iterations" => a.iterations = num()? as usize,
            "--runs" => a.runs = (num()? as usize).max(1),
            "--seed" => a.seed = num()?,
            "--matrix" => a.matrix = PathBuf::from(&value),
            _ => return Err(format!("unknown option {flag}\n{USAGE}")),
        }
    }
    if a.rows == 0 || a.cols == 0 || a.k == 0 || a.k > a.rows.min(a.cols) {
        return Err(format!("need 1 <= k <= min(rows, cols), got {}×{} → {}", a.rows, a.cols, a.k));
    }
    Ok(a)
}

/// The singular values the generator puts in: `σ₀ = 30`, `σ_i = (i + 1)^(−0.8)`.
fn sigma(i: usize) -> f64 {
    if i == 0 { 30.0 } else { (i as f64 + 1.0).powf(-0.8) }
}

/// `Q₁ diag(σ) Q₂ᵀ` with `Q₁`, `Q₂` orthonormalised seeded Gaussians (the `fit` bench's
/// matrix), column-major.
fn generate(n: usize, m: usize, seed: u64) -> Array2<f32> {
    let r = n.min(m);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut g = |rows: usize| {
        let a = Array2::<f32>::from_shape_simple_fn((rows, r).f(), || rng.sample(StandardNormal));
        btf_linalg::orthonormalize(a.view())
    };
    let (mut q1, q2) = (g(n), g(m));
    for (i, mut c) in q1.columns_mut().into_iter().enumerate() {
        c *= sigma(i) as f32;
    }
    btf_linalg::matmul(q1.view(), q2.t())
}

/// The metadata that identifies a generated matrix.
fn identity(a: &Args) -> HashMap<String, String> {
    HashMap::from([
        ("generator".to_string(), "btf-model rsvd_compare: 30, (i+1)^-0.8".to_string()),
        ("rows".to_string(), a.rows.to_string()),
        ("cols".to_string(), a.cols.to_string()),
        ("seed".to_string(), a.seed.to_string()),
    ])
}

/// Reads the matrix if `path` holds one with the same parameters.
fn read_existing(path: &Path, want: &HashMap<String, String>) -> Option<Array2<f32>> {
    let bytes = std::fs::read(path).ok()?;
    let st = SafeTensors::deserialize(&bytes).ok()?;
    let (_, meta) = SafeTensors::read_metadata(&bytes).ok()?;
    let have = meta.metadata().as_ref()?;
    if want.iter().any(|(k, v)| have.get(k) != Some(v)) {
        return None;
    }
    let t = st.tensor("A").ok()?;
    let (n, m) = (want["rows"].parse().ok()?, want["cols"].parse().ok()?);
    if t.dtype() != Dtype::F32 || t.shape() != [n, m] {
        return None;
    }
    let values: Vec<f32> =
        t.data().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    let rows = Array2::from_shape_vec((n, m), values).ok()?;
    let mut a = Array2::<f32>::zeros((n, m).f());
    a.assign(&rows);
    Some(a)
}

fn write(path: &Path, a: &Array2<f32>, meta: HashMap<String, String>) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let rows = a.as_standard_layout();
    let bytes: Vec<u8> = rows.iter().flat_map(|x| x.to_le_bytes()).collect();
    let view = TensorView::new(Dtype::F32, vec![a.nrows(), a.ncols()], &bytes)
        .map_err(|e| format!("tensor view: {e}"))?;
    let tmp = path.with_extension("safetensors.tmp");
    safetensors::serialize_to_file([("A", view)], Some(meta), &tmp)
        .map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

/// `‖A − U UᵀA‖_F / ‖A‖_F` in f64, 256 columns at a time (the f32 products would round
/// at ~1e-4 relative to `‖A‖`, more than the differences compared here).
fn projection_error(a: ArrayView2<'_, f32>, u: ArrayView2<'_, f32>) -> f64 {
    let u = u.mapv(f64::from);
    let (mut res, mut total) = (0.0f64, 0.0f64);
    let m = a.ncols();
    for start in (0..m).step_by(256) {
        let blk = a.slice(s![.., start..(start + 256).min(m)]).mapv(f64::from);
        total += blk.iter().map(|x| x * x).sum::<f64>();
        let c = btf_linalg::matmul(u.t(), blk.view());
        let r = &blk - &btf_linalg::matmul(u.view(), c.view());
        res += r.iter().map(|x| x * x).sum::<f64>();
    }
    (res / total).sqrt()
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let meta = identity(&args);
    let t = Instant::now();
    let (a, generated) = match read_existing(&args.matrix, &meta) {
        Some(a) => (a, false),
        None => {
            let a = generate(args.rows, args.cols, args.seed);
            if let Err(e) = write(&args.matrix, &a, meta) {
                eprintln!("rsvd_compare: {e}");
                std::process::exit(1);
            }
            (a, true)
        }
    };
    let prepare_s = t.elapsed().as_secs_f64();
    eprintln!(
        "rsvd_compare: {}×{} matrix {} {} in {prepare_s:.1} s",
        args.rows,
        args.cols,
        if generated { "generated and written to" } else { "read from" },
        args.matrix.display()
    );

    let fitter = Fitter::RandomizedSvd(RandomizedSvdParams {
        oversample: args.oversample,
        power_iterations: args.iterations,
    });
    let mut times = Vec::with_capacity(args.runs);
    let mut space = None;
    for run in 0..args.runs {
        let t = Instant::now();
        let fitted = fitter.fit(a.view(), args.k, 1).unwrap_or_else(|e| {
            eprintln!("rsvd_compare: fit failed: {e}");
            std::process::exit(1);
        });
        times.push(t.elapsed().as_secs_f64());
        eprintln!("rsvd_compare: run {} of {}: {:.3} s", run + 1, args.runs, times[run]);
        space = Some(fitted);
    }
    let space = space.expect("runs >= 1");
    let error = projection_error(a.view(), space.basis.view());
    let r = args.rows.min(args.cols);
    let all: f64 = (0..r).map(|i| sigma(i).powi(2)).sum();
    let tail: f64 = (args.k..r).map(|i| sigma(i).powi(2)).sum();
    let best = times.iter().copied().fold(f64::INFINITY, f64::min);
    let out = serde_json::json!({
        "implementation": "btf-model Fitter::RandomizedSvd (faer)",
        "rows": args.rows,
        "cols": args.cols,
        "k": args.k,
        "oversample": args.oversample,
        "power_iterations": args.iterations,
        "normalizer": "CholeskyQR (f64): one pass between power iterations, orthonormal at the end",
        "rayon_threads": std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "all".into()),
        "matrix": args.matrix.display().to_string(),
        "matrix_generated": generated,
        "prepare_s": prepare_s,
        "times_s": times,
        "best_s": best,
        "projection_error": error,
        "optimum_error": (tail / all).sqrt(),
    });
    println!("{out}");
}
