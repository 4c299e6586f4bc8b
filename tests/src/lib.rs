//! Helpers for the system tests: locating the workspace's built binaries.
//!
//! A test binary lives in `<target>/<profile>/deps/`; the workspace's binaries live in
//! `<target>/<profile>/`. `cargo test --workspace` builds every binary before any test runs,
//! so the binary is there and fresh; when a single package is tested (`cargo test -p
//! system-tests`) and the binary is missing, the helper builds it once with the same cargo,
//! profile and target dir. (A binary that exists is used as is: after changing the server,
//! run `cargo test --workspace` or build `haptic-server` first.)
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

static BUILD_LOCK: Mutex<()> = Mutex::new(());

/// The `<target>/<profile>` directory of the running test binary.
///
/// # Panics
///
/// If the test executable's path has no `deps` parent (not run by cargo).
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    let deps = exe.parent().expect("test exe has a parent");
    let dir = if deps.file_name().is_some_and(|n| n == "deps") {
        deps.parent().expect("deps has a parent")
    } else {
        deps
    };
    dir.to_path_buf()
}

/// Path of the workspace binary `bin` of package `package`, building it if it is missing.
///
/// # Panics
///
/// If the build fails.
pub fn workspace_binary(package: &str, bin: &str) -> PathBuf {
    let dir = profile_dir();
    let path = dir.join(bin);
    let _guard = BUILD_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !path.exists() {
        build(package, &dir);
    }
    assert!(path.exists(), "{} was not built", path.display());
    path
}

fn build(package: &str, profile_dir: &Path) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let target_dir = profile_dir.parent().expect("profile dir has a parent");
    let mut cmd = Command::new(cargo);
    let _ = cmd
        .args(["build", "-p", package, "--bins"])
        .arg("--target-dir")
        .arg(target_dir);
    if profile_dir.file_name().is_some_and(|n| n == "release") {
        let _ = cmd.arg("--release");
    }
    let status = cmd
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .expect("run cargo build");
    assert!(status.success(), "cargo build -p {package} failed");
}

/// A service-name prefix no other test or run uses: `systest-<pid>-<ns>-<tag>`.
pub fn unique_prefix(tag: &str) -> String {
    let ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("systest-{}-{ns}-{tag}", std::process::id())
}
