//! dev
#![allow(clippy::print_stdout)]
fn main() { println!("{:?} ms per call", { let (a,b,c) = btf_sampling::fast::micro(); (a, b, c) }); }
