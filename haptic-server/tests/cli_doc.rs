//! `docs/cli.md` names every environment variable the workspace's code reads (`env::var`,
//! `env::var_os`, and `..._ENV` name constants, in every crate's `src/` and build script), has
//! the exit-code table, and the README links it and `docs/scene-format.md`.
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Every `.rs` file under `dir`, recursively.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The sources the binaries are built from: each crate's `src/` and `build.rs`.
fn sources() -> Vec<PathBuf> {
    let root = root();
    let mut crates = vec![
        root.join("haptic-server"),
        root.join("deform-core"),
        root.join("shm-protocol"),
    ];
    for e in std::fs::read_dir(root.join("crates")).unwrap() {
        crates.push(e.unwrap().path());
    }
    let mut files = Vec::new();
    for c in crates {
        rust_files(&c.join("src"), &mut files);
        if c.join("build.rs").is_file() {
            files.push(c.join("build.rs"));
        }
    }
    files.sort();
    files
}

/// The variable names `text` reads: `var("X")`, `var_os("X")`, `_ENV: &str = "X"`, and the
/// string literals of a `for var in ["X", "Y"]` loop that feeds `var_os(var)`.
fn variables(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let literal_after = |s: &str| -> Option<String> {
        let s = s.trim_start().strip_prefix('"')?;
        let end = s.find('"')?;
        Some(s[..end].to_string())
    };
    for pat in ["env::var(", "env::var_os(", "_ENV: &str ="] {
        for (i, _) in text.match_indices(pat) {
            if let Some(name) = literal_after(&text[i + pat.len()..]) {
                out.insert(name);
            }
        }
    }
    for (i, _) in text.match_indices("for var in [") {
        let rest = &text[i + "for var in [".len()..];
        let list = &rest[..rest.find(']').unwrap_or(0)];
        for name in list.split(',').filter_map(literal_after) {
            out.insert(name);
        }
    }
    // Cargo's own variables in build scripts are not the user's environment.
    out.retain(|n| !n.starts_with("CARGO"));
    out
}

#[test]
fn every_environment_variable_read_is_in_docs_cli_md() {
    let doc = read(&root().join("docs/cli.md"));
    let mut read_by = Vec::new();
    for f in sources() {
        for v in variables(&read(&f)) {
            read_by.push((v, f.clone()));
        }
    }
    let names: BTreeSet<&str> = read_by.iter().map(|(v, _)| v.as_str()).collect();
    for known in [
        "HAPTIC_SERVER_WORKER_BIN",
        "BEAMSKEL_CACHE_DIR",
        "OPENHAPTICS_LIB_DIR",
        "OH_SDK_BASE",
        "3DTOUCH_BASE",
    ] {
        assert!(names.contains(known), "{known} not found in the sources");
    }
    let missing: Vec<String> = read_by
        .iter()
        .filter(|(v, _)| !doc.contains(&format!("`{v}`")))
        .map(|(v, f)| format!("{v} (read in {})", f.display()))
        .collect();
    assert!(missing.is_empty(), "not in docs/cli.md: {missing:?}");
    // Read through libraries, not `env::var` here.
    for v in ["RUST_LOG", "IOX2_LOG_LEVEL"] {
        assert!(doc.contains(&format!("`{v}`")), "{v}");
    }
}

#[test]
fn the_variable_scan_finds_what_it_must() {
    let text = r#"
        let a = std::env::var("ONE").ok();
        if let Some(d) = env::var_os( "TWO") {}
        pub const X_ENV: &str = "THREE";
        for var in ["FOUR", "FIVE"] { std::env::var_os(var); }
        std::env::var_os("CARGO_FEATURE_X");
    "#;
    let got: Vec<String> = variables(text).into_iter().collect();
    assert_eq!(got, ["FIVE", "FOUR", "ONE", "THREE", "TWO"]);
}

#[test]
fn docs_cli_md_has_the_exit_codes_and_the_readme_links_the_docs() {
    let doc = read(&root().join("docs/cli.md"));
    for row in ["| 0 |", "| 1 |", "| 2 |"] {
        assert!(doc.contains(row), "no exit-code row `{row}`");
    }
    for bin in ["haptic-server", "mesh-worker", "deform"] {
        assert!(doc.contains(&format!("| `{bin}")), "no row for {bin}");
    }
    let readme = read(&root().join("README.md"));
    for link in ["(docs/cli.md", "(docs/scene-format.md)"] {
        assert!(readme.contains(link), "README does not link {link}");
    }
    // The README's two commands stay as they are.
    assert!(readme.contains("\nbash scripts/demo.sh\n"));
    assert!(readme.contains("\ncargo test --workspace --no-fail-fast\n"));
}
