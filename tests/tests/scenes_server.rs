//! `haptic-server run --scene` serves every shipped scene, including the multi-tool ones:
//! the grasp's three fingers (one on the simulated device, two scripted) form their regions
//! one after another, observed over real iceoryx2 shared memory.
//!
//! The grasp runs at 25 Hz: its tick costs ~10 ms in an unoptimised build (capsule contact
//! over 3024 triangles), and the scripted fingers follow the servo's wall clock, so the
//! regions form at the same scene times (0.85, 1.45, 2.05 s) at any rate. Every test uses its
//! own prefix, waits with deadlines and kills the server if it fails first.
use std::io::Read;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use shm_protocol::service;
use shm_protocol::{AnchorFrame, DeviceFrame, ServiceNames};
use system_tests::{unique_prefix, workspace_binary};

const MAX_FORCE_N: f64 = 8.5;

/// Kills the server when the test fails before it exits.
struct Guard(Option<Child>);

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(c) = &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

fn spawn_run(scene: &PathBuf, prefix: &str, rate_hz: &str, duration_s: &str) -> Guard {
    let bin = workspace_binary("haptic-server", "haptic-server");
    let child = Command::new(bin)
        .arg("run")
        .arg("--scene")
        .arg(scene)
        .args(["--prefix", prefix, "--rate-hz", rate_hz])
        .args(["--duration-s", duration_s, "--json"])
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn haptic-server");
    Guard(Some(child))
}

fn wait_exit(g: &mut Guard, within: Duration) -> (i32, String, String) {
    let child = g.0.as_mut().unwrap();
    let deadline = Instant::now() + within;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < deadline, "the server did not exit");
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut out = String::new();
    let mut err = String::new();
    let _ = child.stdout.take().unwrap().read_to_string(&mut out);
    let _ = child.stderr.take().unwrap().read_to_string(&mut err);
    let _ = g.0.take();
    (status.code().unwrap_or(-1), out, err)
}

#[test]
fn every_shipped_scene_is_served() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "the shipped scenes: {files:?}");
    for f in &files {
        let prefix = unique_prefix("scene");
        let mut g = spawn_run(f, &prefix, "50", "0.5");
        let (code, out, err) = wait_exit(&mut g, Duration::from_secs(120));
        assert_eq!(code, 0, "{} was not served:\n{err}", f.display());
        let v: serde_json::Value =
            serde_json::from_str(out.lines().last().unwrap_or("")).expect("JSON summary");
        let ticks = v["ticks"].as_u64().unwrap();
        assert!(ticks >= 10, "{}: {ticks} ticks", f.display());
        assert!(v["max_force_n"].as_f64().unwrap() <= MAX_FORCE_N);
    }
}

#[test]
fn grasp_regions_form_one_after_another_in_the_server() {
    set_log_level_from_env_or(LogLevel::Error);
    let prefix = unique_prefix("grasp");
    let names = ServiceNames::new(&prefix, "holed-cylinder-grasp").unwrap();
    let mut g = spawn_run(
        &scenes_dir().join("holed-cylinder-grasp.toml"),
        &prefix,
        "25",
        "2.8",
    );
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let anchors = loop {
        if let Ok(s) = service::open::<_, AnchorFrame>(&node, &names) {
            break s;
        }
        assert!(Instant::now() < deadline, "no anchors service");
        assert!(
            g.0.as_mut().unwrap().try_wait().unwrap().is_none(),
            "the server exited before serving"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    let device = service::open::<_, DeviceFrame>(&node, &names).unwrap();
    let a_sub = anchors.subscriber_builder().create().unwrap();
    let d_sub = device.subscriber_builder().create().unwrap();

    // the region count of each frame, in order, and the tools of the regions
    let mut counts: Vec<u32> = Vec::new();
    let mut tools_at_three: Option<Vec<u16>> = None;
    let mut tool_count = 0u32;
    let mut device_frames = 0u64;
    let mut max_device_force = 0.0f64;
    loop {
        let exited = g.0.as_mut().unwrap().try_wait().unwrap().is_some();
        while let Some(s) = a_sub.receive().unwrap() {
            let f = s.payload();
            let n = f.contact_count as usize;
            for c in &f.contacts[..n] {
                let finite = c
                    .point
                    .iter()
                    .chain(&c.normal)
                    .chain(&c.force)
                    .chain([&c.depth])
                    .all(|x| x.is_finite());
                assert!(finite, "region {c:?} is not finite");
            }
            assert!(f.displacement.as_flattened().iter().all(|x| x.is_finite()));
            if n == 3 && tools_at_three.is_none() {
                tools_at_three = Some(f.contacts[..3].iter().map(|c| c.tool).collect());
            }
            counts.push(f.contact_count);
        }
        while let Some(s) = d_sub.receive().unwrap() {
            let d = s.payload();
            device_frames += 1;
            tool_count = d.tool_count;
            let f = d.commanded_force;
            let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            assert!(n.is_finite());
            max_device_force = max_device_force.max(n);
        }
        if exited {
            break;
        }
        assert!(Instant::now() < deadline, "the grasp run did not end");
        std::thread::sleep(Duration::from_millis(5));
    }
    let (code, _out, err) = wait_exit(&mut g, Duration::from_secs(10));
    assert_eq!(code, 0, "server failed:\n{err}");
    assert!(
        device_frames > 20,
        "device frames received: {device_frames}"
    );
    assert_eq!(tool_count, 3, "every tool on the wire");
    assert!(
        max_device_force > 0.1 && max_device_force <= MAX_FORCE_N,
        "device force {max_device_force} N"
    );
    // the first frame with 1, 2 and 3 regions, in that order; never more than 3
    let first = |k: u32| counts.iter().position(|&c| c == k);
    let (f1, f2, f3) = (first(1), first(2), first(3));
    assert!(
        matches!((f1, f2, f3), (Some(a), Some(b), Some(c)) if a < b && b < c),
        "region counts rise 1 -> 2 -> 3: first at {f1:?}, {f2:?}, {f3:?} of {counts:?}"
    );
    assert!(counts.iter().all(|&c| c <= 3), "{counts:?}");
    // up to the third region the count never falls (the fingers keep closing)
    let until = f3.unwrap();
    assert!(
        counts[..=until].windows(2).all(|w| w[1] >= w[0]),
        "the count only rises while the fingers close: {counts:?}"
    );
    assert_eq!(
        tools_at_three,
        Some(vec![0, 1, 2]),
        "formation order: thumb, index, middle"
    );
}
