//! The `scene_toml` target: `fuzz_bodies::scene_toml` (crates/fuzz-bodies) on libFuzzer's
//! inputs; the stable test suite runs the same body (crates/fuzz-bodies/tests/bodies.rs).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fuzz_bodies::scene_toml(data));
