//! The `replay` device driver in the server process: `haptic-server run --recording FILE`
//! plays a recording (written here with `shm_protocol::record`'s writer) back tick for tick.
//! Observed over real shared memory: the replayed `device` frames carry the recorded
//! positions and velocities bit for bit, the server's force follows the replayed press, and
//! without `--duration-s` the run stops by itself when the recording ends.
//!
//! The test holds the server's loop at its start (`--await-worker-s`, released by creating a
//! `mesh` publisher as a worker would) until its subscribers are connected, so it sees every
//! tick from the first.
use std::process::Command;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shm_protocol::record::{RecordEntry, RecordHeader, RecordWriter, RecordedSample};
use shm_protocol::service;
use shm_protocol::{DeviceFrame, ServiceNames};
use system_tests::server_bin;
use test_support::{Proc, node, unique_prefix, until};

/// The recorded press of the default ring's top (probe radius 10 mm, ring top z = 140 mm):
/// 200 ticks 10 mm above, press to 3 mm into the ring over 400 ticks, hold 400, release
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
            let z = 0.160 - s * 0.0130;
            let x = 1e-6 * (0.37 * k as f64).sin();
            DeviceFrame {
                tool_count: 1,
                position: [x, 0.0, z],
                orientation: [0.0, 0.0, 0.0, 1.0],
                velocity: [3.7e-4 * (0.37 * k as f64).cos(), 0.0, -0.0130 * s],
                tool_positions: [[x, 0.0, z]; shm_protocol::MAX_TOOLS],
                ..DeviceFrame::default()
            }
        })
        .collect()
}

#[test]
fn replay_driver_plays_the_recording_bit_for_bit_and_the_force_follows() {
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
    let mut cmd = Command::new(server_bin());
    let _ = cmd
        .args(["run", "--prefix", &prefix, "--json"])
        .args(["--device", "replay", "--recording"])
        .arg(&path)
        .args(["--await-worker-s", "60"])
        .env("RUST_LOG", "warn");
    let mut server = Proc::spawn("haptic-server", cmd);
    let node = node();
    let deadline = Instant::now() + Duration::from_secs(120);
    let device = until(deadline, "the device service", || {
        assert!(server.is_running(), "the server exited before serving");
        service::open::<_, DeviceFrame>(&node, &names).ok()
    });
    let sub = device.subscriber_builder().create().unwrap();
    // release the server's start gate, as a worker that loaded the scene would
    let mesh = until(deadline, "the mesh service", || {
        service::open_mesh::<ipc::Service>(&node, &names).ok()
    });
    let _gate = mesh
        .publisher_builder()
        .initial_max_slice_len(3)
        .create()
        .unwrap();

    let mut received: Vec<DeviceFrame> = Vec::new();
    loop {
        let exited = !server.is_running();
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
    let exit = server.wait(Duration::from_secs(30));
    let _ = std::fs::remove_file(&path);
    assert_eq!(
        exit.code, 0,
        "the server stops cleanly at the end:\n{}",
        exit.stderr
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
    // 3 mm into the ring (about 2.2 N in the default tier: the ring is compliant)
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
            "holding 3 mm in: force {:?}",
            r.commanded_force
        );
    }
    assert!(in_range(1450, 1500).all(|r| r.commanded_force[2].abs() < 1e-9));
}
