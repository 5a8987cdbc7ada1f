//! API tests of `btf-model` (one test binary).

mod cluster;
mod common;
mod factored;
mod factors;
mod fitters;
mod merging;
mod python;
