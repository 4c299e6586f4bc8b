//! The `snapshot_decode` target: `fuzz_bodies::snapshot_decode` (crates/fuzz-bodies) on libFuzzer's
//! inputs; the stable test suite runs the same body (crates/fuzz-bodies/tests/bodies.rs).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fuzz_bodies::snapshot_decode(data));
