//! The merge step of a cluster fit on its own: the checkpoints of a fit (one eigenspace per
//! material and channel, e.g. from `paper_scale MATERIALS SIZE DIR`) merged by the tree of
//! pairwise merges (`merge_tree`) and by the block merge (`BlockMerge`) the fits use,
//! alternately, on the same leaves, with the time of each and how far the two models
//! differ:
//!
//! ```sh
//! cargo build --release -p btf-model --example paper_scale --example merge_scale
//! target/release/examples/paper_scale 11 48 /tmp/leaves
//! target/release/examples/merge_scale /tmp/leaves [ROUNDS] [KEEP]
//! ```
//!
//! Timings go to stderr (an example is a program, so it prints).
#![allow(clippy::print_stderr)]

use std::path::PathBuf;
use std::time::Instant;

use btf_color::ModelChannel;
use btf_model::{BlockMerge, Checkpoint, EigenSpace, merge_tree};

fn main() {
    let mut args = std::env::args().skip(1);
    let dir = PathBuf::from(args.next().expect("usage: merge_scale DIR [ROUNDS] [KEEP]"));
    let rounds: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(2);
    let keep_arg: Option<usize> = args.next().and_then(|a| a.parse().ok());
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("read the checkpoint folder")
        .map(|e| e.expect("folder entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "safetensors"))
        .collect();
    paths.sort();
    for channel in ModelChannel::ALL {
        let mut leaves: Vec<(usize, EigenSpace, usize)> = Vec::new();
        for path in &paths {
            let ck = Checkpoint::load(path).expect("load a checkpoint");
            if ck.channel == channel {
                leaves.push((ck.index, ck.space, ck.params.keep));
            }
        }
        leaves.sort_by_key(|(index, _, _)| *index);
        let Some(&(_, ref first, fit_keep)) = leaves.first() else { continue };
        let keep = keep_arg.unwrap_or(fit_keep);
        let widths: usize = leaves.iter().map(|(_, s, _)| s.components()).sum();
        eprintln!(
            "{}: {} leaves of {} rows, {widths} components in all, keep {keep}",
            channel.name(),
            leaves.len(),
            first.dim()
        );
        let spaces: Vec<EigenSpace> = leaves.into_iter().map(|(_, s, _)| s).collect();
        let (mut tree, mut block) = (None, None);
        for round in 0..rounds {
            let t = Instant::now();
            tree = Some(merge_tree(spaces.clone(), keep).expect("tree merge"));
            let tree_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let mut merge = BlockMerge::new(keep);
            for s in spaces.iter().cloned() {
                merge.push(s).expect("block merge");
            }
            block = Some(merge.finish().expect("block merge"));
            let block_s = t.elapsed().as_secs_f64();
            eprintln!(
                "  round {round}: tree {tree_s:.1} s, block {block_s:.1} s ({:.2}×)",
                tree_s / block_s
            );
        }
        let (tree, block) = (tree.expect("a round"), block.expect("a round"));
        let s0 = f64::from(tree.singular_values[0]);
        let dsigma = tree
            .singular_values
            .iter()
            .zip(&block.singular_values)
            .map(|(&a, &b)| f64::from((a - b).abs()) / s0)
            .fold(0.0, f64::max);
        // Mean cos² of the principal angles between the two bases: 1 for the same span.
        let cross = btf_linalg::matmul(tree.basis.t(), block.basis.view());
        let k = tree.components().min(block.components());
        let agreement = cross.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>() / k as f64;
        let energy = |s: &EigenSpace| s.energy();
        eprintln!(
            "  components tree {} block {}; max |Δσ|/σ₁ {dsigma:.2e}; span agreement {agreement:.6}; \
             energy tree {:.6e} block {:.6e}",
            tree.components(),
            block.components(),
            energy(&tree),
            energy(&block)
        );
    }
}
