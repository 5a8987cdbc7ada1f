//! API tests of `btf-model` (one test binary).

mod cluster;
mod common;
mod fitters;
mod merging;
mod python;
mod factors;
