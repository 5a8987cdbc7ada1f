//! Fitting the model of a material cluster (method.md §3): per material and channel an
//! eigenspace, each written as a checkpoint, then a balanced tree merge.
//!
//! Materials stream one at a time from a [`MaterialSource`]; only one material (and, per
//! channel, its one data matrix) is in memory, plus the `O(log N)` partial merges.
//! Materials stored as factors (DFMF) are fitted from the factors without their product
//! (see [`fit_material`]).
//! Parallelism is one level only: materials are fitted one after the other and the big
//! matrix products inside each fit use the rayon pool (btf-linalg).
//!
//! Three ways to run it, with the same result:
//! - [`fit_cluster`]: everything in one process; with a checkpoint folder an interrupted
//!   run resumes where it stopped;
//! - [`fit_material`] per material as independent jobs (a batch scheduler's job array)
//!   writing into one checkpoint folder, then [`merge_checkpoints`].

use std::path::{Path, PathBuf};
use std::time::Instant;

use btf_color::{ColorModel, ModelChannel};
use btf_io::{Btf, DfmfFactors, Flow, MaterialSource, Progress, Sampling};
use serde::{Deserialize, Serialize};

use crate::file::{to_json, tool_version};
use crate::tensors::{Tensor, TensorFile, file_error};
use crate::{
    ChannelModel, ClusterModel, EigenSpace, Error, Fitter, ModelKind, PatchGrid, Result, TreeMerge,
    abrdf_matrix, abtf_matrix, eigenspace_of_abtf_factors, eigenspace_of_factors, patch_positions,
};

/// Parameters of a cluster fit. Defaults (`ClusterFitParams::default()`), from the paper:
/// - `kind`: ABTF with 3×3 patches;
/// - `components`: 200 for log Y, 100 each for U/Y and V/Y per material (ABRDF the same);
/// - `keep`: 2048 components after the merge;
/// - `fitter`: [`Fitter::default`] (the randomized SVD, see ARCHITECTURE.md);
/// - `seed`: 0 (each material and channel gets its own seed derived from it);
/// - `mean`: `false` (no mean subtraction, method.md §3);
/// - `checkpoint_dir`: `None` (no checkpoints, no resume).
///
/// Built with [`ClusterFitParams::new`] and the setters (each takes and returns the
/// parameters), then [`fit`](ClusterFitParams::fit); the fields stay public for reading
/// and for changing one of an existing set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct ClusterFitParams {
    /// ABRDF or ABTF (with patch size); ABTF fits use non-overlapping patches.
    pub kind: ModelKind,
    /// Components fitted per material, per channel (`ModelChannel::ALL` order).
    pub components: [usize; 3],
    /// Components kept after merging.
    pub keep: usize,
    /// The per-material fitting method.
    pub fitter: Fitter,
    /// Seed of all random starts and sketches.
    pub seed: u64,
    /// Fit centred data and merge with Hall et al.'s mean update.
    pub mean: bool,
    /// Where per-(material, channel) checkpoints go; not part of the recorded parameters.
    #[serde(skip)]
    pub checkpoint_dir: Option<PathBuf>,
}

impl Default for ClusterFitParams {
    fn default() -> Self {
        ClusterFitParams {
            kind: ModelKind::Abtf { patch: 3 },
            components: [200, 100, 100],
            keep: 2048,
            fitter: Fitter::default(),
            seed: 0,
            mean: false,
            checkpoint_dir: None,
        }
    }
}

impl ClusterFitParams {
    /// The defaults (listed on the type) for a model of `kind`.
    pub fn new(kind: ModelKind) -> Self {
        ClusterFitParams { kind, ..ClusterFitParams::default() }
    }

    /// Components fitted per material for log Y, U/Y and V/Y.
    pub fn components(mut self, components: [usize; 3]) -> Self {
        self.components = components;
        self
    }

    /// Components kept after merging.
    pub fn keep(mut self, keep: usize) -> Self {
        self.keep = keep;
        self
    }

    /// The per-material fitting method.
    pub fn fitter(mut self, fitter: Fitter) -> Self {
        self.fitter = fitter;
        self
    }

    /// Seed of all random starts and sketches.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Whether to fit centred data (Hall et al.'s mean update when merging).
    pub fn mean(mut self, mean: bool) -> Self {
        self.mean = mean;
        self
    }

