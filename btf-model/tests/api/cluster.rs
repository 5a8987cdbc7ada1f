//! Cluster fits: single process, sharded, interrupted and resumed; model files.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use btf_color::ModelChannel;
use btf_core::{Btf, Flow, Limits, MaterialSource, NoProgress, Progress, Sampling};
use btf_model::{
    Checkpoint, ClusterFitParams, ClusterModel, FitOutcome, Fitter, LinearModel, ModelInfo,
    ModelKind, PatchLayout, abtf_matrix, fit_cluster, fit_material, merge_checkpoints,
};
use ndarray::{Array2, Axis, concatenate};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common::*;

/// Small procedural materials: smooth lobes times a per-material texture, linear RGB.
struct Toy {
    count: usize,
    size: usize,
    sampling: Sampling,
    loads: AtomicUsize,
}

impl Toy {
    fn new(count: usize, size: usize) -> Self {
        Toy {
            count,
            size,
            sampling: Sampling::regular_hemisphere(1, 4),
            loads: AtomicUsize::new(0),
        }
    }
}

impl MaterialSource for Toy {
    fn len(&self) -> usize {
        self.count
    }
    fn name(&self, index: usize) -> String {
        format!("toy{:02}", index + 1)
    }
    fn load(&self, index: usize) -> btf_core::Result<Btf> {
        self.loads.fetch_add(1, Ordering::SeqCst);
        let s = &self.sampling;
        let mut btf = Btf::zeros(
            self.size,
            self.size,
            Btf::rgb_names(),
            s.clone(),
            s.clone(),
            &Limits::default(),
        )?;
        let mut rng = ChaCha8Rng::seed_from_u64(index as u64);
        let tex: Vec<f32> =
            (0..self.size * self.size).map(|_| rng.random_range(0.2..1.0)).collect();
        let (nl, nv) = (s.len(), s.len());
        for c in 0..3 {
            for y in 0..self.size {
                for x in 0..self.size {
                    let t = tex[y * self.size + x];
                    let abrdf = btf.abrdf_mut(c, x, y);
                    for v in 0..nv {
                        for l in 0..nl {
                            let lobe = 1.0 + ((l * 3 + v * 5 + c + index) % 7) as f32 * 0.3 * t;
                            abrdf[v * nl + l] = 0.05
                                + t * lobe * (1.0 + 0.2 * c as f32)
                                + rng.random_range(0.0..0.01);
                        }
                    }
                }
            }
        }
        Ok(btf)
    }
}

fn small_params(kind: ModelKind) -> ClusterFitParams {
    ClusterFitParams::new(kind).components([5, 3, 3]).keep(8).seed(9)
}

fn done(outcome: FitOutcome) -> ClusterModel {
    match outcome {
        FitOutcome::Done(m) => m,
        other => panic!("fit did not finish: {other:?}"),
    }
}

/// Same span and singular values (sign-free comparison of two fits).
fn assert_same_model(a: &ClusterModel, b: &ClusterModel, tol: f64) {
    assert_eq!(a.info().components, b.info().components);
    assert_eq!(a.info().materials, b.info().materials);
    assert_eq!(a.info().samples, b.info().samples);
    for c in ModelChannel::ALL {
        let (ma, mb) = (a.channel(c), b.channel(c));
        let scale = f64::from(ma.singular_values()[0]);
        for (x, y) in ma.singular_values().iter().zip(mb.singular_values()) {
            assert!(
                (f64::from(*x) - f64::from(*y)).abs() <= tol * scale,
                "{}: σ {x} vs {y}",
                c.name()
            );
        }
        let pa = btf_linalg::matmul(ma.basis(), ma.basis().t());
        let pb = btf_linalg::matmul(mb.basis(), mb.basis().t());
        let diff = (&pa - &pb).iter().fold(0.0f32, |m, x| m.max(x.abs()));
        assert!(f64::from(diff) <= tol, "{}: projectors differ by {diff}", c.name());
    }
}

/// Deterministic arithmetic on the same thread pool makes the runs agree bit for bit in
/// practice; the assertion allows f32 rounding (`f32_tol` at the basis' row count) so it
/// does not depend on that.
#[test]
fn sharded_fit_equals_the_single_process_fit() {
    let source = Toy::new(5, 6);
    let params = small_params(ModelKind::Abtf { patch: 2 });
    let single = done(fit_cluster(&source, &params, &NoProgress).unwrap());
    assert_eq!(single.info().components, [8, 8, 8]);
    assert_eq!(single.info().samples, 5 * 9);
    assert_eq!(single.info().materials, vec!["toy01", "toy02", "toy03", "toy04", "toy05"]);
    assert_eq!(single.info().fit["keep"], 8);

    let dir = tempfile::tempdir().unwrap();
    let sharded_params = params.clone().checkpoint_dir(dir.path().to_path_buf());
    // Jobs in any order.
    for index in [3, 0, 4, 2, 1] {
        let fit = fit_material(&source, index, &sharded_params).unwrap();
        assert_eq!(fit.name, source.name(index));
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 15);
    let sharded = merge_checkpoints(dir.path(), None).unwrap();
    assert_same_model(&single, &sharded, f32_tol(100));
    // Another keep at merge time.
    let smaller = merge_checkpoints(dir.path(), Some(4)).unwrap();
    assert_eq!(smaller.info().components, [4, 4, 4]);

    // A missing checkpoint is named.
    std::fs::remove_file(dir.path().join(Checkpoint::file_name(2, "toy03", ModelChannel::UOverY)))
        .unwrap();
    let err = merge_checkpoints(dir.path(), None).unwrap_err().to_string();
    assert!(err.contains("2:u_over_y"), "{err}");
}

