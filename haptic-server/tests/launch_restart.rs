//! `haptic-server launch` restarts a mesh worker that exits unasked (issue 12, item 5), with a
//! back-off, while the server and its servo go on; a worker that keeps crashing makes launch
//! give up after a bounded number of restarts in a row. The worker is a shell script standing
//! in for mesh-worker (`HAPTIC_SERVER_WORKER_BIN`): it crashes or SIGKILLs itself on cue and
//! prints a worker summary when launch stops it. Every wait has a deadline.
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn temp_dir(tag: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let d = std::env::temp_dir().join(format!(
        "launch-restart-{tag}-{}-{nanos}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn script(dir: &Path, body: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.join("fake-worker.sh");
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

/// Runs `launch` with the fake worker until it exits (deadline 120 s).
fn launch(worker: &Path, restarts: Option<&str>, prefix: &str, duration_s: &str) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_haptic-server"));
    let _ = cmd
        .args(["launch", "--json", "--await-worker-s", "0"])
        .args(["--duration-s", duration_s, "--prefix", prefix])
        .env("HAPTIC_SERVER_WORKER_BIN", worker)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if let Some(n) = restarts {
        let _ = cmd.env("HAPTIC_SERVER_WORKER_RESTARTS", n);
    }
    let mut child = cmd.spawn().unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("launch did not end within 120 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn prefix(tag: &str) -> String {
    format!("restart{tag}{}", std::process::id())
}

/// A worker SIGKILLed twice (it kills itself on its first two runs) is restarted each time
/// after 0.25 s, then 0.5 s; the third one runs to the end: launch ends normally, its summary
/// counts 2 restarts and carries the last worker's figures, and the server ran its whole
/// duration (its own summary, exit 0).
#[test]
fn a_sigkilled_worker_is_restarted_with_a_backoff_and_the_server_goes_on() {
    let dir = temp_dir("kill");
    let count = dir.join("runs");
    let worker = script(
        &dir,
        &format!(
            r#"n=$(cat "{c}" 2>/dev/null || echo 0); n=$((n+1)); echo $n > "{c}"
if [ $n -le 2 ]; then kill -KILL $$; fi
trap 'echo "{{\"frames\":7,\"skipped\":1,\"fps\":2.5}}"; exit 0' TERM INT
while :; do sleep 0.05; done"#,
            c = count.display()
        ),
    );
    let out = launch(&worker, None, &prefix("kill"), "4");
    let err = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{err}\n{stdout}");
    let restarting: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("mesh-worker exited unasked"))
        .collect();
    assert_eq!(restarting.len(), 2, "{err}");
    assert!(restarting[0].contains("(signal 9)"), "{err}");
    assert!(restarting[0].contains("restarting it in 0.25 s"), "{err}");
    assert!(restarting[1].contains("restarting it in 0.50 s"), "{err}");
    assert_eq!(
        err.lines()
            .filter(|l| l.contains("mesh-worker restarted (pid"))
            .count(),
        2,
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&count).unwrap().trim(), "3");
    let last = stdout.lines().last().unwrap_or("");
    let v: serde_json::Value = serde_json::from_str(last).unwrap();
    assert_eq!(v["worker"]["restarts"], 2, "{last}");
    assert_eq!(
        v["worker"]["frames"], 7,
        "the last worker's figures: {last}"
    );
    let ticks = v["server"]["ticks"].as_u64().unwrap();
    assert!(ticks > 0, "the server ran: {last}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A worker that crashes at once every time: restarted at most N times in a row
/// (`HAPTIC_SERVER_WORKER_RESTARTS`, 2 here), then launch gives up with one line naming the
/// worker's exit, stops the server and exits 1.
#[test]
fn a_worker_that_keeps_crashing_makes_launch_give_up_after_its_restarts() {
    let dir = temp_dir("crash");
    let worker = script(&dir, "echo 'error: fake worker crash' >&2\nexit 3");
    let out = launch(&worker, Some("2"), &prefix("crash"), "600");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let restarting = err
        .lines()
        .filter(|l| l.contains("mesh-worker exited unasked (exit code 3)"))
        .count();
    assert_eq!(restarting, 2, "{err}");
    assert!(err.contains("exited 3 times in a row; giving up"), "{err}");
    assert!(
        err.contains("mesh-worker exited early with exit code 3: error: fake worker crash"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