    /// Where per-(material, channel) checkpoints go: a rerun resumes from them.
    pub fn checkpoint_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.checkpoint_dir = Some(dir.into());
        self
    }

    /// Fits the model of every material of `source`: [`fit_cluster`] without progress
    /// reports, so it runs to the end. The stoppable, reporting fit is [`fit_cluster`].
    ///
    /// # Errors
    /// As [`ClusterFitParams::check`] and [`fit_cluster`].
    pub fn fit(&self, source: &dyn MaterialSource) -> Result<ClusterModel> {
        match fit_cluster(source, self, &btf_io::NoProgress)? {
            FitOutcome::Done(model) => Ok(model),
            FitOutcome::Stopped { .. } => unreachable!("a fit stops only when its progress asks"),
        }
    }

    /// Checks the parameters once.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for zero components, `keep == 0`, patch size 0, or
    /// invalid fitter parameters.
    pub fn check(&self) -> Result<()> {
        let bad = |reason: String| Err(Error::InvalidParameter { what: "cluster fit", reason });
        if self.components.contains(&0) {
            return bad(format!("components must be >= 1 per channel, got {:?}", self.components));
        }
        if self.keep == 0 {
            return bad("keep must be >= 1".into());
        }
        if self.kind.patch() == 0 {
            return bad("patch size must be >= 1".into());
        }
        self.fitter.check()
    }

    /// What must agree between a checkpoint and a run that reuses it.
    fn fingerprint(&self, channel: ModelChannel) -> serde_json::Value {
        serde_json::json!({
            "kind": self.kind,
            "components": self.components[channel.index()],
            "fitter": self.fitter,
            "seed": self.seed,
            "mean": self.mean,
        })
    }

    /// The seed of one material's channel: a SplitMix64 mix of the run's seed, the
    /// material index and the channel, so shards reproduce the single-process run.
    fn seed_for(&self, index: usize, channel: ModelChannel) -> u64 {
        let mut z = self
            .seed
            .wrapping_add((index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
            .wrapping_add(channel.index() as u64 + 1);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// How [`fit_cluster`] ended.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum FitOutcome {
    /// All materials fitted and merged.
    Done(ClusterModel),
    /// The progress sink asked to stop; every finished (material, channel) is in the
    /// checkpoint folder (if one was given), and a rerun resumes from there.
    Stopped {
        /// Materials fully fitted.
        completed: usize,
        /// Materials in the source.
        total: usize,
    },
}

/// The per-material result: one eigenspace per channel.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialFit {
    /// Index in the source.
    pub index: usize,
    /// The material's name.
    pub name: String,
    /// Its light sampling.
    pub lights: Sampling,
    /// Its view sampling.
    pub views: Sampling,
    /// Eigenspaces in `ModelChannel::ALL` order.
    pub channels: [EigenSpace; 3],
    /// Per channel `[min, max]` of the material's data (colour model 11); `None` for a
    /// channel loaded from a checkpoint that does not record it.
    pub value_ranges: [Option<[f32; 2]>; 3],
}

/// One (material, channel) eigenspace on disk: a safetensors file with tensors `basis`
/// (`[n', k]`, row-major), `singular_values` and, for centred fits, `mean`, and the run's
/// parameters in its metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The material's index in the source.
    pub index: usize,
    /// Materials in the source (so a merge can tell whether any are missing).
    pub total: usize,
    /// The material's name.
    pub material: String,
    /// The channel.
    pub channel: ModelChannel,
    /// The light sampling.
    pub lights: Sampling,
    /// The view sampling.
    pub views: Sampling,
    /// The parameters of the run that wrote it (without the checkpoint folder).
    pub params: ClusterFitParams,
    /// The eigenspace.
    pub space: EigenSpace,
    /// `[min, max]` of the channel's data, if recorded.
    pub value_range: Option<[f32; 2]>,
    /// What the material was: [`MaterialSource::fingerprint`] when it was fitted.
    pub input: serde_json::Value,
}

/// `format` value of checkpoint files.
pub const CHECKPOINT_FORMAT: &str = "sparse-btf-checkpoint";
/// `format_version` of checkpoint files: 2 records the input's fingerprint.
const CHECKPOINT_VERSION: &str = "2";

impl Checkpoint {
    /// `0003-gravel04.log_y.safetensors`.
    pub fn file_name(index: usize, material: &str, channel: ModelChannel) -> String {
        format!("{index:04}-{material}.{}.safetensors", channel.name())
    }

