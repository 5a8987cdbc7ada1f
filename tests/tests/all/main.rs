//! The workspace's end-to-end tests and repository rules, one test binary (one link, one
//! process start): `workspace` checks the crate graph and shared settings over
//! `cargo metadata`; `interop` checks files against the free `btf.hh` loader.

mod interop;
mod workspace;
