//! The `replay` device driver in the server process: `haptic-server run --recording FILE`
//! plays a recording (written here with `shm_protocol::record`'s writer) back tick for tick.
//! Observed over real shared memory: the replayed `device` frames carry the recorded
//! positions and velocities bit for bit, the server's force follows the replayed press, and
//! without `--duration-s` the run stops by itself when the recording ends.
//!
//! The test holds the server's loop at its start (`--await-worker-s`, released by creating a
//! `mesh` publisher as a worker would) until its subscribers are connected, so it sees every
//! tick from the first.
use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shm_protocol::record::{RecordEntry, RecordHeader, RecordWriter, RecordedSample};
use shm_protocol::service;
use shm_protocol::{DeviceFrame, ServiceNames};
use system_tests::{unique_prefix, workspace_binary};

struct Guard(Option<Child>);

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(c) = &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// The recorded press of the default ring's top (probe radius 10 mm, ring top z = 140 mm):
/// 200 ticks 10 mm above, press to 0.3 mm into the ring over 400 ticks, hold 400, release
/// over 400, 100 at rest; a small x jitter so the positions' low bits are not round numbers.
fn recorded_frames() -> Vec<DeviceFrame> {
    let n = 1500;
    (0..n)
        .map(|k| {
            let s = match k {
                0..200 => 0.0,
                200..600 => (k - 200) as f64 / 400.0,
                600..1000 => 1.0,
                1000..1400 => 1.0 - (k - 1000) as f64 / 400.0,
                _ => 0.0,
            };
            let z = 0.160 - s * 0.0103;
            let x = 1e-6 * (0.37 * k as f64).sin();
            DeviceFrame {
                tool_count: 1,
                position: [x, 0.0, z],
                orientation: [0.0, 0.0, 0.0, 1.0],
                velocity: [3.7e-4 * (0.37 * k as f64).cos(), 0.0, -0.0103 * s],
                tool_positions: [[x, 0.0, z]; shm_protocol::MAX_TOOLS],
                ..DeviceFrame::default()
            }
        })
        .collect()
}

#[test]
fn replay_driver_plays_the_recording_bit_for_bit_and_the_force_follows() {
    set_log_level_from_env_or(LogLevel::Error);
    let frames = recorded_frames();
    let path = std::env::temp_dir().join(format!("systest-replay-{}.bskrec", std::process::id()));
    {
        let mut w = RecordWriter::create(&path, &RecordHeader::new("beamskel", "ring", 0)).unwrap();
        for (k, f) in frames.iter().enumerate() {
            w.write(&RecordEntry {
                received_ns: k as u64 * 1_000_000,
                sample: RecordedSample::Device(f.into()),
            })
            .unwrap();
        }
        w.flush().unwrap();
    }
    let prefix = unique_prefix("replay");
    let names = ServiceNames::new(&prefix, "ring").unwrap();
    let bin = workspace_binary("haptic-server", "haptic-server");
    let mut g = Guard(Some(
        Command::new(bin)
            .args(["run", "--prefix", &prefix, "--json"])
            .args(["--device", "replay", "--recording"])
            .arg(&path)
            .args(["--await-worker-s", "60"])
            .env("RUST_LOG", "warn")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn haptic-server"),
    ));
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let device = loop {
        if let Ok(s) = service::open::<_, DeviceFrame>(&node, &names) {
            break s;
        }
        assert!(Instant::now() < deadline, "no device service");
        assert!(
            g.0.as_mut().unwrap().try_wait().unwrap().is_none(),
            "the server exited before serving"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    let sub = device.subscriber_builder().create().unwrap();
    // release the server's start gate, as a worker that loaded the scene would
    let mesh = loop {
        if let Ok(m) = service::open_mesh::<ipc::Service>(&node, &names) {
            break m;
        }
        assert!(Instant::now() < deadline, "no mesh service");
        std::thread::sleep(Duration::from_millis(5));
    };
    let _gate = mesh
        .publisher_builder()
        .initial_max_slice_len(3)
        .create()
        .unwrap();

    let mut received: Vec<DeviceFrame> = Vec::new();
    loop {
        let exited = g.0.as_mut().unwrap().try_wait().unwrap().is_some();
        while let Some(s) = sub.receive().unwrap() {
            received.push(*s.payload());
        }
        if exited {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the replay did not stop at the end of the recording"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let child = g.0.as_mut().unwrap();
    let status = child.wait().unwrap();
    let mut err = String::new();
    let _ = child.stderr.take().unwrap().read_to_string(&mut err);
    let _ = g.0.take();
    let _ = std::fs::remove_file(&path);
    assert!(
        status.success(),
        "the server stops cleanly at the end:\n{err}"
    );

    // tick k (its sequence number) plays recorded sample k; a reader stalled for more than
    // its 128-sample buffer may lose some frames, so match by sequence, not by position
    assert!(
        received.len() >= frames.len() * 9 / 10,
        "{} frames received for {} recorded",
        received.len(),
        frames.len()
    );
    assert_eq!(received[0].header.sequence, 0, "seen from the first tick");
    assert!(
        received.last().unwrap().header.sequence >= frames.len() as u64,
        "the run went past the recording's end"
    );
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for r in &received {
        let k = r.header.sequence as usize;
        // after the last sample the last pose is held
        let want = &frames[k.min(frames.len() - 1)];
        assert_eq!(
            bits(&r.position),
            bits(&want.position),
            "position, tick {k}"
        );
        assert_eq!(
            bits(&r.velocity),
            bits(&want.velocity),
            "velocity, tick {k}"
        );
        assert_eq!(r.tool_positions[0], r.position);
        let f = r.commanded_force;
        let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        assert!(n.is_finite() && n <= 8.5, "tick {k}: force {f:?}");
    }
    // the force follows the replayed motion: none while 10 mm above, pushed up (+z) while
    // 0.3 mm into the ring
    let in_range = |a: u64, b: u64| {
        received
            .iter()
            .filter(move |r| (a..b).contains(&r.header.sequence))
    };
    assert!(in_range(0, 200).all(|r| r.commanded_force == [0.0; 3]));
    assert!(in_range(700, 1000).count() > 0);
    for r in in_range(700, 1000) {
        assert!(
            r.commanded_force[2] > 1.0,
            "holding 0.3 mm in: force {:?}",
            r.commanded_force
        );
    }
    assert!(in_range(1450, 1500).all(|r| r.commanded_force[2].abs() < 1e-9));
}
