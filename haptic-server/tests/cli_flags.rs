//! Every duration and rate flag is validated by clap (issue 12: `--await-worker-s 1e300` was a
//! `Duration::from_secs_f64` panic, exit 101): a bad value is exit code 2 and one line naming
//! the flag and the valid range; `--inject-fault` is parsed the same way.
use std::process::Command;

fn run(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_haptic-server"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn out_of_range_and_non_finite_flags_are_clap_errors_not_panics() {
    let cases: &[(&[&str], &str, &str)] = &[
        (
            &["run", "--await-worker-s", "1e300"],
            "--await-worker-s",
            "0 to 1e6 s",
        ),
        (
            &["run", "--await-worker-s=-1"],
            "--await-worker-s",
            "0 to 1e6 s",
        ),
        (
            &["run", "--duration-s", "NaN"],
            "--duration-s",
            "not finite",
        ),
        (
            &["run", "--duration-s", "inf"],
            "--duration-s",
            "not finite",
        ),
        (&["run", "--duration-s", "0"], "--duration-s", "more than 0"),
        // --rate-hz and --fps are the old spellings of --servo-hz and --graphics-hz (hidden
        // aliases): clap names the new ones
        (&["run", "--rate-hz", "1e300"], "--servo-hz", "1..=10000 Hz"),
        (&["run", "--servo-hz", "0"], "--servo-hz", "1..=10000 Hz"),
        (
            &["baseline", "--duration-s", "1e300"],
            "--duration-s",
            "at most 1e6 s",
        ),
        (
            &["baseline", "--rate-hz", "0.5"],
            "--servo-hz",
            "1..=10000 Hz",
        ),
        (
            &["launch", "--fps", "1e-300"],
            "--graphics-hz",
            "0.001 to 10000 Hz",
        ),
        (
            &["launch", "--graphics-hz", "1e300"],
            "--graphics-hz",
            "0.001 to 10000 Hz",
        ),
        (
            &["run", "--inject-fault", "melt@1..2"],
            "--inject-fault",
            "unknown fault kind",
        ),
        (
            &["run", "--inject-fault", "nan@9..3"],
            "--inject-fault",
            "END must be greater",
        ),
        (
            &["run", "--inject-fault", "nan"],
            "--inject-fault",
            "KIND@START..END",
        ),
    ];
    for (args, flag, why) in cases {
        let (code, err) = run(args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(flag) && err.contains(why), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

/// `haptic-server run --inject-fault` as a process: a NaN window early in the default scene's run
/// is counted, named in the summary's fault bits and in the log, the force is back to zero at
/// the end, and the run ends normally (exit 0); a panic ends it with exit 1, never a hang.
#[test]
fn inject_fault_from_the_command_line_is_named_and_survived() {
    let prefix = format!("test-cli-inject-{}", std::process::id());
    let out = Command::new(env!("CARGO_BIN_EXE_haptic-server"))
        .args(["run", "--prefix", &prefix, "--duration-s", "2.5", "--json"])
        .args(["--inject-fault", "nan@300..500"])
        .env("RUST_LOG", "info")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    let bits = v["fault_bits"].as_u64().unwrap() as u32;
    assert_ne!(
        bits & wire_bridge::faults::DEVICE_NON_FINITE_READING,
        0,
        "{v}"
    );
    assert!(v["faults"].as_u64().unwrap() >= 200, "{v}");
    assert_eq!(v["ramped_to_zero"].as_bool(), Some(true));
    assert!(
        err.contains("nan@300..500"),
        "the schedule is logged: {err}"
    );
    assert!(
        err.contains("device_non_finite_reading"),
        "the fault is named in the log: {err}"
    );
    assert!(
        err.contains("fault latched: the force ramps to zero")
            && err.contains("fault cleared: the force ramps back in"),
        "the latch and the recovery are logged: {err}"
    );

    let prefix = format!("test-cli-panic-{}", std::process::id());
    let out = Command::new(env!("CARGO_BIN_EXE_haptic-server"))
        .args(["run", "--prefix", &prefix, "--duration-s", "20"])
        .args(["--inject-fault", "panic@500"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("the servo thread panicked") && err.contains("ramped to zero"),
        "{err}"
    );
}
