//! libFuzzer target: [`btf_fuzz::ubo2003`] on every input.

#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| btf_fuzz::ubo2003(data));
