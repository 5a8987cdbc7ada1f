//! The last step of a sharded fit: a folder of checkpoints merged into the cluster model.

use std::path::{Path, PathBuf};

use btf_color::ModelChannel;

use crate::{BlockMerge, ClusterModel, Error, Result};

use super::assemble::{add_ranges, assemble};
use super::checkpoint::is_checkpoint_name;
use super::*;

/// The final step of a sharded fit: merges every checkpoint in `dir` (as written by
/// [`fit_material`] jobs) into the cluster model, in material order by the same [`BlockMerge`]
/// as [`fit_cluster`], keeping `keep` components (default: the `keep` the jobs were run
/// with). Only files named as [`Checkpoint::file_name`] makes them are considered; only
/// headers are read up front, each basis is loaded when its turn comes.
///
/// # Errors
/// [`Error::File`] if no checkpoints are found, some materials or channels are missing
/// or doubled, or the checkpoints disagree in parameters or samplings; as
/// [`Checkpoint::load`].
pub fn merge_checkpoints(dir: &Path, keep: Option<usize>) -> Result<ClusterModel> {
    let mut heads = Vec::new();
    for path in btf_core::list_files(dir)? {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        if is_checkpoint_name(name) {
            heads.push((Checkpoint::load_header(&path)?, path));
        }
    }
    let Some((first, first_path)) = heads.first().map(|(h, p)| (h.clone(), p.clone())) else {
        return Err(Error::File {
            path: dir.to_path_buf(),
            what: "holds no checkpoints (*.safetensors)".into(),
        });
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
            return Err(Error::File {
                path: path.clone(),
                what: format!(
                    "comes from another run than {} (parameters, samplings or material count differ)",
                    first_path.display()
                ),
            });
        }
        let slot = &mut slots[h.index][h.channel.index()];
        if slot.is_some() {
            return Err(Error::File {
                path: path.clone(),
                what: format!("a second checkpoint for material {} {}", h.index, h.channel.name()),
            });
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
        return Err(Error::File {
            path: dir.to_path_buf(),
            what: format!(
                "{} of {} checkpoints missing (material:channel {}); rerun those jobs",
                missing.len(),
                3 * total,
                missing.join(", ")
            ),
        });
    }
    let mut params = first.params.clone();
    if let Some(k) = keep {
        params.keep = k;
    }
    params.check()?;
    let mut merges: [BlockMerge; 3] = std::array::from_fn(|_| BlockMerge::new(params.keep));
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
            merges[c.index()].push(ck.space)?;
        }
        add_ranges(&mut range, &mut range_known, ranges);
    }
    Ok(assemble(merges, &params, &first.lights, &first.views, names, samples)?
        .with_value_range(range.filter(|_| range_known)))
}
