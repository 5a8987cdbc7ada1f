//! Fuzzes the Bonn header parser: any bytes must give `Ok` or an error, never a panic, a
//! hang or an allocation beyond the default limits. Also decodes what parses, under a small
//! memory limit, so the plane and chunk readers are exercised too.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if btf_io::parse_header_bytes(data).is_ok() {
        let options = btf_io::ReadOptions {
            limits: btf_io::Limits { max_bytes: 64 << 20 },
            ..btf_io::ReadOptions::default()
        };
        let _ = btf_io::read_bytes(data, &options);
    }
});