    /// Writes the checkpoint into `dir` (atomically) and returns its path.
    ///
    /// # Errors
    /// [`Error::Io`] if writing fails.
    pub fn save(&self, dir: &Path) -> Result<PathBuf> {
        let path = dir.join(Self::file_name(self.index, &self.material, self.channel));
        let mut tensors = vec![
            ("basis".to_string(), Tensor::Matrix(self.space.basis.view())),
            ("singular_values".to_string(), Tensor::Vector(self.space.singular_values.view())),
        ];
        if let Some(mean) = &self.space.mean {
            tensors.push(("mean".to_string(), Tensor::Vector(mean.view())));
        }
        let mut meta = std::collections::BTreeMap::from([
            ("format".to_string(), CHECKPOINT_FORMAT.to_string()),
            ("format_version".to_string(), CHECKPOINT_VERSION.to_string()),
            ("input".to_string(), self.input.to_string()),
            ("index".to_string(), self.index.to_string()),
            ("total".to_string(), self.total.to_string()),
            ("material".to_string(), self.material.clone()),
            ("channel".to_string(), self.channel.name().to_string()),
            ("samples".to_string(), self.space.samples.to_string()),
            ("lights".to_string(), to_json(&self.lights)),
            ("views".to_string(), to_json(&self.views)),
            ("params".to_string(), to_json(&self.params)),
            ("tool_version".to_string(), tool_version()),
        ]);
        if let Some(r) = self.value_range {
            meta.insert("value_range".to_string(), to_json(&r));
        }
        crate::tensors::write(&path, tensors, meta)?;
        Ok(path)
    }

    /// Reads a checkpoint, checking the tensor shapes against its samplings and kind.
    ///
    /// # Errors
    /// [`Error::File`] for a file that is not a valid checkpoint; [`Error::Io`].
    pub fn load(path: &Path) -> Result<Checkpoint> {
        let (mut head, mut file) = Self::open(path)?;
        let rows = head.params.kind.texels_per_column() * head.lights.len() * head.views.len();
        let k = match file.shape("basis") {
            Some(&[r, k]) if r == rows => k,
            other => {
                return Err(file_error(
                    path,
                    format!(
                        "tensor `basis` has shape {other:?}, {rows} rows expected from the kind and samplings"
                    ),
                ));
            }
        };
        head.space.basis = file.read_matrix("basis", rows, k)?;
        head.space.singular_values = file.read_vector("singular_values", k)?;
        if head.params.mean {
            head.space.mean = Some(file.read_vector("mean", rows)?);
        }
        Ok(head)
    }

    /// The checkpoint's metadata, with an empty eigenspace (for planning a merge without
    /// loading every basis).
    ///
    /// # Errors
    /// As [`Checkpoint::load`].
    pub fn load_header(path: &Path) -> Result<Checkpoint> {
        Ok(Self::open(path)?.0)
    }

    fn open(path: &Path) -> Result<(Checkpoint, TensorFile)> {
        let file = TensorFile::open(path)?;
        let meta = file.metadata();
        let get = |key: &str| -> Result<&str> {
            meta.get(key)
                .map(String::as_str)
                .ok_or_else(|| file_error(path, format!("metadata key `{key}` is missing")))
        };
        if get("format")? != CHECKPOINT_FORMAT {
            return Err(file_error(path, "not a sparse-btf checkpoint".into()));
        }
        if get("format_version")? != CHECKPOINT_VERSION {
            return Err(file_error(
                path,
                format!(
                    "checkpoint format version {}, this tool reads {CHECKPOINT_VERSION} (which records the input's fingerprint); delete it or use another checkpoint folder",
                    get("format_version")?
                ),
            ));
        }
        let num = |key: &str| -> Result<u64> {
            get(key)?.parse().map_err(|e| file_error(path, format!("metadata `{key}`: {e}")))
        };
        let json = |key: &str| -> Result<serde_json::Value> {
            serde_json::from_str(get(key)?)
                .map_err(|e| file_error(path, format!("metadata `{key}`: {e}")))
        };
        let de = |key: &str| -> Result<Sampling> {
            serde_json::from_value(json(key)?)
                .map_err(|e| file_error(path, format!("metadata `{key}`: {e}")))
        };
        let channel = ModelChannel::from_name(get("channel")?).ok_or_else(|| {
            file_error(path, format!("unknown channel `{}`", get("channel").unwrap_or_default()))
        })?;
        let params: ClusterFitParams = serde_json::from_value(json("params")?)
            .map_err(|e| file_error(path, format!("metadata `params`: {e}")))?;
        let to_usize =
            |v: u64| usize::try_from(v).map_err(|_| file_error(path, format!("{v} out of range")));
        let value_range = match meta.get("value_range") {
            None => None,
            Some(text) => match serde_json::from_str::<[f32; 2]>(text) {
                Ok([lo, hi]) if lo.is_finite() && hi.is_finite() && lo <= hi => Some([lo, hi]),
                _ => {
                    return Err(file_error(
                        path,
                        format!("metadata `value_range` = `{text}`: not a finite [min, max]"),
                    ));
                }
            },
        };
        let head = Checkpoint {
            index: to_usize(num("index")?)?,
            total: to_usize(num("total")?)?,
            material: get("material")?.to_string(),
            channel,
            lights: de("lights")?,
            views: de("views")?,
            params,
            space: EigenSpace {
                basis: ndarray::Array2::zeros((0, 0)),
                singular_values: ndarray::Array1::zeros(0),
                samples: num("samples")?,
                mean: None,
            },
            value_range,
            input: json("input")?,
        };
        Ok((head, file))
    }
}

