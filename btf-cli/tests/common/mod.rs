//! Helpers shared by the end-to-end tests: run the built `btf` binary.
// Each test file is its own crate and uses only some of these.
#![allow(dead_code)]

use std::process::{Command, Output};

/// Runs `btf ARGS` and returns its output, whatever the exit status.
pub fn btf(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_btf")).args(args).output().expect("the binary runs")
}

/// Runs `btf ARGS`, which must succeed, and returns its stdout.
#[track_caller]
pub fn ok(args: &[&str]) -> String {
    let out = btf(args);
    assert!(out.status.success(), "btf {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("stdout is UTF-8")
}
