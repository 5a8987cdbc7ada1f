//! libFuzzer target: [`btf_fuzz::sample_set`] on every input.

#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| btf_fuzz::sample_set(data));
