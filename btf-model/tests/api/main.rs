//! API tests of `btf-model` (one test binary).

mod block_merge;
mod cluster;
mod common;
mod factored;
mod factors;
mod fitters;
mod merging;
mod python;
