//! "Fuzz" runs of the scene parser (issue 12, item 6), as proptests with many cases:
//! `cargo fuzz` is not set up here (docs/reliability.md says why). `Scene::from_toml_str`
//! must return a scene or a `SceneLoadError` for any text - never panic, never hang:
//!
//! - arbitrary strings (mostly not TOML);
//! - each shipped scene with bytes overwritten, inserted or cut (mostly TOML, often with a
//!   value out of range or of the wrong type, an unknown key, a broken table).
//!
//! Cases per property: `FUZZ_CASES` (default 500).
use deform_core::scene::Scene;
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(500)
}

fn shipped() -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut v: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "toml").then(|| std::fs::read_to_string(&p).ok())?
        })
        .collect();
    v.sort();
    v
}

/// Bytes that make TOML interesting when dropped in.
const TOKENS: &[&str] = &[
    "=",
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    ",",
    "\"",
    "'",
    "\n",
    "#",
    ".",
    "-",
    "1e308",
    "-1",
    "nan",
    "inf",
    "0",
    "1e-320",
    "true",
    "\"\u{0}\"",
    "9999999999999999999999",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn any_text_parses_or_fails(text in ".{0,2000}") {
        let _ = Scene::from_toml_str(&text, "fuzz.toml");
    }

    #[test]
    fn damaged_shipped_scenes_parse_or_fail(
        which in any::<usize>(),
        edits in proptest::collection::vec((any::<usize>(), 0usize..TOKENS.len(), any::<bool>()), 1..8),
        cut in any::<usize>(),
    ) {
        let all = shipped();
        let mut text = all[which % all.len()].clone();
        for (at, tok, replace) in edits {
            let mut i = at % (text.len() + 1);
            while !text.is_char_boundary(i) {
                i -= 1;
            }
            if replace && i < text.len() {
                let mut j = i + 1;
                while !text.is_char_boundary(j) {
                    j += 1;
                }
                text.replace_range(i..j, TOKENS[tok]);
            } else {
                text.insert_str(i, TOKENS[tok]);
            }
        }
        let mut c = cut % (text.len() + 1);
        while !text.is_char_boundary(c) {
            c -= 1;
        }
        text.truncate(c.max(text.len() / 2));
        let _ = Scene::from_toml_str(&text, "fuzz.toml");
    }
}

#[test]
fn the_seed_scenes_load() {
    let all = shipped();
    assert!(all.len() >= 5, "{} shipped scenes", all.len());
    for t in &all {
        Scene::from_toml_str(t, "seed.toml").unwrap();
    }
}