/// Fits one material (all three channels) — the independent job of a sharded fit. With a
/// checkpoint folder, channels whose checkpoint already exists (made with the same
/// parameters) are loaded instead of refitted, and new ones are written.
///
/// Factored path: when the source offers the material's model-11 channels as stored
/// factors `D_c = U_c·SxV_cᵀ` of rank `K_c` ([`MaterialSource::load_factors`]; a
/// [`btf_io::FileSource`] does for DFMF files, the UBO2014 format) and `params.mean` is
/// false, each channel's eigenspace is computed from the factors alone, exactly (f64 QR of
/// the factors and an SVD of a small core, [`eigenspace_of_factors`]; ABTF:
/// [`eigenspace_of_abtf_factors`] over the same non-overlapping patches as the dense path),
/// so no `n×m` matrix is formed and `params.fitter` and the seeds are not used. It keeps
/// `components[c]` vectors, at most `K_c` (the rank of the data). A centred fit
/// (`mean: true`) always takes the dense path: the centred data are not the stored product.
/// Checkpoints are the same either way. Which path was taken is logged (`log::info`).
///
/// # Errors
/// [`Error::Mismatch`] if the material is not three-channel RGB or colour model 11 or is
/// too small for one patch; [`Error::File`] if an existing checkpoint was made with other
/// parameters; errors of the source, the fitter and the file system.
pub fn fit_material(
    source: &dyn MaterialSource,
    index: usize,
    params: &ClusterFitParams,
) -> Result<MaterialFit> {
    params.check()?;
    Ok(fit_material_inner(source, index, params, &mut || Flow::Continue)?.expect("never stopped"))
}

