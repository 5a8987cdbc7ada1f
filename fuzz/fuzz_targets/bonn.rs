//! libFuzzer target: [`btf_fuzz::bonn`] on every input.

#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| btf_fuzz::bonn(data));
