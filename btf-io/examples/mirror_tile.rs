//! A larger DFMF file from a smaller one, for tests at the size real files have: the
//! texture is repeated with every other copy mirrored (so no seam is a jump), the factors
//! are read and written without forming the product.
//!
//! `cargo run --release -p btf-io --example mirror_tile -- IN.btf SIDE OUT.btf` writes a
//! SIDE×SIDE texel DFMF whose `U` and singular values are IN's and whose texel `(x, y)` is
//! IN's texel `(mirror(x), mirror(y))`.

// An example's one line of output is its result.
#![allow(clippy::print_stdout)]

use std::path::PathBuf;

use btf_io::{ChannelFactors, ReadOptions};
use ndarray::Array2;

/// The source coordinate of `x` on an axis of `n` texels repeated with mirroring.
fn mirror(x: usize, n: usize) -> usize {
    let period = x % (2 * n);
    if period < n { period } else { 2 * n - 1 - period }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, side, output] = args.as_slice() else {
        return Err("usage: mirror_tile IN.btf SIDE OUT.btf".into());
    };
    let side: usize = side.parse().map_err(|_| format!("SIDE must be a count, got {side:?}"))?;
    let small = btf_io::read_dfmf_factors(&PathBuf::from(input), &ReadOptions::default())?;
    let (w, h) = (small.width, small.height);
    let planes = small
        .planes
        .iter()
        .map(|p| {
            let k = p.s.len();
            let sxv = Array2::from_shape_fn((side * side, k), |(t, j)| {
                let (x, y) = (mirror(t % side, w), mirror(t / side, h));
                p.sxv[[y * w + x, j]]
            });
            ChannelFactors { s: p.s.clone(), u: p.u.clone(), sxv }
        })
        .collect();
    let big = btf_io::DfmfFactors { width: side, height: side, planes, ..small };
    btf_io::write_dfmf_factors(&PathBuf::from(output), &big)?;
    println!("wrote {output}: {side}×{side} texels from {w}×{h} of {input}");
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn mirror_repeats_and_reflects() {
        let got: Vec<usize> = (0..9).map(|x| super::mirror(x, 3)).collect();
        assert_eq!(got, [0, 1, 2, 2, 1, 0, 0, 1, 2]);
    }
}
