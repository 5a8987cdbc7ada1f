//! The cluster model from the three channels' merges, and the union of the materials' value
//! ranges.

use std::time::Instant;

use btf_color::ModelChannel;
use btf_core::Sampling;

use crate::{BlockMerge, ChannelModel, ClusterModel, Result};

use super::*;

/// Adds a material's ranges to the running union; `known` turns false for good once a
/// material's range is unknown (a checkpoint from an older version).
pub(super) fn add_ranges(
    acc: &mut Option<[[f32; 2]; 3]>,
    known: &mut bool,
    ranges: [Option<[f32; 2]>; 3],
) {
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

pub(super) fn assemble(
    merges: [BlockMerge; 3],
    params: &ClusterFitParams,
    lights: &Sampling,
    views: &Sampling,
    materials: Vec<String>,
    samples: u64,
) -> Result<ClusterModel> {
    let mut channels = Vec::with_capacity(3);
    for (c, merge) in ModelChannel::ALL.into_iter().zip(merges) {
        let t = Instant::now();
        let space = merge.finish()?;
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
