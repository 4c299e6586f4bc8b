//! The `scene` topic's snapshot blob decoder (`SceneSnapshot::decode`) on any bytes, with the
//! hash a reader would check (the blob's own, so the decoder itself is reached) and a wrong one.
#![no_main]
use libfuzzer_sys::fuzz_target;
use shm_protocol::SceneSnapshot;
use shm_protocol::scene::blob_hash;

fuzz_target!(|data: &[u8]| {
    let _ = SceneSnapshot::decode(data, blob_hash(data));
    let _ = SceneSnapshot::decode(data, 0);
});