/// `None` if `after_channel` asked to stop.
fn fit_material_inner(
    source: &dyn MaterialSource,
    index: usize,
    params: &ClusterFitParams,
    after_channel: &mut dyn FnMut() -> Flow,
) -> Result<Option<MaterialFit>> {
    let total = source.len();
    if index >= total {
        return Err(Error::InvalidParameter {
            what: "fit_material",
            reason: format!("material index {index}, the source has {total}"),
        });
    }
    let name = source.name(index);
    if let Some(dir) = &params.checkpoint_dir {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io(btf_io::Error::io(dir, e)))?;
    }
    // What the material is now; a checkpoint of anything else must not be reused.
    let input = if params.checkpoint_dir.is_some() {
        source.fingerprint(index)?
    } else {
        serde_json::Value::Null
    };
    // Existing checkpoints first.
    let mut done: [Option<Checkpoint>; 3] = [None, None, None];
    if let Some(dir) = &params.checkpoint_dir {
        for c in ModelChannel::ALL {
            let path = dir.join(Checkpoint::file_name(index, &name, c));
            if path.exists() {
                let ck = Checkpoint::load(&path)?;
                if ck.params.fingerprint(c) != params.fingerprint(c)
                    || ck.index != index
                    || ck.total != total
                {
                    return Err(file_error(
                        &path,
                        format!(
                            "checkpoint made with other parameters ({} of {} materials, {}); delete it or use another checkpoint folder",
                            ck.index,
                            ck.total,
                            ck.params.fingerprint(c)
                        ),
                    ));
                }
                if ck.input != input {
                    return Err(file_error(
                        &path,
                        format!(
                            "checkpoint of another input: it was fitted on {}, material {index} is now {input}; delete it or use another checkpoint folder",
                            ck.input
                        ),
                    ));
                }
                log::info!("{name}: {} loaded from checkpoint", c.name());
                done[c.index()] = Some(ck);
            }
        }
    }
    let mut data: Option<Loaded> = None;
    let mut samplings: Option<(Sampling, Sampling)> =
        done.iter().flatten().next().map(|c| (c.lights.clone(), c.views.clone()));
    let mut spaces: Vec<EigenSpace> = Vec::with_capacity(3);
    let mut value_ranges = [None; 3];
    for c in ModelChannel::ALL {
        if let Some(ck) = done[c.index()].take() {
            value_ranges[c.index()] = ck.value_range;
            spaces.push(ck.space);
            if after_channel() == Flow::Stop && c != ModelChannel::VOverY {
                return Ok(None);
            }
            continue;
        }
        if data.is_none() {
            let loaded = load(source, index, &name, params)?;
            let (l, v) = loaded.samplings();
            if let Some((sl, sv)) = &samplings
                && !(sl.same_directions(l, 1e-9) && sv.same_directions(v, 1e-9))
            {
                return Err(Error::Mismatch(format!(
                    "material {name}: its samplings differ from its checkpoints'"
                )));
            }
            samplings = Some((l.clone(), v.clone()));
            data = Some(loaded);
        }
        let t = Instant::now();
        let k = params.components[c.index()];
        let seed = params.seed_for(index, c);
        let range = match data.as_ref().expect("loaded above") {
            Loaded::Dense(b) => dense_range(b, c.index()),
            Loaded::Factors(f) => {
                let p = &f.planes[c.index()];
                factor_range(p.u.view(), p.sxv.view())
            }
        };
        value_ranges[c.index()] = Some(range);
        let space = match data.as_ref().expect("loaded above") {
            Loaded::Dense(b) => match params.kind {
                ModelKind::Abrdf => {
                    fit_one(&params.fitter, abrdf_matrix(b, c.index())?, k, seed, params.mean)?
                }
                ModelKind::Abtf { patch } => {
                    let d = abtf_matrix(b, c.index(), patch, PatchGrid::NonOverlapping)?;
                    fit_one(&params.fitter, d.view(), k, seed, params.mean)?
                }
            },
            Loaded::Factors(f) => {
                let p = &f.planes[c.index()];
                match params.kind {
                    ModelKind::Abrdf => eigenspace_of_factors(p.u.view(), p.sxv.t(), k)?,
                    ModelKind::Abtf { patch } => {
                        let positions =
                            patch_positions(f.width, f.height, patch, PatchGrid::NonOverlapping);
                        if positions.is_empty() {
                            return Err(Error::Mismatch(format!(
                                "no {patch}×{patch} patch fits a {}×{} texture",
                                f.width, f.height
                            )));
                        }
                        eigenspace_of_abtf_factors(
                            p.u.view(),
                            p.sxv.t(),
                            f.width,
                            f.height,
                            patch,
                            &positions,
                            k,
                        )?
                    }
                }
            }
        };
        log::info!(
            "{name}: {} → {} components of {}×{} in {:.1} s",
            c.name(),
            space.components(),
            space.dim(),
            space.samples,
            t.elapsed().as_secs_f64()
        );
        if let Some(dir) = &params.checkpoint_dir {
            let (lights, views) = samplings.clone().expect("set when loading");
            let ck = Checkpoint {
                index,
                total,
                material: name.clone(),
                channel: c,
                lights,
                views,
                params: params.clone(),
                space,
                value_range: Some(range),
                input: input.clone(),
            };
            ck.save(dir)?;
            spaces.push(ck.space);
        } else {
            spaces.push(space);
        }
        if after_channel() == Flow::Stop && c != ModelChannel::VOverY {
            return Ok(None);
        }
    }
    let (lights, views) = samplings.expect("at least one channel");
    Ok(Some(MaterialFit {
        index,
        name,
        lights,
        views,
        channels: spaces.try_into().expect("three channels"),
        value_ranges,
    }))
}

/// `[min, max]` of one channel of a dense BTF (finite values only).
fn dense_range(b: &Btf, channel: usize) -> [f32; 2] {
    let plane = b.texels() * b.pairs();
    finite_range(&b.data()[channel * plane..(channel + 1) * plane])
}

fn finite_range(values: &[f32]) -> [f32; 2] {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if lo > hi { [0.0, 0.0] } else { [lo, hi] }
}

