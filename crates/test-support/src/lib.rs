//! # test-support
//!
//! The helpers the workspace's integration and system tests share, in one place (a
//! `publish = false` crate used only as a dev-dependency):
//!
//! ```text
//! names     unique_prefix / unique_names   a service namespace no other test or run uses
//!           node                           an iceoryx2 node with quiet logs, no signal handlers
//! wait      until / wait_for               poll a condition until a deadline (never sleep-and-hope)
//! process   Proc                           a child with stdout + stderr drained, killed on drop
//!           run / stdout_ok                run a binary to completion; its stdout on success
//!           workspace_binary               a workspace binary next to the test executable
//! mesh      collect_mesh                   received `mesh` samples, checked against the rest shape
//!           assert_mesh_follows            meshes in order, from anchor frames paced on the device
//!                                          clock, never faster than the worker's fps
//! pacing    assert_paced                   sequence numbers vs device time stamps: never faster
//!                                          than the publisher's configured rate
//! help      help::assert_every_help_is_plain   every subcommand's --help is plain text
//!           help::help_snapshots           every --help as (file name, text) for snapshot
//! snapshot  snapshot::assert_snapshots     texts against committed files (BLESS=1 writes them)
//! clock     monotonic_ns                   CLOCK_MONOTONIC [ns], the clock of every header
//! ```
//!
//! Rates measured on the wall clock are *reported* (printed), not asserted: on a loaded
//! machine they say more about the machine than about the code. What the tests assert is
//! load-independent: counts, order, and the relation between sequence numbers and the
//! device clock.
#![forbid(unsafe_code)]

pub mod help;
mod mesh;
mod process;
pub mod snapshot;

pub use mesh::{MeshPacing, MeshSample, assert_mesh_follows, collect_mesh};
pub use process::{Exit, Proc, profile_dir, run, stdout_ok, workspace_binary};
/// `CLOCK_MONOTONIC` \[ns\], the clock of every header's time stamps (the workspace's one
/// clock, `wire_bridge::clock`).
pub use wire_bridge::clock::monotonic_ns;

use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shm_protocol::ServiceNames;

static COUNTER: AtomicU32 = AtomicU32::new(0);

/// A service-name prefix no other test or run uses: `test-<tag>-<pid>-<n>-<ns>`.
pub fn unique_prefix(tag: &str) -> String {
    let ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!("test-{tag}-{}-{n}-{ns}", std::process::id())
}

/// The namespace `<unique_prefix(tag)>/<scene>`; also quiets iceoryx2's log.
///
/// # Panics
///
/// If `tag` or `scene` is not a valid service-name part.
pub fn unique_names(tag: &str, scene: &str) -> ServiceNames {
    quiet_iceoryx2();
    ServiceNames::new(&unique_prefix(tag), scene).expect("valid service names")
}

/// iceoryx2 logs errors only (unless `IOX2_LOG_LEVEL` says otherwise).
pub fn quiet_iceoryx2() {
    set_log_level_from_env_or(LogLevel::Error);
}

/// An iceoryx2 node of this test process: quiet logs, no signal handlers installed.
///
/// # Panics
///
/// If the node cannot be created.
pub fn node() -> Node<ipc::Service> {
    quiet_iceoryx2();
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .expect("iceoryx2 node")
}

/// Polls `f` until it returns `Some`; panics with "timed out waiting for {what}" at `deadline`.
pub fn until<T>(deadline: Instant, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Polls `cond` until it holds; panics after `within`.
pub fn wait_for(what: &str, within: Duration, mut cond: impl FnMut() -> bool) {
    until(Instant::now() + within, what, || cond().then_some(()));
}

/// Checks a publisher's pacing on its own clock: for every sample `j` after the first,
/// `(seq_j - seq_0) / rate_hz <= (t_j - t_0) + slack`, i.e. no stretch of samples came faster
/// than the configured rate, whatever the load. `samples` are `(sequence, device time [ns])`
/// in receive order; sequences and times must rise strictly. `slack` is what the publisher's
/// schedule allows the first sample to be late by (the haptic server: its largest lateness;
/// a sleep-paced publisher: one period). Returns the device-clock rate over the samples
/// \[Hz\], for the report.
///
/// A slow machine makes the publisher slower, never faster, so this cannot fail from load;
/// it fails when the ticks outrun their schedule or the time stamps do not belong to the
/// sequence numbers.
///
/// # Panics
///
/// On fewer than two samples, a sequence or time that does not rise, or a stretch faster
/// than the rate.
pub fn assert_paced(what: &str, samples: &[(u64, u64)], rate_hz: f64, slack: Duration) -> f64 {
    assert!(samples.len() >= 2, "{what}: {} samples", samples.len());
    for w in samples.windows(2) {
        assert!(
            w[1].0 > w[0].0 && w[1].1 > w[0].1,
            "{what}: sequence and device time must rise: {:?} then {:?}",
            w[0],
            w[1]
        );
    }
    let (s0, t0) = samples[0];
    let slack_s = slack.as_secs_f64();
    for &(s, t) in &samples[1..] {
        let ticks_s = (s - s0) as f64 / rate_hz;
        let span_s = (t - t0) as f64 * 1e-9;
        assert!(
            ticks_s <= span_s + slack_s + 1e-9,
            "{what}: sequences {s0}..{s} ({ticks_s:.6} s at {rate_hz} Hz) within {span_s:.6} s \
             of device time (+ {slack_s:.6} s slack): faster than the configured rate"
        );
    }
    let (s1, t1) = samples[samples.len() - 1];
    (s1 - s0) as f64 / ((t1 - t0) as f64 * 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 kHz ticks, the first 3 ms late and caught up (two ticks 0.5 ms apart).
    fn paced() -> Vec<(u64, u64)> {
        vec![
            (10, 13_000_000),
            (11, 13_500_000),
            (12, 14_000_000),
            (13, 15_000_000),
            (14, 16_000_000),
        ]
    }

    #[test]
    fn a_caught_up_stall_is_paced_within_its_lateness() {
        let r = assert_paced("t", &paced(), 1000.0, Duration::from_millis(3));
        assert!((r - 4.0 / 3e-3).abs() < 1e-6, "{r}");
    }

    #[test]
    #[should_panic(expected = "faster than the configured rate")]
    fn ticks_faster_than_the_rate_fail() {
        let _ = assert_paced("t", &paced(), 1000.0, Duration::ZERO);
    }

    #[test]
    #[should_panic(expected = "must rise")]
    fn a_time_that_does_not_rise_fails() {
        let mut s = paced();
        s[2].1 = s[1].1;
        let _ = assert_paced("t", &s, 1000.0, Duration::from_secs(1));
    }

    #[test]
    fn unique_prefixes_differ_and_make_valid_names() {
        let (a, b) = (unique_names("x", "ring"), unique_names("x", "ring"));
        assert_ne!(a.prefix(), b.prefix());
    }

    #[test]
    fn a_process_is_waited_on_with_its_output() {
        let mut c = std::process::Command::new("sh");
        let _ = c.args(["-c", "echo out; echo err >&2; echo '{\"k\":1}'; exit 3"]);
        let e = Proc::spawn("sh", c).wait(Duration::from_secs(30));
        assert_eq!(e.code, 3);
        assert_eq!(e.stderr, "err");
        assert_eq!(e.json()["k"], 1);
    }
}
