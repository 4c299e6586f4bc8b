//! The scene parser (`Scene::from_toml_str`) on any text: a scene or a typed error, never a
//! panic, a hang or an allocation beyond the input's size.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = deform_core::scene::Scene::from_toml_str(text, "fuzz.toml");
    }
});