/// `[min, max]` of a stored product `U·SxVᵀ` (pairs × texels), formed a block of texels at
/// a time (64 MiB of f32 per block), never whole.
fn factor_range(u: ndarray::ArrayView2<'_, f32>, sxv: ndarray::ArrayView2<'_, f32>) -> [f32; 2] {
    let block = ((16usize << 20) / u.nrows().max(1)).clamp(1, sxv.nrows().max(1));
    let mut acc = [f32::INFINITY, f32::NEG_INFINITY];
    for start in (0..sxv.nrows()).step_by(block) {
        let rows = sxv.slice(ndarray::s![start..(start + block).min(sxv.nrows()), ..]);
        let product = btf_linalg::matmul(u, rows.t());
        let [lo, hi] = finite_range(product.as_slice_memory_order().expect("owned product"));
        acc = [acc[0].min(lo), acc[1].max(hi)];
    }
    if acc[0] > acc[1] { [0.0, 0.0] } else { acc }
}

/// Adds a material's ranges to the running union; `known` turns false for good once a
/// material's range is unknown (a checkpoint from an older version).
fn add_ranges(acc: &mut Option<[[f32; 2]; 3]>, known: &mut bool, ranges: [Option<[f32; 2]>; 3]) {
    let [Some(a), Some(b), Some(c)] = ranges else {
        *known = false;
        return;
    };
    let r = [a, b, c];
    *acc = Some(match acc {
        None => r,
        Some(o) => std::array::from_fn(|i| [o[i][0].min(r[i][0]), o[i][1].max(r[i][1])]),
    });
}

/// One material's data as the fit sees it: the dense model-11 BTF, or the stored factors
/// of its model-11 channels ([`MaterialSource::load_factors`]).
#[allow(clippy::large_enum_variant)]
enum Loaded {
    Dense(Btf),
    Factors(DfmfFactors),
}

impl Loaded {
    fn samplings(&self) -> (&Sampling, &Sampling) {
        match self {
            Loaded::Dense(b) => (b.lights(), b.views()),
            Loaded::Factors(f) => (&f.lights, &f.views),
        }
    }
}

/// Loads material `index`: its factors if the source has them and the fit has no mean
/// (a centred fit needs the data minus their mean, no longer a product of the stored
/// factors), else the dense BTF, encoded to colour model 11.
fn load(
    source: &dyn MaterialSource,
    index: usize,
    name: &str,
    params: &ClusterFitParams,
) -> Result<Loaded> {
    let t = Instant::now();
    if !params.mean
        && let Some(f) = source.load_factors(index)?
    {
        let (n, m) = (f.lights.len() * f.views.len(), f.width * f.height);
        let ok = f.color_model == ColorModel::YlogUdivYVdivY
            && f.planes.len() == 3
            && f.planes
                .iter()
                .all(|p| p.u.nrows() == n && p.sxv.nrows() == m && p.u.ncols() == p.sxv.ncols());
        if !ok {
            return Err(Error::Mismatch(format!(
                "material {name}: the source's factors are not three colour-model-11 channels of {n} direction pairs × {m} texels"
            )));
        }
        log::info!(
            "{name}: factored path, {}×{} texels, K = {:?}, loaded in {:.1} s",
            f.width,
            f.height,
            f.planes.iter().map(|p| p.u.ncols()).collect::<Vec<_>>(),
            t.elapsed().as_secs_f64()
        );
        return Ok(Loaded::Factors(f));
    }
    let mut b = source.load(index)?;
    if !b.is_model11() {
        if b.channel_count() != 3 {
            return Err(Error::Mismatch(format!(
                "material {name} has channels {:?}; linear RGB or colour model 11 is needed",
                b.channel_names()
            )));
        }
        b.encode_model11()?;
    }
    log::info!(
        "{name}: dense path{}, loaded {}×{} texels in {:.1} s",
        if params.mean { " (centred fit)" } else { "" },
        b.width(),
        b.height(),
        t.elapsed().as_secs_f64()
    );
    Ok(Loaded::Dense(b))
}

