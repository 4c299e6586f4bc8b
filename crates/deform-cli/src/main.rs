//! `deform`: the operator's tool.
fn main() {}
