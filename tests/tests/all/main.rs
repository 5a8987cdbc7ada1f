//! The workspace's end-to-end tests and repository rules, one test binary (one link, one
//! process start): `workspace` checks the crate graph and shared settings over
//! `cargo metadata`; `modules` forbids module cycles within a crate; `sizes` limits the
//! length of source files and functions; `interop` checks files against the free `btf.hh` loader;
//! `fuzz_replay` runs every committed fuzz input through its target's function.

mod fuzz_replay;
mod interop;
mod modules;
mod sizes;
mod workspace;