/// Whether a file name has the form [`Checkpoint::file_name`] gives (other files in the
/// folder, such as a model written next to the checkpoints, are ignored).
/// The checkpoints in `dir` of `source`'s materials that were fitted on another input: their
/// recorded fingerprint differs from [`MaterialSource::fingerprint`] now (a replaced file,
/// another crop or size). A fit refuses these; a caller that wants those materials fitted
/// anew removes them first. Only checkpoints under the names this source's materials
/// would use are examined, so other files in `dir` are left alone.
///
/// # Errors
/// As [`Checkpoint::load_header`] and [`MaterialSource::fingerprint`].
pub fn stale_checkpoints(dir: &Path, source: &dyn MaterialSource) -> Result<Vec<PathBuf>> {
    let mut stale = Vec::new();
    for index in 0..source.len() {
        let name = source.name(index);
        let mut input = None;
        for c in ModelChannel::ALL {
            let path = dir.join(Checkpoint::file_name(index, &name, c));
            if !path.is_file() {
                continue;
            }
            let recorded = Checkpoint::load_header(&path)?.input;
            let now = match &input {
                Some(v) => v,
                None => input.insert(source.fingerprint(index)?),
            };
            if &recorded != now {
                stale.push(path);
            }
        }
    }
    Ok(stale)
}

fn is_checkpoint_name(name: &str) -> bool {
    let digits = name.bytes().take_while(u8::is_ascii_digit).count();
    digits >= 4
        && name[digits..].starts_with('-')
        && ModelChannel::ALL.iter().any(|c| name.ends_with(&format!(".{}.safetensors", c.name())))
}

fn fit_one(
    fitter: &Fitter,
    data: ndarray::ArrayView2<'_, f32>,
    k: usize,
    seed: u64,
    mean: bool,
) -> Result<EigenSpace> {
    if mean { fitter.fit_centered(data, k, seed) } else { fitter.fit(data, k, seed) }
}

/// Fits the model of all materials of `source`: per material and channel an eigenspace
/// (checkpointed when `params.checkpoint_dir` is set; existing checkpoints are reused, so
/// an interrupted fit resumes), merged along a balanced tree to `params.keep` components.
///
/// Progress: one task `fit` of `3·materials` units, one per (material, channel); when
/// [`Progress::advance`] answers [`Flow::Stop`] the fit ends after that checkpoint with
/// [`FitOutcome::Stopped`].
///
/// # Errors
/// [`Error::Mismatch`] for an empty source or materials with different samplings; as
/// [`fit_material`].
pub fn fit_cluster(
    source: &dyn MaterialSource,
    params: &ClusterFitParams,
    progress: &dyn Progress,
) -> Result<FitOutcome> {
    params.check()?;
    let total = source.len();
    if total == 0 {
        return Err(Error::Mismatch("the material source is empty".into()));
    }
    if params.checkpoint_dir.is_none() {
        log::debug!("no checkpoint folder: an interrupted fit starts again from the beginning");
    }
    progress.begin("fit", 3 * total as u64);
    let mut trees: [TreeMerge; 3] = std::array::from_fn(|_| TreeMerge::new(params.keep));
    let mut materials = Vec::with_capacity(total);
    let mut samples = 0u64;
    let mut samplings: Option<(Sampling, Sampling)> = None;
    let (mut range, mut range_known) = (None, true);
    for index in 0..total {
        let mut stop = false;
        let fit = fit_material_inner(source, index, params, &mut || {
            let flow = progress.advance(1);
            stop |= flow == Flow::Stop;
            flow
        })?;
        let Some(fit) = fit else {
            progress.finish();
            return Ok(FitOutcome::Stopped { completed: index, total });
        };
        match &samplings {
            None => samplings = Some((fit.lights.clone(), fit.views.clone())),
            Some((l, v)) => {
                if !(l.same_directions(&fit.lights, 1e-9) && v.same_directions(&fit.views, 1e-9)) {
                    return Err(Error::Mismatch(format!(
                        "material {} is sampled at {}×{} directions, the first material at {}×{} (or at other directions)",
                        fit.name,
                        fit.lights.len(),
                        fit.views.len(),
                        l.len(),
                        v.len()
                    )));
                }
            }
        }
        samples += fit.channels[0].samples;
        add_ranges(&mut range, &mut range_known, fit.value_ranges);
        materials.push(fit.name);
        for (tree, space) in trees.iter_mut().zip(fit.channels) {
            tree.push(space)?;
        }
        if stop {
            progress.finish();
            return Ok(FitOutcome::Stopped { completed: index + 1, total });
        }
    }
    progress.finish();
    let (lights, views) = samplings.expect("at least one material");
    let model = assemble(trees, params, &lights, &views, materials, samples)?
        .with_value_range(range.filter(|_| range_known));
    Ok(FitOutcome::Done(model))
}

