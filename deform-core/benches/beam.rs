//! Beam benchmarks (divan).
fn main() {
    divan::main();
}