struct StopAfter {
    units: AtomicU64,
    limit: u64,
}

impl Progress for StopAfter {
    fn begin(&self, _task: &str, _total: u64) {}
    fn advance(&self, units: u64) -> Flow {
        let done = self.units.fetch_add(units, Ordering::SeqCst) + units;
        if done >= self.limit { Flow::Stop } else { Flow::Continue }
    }
    fn finish(&self) {}
}

#[test]
fn interrupted_fit_resumes_from_its_checkpoints() {
    let source = Toy::new(3, 6);
    let dir = tempfile::tempdir().unwrap();
    let params = small_params(ModelKind::Abrdf).checkpoint_dir(dir.path().to_path_buf());
    let stop = StopAfter { units: AtomicU64::new(0), limit: 4 };
    // Stop after the 4th checkpoint: material 0 complete, material 1's log_y written.
    assert_eq!(
        fit_cluster(&source, &params, &stop).unwrap(),
        FitOutcome::Stopped { completed: 1, total: 3 }
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 4);
    assert!(dir.path().join(Checkpoint::file_name(1, "toy02", ModelChannel::LogY)).exists());
    let loads_before = source.loads.load(Ordering::SeqCst);
    let resumed = done(fit_cluster(&source, &params, &NoProgress).unwrap());
    // Material 0 came entirely from checkpoints; 1 and 2 were loaded once each.
    assert_eq!(source.loads.load(Ordering::SeqCst) - loads_before, 2);
    let fresh = done(fit_cluster(&source, &small_params(ModelKind::Abrdf), &NoProgress).unwrap());
    assert_same_model(&fresh, &resumed, f32_tol(25));

    // Different parameters refuse the old checkpoints.
    let other = params.clone().seed(10);
    let err = fit_cluster(&source, &other, &NoProgress).unwrap_err().to_string();
    assert!(err.contains("other parameters"), "{err}");
}

/// A checkpoint records what its material was: a rerun after an input file was replaced
/// (same name, other content) refuses it instead of mixing old and new materials.
#[test]
fn checkpoints_of_another_input_are_refused() {
    let toy = Toy::new(3, 6);
    let dir = tempfile::tempdir().unwrap();
    let files: Vec<std::path::PathBuf> = (0..2)
        .map(|i| {
            let path = dir.path().join(format!("m{i}.bdi"));
            let options = btf_io::WriteOptions { format: btf_io::Format::Bdi, components: None };
            btf_io::write(&path, &toy.load(i).unwrap(), &options).unwrap();
            path
        })
        .collect();
    let source = btf_io::FileSource::new(files.clone(), btf_io::ReadOptions::default());
    let ck = dir.path().join("ck");
    let params = small_params(ModelKind::Abrdf).checkpoint_dir(ck.clone());
    let stop = StopAfter { units: AtomicU64::new(0), limit: 3 };
    assert_eq!(
        fit_cluster(&source, &params, &stop).unwrap(),
        FitOutcome::Stopped { completed: 1, total: 2 }
    );
    // The same files resume; one replaced is refused, naming the checkpoint and both inputs.
    done(fit_cluster(&source, &params, &NoProgress).unwrap());
    let options = btf_io::WriteOptions { format: btf_io::Format::Bdi, components: None };
    btf_io::write(&files[0], &toy.load(2).unwrap(), &options).unwrap();
    let err = fit_cluster(&source, &params, &NoProgress).unwrap_err();
    let msg = err.to_string();
    match &err {
        btf_model::Error::File { path, what } => {
            assert_eq!(path, &ck.join(Checkpoint::file_name(0, "m0", ModelChannel::LogY)));
            assert!(what.contains("checkpoint of another input"), "{msg}");
            assert_eq!(what.matches("m0.bdi").count(), 2, "both fingerprints named: {msg}");
        }
        other => panic!("expected Error::File, got {other:?}"),
    }
    assert!(msg.contains("0000-m0.log_y.safetensors"), "{msg}");
}

