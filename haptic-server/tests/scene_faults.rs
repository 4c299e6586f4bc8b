//! A fault schedule from the scene file (`[[faults]]`, docs/scene-format.md), the twin of
//! `--inject-fault`: its seconds become ticks at the servo rate served, bad entries are load
//! errors naming the key, and a server serving such a scene injects them (named in the log
//! and the summary's fault bits).
use std::path::PathBuf;
use std::process::Command;

use haptic_server::config::{DEFAULT_SCENE_TOML, ServerConfig};

fn scene_file(tag: &str, faults: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("scene-faults-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ring.toml");
    std::fs::write(&path, format!("{DEFAULT_SCENE_TOML}\n{faults}\n")).unwrap();
    path
}

#[test]
fn scene_faults_become_tick_windows_at_the_scene_rate() {
    let f = scene_file(
        "ok",
        "[[faults]]\nkind = \"nan\"\nstart_s = 0.3\nend_s = 0.5\n\n[[faults]]\nkind = \"panic-publisher\"\nstart_s = 2\n",
    );
    let c = ServerConfig::from_scene(&f).unwrap();
    let got: Vec<String> = c.inject.iter().map(ToString::to_string).collect();
    let rate = c.servo.rate_hz;
    assert_eq!(rate, 1000.0);
    assert_eq!(got, ["nan@300..500", "panic-publisher@2000..2001"]);
    let _ = std::fs::remove_dir_all(f.parent().unwrap());
}

#[test]
fn bad_scene_faults_are_load_errors_naming_the_key() {
    for (tag, entry, key, says) in [
        (
            "kind",
            "[[faults]]\nkind = \"melt\"\nstart_s = 1\n",
            "faults[0].kind",
            "unknown fault kind",
        ),
        (
            "end",
            "[[faults]]\nkind = \"nan\"\nstart_s = 1\nend_s = 0.5\n",
            "faults[0].end_s",
            "> start_s",
        ),
        (
            "start",
            "[[faults]]\nkind = \"nan\"\nstart_s = -1\n",
            "faults[0].start_s",
            "0 ..= 1e6",
        ),
        (
            "unknown-key",
            "[[faults]]\nkind = \"nan\"\nstart_s = 1\nticks = 3\n",
            "ticks",
            "",
        ),
    ] {
        let f = scene_file(tag, entry);
        let e = ServerConfig::from_scene(&f).unwrap_err().to_string();
        assert!(e.contains(key) && e.contains(says), "{tag}: {e}");
        let _ = std::fs::remove_dir_all(f.parent().unwrap());
    }
}

#[test]
fn a_server_serving_a_scene_with_faults_injects_them() {
    let f = scene_file(
        "run",
        "[[faults]]\nkind = \"nan\"\nstart_s = 0.3\nend_s = 0.5\n",
    );
    let prefix = format!("test-scene-faults-{}", std::process::id());
    let o = Command::new(env!("CARGO_BIN_EXE_haptic-server"))
        .args([
            "run",
            "--prefix",
            &prefix,
            "--duration-s",
            "1",
            "--json",
            "--scene",
        ])
        .arg(&f)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("fault injection scheduled") && err.contains("nan@300..500"),
        "{err}"
    );
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out.lines().rev().find(|l| l.starts_with('{')).unwrap();
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    let bits = v["fault_bits"].as_u64().unwrap() as u32;
    assert_ne!(
        bits & wire_bridge::faults::DEVICE_NON_FINITE_READING,
        0,
        "{v}"
    );
    assert!(v["faults"].as_u64().unwrap() >= 200, "{v}");
    let _ = std::fs::remove_dir_all(f.parent().unwrap());
}