fn assemble(
    trees: [TreeMerge; 3],
    params: &ClusterFitParams,
    lights: &Sampling,
    views: &Sampling,
    materials: Vec<String>,
    samples: u64,
) -> Result<ClusterModel> {
    let mut channels = Vec::with_capacity(3);
    for (c, tree) in ModelChannel::ALL.into_iter().zip(trees) {
        let t = Instant::now();
        let space = tree.finish()?;
        log::info!(
            "merged {}: {} components in {:.1} s",
            c.name(),
            space.components(),
            t.elapsed().as_secs_f64()
        );
        channels.push(ChannelModel::from_eigenspace(
            params.kind,
            c,
            lights.clone(),
            views.clone(),
            space,
        )?);
    }
    ClusterModel::new(
        channels.try_into().expect("three channels"),
        materials,
        samples,
        serde_json::to_value(params).expect("plain data serialise"),
    )
}

/// The final step of a sharded fit: merges every checkpoint in `dir` (as written by
/// [`fit_material`] jobs) into the cluster model, in material order along the same tree
/// as [`fit_cluster`], keeping `keep` components (default: the `keep` the jobs were run
/// with). Only files named as [`Checkpoint::file_name`] makes them are considered; only
/// headers are read up front, each basis is loaded when its turn comes.
///
/// # Errors
/// [`Error::Mismatch`] if no checkpoints are found, some materials or channels are
/// missing, or the checkpoints disagree in parameters or samplings; as [`Checkpoint::load`].
pub fn merge_checkpoints(dir: &Path, keep: Option<usize>) -> Result<ClusterModel> {
    let mut heads = Vec::new();
    for path in btf_io::list_files(dir)? {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        if is_checkpoint_name(name) {
            heads.push((Checkpoint::load_header(&path)?, path));
        }
    }
    let Some((first, first_path)) = heads.first().map(|(h, p)| (h.clone(), p.clone())) else {
        return Err(Error::Mismatch(format!(
            "no checkpoints (*.safetensors) in {}",
            dir.display()
        )));
    };
    let total = first.total;
    let mut slots: Vec<[Option<PathBuf>; 3]> = vec![[None, None, None]; total];
    let mut names = vec![String::new(); total];
    for (h, path) in &heads {
        let same_run = h.total == total
            && ModelChannel::ALL
                .iter()
                .all(|&c| h.params.fingerprint(c) == first.params.fingerprint(c))
            && h.params.keep == first.params.keep
            && h.lights.same_directions(&first.lights, 1e-9)
            && h.views.same_directions(&first.views, 1e-9);
        if !same_run || h.index >= total {
            return Err(Error::Mismatch(format!(
                "{} and {} come from different runs (parameters, samplings or material count differ)",
                path.display(),
                first_path.display()
            )));
        }
        let slot = &mut slots[h.index][h.channel.index()];
        if slot.is_some() {
            return Err(Error::Mismatch(format!(
                "two checkpoints for material {} {}",
                h.index,
                h.channel.name()
            )));
        }
        *slot = Some(path.clone());
        names[h.index] = h.material.clone();
    }
    let missing: Vec<String> = slots
        .iter()
        .enumerate()
        .flat_map(|(i, s)| {
            ModelChannel::ALL
                .iter()
                .filter(move |c| s[c.index()].is_none())
                .map(move |c| format!("{i}:{}", c.name()))
        })
        .collect();
    if !missing.is_empty() {
        return Err(Error::Mismatch(format!(
            "{} of {} checkpoints missing in {} (material:channel {}); rerun those jobs",
            missing.len(),
            3 * total,
            dir.display(),
            missing.join(", ")
        )));
    }
    let mut params = first.params.clone();
    if let Some(k) = keep {
        params.keep = k;
    }
    params.check()?;
    let mut trees: [TreeMerge; 3] = std::array::from_fn(|_| TreeMerge::new(params.keep));
    let mut samples = 0u64;
    let (mut range, mut range_known) = (None, true);
    for slot in &slots {
        let mut ranges = [None; 3];
        for (c, path) in ModelChannel::ALL.iter().zip(slot) {
            let ck = Checkpoint::load(path.as_ref().expect("checked"))?;
            if *c == ModelChannel::LogY {
                samples += ck.space.samples;
            }
            ranges[c.index()] = ck.value_range;
            trees[c.index()].push(ck.space)?;
        }
        add_ranges(&mut range, &mut range_known, ranges);
    }
    Ok(assemble(trees, &params, &first.lights, &first.views, names, samples)?
        .with_value_range(range.filter(|_| range_known)))
}
