//! API tests of `btf-model` (one test binary).

mod common;
mod fitters;
mod merging;
