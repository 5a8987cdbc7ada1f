//! libFuzzer target: [`btf_fuzz::manifest`] on every input.

#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| btf_fuzz::manifest(data));
