//! The one-process cluster fit: every material in turn, merged as it goes.

use btf_core::{Flow, MaterialSource, Progress, Sampling};

use crate::{BlockMerge, ClusterModel, Error, Result};

use super::assemble::{add_ranges, assemble};
use super::material::fit_material_inner;
use super::*;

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

/// Fits the model of all materials of `source`: per material and channel an eigenspace
/// (checkpointed when `params.checkpoint_dir` is set; existing checkpoints are reused, so
/// an interrupted fit resumes), merged by a [`BlockMerge`] to `params.keep` components.
///
/// Progress: one task `fit` of `3·materials` units, one per (material, channel); when
/// [`Progress::advance`] answers [`Flow::Stop`] the fit ends after that checkpoint with
/// [`FitOutcome::Stopped`].
///
/// # Errors
/// [`Error::InvalidParameter`] for an empty source, [`Error::Mismatch`] for materials with
/// different samplings; as
/// [`fit_material`].
pub fn fit_cluster(
    source: &dyn MaterialSource,
    params: &ClusterFitParams,
    progress: &dyn Progress,
) -> Result<FitOutcome> {
    params.check()?;
    let total = source.len();
    if total == 0 {
        return Err(Error::invalid_parameter("fit_cluster", "the material source is empty"));
    }
    if params.checkpoint_dir.is_none() {
        log::debug!("no checkpoint folder: an interrupted fit starts again from the beginning");
    }
    progress.begin("fit", 3 * total as u64);
    let mut merges: [BlockMerge; 3] = std::array::from_fn(|_| BlockMerge::new(params.keep));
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
                    return Err(Error::mismatch(
                        "fit_cluster: samplings of every material",
                        format!("the first material's {}×{} directions", l.len(), v.len()),
                        format!(
                            "{}×{} or other directions in material {}",
                            fit.lights.len(),
                            fit.views.len(),
                            fit.name
                        ),
                    ));
                }
            }
        }
        samples += fit.channels[0].samples;
        add_ranges(&mut range, &mut range_known, fit.value_ranges);
        materials.push(fit.name);
        for (merge, space) in merges.iter_mut().zip(fit.channels) {
            merge.push(space)?;
        }
        if stop {
            progress.finish();
            return Ok(FitOutcome::Stopped { completed: index + 1, total });
        }
    }
    progress.finish();
    let (lights, views) = samplings.expect("at least one material");
    let model = assemble(merges, params, &lights, &views, materials, samples)?
        .with_value_range(range.filter(|_| range_known));
    Ok(FitOutcome::Done(model))
}

impl ClusterFitParams {
    /// Fits the model of every material of `source`: [`fit_cluster`] without progress
    /// reports, so it runs to the end. The stoppable, reporting fit is [`fit_cluster`].
    ///
    /// # Errors
    /// As [`ClusterFitParams::check`] and [`fit_cluster`].
    pub fn fit(&self, source: &dyn MaterialSource) -> Result<ClusterModel> {
        match fit_cluster(source, self, &btf_core::NoProgress)? {
            FitOutcome::Done(model) => Ok(model),
            FitOutcome::Stopped { .. } => unreachable!("a fit stops only when its progress asks"),
        }
    }
}
