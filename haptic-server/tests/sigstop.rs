//! `kill -STOP` / `kill -CONT` of a running server (issue 12: a debugger, a preempted VM): the
//! run goes on to its `--duration-s` (iceoryx2 reports the interrupted sleep as an interrupt;
//! before, that ended the server about every other time), the tick after each stop is counted
//! as a stall, and no tick changes the force by more than `slew * period` (5 N at 1 kHz).
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

#[test]
fn stopping_and_continuing_the_server_neither_ends_it_nor_bypasses_the_slew_limit() {
    let prefix = format!("test-sigstop-{}", std::process::id());
    let mut child = Command::new(env!("CARGO_BIN_EXE_haptic-server"))
        .args(["run", "--prefix", &prefix, "--duration-s", "4", "--json"])
        .env("RUST_LOG", "info")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = mpsc::channel::<String>();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    // wait (with a deadline) until the servo loop has ticked: the first once-a-second `servo`
    // statistics line
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut log = Vec::new();
    while !log.iter().any(|l: &String| l.contains("lateness_p99_us")) {
        let left = deadline.saturating_duration_since(Instant::now());
        match rx.recv_timeout(left) {
            Ok(l) => log.push(l),
            Err(_) => panic!("the server did not start: {log:?}"),
        }
    }
    let pid = child.id() as libc::pid_t;
    for _ in 0..3 {
        // the stall under test (not a synchronisation): 0.3 s stopped, then 0.2 s running
        // SAFETY: signals to our own child process.
        #[allow(unsafe_code)]
        unsafe {
            assert_eq!(libc::kill(pid, libc::SIGSTOP), 0);
        }
        std::thread::sleep(Duration::from_millis(300));
        #[allow(unsafe_code)]
        // SAFETY: as above.
        unsafe {
            assert_eq!(libc::kill(pid, libc::SIGCONT), 0);
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let out = child.wait_with_output().unwrap();
    let _ = reader.join();
    log.extend(rx.try_iter());
    let err = log.join("\n");
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        !err.contains("termination requested"),
        "a stop/continue is no termination request: {err}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert!(v["stalls"].as_u64().unwrap() >= 3, "{v}");
    assert!(
        v["duration_s"].as_f64().unwrap() > 3.5,
        "the run lasted its duration: {v}"
    );
    let step = v["max_force_step_n"].as_f64().unwrap();
    let bound = 5000.0 / v["configured_rate_hz"].as_f64().unwrap();
    assert!(
        step <= bound * (1.0 + 1e-9),
        "{step} N in one tick (bound {bound} N): {v}"
    );
    assert!(
        v["max_force_n"].as_f64().unwrap() > 1.0,
        "the probe pressed: {v}"
    );
    println!(
        "FAULT-MATRIX|`kill -STOP` 0.3 s / `kill -CONT`, 3 times (the server process, debug build)|not ramped (timing): at most {step:.3} N per tick, {} stalls counted|yes: the run lasts its `--duration-s`|tests/sigstop.rs::stopping_and_continuing_the_server_neither_ends_it_nor_bypasses_the_slew_limit",
        v["stalls"]
    );
}
