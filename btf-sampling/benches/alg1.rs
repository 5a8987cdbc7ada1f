//! Algorithm 1 bench (placeholder).
fn main() {}
