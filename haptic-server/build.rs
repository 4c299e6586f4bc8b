//! Finds the OpenHaptics HD library when the `openhaptics` feature is on.
//!
//! Linking is attempted only where libHD is found: then this script emits
//! `cargo:rustc-link-lib=HD` and the cfg `openhaptics_sdk`, and the driver calls the real HD
//! API. Without it the crate still builds (CI runs `cargo check --features openhaptics`) and
//! the driver's `open` returns `DeviceOpenError::SdkMissing`.
//!
//! Search order: `$OPENHAPTICS_LIB_DIR`, `$OH_SDK_BASE/lib`, `$3DTOUCH_BASE/lib`,
//! `/usr/lib`, `/usr/lib64`, `/usr/local/lib`, `/usr/lib/x86_64-linux-gnu`,
//! `/opt/OpenHaptics/Developer/lib`.
use std::path::PathBuf;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(openhaptics_sdk)");
    println!("cargo::rerun-if-env-changed=OPENHAPTICS_LIB_DIR");
    println!("cargo::rerun-if-env-changed=OH_SDK_BASE");
    println!("cargo::rerun-if-env-changed=3DTOUCH_BASE");
    if std::env::var_os("CARGO_FEATURE_OPENHAPTICS").is_none() {
        return;
    }
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(d) = std::env::var_os("OPENHAPTICS_LIB_DIR") {
        dirs.push(d.into());
    }
    for var in ["OH_SDK_BASE", "3DTOUCH_BASE"] {
        if let Some(d) = std::env::var_os(var) {
            dirs.push(PathBuf::from(d).join("lib"));
        }
    }
    for d in [
        "/usr/lib",
        "/usr/lib64",
        "/usr/local/lib",
        "/usr/lib/x86_64-linux-gnu",
        "/opt/OpenHaptics/Developer/lib",
    ] {
        dirs.push(d.into());
    }
    let found = dirs
        .iter()
        .find(|d| d.join("libHD.so").exists() || d.join("libHD.a").exists());
    match found {
        Some(dir) => {
            println!("cargo::rustc-link-search=native={}", dir.display());
            println!("cargo::rustc-link-lib=HD");
            println!("cargo::rustc-cfg=openhaptics_sdk");
        }
        None => {
            println!(
                "cargo::warning=openhaptics feature: libHD not found (set OPENHAPTICS_LIB_DIR); the driver will report SdkMissing at open"
            );
        }
    }
}