/// Nothing truncated (per-material k ≥ its rank, keep ≥ the total): the cluster model is
/// the exact SVD of all training matrices side by side — checks data assembly, seeds,
/// colour transform and merge end to end.
#[test]
fn untruncated_cluster_fit_is_the_svd_of_all_materials() {
    let source = Toy::new(3, 6);
    let p = 2;
    let params = ClusterFitParams::new(ModelKind::Abtf { patch: p })
        .components([9, 9, 9])
        .keep(27)
        .fitter(Fitter::ExactSvd);
    let model = done(fit_cluster(&source, &params, &NoProgress).unwrap());
    for c in ModelChannel::ALL {
        let blocks: Vec<Array2<f32>> = (0..3)
            .map(|i| {
                let mut b = source.load(i).unwrap();
                b.encode_model11().unwrap();
                abtf_matrix(&b, c.index(), p, PatchLayout::NonOverlapping).unwrap()
            })
            .collect();
        let views: Vec<_> = blocks.iter().map(|b| b.view()).collect();
        let all = concatenate(Axis(1), &views).unwrap();
        let s = btf_linalg::singular_values(all.mapv(f64::from).view()).unwrap();
        let m = model.channel(c);
        assert_eq!(m.components(), 27);
        for (i, &si) in s.iter().enumerate() {
            let mi = f64::from(m.singular_values()[i]);
            assert!((mi - si).abs() <= f32_tol(100) * s[0], "{} σ{i}: {mi} vs {si}", c.name());
        }
        assert!(projection_error(m.basis(), all.view()) < f32_tol(100));
        assert!(m.orthonormality_error() < f32_tol(100));
    }
}

#[test]
fn model_file_round_trips_and_reports_its_metadata() {
    let source = Toy::new(2, 6);
    let params = small_params(ModelKind::Abtf { patch: 3 }).mean(true);
    let model = done(fit_cluster(&source, &params, &NoProgress).unwrap());
    assert!(model.channel(ModelChannel::LogY).mean().is_some());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("toy.safetensors");
    model.save(&path).unwrap();
    let back = ClusterModel::load(&path).unwrap();
    assert_eq!(back, model, "bit-exact round trip");
    let info = ModelInfo::read(&path).unwrap();
    assert_eq!(&info, model.info());
    assert_eq!(info.kind, ModelKind::Abtf { patch: 3 });
    assert_eq!(info.rows(), 9 * 25);
    assert_eq!(info.color_model, 11);
    assert!(info.tool_version.starts_with("btf-model "));
    assert_eq!(info.fit["fitter"]["method"], "randomized_svd");

    // Two cluster models merge into a global one (the ABRDF recipe).
    let merged = ClusterModel::merge(&[model.clone(), back], 6).unwrap();
    assert_eq!(merged.info().materials.len(), 4);
    assert_eq!(merged.info().components, [6, 6, 6]);
}

/// The fit records each channel's training range (colour model 11), computed here from the
/// materials directly; the sharded merge, a saved file and a merge of models carry the same
/// range (a merge: the union).
#[test]
fn fits_record_the_training_range() {
    let source = Toy::new(3, 6);
    let mut want = [[f32::INFINITY, f32::NEG_INFINITY]; 3];
    for i in 0..source.len() {
        let mut b = source.load(i).unwrap();
        b.encode_model11().unwrap();
        let plane = b.texels() * b.pairs();
        for (c, w) in want.iter_mut().enumerate() {
            for &v in &b.data()[c * plane..(c + 1) * plane] {
                *w = [w[0].min(v), w[1].max(v)];
            }
        }
    }
    let params = small_params(ModelKind::Abrdf);
    let single = done(fit_cluster(&source, &params, &NoProgress).unwrap());
    assert_eq!(single.info().value_range, Some(want));

    let dir = tempfile::tempdir().unwrap();
    let sharded_params = params.clone().checkpoint_dir(dir.path().to_path_buf());
    for index in 0..source.len() {
        fit_material(&source, index, &sharded_params).unwrap();
    }
    assert_eq!(merge_checkpoints(dir.path(), None).unwrap().info().value_range, Some(want));

    let path = dir.path().join("model.safetensors");
    single.save(&path).unwrap();
    assert_eq!(ClusterModel::load(&path).unwrap().info().value_range, Some(want));
    assert_eq!(ModelInfo::read(&path).unwrap().value_range, Some(want));

    // Merging with a model of a wider range takes the union; with one of unknown range,
    // the union is unknown.
    let wider = single.clone().with_value_range(Some([[-20.0, 0.5], [0.0, 0.0], [0.0, 0.0]]));
    let merged = ClusterModel::merge(&[single.clone(), wider], 8).unwrap();
    let r = merged.info().value_range.unwrap();
    assert_eq!(r[0], [-20.0, want[0][1].max(0.5)]);
    assert_eq!(r[1], [want[1][0].min(0.0), want[1][1].max(0.0)]);
    let unknown = single.clone().with_value_range(None);
    assert_eq!(ClusterModel::merge(&[single, unknown], 8).unwrap().info().value_range, None);
}
