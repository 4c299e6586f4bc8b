//! Finds the OpenHaptics HD library when the `openhaptics` feature is on.
//!
//! ```text
//! feature hd-standin   cfg openhaptics_sdk, nothing linked here: the symbols come from the
//!                      in-repository stand-in (crates/hd-standin, tests only)
//! feature openhaptics  search for libHD.so / libHD.a (Linux) or hd.lib / HD.lib (Windows):
//!                      found    -> link it, cfg openhaptics_sdk, rerun-if-changed on the file,
//!                                  and an rpath to $OPENHAPTICS_LIB_DIR when the library came
//!                                  from there (a custom folder the loader does not search)
//!                      missing  -> a cargo warning; the driver's open reports SdkMissing
//! ```
//!
//! Search order: `$OPENHAPTICS_LIB_DIR`, `$OH_SDK_BASE/lib` (and `lib/x64/Release`,
//! `lib/x64`, the Windows SDK's layout), `$3DTOUCH_BASE/lib` (same), then on Linux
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
    if std::env::var_os("CARGO_FEATURE_HD_STANDIN").is_some() {
        println!("cargo::rustc-cfg=openhaptics_sdk");
        return;
    }
    let windows = std::env::var("CARGO_CFG_TARGET_OS").is_ok_and(|os| os == "windows");
    let custom = std::env::var_os("OPENHAPTICS_LIB_DIR").map(PathBuf::from);
    let mut dirs: Vec<PathBuf> = Vec::new();
    dirs.extend(custom.clone());
    for var in ["OH_SDK_BASE", "3DTOUCH_BASE"] {
        if let Some(d) = std::env::var_os(var) {
            let lib = PathBuf::from(d).join("lib");
            dirs.push(lib.join("x64").join("Release"));
            dirs.push(lib.join("x64"));
            dirs.push(lib);
        }
    }
    if !windows {
        for d in [
            "/usr/lib",
            "/usr/lib64",
            "/usr/local/lib",
            "/usr/lib/x86_64-linux-gnu",
            "/opt/OpenHaptics/Developer/lib",
        ] {
            dirs.push(d.into());
        }
    }
    let names: &[&str] = if windows {
        &["hd.lib", "HD.lib"]
    } else {
        &["libHD.so", "libHD.a"]
    };
    match find(&dirs, names) {
        Some((dir, file)) => {
            println!("cargo::rerun-if-changed={}", file.display());
            println!("cargo::rustc-link-search=native={}", dir.display());
            println!("cargo::rustc-link-lib=HD");
            let from_custom = custom.as_deref().is_some_and(|c| c == dir);
            if !windows && from_custom && file.extension().is_some_and(|e| e == "so") {
                println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
            }
            println!("cargo::rustc-cfg=openhaptics_sdk");
        }
        None => {
            println!(
                "cargo::warning=openhaptics feature: the HD library ({}) was not found (set OPENHAPTICS_LIB_DIR); the driver will report SdkMissing at open",
                names.join(" or ")
            );
        }
    }
}

fn find(dirs: &[PathBuf], names: &[&str]) -> Option<(PathBuf, PathBuf)> {
    dirs.iter().find_map(|d| {
        names
            .iter()
            .map(|n| d.join(n))
            .find(|f| f.exists())
            .map(|f| (d.clone(), f))
    })
}
